"""TD3's training loop (the direct and structured policies): `num_envs` envs step together;
every step stores their transitions and does `updates_per_step * num_envs` updates once
`random_steps` have passed. The replay buffer (`agents.lean_buffer`) stores each observation
once; transitions whose physics went non-finite are stored with weight 0, so they never train.

`chunk`, the number of chunks the state has run, is the same for every run of a program, so
vmapped programs take it unbatched (`Training.vmapped_chunk`). What it decides is then a real
`lax.cond` rather than a select that computes both sides: TD3 skips its updates in the random
phase.
"""

import dataclasses
import math
from collections.abc import Callable

import jax
import jax.numpy as jnp
from flax import struct

from mjx_quad.learn.acting import policy_function
from mjx_quad.learn.agents import lean_buffer, td3
from mjx_quad.learn.config import TrainConfig
from mjx_quad.learn.loops.common import (
    Progress,
    RunSettings,
    Training,
    cost_function,
    default_run_settings,
    evaluate_and_record,
    new_progress,
    updates_per_iteration,
)
from mjx_quad.learn.masking import apply_if
from mjx_quad.sim.env import V_D_INDEX, EnvState, QuadrupedEnv
from mjx_quad.sim.rollout import replace_done, reset_batch


@struct.dataclass
class TD3TrainState:
    """Everything a TD3 run carries from one chunk to the next."""

    agent: td3.TD3State
    buffer: lean_buffer.LeanBufferState
    env_state: EnvState  # (num_envs, ...) the running training envs
    episode_return: jnp.ndarray  # (num_envs,) running training returns
    chunk_return: jnp.ndarray  # sum of finished training returns in this chunk
    chunk_episodes: jnp.ndarray  # finished training episodes in this chunk
    early_stop: jnp.ndarray  # bool: this run's cost function (traced, so both can vmap)
    normalize_observations: jnp.ndarray  # bool: the networks see normalized inputs (traced)
    settings: RunSettings  # exploration noise and task settings of this run (traced)
    key: jax.Array
    progress: Progress


