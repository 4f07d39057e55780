"""The training command, `python -m mjx_quad.train policy=highly_structured seeds=5 total_steps=3e5`
(`mjx_quad/train.py` calls `main`).

Trains `seeds` runs at once (vmapped), one evaluation period per jitted chunk, and writes a run
folder (see `run_folder`). Any field of `config.TrainConfig` can be overridden as key=value.
Bad input ends with one sentence on stderr and exit code 2. SIGTERM or Ctrl-C during training
stops a run once the chunk in progress is checkpointed, with a notice when the signal comes and
one sentence naming the `resume=` that continues it (exit code 128 + the signal's number); a
second one kills it at once. Compiled programs are kept in JAX's persistent cache
(`~/.cache/mjx_quad/jax`, or `JAX_COMPILATION_CACHE_DIR`; empty turns it off).
"""

import contextlib
import dataclasses
import os
import shutil
import signal
import sys
import time
from collections.abc import Iterator
from datetime import datetime
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from tensorboardX import SummaryWriter
from tqdm import tqdm

from mjx_quad.errors import ConfigError, ModelError, check_path_kind, error_line
from mjx_quad.learn.algorithms import algorithm_spec
from mjx_quad.learn.config import TrainConfig
from mjx_quad.learn.make_train import make_train, seed_keys
from mjx_quad.run import checkpoints, run_folder
from mjx_quad.run.chunk_loop import run_chunks
from mjx_quad.run.cli_config import help_text, parse_overrides
from mjx_quad.run.compilation_cache import use_compilation_cache
from mjx_quad.run.garbage_collection import collect_less_often
from mjx_quad.run.sharding import compile_chunk, devices_used, sharded_programs
from mjx_quad.run.validation import validate


class TrainingFault(RuntimeError):
    """Training produced non-finite parameters; the message names the seed and the step."""


class TrainingStopped(RuntimeError):
    """A signal stopped the run; the message says what is checkpointed and how to go on."""

    def __init__(self, message: str, exit_code: int):
        super().__init__(message)
        self.exit_code = exit_code


STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT)  # `timeout`, SLURM, `docker stop`; Ctrl-C


class StopRequest:
    """A signal handler that only takes note, so that the training loop stops at a chunk's end,
    after its checkpoint, and not wherever the signal lands (a checkpoint half written, or a
    finished chunk not yet saved). It hands both signals back to the system's default, so a
    second one kills the process at once (the checkpoints already on disk survive that)."""

    def __init__(self):
        self.received: signal.Signals | None = None

    def __call__(self, signum: int, frame) -> None:
        self.received = signal.Signals(signum)
        for s in STOP_SIGNALS:
            signal.signal(s, signal.SIG_DFL)
        notice = (
            f"\n{self.received.name}: stopping after the chunk in progress is checkpointed "
            "(send it again to stop at once)\n"
        )
        with contextlib.suppress(OSError):  # not print: the signal may land inside a write
            os.write(2, notice.encode())

    def error(self, run_dir: Path, saved: int, chunks: int) -> TrainingStopped:
        """The error that ends the run, with `saved` of its `chunks` checkpointed."""
        name = self.received.name
        if saved:
            message = (
                f"{name} stopped the run with {saved} of {chunks} chunks checkpointed: "
                f"continue it with resume={run_dir}"
            )
        else:
            message = (
                f"{name} stopped the run before its first checkpoint, so there is nothing to "
                f"resume: start it again (out_dir={run_dir} overwrite=true reuses the folder)"
            )
        return TrainingStopped(message, 128 + int(self.received))


@contextlib.contextmanager
def stop_on_signals() -> Iterator[StopRequest]:
    """While inside, SIGTERM (`timeout`, SLURM, `docker stop`) and SIGINT (Ctrl-C) are noted by
    the StopRequest yielded; the previous handlers come back on leaving."""
    request = StopRequest()
    previous = {s: signal.signal(s, request) for s in STOP_SIGNALS}
    try:
        yield request
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def choose_run_dir(cfg: TrainConfig) -> Path:
    """The run folder's path, refusing an existing non-empty one unless told to overwrite."""
    if cfg.out_dir:
        run_dir = Path(cfg.out_dir)
        check_path_kind("out_dir", run_dir)
    else:
        run_dir = Path("runs") / f"{cfg.policy}-{datetime.now():%Y%m%d-%H%M%S}"
    if run_dir.exists() and any(run_dir.iterdir()) and not cfg.overwrite:
        raise ConfigError(
            f"run folder {run_dir} already exists: pass resume={run_dir} to continue it "
            "or overwrite=true to replace it"
        )
    return run_dir


