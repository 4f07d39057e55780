"""Shared fixtures: tiny command-line runs (one per policy, sharded, killed and resumed, and the
structured one overlapped, on one and on 8 devices) and the quickstart notebook, each run once
per session by the worker that runs their tests (`pytest -n 2`: see
`pytest_collection_modifyitems`).

Compiled programs are also kept in a persistent JAX cache for the session (set up before
pytest-xdist starts its workers, so they and every subprocess share it through the environment):
a test that runs the fixture's exact CLI config again, in this process or another, loads the
executable instead of compiling it for another minute. XLA's CPU backend compiles at its lowest
optimization level (also inherited).
"""

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", tempfile.mkdtemp(prefix="mjx_quad_jax_cache_"))
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "1")
# The suite's time is mostly XLA compiling tiny programs: LLVM's cheapest optimization level
# compiles about 20 % faster here, and the programs it makes run just as correctly.
if "xla_backend_optimization_level" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = (
        os.environ.get("XLA_FLAGS", "") + " --xla_backend_optimization_level=0"
    ).strip()

# Tests import the benchmark scripts (`from benchmarks import rise_steps`): the repository root.
REPO_ROOT = str(Path(__file__).resolve().parent.parent)
if REPO_ROOT not in sys.path:
    sys.path.insert(0, REPO_ROOT)

import jax  # noqa: E402
import pytest  # noqa: E402

from mjx_quad.run.compilation_cache import use_compilation_cache  # noqa: E402

use_compilation_cache(os.environ)  # the folder set above, or none where the caller set it empty
jax.config.update(
    "jax_persistent_cache_min_compile_time_secs",
    float(os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"]),
)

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
POLICIES = ("direct", "structured", "highly_structured")


def tiny_run(policy: str) -> list[str]:
    """Overrides of a run small enough for a test: few steps, tiny networks of its algorithm."""
    networks = TINY_NETWORKS["ddpg" if policy == "highly_structured" else "td3"]
    return [f"policy={policy}", *TINY_RUN, *networks]


NOTEBOOK = Path(REPO_ROOT) / "examples" / "quickstart.ipynb"


@pytest.fixture
def keep_compilation_cache():
    """Put JAX's cache setting back as the test found it (tests that change it use this)."""
    before = jax.config.jax_compilation_cache_dir
    yield
    jax.config.update("jax_compilation_cache_dir", before)


def one_sentence_exit(capsys, call, *args) -> str:
    """Run `call(*args)`, which must exit with code 2 after one line on stderr; return the line."""
    with pytest.raises(SystemExit) as stop:
        call(*args)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def unusable_cache_folder(tmp_path: Path) -> str:
    """A cache path under a plain file, so no folder can be made there."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    return str(blocker / "cache")


def damage_checkpoint(run_dir: Path, step: int) -> None:
    """Cut every data file of checkpoint `step` to a third, as a copy cut short would."""
    for path in (Path(run_dir) / "checkpoints" / str(step)).rglob("*"):
        if path.is_file() and path.stat().st_size > 0 and "process" in str(path):
            path.write_bytes(path.read_bytes()[: path.stat().st_size // 3])


def checkpoint_steps(run_dir: Path) -> list[int]:
    """The chunks with a checkpoint in `run_dir/checkpoints`, oldest first."""
    return sorted(
        int(p.name) for p in (Path(run_dir) / "checkpoints").iterdir() if p.name.isdigit()
    )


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
def overlapped_run(cli_root) -> Path:
    """Run folder of the structured CLI run with overlap_evaluation=true (TD3: one evaluation in
    flight here, so 7 chunks for 6 points)."""
    out = cli_root / "overlapped"
    _finished(run_cli(f"out_dir={out}", "overlap_evaluation=true", *tiny_run("structured")))
    return out


@pytest.fixture(scope="session")
def sharded_overlapped_run(cli_root, overlapped_run) -> Path:
    """Run folder of the overlapped structured CLI run again with 8 forced CPU devices."""
    out = cli_root / "sharded_overlapped"
    overrides = (f"out_dir={out}", "overlap_evaluation=true", *tiny_run("structured"))
    _finished(run_cli(*overrides, env=ON_8_DEVICES))
    return out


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
    "cli_overlapped_runs": {"overlapped_run", "sharded_overlapped_run"},
    "cli_notebook": {"executed_notebook"},
}


def _cli_group(item) -> str | None:
    fixtures = set(getattr(item, "fixturenames", ()))
    return next((group for group, names in CLI_GROUPS.items() if names & fixtures), None)


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(items: list) -> None:
    """Tests of the command-line runs are slow (end to end through subprocesses) and grouped by
    the runs they read, for pytest-xdist's `--dist loadgroup`, so one worker makes each run once;
    every other module is a group of its own, so its module fixtures compile once. The groups
    with slow tests go first, the command-line ones before all (the longest work first keeps
    both workers busy to the end); a stable sort keeps the order within each."""
    groups = {}
    for item in items:
        cli_group = _cli_group(item)
        if cli_group:
            item.add_marker(pytest.mark.slow)
        groups[item] = cli_group or item.nodeid.split("::")[0]
        item.add_marker(pytest.mark.xdist_group(groups[item]))
    slow_groups = {groups[item] for item in items if item.get_closest_marker("slow")}
    rank = {group: i for i, group in enumerate(CLI_GROUPS)}
    items.sort(
        key=lambda item: (rank.get(groups[item], len(rank)), groups[item] not in slow_groups)
    )


def hand_set_actor(seeds: int) -> dict:
    """`seeds` copies of a linear-sigmoid actor whose action is `planner.reference_action()` at
    any v_d (the hand-set trot as a trained highly structured actor)."""
    import jax.numpy as jnp

    from mjx_quad.learn.agents import one_step_ddpg
    from mjx_quad.sim.controllers import planner

    target = jnp.clip(planner.reference_action(), 1e-4, 1 - 1e-4)
    params = one_step_ddpg.init(
        jax.random.PRNGKey(0), 16, one_step_ddpg.OneStepDDPGConfig()
    ).actor_params
    linear = {"kernel": jnp.zeros((1, 16)), "bias": jnp.log(target / (1 - target))}
    params = {"params": {"linear": linear}} | {k: v for k, v in params.items() if k != "params"}
    return jax.tree.map(lambda x: jnp.stack([x] * seeds), params)
