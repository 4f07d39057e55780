"""The quadruped behind brax's `Env` interface, so brax's own training code can drive it.

brax agents emit actions in [-1, 1]; for the highly structured policy (actions in [0, 1]) they
are mapped by a = (u + 1) / 2. The observation is the actor's input: the 26 values for direct
and structured, v_d alone for highly structured. `pipeline_state` holds our `EnvState`.

brax's `EpisodeWrapper` marks a time-out as a truncation only where the inner env has not ended
the episode itself, so a brax trainer should get `episode_length` one step longer than
`TaskConfig.episode_steps` (or early stop alone ending episodes): brax then owns the time limit
and bootstraps through it (`benchmarks/brax_baselines.py` does so).
"""

import jax
import jax.numpy as jnp
from brax.envs.base import Env, State

from mjx_quad.sim.env import EnvConfig, QuadrupedEnv


class BraxQuadruped(Env):
    """brax `Env` adapter around `QuadrupedEnv` (reset/step on a brax `State`)."""

    def __init__(self, config: EnvConfig | None = None):
        self.env = QuadrupedEnv(config or EnvConfig())

    def reset(self, rng: jax.Array) -> State:
        """A new episode; v_d is drawn from rng."""
        inner = self.env.reset(rng)
        return State(
            pipeline_state=inner,
            obs=self.env.actor_input(inner.obs),
            reward=jnp.zeros(()),
            done=jnp.zeros(()),
            metrics=dict(inner.metrics),
            info={"truncation": jnp.zeros(())},
        )

    def step(self, state: State, action: jax.Array) -> State:
        """One control step with an action in [-1, 1]."""
        if self.env.policy.action_low == 0.0:
            action = 0.5 * (action + 1.0)
        inner = self.env.step(state.pipeline_state, action)
        return state.replace(
            pipeline_state=inner,
            obs=self.env.actor_input(inner.obs),
            reward=inner.reward,
            done=inner.done.astype(jnp.float32),
            metrics={**state.metrics, **inner.metrics},
            info={**state.info, "truncation": inner.truncated.astype(jnp.float32)},
        )

    @property
    def observation_size(self) -> int:
        """The actor input's size."""
        return self.env.actor_input_size

    @property
    def action_size(self) -> int:
        """The policy's action size."""
        return self.env.action_size

    @property
    def backend(self) -> str:
        """Physics backend name."""
        return "mjx"
