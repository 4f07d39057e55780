"""Spread vmapped training runs over every device with `jax.sharding` (no process pools).

A seed-stacked `TrainState` has the runs on its leading axis, and TD3's running envs on the
second axis of `env_state` (and `episode_return`). `train_state_sharding` lays them out on a
2-D `Mesh` of axes ("seeds", "envs"): the runs are split over the first, a run's envs over the
second, everything else of a run is replicated along "envs". Runs never talk to each other, so
the seeds axis needs no communication; splitting envs costs one gather of each step's
transitions into the run's buffer. `jax.jit` then partitions the whole chunk by itself.

Several hosts: call `jax.distributed.initialize()` on every host before anything else;
`jax.devices()` then lists the devices of all hosts and the same code shards over all of them
(each host must feed its own part of the inputs, e.g. with
`jax.make_array_from_process_local_data`).
"""

import math

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

SEEDS, ENVS = "seeds", "envs"


def _largest_divisor(n: int, at_most: int) -> int:
    return max(d for d in range(1, min(n, at_most) + 1) if n % d == 0)


def make_mesh(seeds: int, num_envs: int = 1, devices: list | None = None) -> Mesh:
    """A ("seeds", "envs") mesh using as many devices as divide the seed and env counts."""
    devices = list(jax.devices() if devices is None else devices)
    along_seeds = _largest_divisor(seeds, len(devices))
    along_envs = _largest_divisor(num_envs, len(devices) // along_seeds)
    grid = np.array(devices[: along_seeds * along_envs]).reshape(along_seeds, along_envs)
    return Mesh(grid, (SEEDS, ENVS))


def seed_sharding(seeds: int, devices: list | None = None) -> NamedSharding:
    """Split the leading (runs) axis of every leaf over the devices."""
    return NamedSharding(make_mesh(seeds, 1, devices), PartitionSpec(SEEDS))


def train_state_sharding(state_shape, num_envs: int, devices: list | None = None):
    """Shardings for a seed-stacked TrainState (shapes from `jax.eval_shape` are enough)."""
    seeds = jax.tree.leaves(state_shape)[0].shape[0]
    mesh = make_mesh(seeds, num_envs, devices)
    by_seed = NamedSharding(mesh, PartitionSpec(SEEDS))
    by_seed_and_env = NamedSharding(mesh, PartitionSpec(SEEDS, ENVS))

    def per_env(x) -> NamedSharding:
        return by_seed_and_env if x.ndim >= 2 and x.shape[1] == num_envs else by_seed

    shardings = jax.tree.map(lambda _: by_seed, state_shape)
    if getattr(state_shape, "env_state", None) is not None:  # TD3's envs
        shardings = shardings.replace(
            env_state=jax.tree.map(per_env, state_shape.env_state),
            episode_return=per_env(state_shape.episode_return),
        )
    return shardings


def sharded_programs(training, keys: jax.Array):
    """(init, chunk, shardings) of a seed-vmapped run spread over the devices.

    `init(keys[, early_stop[, normalize_observations[, settings]]])` builds the sharded
    TrainState (the flags and settings one per run, as `training.init` takes them; they do not
    change its shapes);
    `chunk(state, i)` is the jitted, state-donating `vmap(training.run_chunk)` of chunk index
    `i` (int32, shared by the runs, so not batched), ready for `compile_chunk(chunk, state)`.
    """
    init = jax.vmap(training.init)
    shardings = train_state_sharding(jax.eval_shape(init, keys), training.config.num_envs)
    replicated = NamedSharding(jax.tree.leaves(shardings)[0].mesh, PartitionSpec())
    chunk = jax.jit(
        training.vmapped_chunk,
        in_shardings=(shardings, replicated),
        out_shardings=shardings,
        donate_argnums=0,
    )
    return jax.jit(init, out_shardings=shardings), chunk, shardings


def shapes_only(tree):
    """`tree`'s shapes and dtypes without their shardings: what to lower a sharded program from.

    The program's in_shardings already fix its layout. Traced on avals that carry the mesh, JAX
    derives a sharding for every operation, which makes the lowering slower for the same HLO,
    shardings and results (`benchmarks/compile_time.py --compare-lowering` measures both).
    """
    return jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype), tree)


CHUNK_INDEX = jax.ShapeDtypeStruct((), np.int32)  # what `chunk`'s second argument is


def compile_chunk(chunk, state):
    """`chunk` (from `sharded_programs`) compiled ahead of time for `state`, lowered from shapes;
    call it as `compiled(state, np.int32(i))` for the state after `i` chunks."""
    return chunk.lower(shapes_only(state), CHUNK_INDEX).compile()


def devices_used(shardings) -> int:
    """How many devices a pytree of shardings spreads over."""
    return math.prod(jax.tree.leaves(shardings)[0].mesh.devices.shape)
