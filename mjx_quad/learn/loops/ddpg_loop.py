"""One-step DDPG's training loop (the highly structured policy): rounds of `num_envs` whole
episodes, each with one action drawn from its v_d; each finished episode stores (v_d, a, R)
and triggers `updates_per_step` updates. A chunk runs rounds until the run's env steps reach
its next curve point, then evaluates.
"""

import dataclasses
from collections.abc import Callable

import jax
import jax.numpy as jnp
from flax import struct

from mjx_quad.learn.acting import policy_function
from mjx_quad.learn.agents import one_step_ddpg, replay_buffer
from mjx_quad.learn.agents.types import EpisodeTuple
from mjx_quad.learn.algorithms import V_D_INPUT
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
from mjx_quad.sim.env import EnvState, QuadrupedEnv
from mjx_quad.sim.rollout import EpisodeResult, reset_batch, run_episodes


@struct.dataclass
class DDPGTrainState:
    """Everything a one-step DDPG run carries from one chunk to the next."""

    agent: one_step_ddpg.OneStepDDPGState
    buffer: replay_buffer.ReplayBufferState  # (v_d, a, R) of finished episodes
    chunk_return: jnp.ndarray  # sum of finished training returns in this chunk
    chunk_episodes: jnp.ndarray  # finished training episodes in this chunk
    early_stop: jnp.ndarray  # bool: this run's cost function (traced, so both can vmap)
    settings: RunSettings  # this run's task settings (traced; its exploration noise is unused)
    key: jax.Array
    progress: Progress


@dataclasses.dataclass(frozen=True)
class DDPGLoop:
    """The loop's pure functions over one config, with what it derives from it computed once
    (`DDPGLoop.build`)."""

    cfg: TrainConfig
    env: QuadrupedEnv
    updates: int  # updates after each round (`updates_per_step` per finished episode)
    policy: Callable[[dict, jnp.ndarray], jnp.ndarray]  # the actor at the network precision

    @classmethod
    def build(cls, cfg: TrainConfig, env: QuadrupedEnv) -> "DDPGLoop":
        policy = policy_function(cfg)
        return cls(cfg, env, updates_per_iteration(cfg), policy)

    def init(
        self,
        key: jax.Array,
        early_stop=None,
        normalize_observations=None,
        settings: RunSettings | None = None,
    ) -> DDPGTrainState:
        """A fresh run. `normalize_observations` is unused: the actor sees v_d only; of
        `settings`, the task's are used (one-step DDPG explores with its config's noise)."""
        key, agent_key = jax.random.split(key)
        agent = one_step_ddpg.init(agent_key, self.env.action_size, self.cfg.ddpg)
        return DDPGTrainState(
            agent=agent,
            buffer=one_step_ddpg.init_buffer(
                self.env.action_size, max(1, self.cfg.buffer_episodes)
            ),
            chunk_return=jnp.zeros(()),
            chunk_episodes=jnp.zeros(()),
            early_stop=cost_function(self.cfg, early_stop),
            settings=default_run_settings(self.cfg, self.env) if settings is None else settings,
            key=key,
            progress=new_progress(self.cfg, agent.actor_params),
        )

    def start_round(
        self, state: DDPGTrainState
    ) -> tuple[DDPGTrainState, EnvState, jax.Array, jax.Array]:
        """A round's episode starts and actions (one per episode, drawn from its v_d); the
        state's key is advanced, and the key of the round's updates returned."""
        key, reset_key, act_key, random_key, update_key = jax.random.split(state.key, 5)
        starts = reset_batch(
            self.env, reset_key, self.cfg.num_envs, state.early_stop, state.settings.task
        )
        v_d = starts.velocity.values[:, :1]
        explore = one_step_ddpg.explore(
            state.agent.actor_params, v_d, act_key, self.cfg.ddpg, V_D_INPUT
        )
        uniform = one_step_ddpg.random_action(random_key, explore.shape)
        action = jnp.where(state.progress.env_steps < self.cfg.random_steps, uniform, explore)
        return state.replace(key=key), starts, action, update_key

    def finish_round(
        self,
        state: DDPGTrainState,
        starts: EnvState,
        action: jax.Array,
        result: EpisodeResult,
        update_key: jax.Array,
    ) -> DDPGTrainState:
        """Store the round's (v_d, a, R) tuples, update once per episode, count the round."""
        p = state.progress
        v_d = starts.velocity.values[:, :1]
        buffer = replay_buffer.insert(
            state.buffer, EpisodeTuple(v_d, action, result.episode_return), mask=~result.nonfinite
        )

        def one_update(agent, key):
            return one_step_ddpg.update(agent, buffer, key, self.cfg.ddpg, V_D_INPUT)

        keys = jax.random.split(update_key, self.updates)
        agent, _ = jax.lax.scan(one_update, state.agent, keys)
        return state.replace(
            agent=agent,
            buffer=buffer,
            chunk_return=state.chunk_return + jnp.sum(result.episode_return),
            chunk_episodes=state.chunk_episodes + self.cfg.num_envs,
            progress=p.replace(
                env_steps=p.env_steps + jnp.sum(result.length),
                episodes=p.episodes + self.cfg.num_envs,
                nonfinite_events=p.nonfinite_events + jnp.sum(result.nonfinite).astype(jnp.int32),
            ),
        )

    def round_of_episodes(self, state: DDPGTrainState, active: jax.Array) -> DDPGTrainState:
        """One round: start, run every episode to its end, store and update."""
        state, starts, action, update_key = self.start_round(state)
        _, result = run_episodes(self.env, starts, lambda _: action, active=active)
        return self.finish_round(state, starts, action, result, update_key)

    def round_needed(self, env_steps: jax.Array, evaluations: jax.Array) -> jax.Array:
        """A run with `evaluations` curve points recorded has not reached its next one."""
        cfg = self.cfg
        reached = env_steps >= (evaluations + 1) * cfg.eval_every
        return ~reached & (evaluations < cfg.num_evaluations)

    def rounds_to_target(self, state: DDPGTrainState) -> DDPGTrainState:
        """Rounds until the run's env steps reach its next curve point."""

        def below_target(s: DDPGTrainState) -> jax.Array:
            return self.round_needed(s.progress.env_steps, s.progress.evaluations)

        # The body gets the loop's own predicate: True wherever it runs unbatched; under vmap,
        # False for runs already at their target, whose round is computed and thrown away.
        return jax.lax.while_loop(
            below_target, lambda s: self.round_of_episodes(s, below_target(s)), state
        )

    # DDPG's rounds end where each run's episodes end, so it has no use for the chunk index
    def run_chunk(self, state: DDPGTrainState, chunk: jax.Array | int) -> DDPGTrainState:
        """Rounds to the next curve point, then the evaluation that records it."""
        state = self.rounds_to_target(state)
        actor_params = one_step_ddpg.acting_params(state.agent)
        return evaluate_and_record(state, self.env, self.policy, actor_params, self.cfg)


def make_ddpg_training(cfg: TrainConfig, env: QuadrupedEnv) -> Training:
    """The pure functions of a one-step DDPG run."""
    loop = DDPGLoop.build(cfg, env)
    return Training(cfg, env, loop.init, loop.run_chunk, loop.policy)
