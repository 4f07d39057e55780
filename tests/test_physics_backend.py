"""MJX-JAX and MJX-Warp behind `physics_backend`: the choice, the buffers' size, and Warp's step
under the training loops' nested vmaps, against MJX-JAX (Warp's CPU backend, tiny sizes)."""

import dataclasses

import jax
import jax.numpy as jnp
import mujoco
import pytest
from mujoco import mjx

from mjx_quad.errors import ModelError
from mjx_quad.sim import physics_backend, robot
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv
from mjx_quad.sim.robot import PhysicsConfig

# Warp compiles its kernels for the CPU at the first use (about a minute on a fresh machine)
warp_slow = [
    pytest.mark.skipif(not physics_backend.warp_installed(), reason="warp-lang is not installed"),
    pytest.mark.slow,
]


def needs_warp(test):
    for mark in warp_slow:
        test = mark(test)
    return test


def test_auto_takes_jax_off_the_gpu_and_bad_names_fail_in_one_sentence():
    if jax.default_backend() != "gpu":
        assert physics_backend.resolve_impl("auto") == "jax"
    assert physics_backend.resolve_impl("auto", implicit_damping=True) == "jax"
    assert physics_backend.resolve_impl("jax") == "jax"
    expected = r"^physics.impl must be one of auto, jax, warp, got 'cuda'$"
    with pytest.raises(ModelError, match=expected):
        physics_backend.resolve_impl("cuda")


@needs_warp
def test_warp_refuses_implicit_damping_in_one_sentence():
    physics = PhysicsConfig(impl="warp", implicit_damping=True)
    expected = r"^implicit damping .* runs on MJX-JAX only: set physics.impl=jax$"
    with pytest.raises(ModelError, match=expected):
        QuadrupedEnv(EnvConfig(policy="direct", physics=physics))


def test_capacity_of_the_quadruped():
    # five floor pairs (torso and four shanks), all capsules: 2 contacts each; a pyramidal
    # condim-3 contact has 4 rows, and the eight leg joints are limited
    model = robot.load_model(PhysicsConfig())
    assert physics_backend.capacity(model) == (10, 5 * 2 * 4 + 8)


def test_state_fields_are_every_component_of_mujocos_integration_state():
    states = {name: int(value) for name, value in mujoco.mjtState.__members__.items()}
    count = states.pop("mjNSTATE")
    components = {  # the single bits; the rest are unions (PHYSICS, USER, INTEGRATION, ...)
        name.removeprefix("mjSTATE_") for name, bits in states.items() if bits.bit_count() == 1
    }
    assert len(components) == count
    assert set(physics_backend._STATE_COMPONENT_FIELDS) == components
    fields = {f.name for f in dataclasses.fields(mjx.Data)}
    assert set(physics_backend.STATE_FIELDS) <= fields


def _nested_rollout(env: QuadrupedEnv, seeds: int, envs: int, steps: jax.Array):
    """seeds × envs episodes under two vmaps, each seed's loop as long as its own `steps`
    (a batched while-loop predicate, as in the training loops), random torques."""

    def one_env(key, n):
        state = env.reset(key)

        def body(carry):
            t, state, key = carry
            key, sub = jax.random.split(key)
            action = jax.random.uniform(sub, (env.action_size,), minval=-1.0, maxval=1.0)
            return t + 1, env.step(state, action), key

        return jax.lax.while_loop(lambda c: c[0] < n, body, (0, state, key))[1]

    keys = jax.random.split(jax.random.PRNGKey(3), (seeds, envs))
    per_seed = jax.vmap(one_env, in_axes=(0, None))
    return jax.jit(jax.vmap(per_seed))(keys, steps)


@needs_warp
def test_warp_agrees_with_jax_under_nested_vmaps_and_batched_loops():
    steps = jnp.array([12, 25])
    states = {}
    for impl in ("jax", "warp"):
        env = QuadrupedEnv(EnvConfig(policy="direct", physics=PhysicsConfig(impl=impl)))
        assert env.physics.impl == impl
        states[impl] = _nested_rollout(env, seeds=2, envs=3, steps=steps)
    jax_state, warp_state = states["jax"], states["warp"]
    assert warp_state.data.qpos.shape == (2, 3, 11)
    assert bool(jnp.all(warp_state.steps == steps[:, None]))
    assert not bool(jnp.any(warp_state.nonfinite))
    # float32 both; the two solvers round differently (measured: 4e-7 after 30 steps at rest)
    assert float(jnp.max(jnp.abs(warp_state.data.qpos - jax_state.data.qpos))) < 1e-3
    assert float(jnp.max(jnp.abs(warp_state.reward - jax_state.reward))) < 1e-3


@needs_warp
def test_warp_states_carry_no_shared_buffers_and_an_overflow_is_a_physics_fault():
    env = QuadrupedEnv(EnvConfig(policy="direct", physics=PhysicsConfig(impl="warp")))
    leaves = jax.tree_util.tree_flatten_with_path(env.reset(jax.random.PRNGKey(0)))[0]
    names = {jax.tree_util.keystr(path) for path, _ in leaves}
    assert not any("contact__" in name or name.endswith(".nacon") for name in names)
    # room for one contact per world: the standing robot's four feet overflow it
    env.physics = dataclasses.replace(env.physics, contacts_per_world=1)
    env.step = jax.jit(env._step)
    states = jax.vmap(env.reset)(jax.random.split(jax.random.PRNGKey(0), 2))
    stepped = jax.vmap(env.step)(states, jnp.zeros((2, env.action_size)))
    assert bool(jnp.all(stepped.nonfinite)) and bool(jnp.all(stepped.terminated))
    assert bool(jnp.all(stepped.data.qpos == states.data.qpos))  # rolled back


@needs_warp
def test_a_warp_fault_rolls_back_the_state_that_the_next_step_starts_from():
    env = QuadrupedEnv(EnvConfig(policy="direct", physics=PhysicsConfig(impl="warp")))
    tight = QuadrupedEnv(env.config)  # room for one contact per world: four feet overflow it
    tight.physics = dataclasses.replace(env.physics, contacts_per_world=1)
    states = jax.vmap(env.reset)(jax.random.split(jax.random.PRNGKey(1), 2))
    zeros = jnp.zeros((2, env.action_size))
    bad = jax.vmap(jax.jit(tight._step))(states, zeros)
    assert bool(jnp.all(bad.nonfinite))
    # the faulted step's other fields are kept: the next step must not depend on them
    step = jax.vmap(env.step)
    after, expected = step(bad, zeros), step(states, zeros)
    assert bool(jnp.all(after.data.qpos == expected.data.qpos))
    assert bool(jnp.all(after.data.qvel == expected.data.qvel))


@needs_warp
def test_only_capacity_and_bad_numbers_count_as_warp_faults():
    from mujoco.mjx.third_party.mujoco_warp._src.types import OverflowType

    limits = OverflowType.ITERATIONS | OverflowType.LS_ITERATIONS
    assert int(limits) == physics_backend._ITERATION_LIMITS
    # one solver iteration: the limit is reached at once, and the robot still stands
    physics = PhysicsConfig(impl="warp", solver_iterations=1)
    env = QuadrupedEnv(EnvConfig(policy="direct", physics=physics))
    assert env.model.opt._impl.warn_overflow & int(limits) == 0
    state = _nested_rollout(env, seeds=1, envs=2, steps=jnp.array([10]))
    assert bool(jnp.all(state.data._impl.overflow & int(OverflowType.ITERATIONS)))
    assert not bool(jnp.any(state.nonfinite)) and bool(jnp.all(state.steps == 10))