def resumed_config(cfg: TrainConfig, overrides: list[str]) -> TrainConfig:
    """The config of the run folder named by `resume=`; other overrides are refused."""
    extra = [o for o in overrides if o.split("=", 1)[0].strip() not in ("resume", "progress")]
    if extra:
        raise ConfigError(
            f"resume takes the run's saved config: drop {', '.join(extra)} "
            "(only progress= may be given)"
        )
    check_path_kind("resume", cfg.resume, "run folder")
    saved = run_folder.read_config(cfg.resume)
    try:
        validate(saved)  # the file may have been edited since the run started
    except ConfigError as err:
        raise ConfigError(f"config.yaml holds an invalid config: {err}") from None
    return dataclasses.replace(saved, resume=cfg.resume, progress=cfg.progress)


def check_finite(state, chunk: int, cfg: TrainConfig) -> None:
    """Stop with a TrainingFault if any seed's agent holds non-finite numbers."""
    finite = jax.vmap(
        lambda agent: jnp.all(jnp.stack([jnp.all(jnp.isfinite(x)) for x in jax.tree.leaves(agent)]))
    )(state.agent)
    bad = np.nonzero(~np.asarray(finite))[0]
    if bad.size:
        steps = int(np.asarray(state.progress.env_steps)[bad[0]])
        raise TrainingFault(
            f"seed {int(bad[0])} has non-finite network parameters or optimizer state after "
            f"chunk {chunk + 1} ({steps} env steps); the last good checkpoint is kept"
        )


def check_resumed_progress(training, progress, done: int, run_dir: Path) -> None:
    """A ConfigError unless the restored counters are those of `done` chunks of this config.

    The chunk index tells TD3 where its runs are (random phase or not), and the env-step
    targets place every curve point on the grid, so a config.yaml edited without changing any
    shape (say eval_every and total_steps scaled alike) would otherwise go on from the wrong
    place without a word.
    """
    cfg = training.config
    points = min(done, cfg.num_evaluations)  # each chunk records one point
    recorded = run_folder.recorded_evaluations(progress)
    # the algorithm's chunks may run past their targets (one-step DDPG's by less than a round
    # of whole episodes; TD3's not at all)
    least = points * cfg.eval_every
    over = algorithm_spec(cfg.algorithm).chunk_overshoot(cfg)
    steps = np.asarray(progress.env_steps)
    problem = None
    if recorded != points:
        problem = f"holds {recorded} curve points where {done} chunks of this config make {points}"
    elif steps.min() < least or steps.max() > least + over:
        held = f"{steps.min()}" if steps.min() == steps.max() else f"{steps.min()}–{steps.max()}"
        made = f"{least}" if not over else f"{least}–{least + over}"
        problem = f"holds {held} env steps per run where {done} chunks of this config make {made}"
    if problem:
        raise ConfigError(
            f"checkpoint {run_dir / checkpoints.CHECKPOINT_DIR / str(done)} {problem}: was "
            "config.yaml edited after the run started?"
        )


