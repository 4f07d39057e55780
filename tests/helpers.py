"""What tests share beyond fixtures: the one-sentence exit check, broken paths and
checkpoints made on purpose, and the hand-set trot as a trained actor."""

from pathlib import Path

import jax
import pytest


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
