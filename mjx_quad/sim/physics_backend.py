"""MJX's two implementations of the physics step behind one function: MJX-JAX or MJX-Warp.

`physics.impl` picks one: `jax` (XLA on any device), `warp` (MuJoCo Warp's kernels through
mujoco-mjx's `impl="warp"`; on a CUDA GPU, or on Warp's CPU backend for tests), or `auto` (the
default: Warp on a CUDA GPU where warp-lang imports, JAX otherwise).

A Warp `mjx.Data` holds, beside each world's own arrays, buffers shared by every world of the
batch it is stepped in (the contacts of all worlds, their counts). Those must never be batched
by `vmap`, `while_loop` or a `where` over states, which the training loops do to every field of
an env state; and their size, `naconmax`, is that of the whole batch, which an env stepped under
nested vmaps (seeds × envs) does not know. So `Physics` keeps the shared buffers out of the
states it hands out (their fields hold None) and builds them inside the step, sized for the
worlds it is stepping: `_step_worlds` is a `custom_vmap` whose rule folds every enclosing vmap
axis into one world axis. The capacity per world is an upper bound taken from the model
(`capacity`); a step that overflows it anyway is reported as a physics fault (NaN velocities:
the env rolls it back and ends the episode, `nonfinite`), never silently truncated.

With `jax`, the step is `mjx.step` itself and the states are MJX's own.
"""

import dataclasses
import functools
import importlib.util

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from mjx_quad.errors import ImplError

IMPLS = ("auto", "jax", "warp")

# the most contacts MuJoCo's collision function for a plane and each geom type returns
_GEOM = mujoco.mjtGeom
_PLANE = int(_GEOM.mjGEOM_PLANE)
_PLANE_CONTACTS = {
    int(_GEOM.mjGEOM_SPHERE): 1,
    int(_GEOM.mjGEOM_CAPSULE): 2,
    int(_GEOM.mjGEOM_ELLIPSOID): 1,
    int(_GEOM.mjGEOM_CYLINDER): 4,
    int(_GEOM.mjGEOM_BOX): 4,
}
_SPHERE, _CAPSULE = int(_GEOM.mjGEOM_SPHERE), int(_GEOM.mjGEOM_CAPSULE)
_PAIR_CONTACTS = {  # sphere and capsule pairs among themselves
    frozenset({_SPHERE}): 1,
    frozenset({_SPHERE, _CAPSULE}): 1,
    frozenset({_CAPSULE}): 2,
}
_MAX_CONTACTS_PER_PAIR = 50  # MuJoCo's mjMAXCONPAIR, for any other pair of geom types


def warp_installed() -> bool:
    """warp-lang imports (mujoco-mjx vendors MuJoCo Warp itself)."""
    return importlib.util.find_spec("warp") is not None


def resolve_impl(impl: str, implicit_damping: bool = False) -> str:
    """`jax` or `warp` for a `physics.impl` value; fails with one sentence where it can't run.

    `auto` takes Warp on a CUDA GPU where warp-lang imports and the physics needs nothing Warp
    lacks (the implicit damping step, which is written on MJX-JAX's functions), JAX otherwise.
    """
    if impl not in IMPLS:
        raise ImplError(f"physics.impl must be one of {', '.join(IMPLS)}, got {impl!r}")
    if impl == "auto":
        on_gpu = jax.default_backend() == "gpu"
        return "warp" if on_gpu and warp_installed() and not implicit_damping else "jax"
    if impl == "warp":
        if not warp_installed():
            raise ImplError(
                "physics.impl=warp needs warp-lang: pip install 'mjx_quad[warp]' "
                "(or physics.impl=jax)"
            )
        if implicit_damping:
            raise ImplError(
                "implicit damping (physics.implicit_damping or physics.mixed_damping) runs on "
                "MJX-JAX only: set physics.impl=jax"
            )
    return impl


def _pair_contacts(model: mujoco.MjModel, g1: int, g2: int) -> int:
    types = (int(model.geom_type[g1]), int(model.geom_type[g2]))
    if _PLANE in types:
        other = types[1] if types[0] == _PLANE else types[0]
        return _PLANE_CONTACTS.get(other, _MAX_CONTACTS_PER_PAIR)
    return _PAIR_CONTACTS.get(frozenset(types), _MAX_CONTACTS_PER_PAIR)