def train(cfg: TrainConfig, stop: StopRequest | None = None) -> tuple[Path, dict]:
    """Train (or resume) and write the run folder; returns it and the summary. Once `stop` has
    noted a signal, the run ends at the next chunk boundary with TrainingStopped."""
    run_dir = Path(cfg.resume) if cfg.resume else choose_run_dir(cfg)
    training = make_train(cfg)  # fails on a bad robot XML before anything is written

    start = time.perf_counter()
    keys = seed_keys(cfg)
    init, chunk, shardings = sharded_programs(training, keys)
    if cfg.resume:
        done, state, problems = checkpoints.restore_latest(run_dir, jax.eval_shape(init, keys))
        for problem in problems:
            print(f"warning: {problem}; resuming after chunk {done}", file=sys.stderr)
        check_resumed_progress(training, state.progress, done, run_dir)
        state = jax.device_put(state, shardings)
    else:
        try:
            if run_dir.exists() and cfg.overwrite:
                shutil.rmtree(run_dir)
            run_dir.mkdir(parents=True, exist_ok=True)
            run_folder.write_config(run_dir, cfg)
        except OSError as err:
            raise ConfigError(f"cannot write the run folder {run_dir}: {err.strerror}") from None
        done, state, problems = 0, init(keys), []
    chunk = compile_chunk(chunk, state)
    compile_seconds = time.perf_counter() - start

    progress = jax.device_get(state.progress)
    data = run_folder.write_curves(run_dir, cfg, progress)  # a resumed, finished run: no chunk
    if done:  # a kill while the best policy was being replaced left none
        run_folder.save_best_policy(run_dir, progress.best_actor)
    writer = tensorboard_writer(run_dir, cfg, progress, done)
    bar = tqdm(total=cfg.total_steps, unit="step", disable=not cfg.progress, dynamic_ncols=True)
    run_seconds = 0.0
    try:
        with checkpoints.manager(run_dir) as manager:
            if stop is not None and stop.received is not None:
                raise stop.error(run_dir, done, training.num_chunks)
            for end in run_chunks(training, chunk, state, first=done):
                i, state = end.index, end.state
                check_finite(state, i, cfg)
                checkpoints.save(manager, i + 1, state)
                progress = jax.device_get(state.progress)
                steps = int(np.min(progress.env_steps))
                run_seconds = end.seconds
                bar.update(min(steps, cfg.total_steps) - bar.n)
                point = end.index
                bar.set_postfix(
                    {
                        "steps/s": f"{np.sum(progress.env_steps) / end.seconds:,.0f}",
                        "eval": f"{np.mean(progress.eval_returns[:, point]):.1f}",
                        "best": f"{np.mean(progress.best_return):.1f}",
                    }
                )
                step = int(run_folder.grid(cfg)[point])
                names = cfg.policy_spec.action_names
                run_folder.write_tensorboard(writer, progress, point, step, names)
                data = run_folder.write_curves(run_dir, cfg, progress)
                run_folder.save_best_policy(run_dir, progress.best_actor)
                if stop is not None and stop.received is not None and i + 1 < training.num_chunks:
                    raise stop.error(run_dir, i + 1, training.num_chunks)
    finally:
        bar.close()
        writer.close()
    timing = {
        "compile_seconds": compile_seconds,
        "run_seconds": run_seconds,
        "device": jax.devices()[0].device_kind,
        "devices": devices_used(shardings),
        "resumed_at_chunk": done if cfg.resume else None,
        "damaged_checkpoints": problems,
        "compilation_cache_dir": jax.config.jax_compilation_cache_dir or None,
        # a GPU run repeats bit for bit only with --xla_gpu_deterministic_ops=true (PERFORMANCE.md)
        "xla_flags": os.environ.get("XLA_FLAGS", ""),
    }
    return run_dir, run_folder.write_summary(run_dir, cfg, data, timing)


def tensorboard_writer(run_dir: Path, cfg: TrainConfig, progress, done: int) -> SummaryWriter:
    """The run's TensorBoard writer. A resumed run's events are written anew from its checkpoint,
    which holds every evaluation so far (with the resume's wall time): tensorboardX writes from
    a queue, so a killed writer can lose its last events, and a chunk that ran after the newest
    checkpoint must not show twice."""
    tb_dir = run_dir / "tb"
    if done and tb_dir.exists():
        shutil.rmtree(tb_dir)
    writer = SummaryWriter(str(tb_dir))
    steps, names = run_folder.grid(cfg), cfg.policy_spec.action_names
    for evaluation in range(run_folder.recorded_evaluations(progress)):
        run_folder.write_tensorboard(writer, progress, evaluation, int(steps[evaluation]), names)
    return writer


def summary_line(run_dir: Path, summary: dict) -> str:
    """The one line printed at the end of a run."""
    rise = summary["rise_step"]
    best = np.nanmean([np.nan if b is None else b for b in summary["best_return_per_seed"]])
    return (
        f"{summary['policy']} ({summary['seeds']} seeds, early stop "
        f"{'on' if summary['early_stop'] else 'off'}): highest mean eval return "
        f"{summary['highest_reward']:.1f}, best per seed mean {best:.1f}, rise step "
        f"{rise if rise is not None else 'not reached'}, run {summary['run_seconds']:.1f} s + "
        f"compile {summary['compile_seconds']:.1f} s on {summary['device']} -> {run_dir}"
    )


def main(argv: list[str] | None = None) -> int:
    """Parse overrides, train, print the summary line; 2 on bad input, 3 on non-finite
    parameters, 128 + the signal when a signal stopped the run."""
    argv = sys.argv[1:] if argv is None else argv
    if any(a in ("-h", "--help") for a in argv):
        print(help_text())
        return 0
    collect_less_often()
    try:
        use_compilation_cache(os.environ)
        cfg = parse_overrides(argv)
        if cfg.resume:
            cfg = resumed_config(cfg, argv)
        with stop_on_signals() as stop:
            run_dir, summary = train(cfg, stop)
    except (ConfigError, ModelError) as err:
        print(error_line(err), file=sys.stderr)
        return 2
    except TrainingFault as err:
        print(error_line(err), file=sys.stderr)
        return 3
    except TrainingStopped as err:
        print(error_line(err), file=sys.stderr)
        return err.exit_code
    print(summary_line(run_dir, summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
