"""Whole-training-state checkpoints (orbax), one per chunk, written atomically, last few kept.

The saved pytree is the seed-stacked `TrainState`: parameters, optimizer states, target nets,
replay buffers, env states, PRNG keys, counters and the curves so far. Restoring it and running
the remaining chunks gives the same result as never stopping (bit-identical on the CPU).
"""

import shutil
from pathlib import Path

import jax
import jax.numpy as jnp
import orbax.checkpoint as ocp

from mjx_quad.cli_config import ConfigError

CHECKPOINT_DIR = "checkpoints"
DAMAGED_DIR = "damaged_checkpoints"  # unreadable checkpoints are moved here, never deleted
KEEP = 3


def manager(run_dir: Path) -> ocp.CheckpointManager:
    """The run's checkpoint manager (orbax writes to a temporary folder, then renames)."""
    options = ocp.CheckpointManagerOptions(max_to_keep=KEEP, create=True)
    return ocp.CheckpointManager((Path(run_dir) / CHECKPOINT_DIR).resolve(), options=options)


def _nonempty_leaves(tree) -> list:
    # orbax refuses zero-size arrays (mjx.Data has several); they carry no data, so they are
    # left out on save and rebuilt from the expected structure on restore
    return [x for x in jax.tree.leaves(tree) if x.size > 0]


def save(checkpoints: ocp.CheckpointManager, chunks_done: int, state) -> None:
    """Save the state after `chunks_done` chunks and wait until it is on disk."""
    checkpoints.save(chunks_done, args=ocp.args.StandardSave(_nonempty_leaves(state)))
    checkpoints.wait_until_finished()


def _restore_problem(path: Path, err: Exception) -> str:
    """One sentence on why the checkpoint at `path` could not be restored."""
    first = str(err).strip().splitlines()[0][:200] if str(err).strip() else type(err).__name__
    if isinstance(err, (ValueError, KeyError, TypeError)):
        return f"checkpoint {path} does not match this run's config: {first}"
    return f"checkpoint {path} is damaged: {first}"


def restore_latest(run_dir: Path, abstract_state) -> tuple[int, object, list[str]]:
    """(chunks done, state, problems) of the newest readable checkpoint, or one clear ConfigError.

    `abstract_state` (from `jax.eval_shape`) fixes the expected structure and shapes: a checkpoint
    of another policy, seed count or network size is reported as a mismatch. Newer checkpoints
    that cannot be read are moved to `damaged_checkpoints/` (so the run can save those chunks
    again) and `problems` says why, one sentence each. If none can be read, the ConfigError is
    the newest one's problem and nothing is moved.
    """
    folder = Path(run_dir) / CHECKPOINT_DIR
    if not folder.is_dir():
        raise ConfigError(
            f"{run_dir} has no checkpoints to resume from (it stopped before its first "
            "chunk ended): start it again with overwrite=true"
        )
    expected = _nonempty_leaves(abstract_state)
    problems, restored = [], None
    with manager(run_dir) as checkpoints:
        steps = sorted(checkpoints.all_steps(), reverse=True)
        if not steps:
            raise ConfigError(f"{folder} holds no finished checkpoint to resume from")
        for step in steps:
            try:
                saved = checkpoints.restore(step, args=ocp.args.StandardRestore(expected))
            except Exception as err:  # orbax/tensorstore raise many types for damaged files
                problems.append(_restore_problem(folder / str(step), err))
                continue
            if [(x.shape, x.dtype) for x in saved] != [(x.shape, x.dtype) for x in expected]:
                problems.append(
                    f"checkpoint {folder / str(step)} does not match this run's config "
                    "(shapes differ)"
                )
                continue
            restored = step
            break
    if restored is None:
        raise ConfigError(problems[0])
    for step in steps[: steps.index(restored)]:
        aside = Path(run_dir) / DAMAGED_DIR / str(step)
        aside.parent.mkdir(exist_ok=True)
        shutil.move(folder / str(step), aside)
    saved = iter(saved)
    leaves, treedef = jax.tree.flatten(abstract_state)
    full = [jnp.zeros(x.shape, x.dtype) if x.size == 0 else next(saved) for x in leaves]
    return restored, jax.tree.unflatten(treedef, full), problems