def _filtered_pairs(model: mujoco.MjModel) -> list[tuple[int, int]]:
    """Geom pairs that contype/conaffinity let collide (a superset: no body or parent filter)."""
    pairs = []
    for g1 in range(model.ngeom):
        for g2 in range(g1 + 1, model.ngeom):
            if model.geom_bodyid[g1] == model.geom_bodyid[g2]:
                continue
            if (model.geom_contype[g1] & model.geom_conaffinity[g2]) or (
                model.geom_contype[g2] & model.geom_conaffinity[g1]
            ):
                pairs.append((g1, g2))
    return pairs


def capacity(model: mujoco.MjModel) -> tuple[int, int]:
    """(contacts, constraint rows) one world can have at most: the Warp buffers' size per world.

    Contacts: each explicit pair and each contype/conaffinity pair at the most its geom types
    give. Rows: each contact's rows (pyramidal cone 2·(condim − 1), elliptic condim; 1 for
    frictionless), one per limited joint, six per equality and one per dof with friction loss.
    """
    pairs = [(model.pair_geom1[i], model.pair_geom2[i]) for i in range(model.npair)]
    pairs += _filtered_pairs(model)
    contacts = sum(_pair_contacts(model, g1, g2) for g1, g2 in pairs)
    condim = max([int(d) for d in model.pair_dim] + [int(d) for d in model.geom_condim] + [1])
    elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    per_contact = 1 if condim == 1 else (condim if elliptic else 2 * (condim - 1))
    rows = (
        contacts * per_contact
        + int(np.sum(model.jnt_limited))
        + 6 * model.neq
        + int(np.sum(model.dof_frictionloss > 0))
    )
    return max(contacts, 1), max(rows, 1)


# mjx.Data's field for each component of MuJoCo's integration state (`mjtState`): together,
# everything a physics step starts from
_STATE_COMPONENT_FIELDS = {
    "TIME": "time",
    "QPOS": "qpos",
    "QVEL": "qvel",
    "ACT": "act",
    "HISTORY": "history",
    "WARMSTART": "qacc_warmstart",
    "CTRL": "ctrl",
    "QFRC_APPLIED": "qfrc_applied",
    "XFRC_APPLIED": "xfrc_applied",
    "EQ_ACTIVE": "eq_active",
    "MOCAP_POS": "mocap_pos",
    "MOCAP_QUAT": "mocap_quat",
    "USERDATA": "userdata",
    "PLUGIN": "plugin_state",
    "PLASTIC": "plastic",
}
# the state and the one computed field the env reads between steps (the feet's heights)
STATE_FIELDS = (*_STATE_COMPONENT_FIELDS.values(), "site_xpos")
# and, of a Warp state, MuJoCo Warp's overflow bits: a step sets them and only a reset clears
# them (mujoco_warp's `reset_data`), so a step that overflowed leaves them set for the next
WARP_STATE_FIELDS = ("overflow",)


def where_per_world(take: jax.Array, new, current):
    """The leaves of `new` where `take` (a bool per world: the leaves' leading axes), of
    `current` elsewhere."""

    def pick(a: jax.Array, b: jax.Array) -> jax.Array:
        return jnp.where(jnp.reshape(take, take.shape + (1,) * (b.ndim - take.ndim)), a, b)

    return jax.tree.map(pick, new, current)


def select_state(take: jax.Array, new: mjx.Data, current: mjx.Data) -> mjx.Data:
    """`current` with its state (`STATE_FIELDS`, `WARP_STATE_FIELDS`) taken from `new` where
    `take` (`where_per_world`); its other fields, which every step computes anew from the
    state, stay `current`'s. A `where` over every field would cost a device kernel or two per
    array for nothing: about 90 arrays under MJX-JAX, 200 under MJX-Warp."""
    state = {n: where_per_world(take, getattr(new, n), getattr(current, n)) for n in STATE_FIELDS}
    impl = current._impl
    warp_state = {
        n: where_per_world(take, getattr(new._impl, n), getattr(impl, n))
        for n in WARP_STATE_FIELDS
        if hasattr(impl, n)  # MJX-JAX's has none
    }
    return current.replace(_impl=impl.replace(**warp_state), **state)


@jax.tree_util.register_static  # a static argument of `_step_worlds` (hashed by identity)
@dataclasses.dataclass(frozen=True, eq=False)
class Physics:
    """The MJX model of one implementation and its step on one world (any vmap nesting)."""

    impl: str  # jax | warp
    mj_model: mujoco.MjModel
    model: mjx.Model
    contacts_per_world: int  # Warp's contact buffer per world (0 with jax)
    rows_per_world: int  # Warp's constraint rows per world (0 with jax)

    def put_data(self, data: mujoco.MjData) -> mjx.Data:
        """One world's state from native data, in the form `step` takes and returns."""
        if self.impl == "jax":
            return mjx.put_data(self.mj_model, data)
        full = mjx.put_data(
            self.mj_model,
            data,
            impl="warp",
            naconmax=self.contacts_per_world,
            njmax=self.rows_per_world,
        )
        return _without_shared(full)

    def step(self, data: mjx.Data) -> mjx.Data:
        """One physics step of one world (`mjx.step`); vmap it over any number of axes."""
        if self.impl == "jax":
            return mjx.step(self.model, data)
        worlds = jax.tree.map(lambda x: x[None], data)
        return jax.tree.map(lambda x: x[0], _step_worlds(self, worlds))


