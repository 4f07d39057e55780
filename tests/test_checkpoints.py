"""`checkpoints.restore_latest` on a tiny state: damaged checkpoints are set aside, never lost."""

import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import checkpoint_steps, damage_checkpoint

from mjx_quad.errors import ConfigError
from mjx_quad.run import checkpoints


def _state(value: float) -> dict:
    return {"w": jnp.full((3, 2), value), "n": jnp.arange(4), "empty": jnp.zeros((2, 0))}


def _saved_run(tmp_path, steps=(1, 2, 3)):
    with checkpoints.manager(tmp_path) as manager:
        for step in steps:
            checkpoints.save(manager, step, _state(float(step)))
    return tmp_path


def test_a_damaged_newest_checkpoint_is_moved_aside_each_time_and_the_one_before_restored(
    tmp_path,
):
    run_dir = _saved_run(tmp_path)
    abstract = jax.eval_shape(lambda: _state(0.0))
    aside = run_dir / checkpoints.DAMAGED_DIR
    for attempt, name in ((1, "3"), (2, "3.2")):
        damage_checkpoint(run_dir, 3)
        step, state, problems = checkpoints.restore_latest(run_dir, abstract)
        assert step == 2 and checkpoint_steps(run_dir) == [1, 2]
        np.testing.assert_array_equal(state["w"], np.full((3, 2), 2.0))
        assert state["empty"].shape == (2, 0)
        assert len(problems) == 1 and "checkpoints/3 is damaged" in problems[0]
        assert problems[0].endswith(str(aside / name))
        assert sorted(p.name for p in aside.iterdir()) == ["3", "3.2"][:attempt]
        with checkpoints.manager(run_dir) as manager:  # the run saves chunk 3 again
            checkpoints.save(manager, 3, _state(3.0))
    step, _, problems = checkpoints.restore_latest(run_dir, abstract)
    assert (step, problems) == (3, [])


def test_other_shapes_are_a_mismatch_and_move_nothing(tmp_path):
    run_dir = _saved_run(tmp_path)
    other = jax.eval_shape(lambda: {**_state(0.0), "w": jnp.zeros((4, 2))})
    with pytest.raises(ConfigError, match="checkpoints/3 does not match this run's config"):
        checkpoints.restore_latest(run_dir, other)
    assert (
        checkpoint_steps(run_dir) == [1, 2, 3] and not (run_dir / checkpoints.DAMAGED_DIR).exists()
    )


def test_no_readable_checkpoint_names_the_newest_and_moves_nothing(tmp_path):
    run_dir = _saved_run(tmp_path)
    for step in (1, 2, 3):
        damage_checkpoint(run_dir, step)
    with pytest.raises(ConfigError, match="checkpoints/3 is damaged"):
        checkpoints.restore_latest(run_dir, jax.eval_shape(lambda: _state(0.0)))
    assert (
        checkpoint_steps(run_dir) == [1, 2, 3] and not (run_dir / checkpoints.DAMAGED_DIR).exists()
    )


@pytest.mark.slow
def test_a_failed_restore_prints_no_leftover_orbax_tracebacks(tmp_path):
    """Without `upstream_workarounds.quiet_failed_reads`, orbax's leftover reads printed
    tracebacks under the one sentence in a quarter to a half of such runs (when GC got to them,
    often at exit)."""
    script = f"""
from pathlib import Path
import jax
from helpers import damage_checkpoint
from test_checkpoints import _saved_run, _state
from mjx_quad.run import checkpoints
from mjx_quad.errors import ConfigError
run_dir = _saved_run(Path({str(tmp_path)!r}))
for step in (1, 2, 3):
    damage_checkpoint(run_dir, step)
try:
    checkpoints.restore_latest(run_dir, jax.eval_shape(lambda: _state(0.0)))
except ConfigError as err:
    print(err)
"""
    # run from this folder, so that `python -c` imports its helpers and this module
    here = Path(__file__).parent
    done = subprocess.run([sys.executable, "-c", script], cwd=here, capture_output=True, text=True)
    assert done.returncode == 0 and "checkpoints/3 is damaged" in done.stdout, done.stderr[-2000:]
    assert "Traceback" not in done.stderr and "Exception ignored" not in done.stderr
    assert "was never retrieved" not in done.stderr