@dataclasses.dataclass(frozen=True)
class TD3Schedule:
    """When a TD3 run does what, in env iterations (one vectorized step of its `num_envs` envs),
    computed once from the config. Every run of a program shares it."""

    iterations: int  # env iterations per chunk
    updates: int  # updates after each env iteration
    policy_delay: int  # one actor step every this many updates
    first_learning_iteration: int  # the first iteration that updates
    num_evaluations: int  # curve points of the run

    @classmethod
    def from_config(cls, cfg: TrainConfig) -> "TD3Schedule":
        iterations = cfg.eval_every // cfg.num_envs
        # the first iteration whose env steps (counted after the step) reach random_steps
        first = max(0, -(-cfg.random_steps // cfg.num_envs) - 1)
        return cls(
            iterations=iterations,
            updates=updates_per_iteration(cfg),
            policy_delay=cfg.td3.policy_delay,
            first_learning_iteration=first,
            num_evaluations=cfg.num_evaluations,
        )

    @property
    def updating_from_chunk(self) -> int:
        """The first chunk every step of which updates: earlier ones are (partly) random."""
        return -(-self.first_learning_iteration // self.iterations)

    @property
    def actor_step_period(self) -> int | None:
        """Env iterations after which the actor-step pattern repeats, or None if a chunk is not
        a whole number of them (then each run's step counter decides, as in `td3.update`)."""
        period = self.policy_delay // math.gcd(self.updates, self.policy_delay)
        return period if self.iterations % period == 0 else None

    def actor_step_flags(self, position: jax.Array | int) -> jax.Array:
        """For each update of an iteration at `position` (its index mod `actor_step_period`):
        is it the n-th update since learning began with n % policy_delay == 0?

        Every run of a program starts learning at the same iteration and does the same number
        of updates per iteration, so this flag is shared by all runs: passed to `td3.update`
        unbatched, it lets a vmapped program skip the actor step instead of computing it and
        discarding it.
        """
        n = (position - self.first_learning_iteration) * self.updates
        return (n + jnp.arange(self.updates) + 1) % self.policy_delay == 0


def td3_update(
    agent: td3.TD3State,
    buffer: lean_buffer.LeanBufferState,
    key: jax.Array,
    actor_step: jax.Array | bool | None,
    config: td3.TD3Config,
    action_mask: jax.Array | None = None,
) -> tuple[td3.TD3State, dict[str, jax.Array]]:
    """One TD3 update on a batch sampled from `buffer` (`actor_step` and `action_mask` as in
    `td3.update`)."""
    sample_key, noise_key = jax.random.split(key)
    batch, weight = lean_buffer.sample(buffer, sample_key, config.batch_size)
    return td3.update(agent, batch, noise_key, config, weight, actor_step, action_mask)


def td3_updates(
    agent: td3.TD3State,
    buffer: lean_buffer.LeanBufferState,
    keys: jax.Array,
    actor_steps: jax.Array | None,
    config: td3.TD3Config,
    action_mask: jax.Array | None = None,
) -> td3.TD3State:
    """One update per key, in sequence; `actor_steps` (one flag per key) or, if None, each
    run's step counter says which take the actor step."""

    def one(agent, key_and_flag):
        return td3_update(agent, buffer, *key_and_flag, config, action_mask)

    return jax.lax.scan(one, agent, (keys, actor_steps))[0]


@dataclasses.dataclass(frozen=True)
class TD3Loop:
    """The loop's pure functions over one config, with what it derives from it computed once
    (`TD3Loop.build`)."""

    cfg: TrainConfig
    env: QuadrupedEnv
    schedule: TD3Schedule
    policy: Callable[[dict, jnp.ndarray], jnp.ndarray]  # the actor at the network precision

    @classmethod
    def build(cls, cfg: TrainConfig, env: QuadrupedEnv) -> "TD3Loop":
        policy = policy_function(cfg)
        return cls(cfg, env, TD3Schedule.from_config(cfg), policy)

    def init(
        self,
        key: jax.Array,
        early_stop=None,
        normalize_observations=None,
        settings: RunSettings | None = None,
    ) -> TD3TrainState:
        """A fresh run; the flags and settings default to the config's and may be traced."""
        cfg, env = self.cfg, self.env
        key, agent_key, env_key = jax.random.split(key, 3)
        early_stop = cost_function(cfg, early_stop)
        if normalize_observations is None:
            normalize_observations = cfg.td3.normalize_observations
        if settings is None:
            settings = default_run_settings(cfg, env)
        members = env.policy.members
        if members:
            sizes = tuple(m.action_size for m in members)
            member = settings.task.policy_member
            agent = td3.init_member(agent_key, env.actor_input_size, sizes, member, cfg.td3)
        elif env.policy.initial_action is not None:
            initial = env.policy.initial_action()
            agent = td3.init_anchored(agent_key, env.actor_input_size, initial, cfg.td3)
        else:
            agent = td3.init(agent_key, env.actor_input_size, env.action_size, cfg.td3)
        env_state = reset_batch(env, env_key, cfg.num_envs, early_stop, settings.task)
        buffer = lean_buffer.init(
            cfg.buffer_size,
            cfg.num_envs,
            env_state.obs[0],
            env.action_size,
            V_D_INDEX,
            None if cfg.buffer_dtype == "float32" else jnp.dtype(cfg.buffer_dtype),
        )
        return TD3TrainState(
            agent=agent,
            buffer=buffer,
            env_state=env_state,
            episode_return=jnp.zeros(cfg.num_envs),
            chunk_return=jnp.zeros(()),
            chunk_episodes=jnp.zeros(()),
            early_stop=early_stop,
            normalize_observations=jnp.asarray(normalize_observations, bool),
            settings=settings,
            key=key,
            progress=new_progress(cfg, td3.acting_params(agent)),
        )

    def action_mask(self, state: TD3TrainState) -> jax.Array | None:
        """The run's padded-policy mask (`PolicySpec.action_mask`), None for a plain policy."""
        if not self.env.policy.members:
            return None
        return self.env.policy.action_mask(state.settings.task.policy_member)

    def act(self, state: TD3TrainState, act_key, random_key, run_iteration) -> jax.Array:
        """Uniform random actions in the random phase (`PolicySpec.random_phase_action`), the
        noisy actor's after it (a padded policy's unused entries zero in both)."""
        mask = self.action_mask(state)
        explore = td3.explore(
            td3.acting_params(state.agent),
            self.env.actor_input(state.env_state.obs),
            act_key,
            self.cfg.td3,
            state.settings.exploration_noise,
            mask,
        )
        uniform = td3.random_action(random_key, explore.shape)
        uniform = self.env.policy.random_phase_action(uniform)
        if mask is not None:
            uniform = uniform * mask
        return jnp.where(
            run_iteration * self.cfg.num_envs < self.cfg.random_steps, uniform, explore
        )

    def learn(self, state, buffer, key, iteration, run_iteration) -> td3.TD3State:
        """The observations acted on join the input statistics (where the run normalizes), then
        the iteration's updates, skipped in the random phase."""
        s = self.schedule
        keys = jax.random.split(key, s.updates)
        # Chunks start at multiples of `iterations`, so the position in the actor-step pattern
        # is the iteration's index in the chunk mod period: also shared by all runs.
        period = s.actor_step_period
        flags = None if period is None else s.actor_step_flags(iteration % period)
        # A real conditional (its predicate is unbatched). Without a random phase there is
        # nothing to check.
        learning = (
            True if self.cfg.random_steps == 0 else run_iteration >= s.first_learning_iteration
        )
        counted = state.normalize_observations.astype(jnp.float32)
        observed = td3.observe(
            state.agent, state.env_state.obs, jnp.full(self.cfg.num_envs, counted)
        )
        return apply_if(
            learning,
            lambda agent: td3_updates(
                agent, buffer, keys, flags, self.cfg.td3, self.action_mask(state)
            ),
            observed,
        )

    def env_step(
        self, state: TD3TrainState, chunk: jax.Array, iteration: jax.Array
    ) -> tuple[TD3TrainState, None]:
        """One iteration: act, step, store, learn, reset the envs that are done."""
        n_envs = self.cfg.num_envs
        key, act_key, random_key, reset_key, update_key = jax.random.split(state.key, 5)
        p = state.progress
        # Every run steps in lockstep, so the chunk and the iteration say where all of them are,
        # unbatched under vmap: what depends on that alone is decided once for the program.
        run_iteration = chunk * self.schedule.iterations + iteration
        action = self.act(state, act_key, random_key, run_iteration)
        next_state = jax.vmap(self.env.step)(state.env_state, action)
        buffer = lean_buffer.insert(
            state.buffer,
            next_obs=next_state.obs,
            action=action,
            reward=next_state.reward,
            terminated=next_state.terminated,
            first=state.env_state.steps == 0,
            valid=~next_state.nonfinite,
        )
        agent = self.learn(state, buffer, update_key, iteration, run_iteration)

        done = next_state.done
        episode_return = state.episode_return + next_state.reward
        fresh = reset_batch(self.env, reset_key, n_envs, state.early_stop, state.settings.task)
        env_state = replace_done(done, fresh, next_state)

        finished = jnp.sum(done)
        nonfinite = jnp.sum(next_state.nonfinite).astype(jnp.int32)
        return state.replace(
            agent=agent,
            buffer=buffer,
            env_state=env_state,
            episode_return=jnp.where(done, 0.0, episode_return),
            chunk_return=state.chunk_return + jnp.sum(jnp.where(done, episode_return, 0.0)),
            chunk_episodes=state.chunk_episodes + finished,
            key=key,
            progress=p.replace(
                env_steps=p.env_steps + n_envs,
                episodes=p.episodes + finished.astype(jnp.int32),
                nonfinite_events=p.nonfinite_events + nonfinite,
            ),
        ), None

    def run_chunk(self, state: TD3TrainState, chunk: jax.Array | int) -> TD3TrainState:
        """`iterations` env iterations, then the chunk's evaluation."""
        chunk = jnp.asarray(chunk, jnp.int32)
        iterations = jnp.arange(self.schedule.iterations)
        state = jax.lax.scan(lambda s, i: self.env_step(s, chunk, i), state, iterations)[0]
        actor_params = td3.acting_params(state.agent)
        return evaluate_and_record(state, self.env, self.policy, actor_params, self.cfg)


def make_td3_training(cfg: TrainConfig, env: QuadrupedEnv) -> Training:
    """The pure functions of a TD3 run."""
    loop = TD3Loop.build(cfg, env)
    s = loop.schedule
    return Training(
        cfg,
        env,
        loop.init,
        loop.run_chunk,
        loop.policy,
        updating_from_chunk=s.updating_from_chunk,
    )
