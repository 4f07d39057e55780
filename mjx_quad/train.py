"""Command line: `python -m mjx_quad.train policy=highly_structured seeds=5 total_steps=3e5`.

Trains `seeds` runs at once (vmapped), one evaluation period per jitted chunk, and writes a run
folder (see `run_folder`). Any field of `config.TrainConfig` can be overridden as key=value.
Bad input ends with one sentence on stderr and exit code 2. Compiled programs are kept in JAX's
persistent cache (`~/.cache/mjx_quad/jax`, or `JAX_COMPILATION_CACHE_DIR`; empty turns it off).
"""

import dataclasses
import os
import shutil
import sys
import time
from datetime import datetime
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from tensorboardX import SummaryWriter
from tqdm import tqdm

from mjx_quad import checkpoints, run_folder
from mjx_quad.cli_config import ConfigError, error_line, parse_overrides
from mjx_quad.compilation_cache import use_compilation_cache
from mjx_quad.config import TrainConfig
from mjx_quad.robot import ModelError
from mjx_quad.sharding import compile_chunk, devices_used, sharded_programs
from mjx_quad.trainer import make_train, seed_keys


class TrainingFault(RuntimeError):
    """Training produced non-finite parameters; the message names the seed and the step."""


def choose_run_dir(cfg: TrainConfig) -> Path:
    """The run folder's path, refusing an existing non-empty one unless told to overwrite."""
    if cfg.out_dir:
        run_dir = Path(cfg.out_dir)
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
    saved = run_folder.read_config(cfg.resume)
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


def train(cfg: TrainConfig) -> tuple[Path, dict]:
    """Train (or resume) and write the run folder; returns it and the summary."""
    run_dir = Path(cfg.resume) if cfg.resume else choose_run_dir(cfg)
    training = make_train(cfg)  # fails on a bad robot XML before anything is written

    start = time.perf_counter()
    keys = seed_keys(cfg)
    init, chunk, shardings = sharded_programs(training, keys)
    if cfg.resume:
        done, state, problems = checkpoints.restore_latest(run_dir, jax.eval_shape(init, keys))
        for problem in problems:
            print(f"warning: {problem}; resuming after chunk {done}", file=sys.stderr)
        state = jax.device_put(state, shardings)
    else:
        if run_dir.exists() and cfg.overwrite:
            shutil.rmtree(run_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
        run_folder.write_config(run_dir, cfg)
        done, state, problems = 0, init(keys), []
    chunk = compile_chunk(chunk, state)
    compile_seconds = time.perf_counter() - start

    writer = SummaryWriter(str(run_dir / "tb"))
    bar = tqdm(total=cfg.total_steps, unit="step", disable=not cfg.progress, dynamic_ncols=True)
    run_start = time.perf_counter()
    progress = jax.device_get(state.progress)
    data = run_folder.write_curves(run_dir, cfg, progress)  # a resumed, finished run: no chunk
    try:
        with checkpoints.manager(run_dir) as manager:
            for i in range(done, training.num_chunks):
                state = chunk(state)
                check_finite(state, i, cfg)
                checkpoints.save(manager, i + 1, state)
                progress = jax.device_get(state.progress)
                steps = int(np.min(progress.env_steps))
                elapsed = time.perf_counter() - run_start
                bar.update(min(steps, cfg.total_steps) - bar.n)
                bar.set_postfix(
                    {
                        "steps/s": f"{np.sum(progress.env_steps) / elapsed:,.0f}",
                        "eval": f"{np.mean(progress.eval_returns[:, i]):.1f}",
                        "best": f"{np.mean(progress.best_return):.1f}",
                    }
                )
                run_folder.write_tensorboard(writer, progress, i, int(run_folder.grid(cfg)[i]))
                data = run_folder.write_curves(run_dir, cfg, progress)
                run_folder.save_best_policy(run_dir, progress.best_actor)
    finally:
        bar.close()
        writer.close()
    run_seconds = time.perf_counter() - run_start
    timing = {
        "compile_seconds": compile_seconds,
        "run_seconds": run_seconds,
        "device": jax.devices()[0].device_kind,
        "devices": devices_used(shardings),
        "resumed_at_chunk": done if cfg.resume else None,
        "damaged_checkpoints": problems,
        "compilation_cache_dir": jax.config.jax_compilation_cache_dir or None,
    }
    return run_dir, run_folder.write_summary(run_dir, cfg, data, timing)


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
    """Parse overrides, train, print the summary line; 2 on bad input."""
    argv = sys.argv[1:] if argv is None else argv
    # TF32 matmuls destabilize RL on GPUs: full float32 unless the user chose otherwise
    jax.config.update(
        "jax_default_matmul_precision", os.environ.get("JAX_DEFAULT_MATMUL_PRECISION", "highest")
    )
    try:
        use_compilation_cache(os.environ)
        cfg = parse_overrides(argv)
        if cfg.resume:
            cfg = resumed_config(cfg, argv)
        run_dir, summary = train(cfg)
    except (ConfigError, ModelError) as err:
        print(error_line(err), file=sys.stderr)
        return 2
    except TrainingFault as err:
        print(error_line(err), file=sys.stderr)
        return 3
    print(summary_line(run_dir, summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
