"""Variants of one policy side by side in one program: traced settings against config settings."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad.analysis.study import protocol
from mjx_quad.learn.agents.td3 import TD3Config
from mjx_quad.learn.config import TrainConfig
from mjx_quad.learn.loops.common import default_run_settings
from mjx_quad.learn.make_train import make_train, seed_keys
from mjx_quad.sim import robot
from mjx_quad.sim.env import TaskConfig
from mjx_quad.sim.policies import structured_box_index

TINY = TrainConfig(
    policy="structured",
    seeds=1,
    total_steps=200,
    num_envs=2,
    random_steps=60,
    buffer_size=400,
    eval_every=100,
    eval_episodes=2,
    td3=TD3Config(batch_size=16, actor_hidden=(32, 32), critic_hidden=(32, 32)),
    task=TaskConfig(episode_steps=40),
    progress=False,
)

# the variant: every traced setting away from its default at once
VARIANT = {
    "structured_box": "wide",
    "exploration_noise": 0.3,
    "energy_weight": 1e-3,
    "implicit_damping": True,
}


def variant_config(cfg: TrainConfig) -> TrainConfig:
    """`cfg` with the variant as its own settings."""
    return dataclasses.replace(
        cfg,
        td3=dataclasses.replace(cfg.td3, exploration_noise=VARIANT["exploration_noise"]),
        task=dataclasses.replace(
            cfg.task,
            structured_box=VARIANT["structured_box"],
            energy_weight=VARIANT["energy_weight"],
        ),
        physics=dataclasses.replace(cfg.physics, implicit_damping=True),
    )


def vmapped_programs(cfg: TrainConfig):
    """The training of `cfg` and its jitted, seed-vmapped init and chunk."""
    training = make_train(cfg)
    return training, jax.jit(jax.vmap(training.init)), jax.jit(training.vmapped_chunk)


def train(programs, keys, *flags):
    """Every chunk of a vmapped program (from `vmapped_programs`, so a second run of the same
    program compiles nothing); the final state on the host."""
    training, init, chunk = programs
    state = init(keys, *flags)
    for i in range(training.num_chunks):
        state = chunk(state, np.int32(i))
    return jax.device_get(state)


@pytest.mark.slow
def test_a_two_variant_program_gives_each_variant_what_its_own_program_gives():
    """The default and the variant as two traced groups of one program (both damping paths
    compiled, each env selecting its own). The default group is bit-identical to the same
    program with both groups at the defaults (a group does not see the others' settings); the
    variant group equals a program whose config names the variant's settings (the implicit step
    alone) up to float32 rounding: XLA rounds a batch of two runs, with a select between two
    damping paths, otherwise than a batch of one (the returns here differ by about 1e-5
    relative), so that pair is close, not bit-identical."""
    mixed = dataclasses.replace(TINY, physics=robot.PhysicsConfig(mixed_damping=True))
    programs = vmapped_programs(mixed)
    base = default_run_settings(mixed, programs[0].env)
    changed = base.replace(
        exploration_noise=jnp.float32(VARIANT["exploration_noise"]),
        task=base.task.replace(
            structured_box=jnp.int32(structured_box_index(VARIANT["structured_box"])),
            energy_weight=jnp.float32(VARIANT["energy_weight"]),
            implicit_damping=jnp.asarray(True),
        ),
    )
    keys = jnp.tile(seed_keys(TINY), (2, 1))
    flags = (jnp.array([True, True]), jnp.array([True, True]))

    def two_groups(first, second):
        settings = jax.tree.map(lambda a, b: jnp.stack([a, b]), first, second)
        return train(programs, keys, *flags, settings)

    together, defaults = two_groups(base, changed), two_groups(base, base)  # one program
    alone = train(vmapped_programs(variant_config(TINY)), seed_keys(TINY))

    def pick(state, k):
        return jax.tree.map(lambda x: x[k], (state.progress, state.agent.actor_params))

    for a, b in zip(
        jax.tree.leaves(pick(together, 0)), jax.tree.leaves(pick(defaults, 0)), strict=True
    ):
        np.testing.assert_array_equal(a, b)
    for name in ("eval_returns", "train_returns", "best_return"):
        np.testing.assert_allclose(
            getattr(together.progress, name)[1],
            getattr(alone.progress, name)[0],
            rtol=1e-3,
            atol=1e-3,
            err_msg=name,
        )
    for a, b in zip(
        jax.tree.leaves(pick(together, 1)[1]), jax.tree.leaves(pick(alone, 0)[1]), strict=True
    ):
        np.testing.assert_allclose(a, b, atol=1e-3)
    # the variant changed the run by far more than that (the test would hold for no-op settings)
    returns = together.progress.eval_returns
    assert np.max(np.abs(returns[0] - returns[1])) > 1.0


def study_args(*flags: str):
    return protocol.parse_args(["--seeds", "2", "--total-steps", "1e4", *flags])


def test_variants_become_named_early_stop_groups_of_the_policies_they_concern():
    args = study_args("--variants", "box=wide,noise=0.05,energy=1e-4")
    assert list(protocol.run_groups(args, "structured")) == [
        "no_early_stop",
        "early_stop",
        "early_stop_box_wide",
        "early_stop_noise_0.05",
        "early_stop_energy_1e-4",
    ]
    assert list(protocol.run_groups(args, "direct"))[2:] == [
        "early_stop_noise_0.05",
        "early_stop_energy_1e-4",
    ]
    assert list(protocol.run_groups(args, "highly_structured"))[2:] == ["early_stop_energy_1e-4"]
    group = protocol.run_groups(args, "structured")["early_stop_box_wide"]
    assert group.early_stop and group.normalize_observations and group.changes == (("box", "wide"),)


def test_a_damping_variant_compiles_both_physics_steps_and_others_do_not():
    damping = study_args("--variants", "damping=implicit")
    assert protocol.train_config(damping, "direct").physics.mixed_damping
    assert not protocol.train_config(study_args(), "direct").physics.mixed_damping


def test_the_policy_programs_settings_are_the_groups_in_order():
    args = study_args("--variants", "noise=0.3,energy=0.01", "--cost-functions", "early_stop")
    _, keys, (early_stop, normalize, settings) = protocol.policy_program(args, "direct")
    assert keys.shape[0] == 6 and early_stop.tolist() == [True] * 6 and normalize.all()
    np.testing.assert_allclose(settings.exploration_noise, [0.1, 0.1, 0.3, 0.3, 0.1, 0.1])
    np.testing.assert_allclose(settings.task.energy_weight, [0, 0, 0, 0, 0.01, 0.01])
    np.testing.assert_array_equal(keys[:2], keys[2:4])  # the same seeds in every group


@pytest.mark.parametrize(
    "variants, message",
    [
        ("box", "is not setting=value"),
        ("speed=3", "is not setting=value"),
        ("box=tight", "has a value box cannot take"),
        ("noise=fast", "has a value noise cannot take"),
        ("damping=half", "has a value damping cannot take"),
    ],
)
def test_a_bad_variant_is_one_sentence_and_exit_2(variants, message, capsys):
    args = study_args("--variants", variants)
    with pytest.raises(SystemExit) as exit_info:
        protocol.check_args(args)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and err.count("\n") == 0


def test_td3_trains_on_normalized_observations_by_default_and_raw_on_request():
    assert TrainConfig().td3.normalize_observations
    assert protocol.run_groups(study_args(), "structured")["early_stop"].normalize_observations
    raw = protocol.run_groups(study_args("--observations", "raw"), "direct")["early_stop"]
    assert not raw.normalize_observations
