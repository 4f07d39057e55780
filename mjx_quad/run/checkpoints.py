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

from mjx_quad import upstream_workarounds
from mjx_quad.errors import ConfigError

CHECKPOINT_DIR = "checkpoints"
DAMAGED_DIR = "damaged_checkpoints"  # unreadable checkpoints are moved here, never deleted
KEEP = 3


def manager(run_dir: Path) -> ocp.CheckpointManager:
    """The run's checkpoint manager (orbax writes to a temporary folder, then renames)."""
    options = ocp.CheckpointManagerOptions(max_to_keep=KEEP, create=True)
    return ocp.CheckpointManager(
        (Path(run_dir) / CHECKPOINT_DIR).resolve(),
        options=options,
        item_handlers=ocp.StandardCheckpointHandler(),  # so its metadata can be read
    )


def _nonempty_leaves(tree) -> list:
    # orbax refuses zero-size arrays (mjx.Data has several); they carry no data, so they are
    # left out on save and rebuilt from the expected structure on restore
    return [x for x in jax.tree.leaves(tree) if x.size > 0]


def save(checkpoints: ocp.CheckpointManager, chunks_done: int, state) -> None:
    """Save the state after `chunks_done` chunks and wait until it is on disk."""
    checkpoints.save(chunks_done, args=ocp.args.StandardSave(_nonempty_leaves(state)))
    checkpoints.wait_until_finished()


def _shapes(leaves) -> list:
    return [(tuple(x.shape), jnp.dtype(x.dtype)) for x in leaves]


def _set_aside(run_dir: Path, step: int) -> Path:
    """Move checkpoint `step` to a free name under `damaged_checkpoints/`; nothing is deleted."""
    folder = Path(run_dir) / DAMAGED_DIR
    folder.mkdir(exist_ok=True)
    aside, n = folder / str(step), 1
    while aside.exists():  # the same chunk damaged again after an earlier resume
        n += 1
        aside = folder / f"{step}.{n}"
    shutil.move(Path(run_dir) / CHECKPOINT_DIR / str(step), aside)
    return aside


def _damage_detail(err: Exception) -> str:
    """The first line of an orbax/tensorstore error, short."""
    text = str(err).strip()
    return text.splitlines()[0][:200] if text else type(err).__name__


def restore_latest(run_dir: Path, abstract_state) -> tuple[int, object, list[str]]:
    """(chunks done, state, problems) of the newest readable checkpoint, or one clear ConfigError.

    `abstract_state` (from `jax.eval_shape`) fixes the expected structure and shapes: a
    checkpoint whose saved shapes differ (another policy, seed count or network size, or a
    version of mjx_quad whose state had other fields) is a ConfigError. A newer checkpoint that
    cannot be read is moved to `damaged_checkpoints/`, so that the run saves that chunk again,
    and `problems` says why and where it went, one sentence each. Any error counts as damage, a
    passing one too: such a checkpoint is set aside, not lost. If none can be read, the
    ConfigError names the newest and nothing is moved.
    """
    folder = Path(run_dir) / CHECKPOINT_DIR
    if not folder.is_dir():
        raise ConfigError(
            f"{run_dir} has no checkpoints to resume from (it stopped before its first "
            "chunk ended): start it again with overwrite=true"
        )
    expected = _nonempty_leaves(abstract_state)
    unreadable = []  # (step, why), newest first
    upstream_workarounds.quiet_failed_reads()  # a damaged file's reads would print tracebacks
    with manager(run_dir) as checkpoints:
        steps = sorted(checkpoints.all_steps(), reverse=True)
        if not steps:
            raise ConfigError(f"{folder} holds no finished checkpoint to resume from")
        for step in steps:
            try:
                if _shapes(checkpoints.item_metadata(step).tree) != _shapes(expected):
                    raise ConfigError(
                        f"checkpoint {folder / str(step)} does not match this run's config "
                        "or this version of mjx_quad (its saved shapes or fields differ)"
                    )
                saved = checkpoints.restore(step, args=ocp.args.StandardRestore(expected))
                break
            except ConfigError:
                raise
            except Exception as err:  # orbax/tensorstore raise many types for damaged files
                unreadable.append((step, _damage_detail(err)))
        else:
            step, why = unreadable[0]
            raise ConfigError(f"checkpoint {folder / str(step)} is damaged: {why}")
    problems = [
        f"checkpoint {folder / str(bad)} is damaged ({why}), moved to {_set_aside(run_dir, bad)}"
        for bad, why in unreadable
    ]
    saved = iter(saved)
    leaves, treedef = jax.tree.flatten(abstract_state)
    full = [jnp.zeros(x.shape, x.dtype) if x.size == 0 else next(saved) for x in leaves]
    return step, jax.tree.unflatten(treedef, full), problems
