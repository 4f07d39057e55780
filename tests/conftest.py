"""Shared, compiled-once fixtures: one tiny command-line run per policy."""

import pytest

from mjx_quad.train import main

TINY_RUN = [
    "task.episode_steps=20",
    "total_steps=240",
    "eval_every=40",
    "num_envs=2",
    "eval_episodes=2",
    "random_steps=20",
    "buffer_size=200",
    "seeds=2",
    "agent.batch_size=8",
    "agent.actor_hidden=[16]",
    "agent.critic_hidden=[16]",
    "agent.ddpg_updates=2",
    "progress=false",
]
POLICIES = ("direct", "structured", "highly_structured")


@pytest.fixture(scope="session")
def cli_runs(tmp_path_factory):
    """policy -> run folder of a finished tiny CLI run (6 chunks, 2 seeds)."""
    root = tmp_path_factory.mktemp("cli_runs")
    runs = {}
    for policy in POLICIES:
        run_dir = root / policy
        assert main([f"policy={policy}", f"out_dir={run_dir}", *TINY_RUN]) == 0
        runs[policy] = run_dir
    return runs
