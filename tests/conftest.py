"""Shared fixtures: tiny command-line runs (one per policy, sharded, killed and resumed, and the
structured one overlapped, on one and on 8 devices) and the quickstart notebook, each a session
fixture run in subprocesses by the pytest-xdist worker whose tests use it (see
`pytest_collection_modifyitems`; pyproject.toml runs two workers).

Compiled programs are also kept in a persistent JAX cache for the session (subprocesses inherit
it through the environment), so a test that runs the fixture's exact CLI config again, in this
process or another, loads the executable instead of compiling it for another minute. XLA's
CPU backend compiles at its lowest optimization level (also inherited).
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

from mjx_quad.compilation_cache import use_compilation_cache  # noqa: E402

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


def _environment(extra: dict | None = None) -> dict:
    """This process's environment with the repository on PYTHONPATH, and `extra`."""
    path = os.pathsep.join(filter(None, [REPO_ROOT, os.environ.get("PYTHONPATH")]))
    return dict(os.environ, PYTHONPATH=path, **(extra or {}))


def _start(command: list[str], log: Path, env: dict | None = None) -> subprocess.Popen:
    """Start `command` from the repository root, its output going to `log`."""
    with log.open("w") as out:
        proc = subprocess.Popen(
            command, cwd=REPO_ROOT, env=_environment(env), stdout=out, stderr=out
        )
    proc.log = log
    return proc


def _finished(*procs: subprocess.Popen) -> None:
    """Wait for every process; each must exit 0 (else the end of its output is shown)."""
    for proc in procs:
        if proc.wait(timeout=900) != 0:
            tail = proc.log.read_text()[-3000:]
            raise AssertionError(f"{' '.join(map(str, proc.args))} failed:\n{tail}")


def _cli_run(root: Path, name: str, *overrides: str, env: dict | None = None) -> subprocess.Popen:
    return _start(train_command(f"out_dir={root / name}", *overrides), root / f"{name}.log", env)


def _on_8_devices() -> dict:
    return {
        "XLA_FLAGS": f"{os.environ['XLA_FLAGS']} --xla_force_host_platform_device_count=8",
        "JAX_PLATFORMS": "cpu",
    }


@pytest.fixture(scope="session")
def cli_runs(tmp_path_factory) -> dict[str, Path]:
    """policy -> run folder of a finished tiny CLI run (6 chunks, 2 seeds); the three run at
    once, in three processes."""
    root = tmp_path_factory.mktemp("cli_runs")
    _finished(*[_cli_run(root, policy, *tiny_run(policy)) for policy in POLICIES])
    return {policy: root / policy for policy in POLICIES}


@pytest.fixture(scope="session")
def killed_run(cli_runs, tmp_path_factory) -> dict:
    """The highly structured CLI run, SIGKILLed after its second checkpoint (its programs come
    from the compilation cache), then resumed with `resume=`: {"run_dir", "alive" (when
    killed), "finished" (when killed), "resume" (the resume's CompletedProcess)}."""
    run_dir = tmp_path_factory.mktemp("killed") / "run"
    proc = _cli_run(run_dir.parent, "run", *tiny_run("highly_structured"))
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
    command = train_command(f"resume={run_dir}", "progress=false")
    resume = subprocess.run(
        command, cwd=REPO_ROOT, env=_environment(), capture_output=True, text=True, timeout=900
    )
    return {"run_dir": run_dir, "alive": alive, "finished": finished, "resume": resume}


@pytest.fixture(scope="session")
def sharded_run(cli_runs, tmp_path_factory) -> Path:
    """Run folder of the structured CLI run again with 8 forced CPU devices."""
    root = tmp_path_factory.mktemp("sharded")
    _finished(_cli_run(root, "run", *tiny_run("structured"), env=_on_8_devices()))
    return root / "run"


@pytest.fixture(scope="session")
def overlapped_runs(tmp_path_factory) -> dict[str, Path]:
    """The structured CLI run with overlap_evaluation=true (TD3: one evaluation in flight here,
    so 7 chunks for 6 points), on one device ("plain") and on 8 forced CPU devices ("sharded"),
    at once in two processes."""
    root = tmp_path_factory.mktemp("overlapped")
    overrides = ("overlap_evaluation=true", *tiny_run("structured"))
    _finished(
        _cli_run(root, "plain", *overrides),
        _cli_run(root, "sharded", *overrides, env=_on_8_devices()),
    )
    return {"plain": root / "plain", "sharded": root / "sharded"}


@pytest.fixture(scope="session")
def overlapped_run(overlapped_runs) -> Path:
    return overlapped_runs["plain"]


@pytest.fixture(scope="session")
def executed_notebook(tmp_path_factory) -> Path:
    """examples/quickstart.ipynb run top to bottom by a fresh Jupyter kernel; the executed copy."""
    folder = tmp_path_factory.mktemp("notebook")
    shutil.copy(NOTEBOOK, folder / NOTEBOOK.name)
    command = [sys.executable, "-m", "jupyter", "execute", "--timeout=900", "--output=run"]
    _finished(_start([*command, str(folder / NOTEBOOK.name)], folder / "jupyter.log"))
    return folder / "run.ipynb"


# tests that share a CLI fixture run in one pytest-xdist worker (the fixture runs once); the
# others go by module, so a module's fixtures run once too
CLI_FIXTURE_GROUPS = {
    "cli_runs": "cli_runs",
    "killed_run": "cli_runs",
    "sharded_run": "cli_runs",
    "overlapped_run": "overlapped_runs",
    "overlapped_runs": "overlapped_runs",
    "executed_notebook": "notebook",
}


def pytest_collection_modifyitems(items: list) -> None:
    """Tests that use a CLI run are slow (end to end through the command line); every test gets
    its pytest-xdist group."""
    for item in items:
        names = set(getattr(item, "fixturenames", ()))
        groups = [group for name, group in CLI_FIXTURE_GROUPS.items() if name in names]
        if groups:
            item.add_marker(pytest.mark.slow)
        item.add_marker(pytest.mark.xdist_group(groups[0] if groups else item.path.stem))


def hand_set_actor(seeds: int) -> dict:
    """`seeds` copies of a linear-sigmoid actor whose action is `planner.reference_action()` at
    any v_d (the hand-set trot as a trained highly structured actor)."""
    import jax.numpy as jnp

    from mjx_quad.agents import one_step_ddpg
    from mjx_quad.controllers import planner

    target = jnp.clip(planner.reference_action(), 1e-4, 1 - 1e-4)
    params = one_step_ddpg.init(
        jax.random.PRNGKey(0), 16, one_step_ddpg.OneStepDDPGConfig()
    ).actor_params
    linear = {"kernel": jnp.zeros((1, 16)), "bias": jnp.log(target / (1 - target))}
    params = {"params": {"linear": linear}} | {k: v for k, v in params.items() if k != "params"}
    return jax.tree.map(lambda x: jnp.stack([x] * seeds), params)
