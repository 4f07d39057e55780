"""Tiny command-line runs (one per policy, sharded, killed and resumed) and the quickstart
notebook, as session fixtures: each is
made once per session, by the worker that runs their tests (`xdist_groups` puts the tests of a
family of runs, `CLI_GROUPS`, on one worker).
"""

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO_ROOT = str(Path(__file__).resolve().parent.parent)

TINY_RUN = [
    "task.episode_steps=20",
    "total_steps=240",
    "eval_every=40",
    "num_envs=2",
    "eval_episodes=2",
    "random_steps=20",
    "buffer_size=200",
    "seeds=2",
    "progress=false",
]
TINY_NETWORKS = {
    "td3": ["td3.batch_size=8", "td3.actor_hidden=[16]", "td3.critic_hidden=[16]"],
    "ddpg": ["ddpg.batch_size=8", "ddpg.critic_hidden=[16]", "ddpg.num_updates=2"],
}
# the direct policy's command line is the structured one's (both TD3); the residual policy adds
# the gait clock to the observation and the anchored actor
POLICIES = ("structured", "highly_structured", "residual")


def tiny_run(policy: str) -> list[str]:
    """Overrides of a run small enough for a test: few steps, tiny networks of its algorithm."""
    networks = TINY_NETWORKS["ddpg" if policy == "highly_structured" else "td3"]
    own = ["task.residual_bound=0.04"] if policy == "residual" else []  # a task setting's path
    return [f"policy={policy}", *TINY_RUN, *networks, *own]


NOTEBOOK = Path(REPO_ROOT) / "examples" / "quickstart.ipynb"


def train_command(*overrides: str) -> list[str]:
    """`python -m mjx_quad.train OVERRIDES...` as an argument list."""
    return [sys.executable, "-m", "mjx_quad.train", *overrides]


def subprocess_env(extra: dict | None = None) -> dict:
    """This process's environment for a subprocess run from the repository root, which it can
    import, with `extra` on top."""
    path = os.pathsep.join(filter(None, [REPO_ROOT, os.environ.get("PYTHONPATH")]))
    return dict(os.environ, PYTHONPATH=path, **(extra or {}))


def run_cli(*overrides: str, env: dict | None = None) -> subprocess.CompletedProcess:
    """`python -m mjx_quad.train OVERRIDES...` run to its end from the repository root."""
    return subprocess.run(
        train_command(*overrides),
        cwd=REPO_ROOT,
        env=subprocess_env(env),
        capture_output=True,
        text=True,
        timeout=600,
    )


def _finished(done: subprocess.CompletedProcess) -> None:
    assert done.returncode == 0, done.stderr[-2000:]


ON_8_DEVICES = {
    "XLA_FLAGS": f"{os.environ['XLA_FLAGS']} --xla_force_host_platform_device_count=8",
    "JAX_PLATFORMS": "cpu",
}


@pytest.fixture(scope="session")
def cli_root(tmp_path_factory) -> Path:
    """The folder of the session's command-line runs."""
    return tmp_path_factory.mktemp("cli_runs")


@pytest.fixture(scope="session")
def cli_runs(cli_root):
    """policy -> run folder of a finished tiny CLI run (6 chunks, 2 seeds)."""
    for policy in POLICIES:
        _finished(run_cli(f"out_dir={cli_root / policy}", *tiny_run(policy)))
    return {policy: cli_root / policy for policy in POLICIES}


@pytest.fixture(scope="session")
def killed_run(cli_root, cli_runs):
    """The highly structured CLI run (its compiles cached by `cli_runs`), SIGKILLed once its
    second checkpoint is written, then resumed with `resume=`: {"run_dir", "alive" (when
    killed), "finished" (when killed), "resume" (the resume's CompletedProcess)}."""
    run_dir = cli_root / "killed"
    proc = subprocess.Popen(
        train_command(f"out_dir={run_dir}", *tiny_run("highly_structured")),
        cwd=REPO_ROOT,
        env=subprocess_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 300
    while not (run_dir / "checkpoints" / "2").is_dir() and time.time() < deadline:
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    alive = proc.poll() is None
    if alive:
        os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = (run_dir / "summary.json").exists()
    resume = run_cli(f"resume={run_dir}", "progress=false")
    return {"run_dir": run_dir, "alive": alive, "finished": finished, "resume": resume}


@pytest.fixture(scope="session")
def sharded_run(cli_root, cli_runs):
    """Run folder of the structured CLI run again with 8 forced CPU devices."""
    _finished(run_cli(f"out_dir={cli_root / 'sharded'}", *tiny_run("structured"), env=ON_8_DEVICES))
    return cli_root / "sharded"


@pytest.fixture(scope="session")
def executed_notebook(tmp_path_factory) -> Path:
    """examples/quickstart.ipynb as run top to bottom by a fresh Jupyter kernel."""
    folder = tmp_path_factory.mktemp("notebook")
    shutil.copy(NOTEBOOK, folder / NOTEBOOK.name)
    command = [sys.executable, "-m", "jupyter", "execute", "--timeout=900", "--output=run"]
    done = subprocess.run(
        [*command, str(folder / NOTEBOOK.name)],
        cwd=REPO_ROOT,
        env=subprocess_env(),
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return folder / "run.ipynb"


# xdist group -> the session fixtures of its command-line runs; each family's runs are made
# once, by the worker that runs the group
CLI_GROUPS = {
    "cli_runs": {"cli_runs", "killed_run", "sharded_run"},
    "cli_notebook": {"executed_notebook"},
}