def make(mj_model: mujoco.MjModel, impl: str) -> Physics:
    """The physics of `mj_model` under `impl` (`jax` or `warp`, as `resolve_impl` gives)."""
    if impl == "jax":
        return Physics("jax", mj_model, mjx.put_model(mj_model), 0, 0)
    import warp

    warp.config.log_level = warp.LOG_WARNING  # no banner and no line per kernel module loaded
    contacts, rows = capacity(mj_model)
    model = mjx.put_model(mj_model, impl="warp")
    # MJX-JAX runs its fixed solver and line-search iterations without a word; Warp prints a
    # line whenever a step ends at that limit (about one step in 10^4 here): not a fault
    options = model.opt._impl
    warned = options.warn_overflow & ~_ITERATION_LIMITS
    model = model.replace(opt=model.opt.replace(_impl=options.replace(warn_overflow=warned)))
    return Physics("warp", mj_model, model, contacts, rows)


# MuJoCo Warp's OverflowType bits ITERATIONS and LS_ITERATIONS: the solver or its line search
# stopped at its iteration limit
_ITERATION_LIMITS = 512 | 1024


@functools.cache
def _shared_fields() -> tuple[str, ...]:
    # mujoco-mjx's own table of the Warp Data fields that carry no world axis
    from mujoco.mjx.warp import types as warp_types

    return tuple(name for name, batched in warp_types._BATCH_DIM["Data"].items() if not batched)


def _without_shared(data: mjx.Data) -> mjx.Data:
    impl = data._impl
    blank = {name: None for name in _shared_fields() if hasattr(impl, name)}
    return data.replace(_impl=impl.replace(**blank))


def _with_shared(physics: Physics, data: mjx.Data, worlds: int) -> mjx.Data:
    fresh = mjx.make_data(
        physics.mj_model,
        impl="warp",
        naconmax=physics.contacts_per_world * worlds,
        njmax=physics.rows_per_world,
    )._impl
    shared = {name: getattr(fresh, name) for name in _shared_fields() if hasattr(fresh, name)}
    return data.replace(_impl=data._impl.replace(**shared))


@jax.custom_batching.custom_vmap
def _step_worlds(physics: Physics, data: mjx.Data) -> mjx.Data:
    """`mjx.step` of every world along `data`'s leading axis, with their shared buffers."""
    worlds = data.qpos.shape[0]
    full = _with_shared(physics, data, worlds)
    stepped = jax.vmap(mjx.step, in_axes=(None, 0))(physics.model, full)
    # MuJoCo Warp's own per-world overflow bits (contacts, constraint rows, broadphase, a bad
    # qacc; not the iteration limits, which MJX-JAX reaches as quietly), and the counts against
    # the capacity
    flags = jnp.reshape(stepped._impl.overflow, (worlds, -1)) & ~_ITERATION_LIMITS
    overflow = (
        jnp.any(flags != 0, axis=-1)
        | (jnp.max(stepped._impl.nacon) > physics.contacts_per_world * worlds)
        | (stepped._impl.nefc > physics.rows_per_world)
    )
    qvel = jnp.where(overflow[:, None], jnp.nan, stepped.qvel)
    return _without_shared(stepped.replace(qvel=qvel))


@_step_worlds.def_vmap
def _fold_axis(axis_size: int, in_batched, physics: Physics, data: mjx.Data):
    # another vmap around the world axis: fold its axis into the worlds and step them all
    _, batched = in_batched
    data = jax.tree.map(
        lambda x, b: x if b else jnp.broadcast_to(x, (axis_size, *x.shape)), data, batched
    )
    worlds = data.qpos.shape[1]
    flat = jax.tree.map(lambda x: x.reshape(axis_size * worlds, *x.shape[2:]), data)
    out = _step_worlds(physics, flat)
    out = jax.tree.map(lambda x: x.reshape(axis_size, worlds, *x.shape[1:]), out)
    return out, jax.tree.map(lambda _: True, out)
