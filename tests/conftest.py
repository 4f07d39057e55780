"""Shared fixtures: tiny command-line runs (one per policy, sharded, killed and resumed, and the
structured one overlapped, on one and on 8 devices) and the quickstart notebook, run in the
background while the other tests run.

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
import threading
import time
from concurrent.futures import Future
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


# the structured CLI run again: name -> (overlap_evaluation, on 8 forced CPU devices)
STRUCTURED_VARIANTS = {
    "sharded": ("false", True),
    "overlapped": ("true", False),
    "sharded_overlapped": ("true", True),
}


class BackgroundRuns:
    """The session's command-line runs: subprocesses started with the session, on two threads.

    The suite is mostly single-threaded tracing and compiling, so these runs use the second
    core while the other tests run; each fixture below waits for its own run.
    """

    def __init__(self, root: Path):
        self.root = root
        self.results: dict[str, Future] = {}
        self.procs: list[subprocess.Popen] = []
        self.threads: list[threading.Thread] = []

    def start(self, fixtures: set[str]) -> None:
        """Start the runs behind the fixtures the session's tests use."""
        chains: list[list[str]] = [[], []]
        if "cli_runs" in fixtures:
            chains = [["highly_structured"], ["direct", "structured"]]
        if "killed_run" in fixtures:
            chains[0] += ["killed", "resumed"]  # after the uninterrupted run: compiles cached
        if "sharded_run" in fixtures:
            chains[1].append("sharded")
        if fixtures & {"overlapped_run", "sharded_overlapped_run"}:
            chains[1].append("overlapped")
        if "sharded_overlapped_run" in fixtures:
            chains[1].append("sharded_overlapped")
        if "executed_notebook" in fixtures:
            chains[0].append("notebook")  # the chain that ends first
        for chain in filter(None, chains):
            self.results.update({name: Future() for name in chain})
            thread = threading.Thread(target=self._run_chain, args=(chain,), daemon=True)
            thread.start()
            self.threads.append(thread)

    def result(self, name: str):
        return self.results[name].result()

    def stop(self) -> None:
        for proc in self.procs:
            if proc.poll() is None:
                proc.kill()
        for thread in self.threads:
            thread.join()

    def _run_chain(self, chain: list[str]) -> None:
        for name in chain:
            try:
                self.results[name].set_result(self._step(name))
            except BaseException as err:
                self.results[name].set_exception(err)

    def _step(self, name: str):
        out = self.root / name
        if name in POLICIES:
            return self._run(train_command(f"out_dir={out}", *tiny_run(name)))
        if name in STRUCTURED_VARIANTS:
            overlap, sharded = STRUCTURED_VARIANTS[name]
            command = train_command(
                f"out_dir={out}", f"overlap_evaluation={overlap}", *tiny_run("structured")
            )
            if not sharded:
                return self._run(command)
            flags = f"{os.environ['XLA_FLAGS']} --xla_force_host_platform_device_count=8"
            return self._run(command, {"XLA_FLAGS": flags, "JAX_PLATFORMS": "cpu"})
        if name == "resumed":
            return self._run(train_command(f"resume={self.root / 'killed'}", "progress=false"))
        if name == "notebook":
            return self._execute_notebook(out)
        return self._kill_mid_run(out)

    def _popen(self, command: list[str], env: dict | None = None, **kwargs) -> subprocess.Popen:
        path = os.pathsep.join(filter(None, [REPO_ROOT, os.environ.get("PYTHONPATH")]))
        env = dict(os.environ, PYTHONPATH=path, **(env or {}))
        proc = subprocess.Popen(command, cwd=REPO_ROOT, env=env, text=True, **kwargs)
        self.procs.append(proc)
        return proc

    def _run(self, command: list[str], env: dict | None = None) -> subprocess.CompletedProcess:
        proc = self._popen(command, env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            stdout, stderr = proc.communicate(timeout=600)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise
        return subprocess.CompletedProcess(command, proc.returncode, stdout, stderr)

    def _execute_notebook(self, folder: Path) -> Path:
        """Run examples/quickstart.ipynb top to bottom in a fresh kernel; the executed copy."""
        folder.mkdir()
        shutil.copy(NOTEBOOK, folder / NOTEBOOK.name)
        command = [sys.executable, "-m", "jupyter", "execute", "--timeout=900", "--output=run"]
        done = self._run([*command, str(folder / NOTEBOOK.name)])
        assert done.returncode == 0, done.stderr[-3000:]
        return folder / "run.ipynb"

    def _kill_mid_run(self, run_dir: Path) -> dict:
        """SIGKILL the highly structured run once its second checkpoint is written."""
        command = train_command(f"out_dir={run_dir}", *tiny_run("highly_structured"))
        proc = self._popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.time() + 300
        while not (run_dir / "checkpoints" / "2").is_dir() and time.time() < deadline:
            if proc.poll() is not None:
                break
            time.sleep(0.05)
        alive = proc.poll() is None
        if alive:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
        return {"run_dir": run_dir, "alive": alive, "finished": (run_dir / "summary.json").exists()}


@pytest.fixture(scope="session", autouse=True)
def background_runs(request, tmp_path_factory):
    """Starts the runs that the collected tests' fixtures need."""
    runs = BackgroundRuns(tmp_path_factory.mktemp("cli_runs"))
    items = request.session.items  # a notebook item has no fixtures
    runs.start({name for item in items for name in getattr(item, "fixturenames", ())})
    yield runs
    runs.stop()


def _finished(done: subprocess.CompletedProcess) -> None:
    assert done.returncode == 0, done.stderr[-2000:]


@pytest.fixture(scope="session")
def cli_runs(background_runs):
    """policy -> run folder of a finished tiny CLI run (6 chunks, 2 seeds)."""
    for policy in POLICIES:
        _finished(background_runs.result(policy))
    return {policy: background_runs.root / policy for policy in POLICIES}


@pytest.fixture(scope="session")
def executed_notebook(background_runs) -> Path:
    """examples/quickstart.ipynb as run by a fresh Jupyter kernel (in the background)."""
    return background_runs.result("notebook")


@pytest.fixture(scope="session")
def killed_run(background_runs, cli_runs):
    """The highly structured CLI run, SIGKILLed after its second checkpoint, then resumed with
    `resume=`: {"run_dir", "alive" (when killed), "finished" (when killed), "resume" (the
    resume's CompletedProcess)}."""
    return background_runs.result("killed") | {"resume": background_runs.result("resumed")}


@pytest.fixture(scope="session")
def sharded_run(background_runs, cli_runs):
    """Run folder of the structured CLI run again with 8 forced CPU devices."""
    _finished(background_runs.result("sharded"))
    return background_runs.root / "sharded"


@pytest.fixture(scope="session")
def overlapped_run(background_runs) -> Path:
    """Run folder of the structured CLI run with overlap_evaluation=true (TD3: one evaluation in
    flight here, so 7 chunks for 6 points)."""
    _finished(background_runs.result("overlapped"))
    return background_runs.root / "overlapped"


@pytest.fixture(scope="session")
def sharded_overlapped_run(background_runs, overlapped_run) -> Path:
    """Run folder of the overlapped structured CLI run again with 8 forced CPU devices."""
    _finished(background_runs.result("sharded_overlapped"))
    return background_runs.root / "sharded_overlapped"


BACKGROUND_FIXTURES = {
    "cli_runs",
    "killed_run",
    "sharded_run",
    "overlapped_run",
    "sharded_overlapped_run",
    "executed_notebook",
}


def pytest_collection_modifyitems(items: list) -> None:
    """Tests that wait for a background run are slow (end to end through the command line) and
    go last (a stable sort keeps the order within each group), so the main process works
    meanwhile instead of waiting for them."""
    for item in items:
        if BACKGROUND_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)
    items.sort(key=lambda item: bool(BACKGROUND_FIXTURES & set(getattr(item, "fixturenames", ()))))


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
