"""A whole training run as pure functions of a PRNG key (purejaxrl's `make_train`).

`make_train(cfg)` returns a `Training` whose `init(key)` builds the state of one run and whose
`run_chunk(state, chunk)` advances it by one evaluation period (`eval_every` env steps, then a
noise-free evaluation and best-policy tracking). `train(key)` is the whole run in one jittable
function; `jax.vmap(train)(keys)` trains many seeds at once. The command line drives
`run_chunk` from the host instead, so it can show progress and save between chunks.

`chunk`, the number of chunks the state has run, is the same for every run of a program, so
vmapped programs take it unbatched (`Training.vmapped_chunk`; `train` scans over it). What it
decides is then a real `lax.cond` rather than a select that computes both sides: TD3 skips its
updates in the random phase and in the chunks that only evaluate.

With `overlap_evaluation`, the evaluation of the actor a chunk ends with steps in later chunks,
in one batch with their training envs: on a GPU a batch of both costs little more than one. The
keys, starts and actors are those of an evaluation at the chunk's end (the physics of a wider
batch rounds differently, though, so long episodes come out as another draw); each point is
recorded `Training.evaluation_lag` chunks later, and a run takes as many chunks more, which
evaluate only.
One-step DDPG evaluates in the next chunk's first round of episodes (lag 1), which explores with
the same actor. TD3 keeps `evaluation_slots(cfg)` evaluations in flight, each with a frozen copy
of its actor, stepped beside the training envs until a whole episode has passed (lag: as many
chunks as an episode needs).

TD3 (direct, structured): `num_envs` envs step together; every step stores their transitions
and does `updates_per_step * num_envs` updates once `random_steps` have passed. The replay buffer
(`agents.lean_buffer`) stores each observation once; transitions whose physics went non-finite
are stored with weight 0, so they never train.
One-step DDPG (highly structured): rounds of `num_envs` whole episodes, each with one action drawn
from v_d; each finished episode stores (v_d, a, R) and triggers `updates_per_step` updates.
"""

import dataclasses
import functools
import math
from collections.abc import Callable

import jax
import jax.numpy as jnp
from flax import struct

from mjx_quad.agents import lean_buffer, one_step_ddpg, replay_buffer, td3
from mjx_quad.agents.networks import saturated_fraction
from mjx_quad.agents.types import EpisodeTuple
from mjx_quad.config import NETWORK_PRECISIONS, TrainConfig
from mjx_quad.env import EnvState, QuadrupedEnv
from mjx_quad.masking import apply_if, keep_if
from mjx_quad.rollout import EpisodeResult, evaluate, reset_batch, run_episodes, saturation


@struct.dataclass
class Progress:
    """Counters and the learning curve of one run."""

    env_steps: jnp.ndarray  # int32, control steps summed over the run's envs
    episodes: jnp.ndarray  # int32, finished training episodes
    evaluations: jnp.ndarray  # int32, points written to the curve so far
    eval_steps: jnp.ndarray  # (num_evaluations,) env steps at each evaluation
    eval_returns: jnp.ndarray  # (num_evaluations,) mean noise-free return at each evaluation
    # (num_evaluations,) share of the actor's outputs with |pre-activation| > 3 on the states of
    # each evaluation (`rollout.saturation`): near 1, the actor's gradient has died
    eval_saturation: jnp.ndarray
    train_returns: jnp.ndarray  # (num_evaluations,) mean return of the training episodes
    best_return: jnp.ndarray  # highest mean evaluation return so far
    best_actor: dict  # actor parameters that achieved it
    nonfinite_events: jnp.ndarray  # int32, TD3 steps or DDPG episodes whose physics went non-finite


@struct.dataclass
class EvaluationsInFlight:
    """TD3's overlapped evaluations: slot j steps `eval_episodes` envs with a frozen copy of the
    actor of the chunk that started it, beside the training envs, until its point is recorded."""

    env_state: EnvState  # (slots, eval_episodes, ...)
    actor_params: dict  # (slots, ...) the actor each slot evaluates
    episode_return: jnp.ndarray  # (slots, eval_episodes) rewards summed until the episode ends
    length: jnp.ndarray  # (slots, eval_episodes) int32: steps until the episode ends
    saturated: jnp.ndarray  # (slots, eval_episodes) as `EpisodeResult.saturated`
    alive: jnp.ndarray  # (slots, eval_episodes) bool: the episode has not ended
    eval_steps: jnp.ndarray  # (slots,) int32: the run's env steps when the actor was taken
    train_return: jnp.ndarray  # (slots,) mean return of that chunk's training episodes (or nan)


@struct.dataclass
class TrainState:
    """Everything a run carries from one chunk to the next."""

    agent: td3.TD3State | one_step_ddpg.OneStepDDPGState
    buffer: lean_buffer.LeanBufferState | replay_buffer.ReplayBufferState  # TD3 | DDPG
    env_state: EnvState | None  # TD3's running envs; None for one-step DDPG
    episode_return: jnp.ndarray  # (num_envs,) running training returns (TD3)
    chunk_return: jnp.ndarray  # sum of finished training returns in this chunk
    chunk_episodes: jnp.ndarray  # finished training episodes in this chunk
    early_stop: jnp.ndarray  # bool: this run's cost function (traced, so both can vmap)
    normalize_observations: jnp.ndarray  # bool: TD3 normalizes its inputs (traced like early_stop)
    key: jax.Array
    progress: Progress
    in_flight: EvaluationsInFlight | None = None  # TD3 with overlap_evaluation


@dataclasses.dataclass(frozen=True)
class Training:
    """The pure functions of a run; see the module docstring."""

    config: TrainConfig
    env: QuadrupedEnv
    init: Callable[..., TrainState]  # (key, early_stop=None) -> the state of a fresh run
    run_chunk: Callable[[TrainState, jax.Array | int], TrainState]  # (state, chunks run so far)
    policy: Callable[[dict, jnp.ndarray], jnp.ndarray]  # (actor params, actor input) -> action
    evaluation_lag: int = 0  # chunk i records curve point i - evaluation_lag (overlapped: > 0)

    @property
    def vmapped_chunk(self) -> Callable[[TrainState, jax.Array | int], TrainState]:
        """`run_chunk` over a batch of runs, with the chunk index they share left unbatched."""
        return jax.vmap(self.run_chunk, in_axes=(0, None))

    @property
    def num_chunks(self) -> int:
        """Chunks in a whole run: one per evaluation, and `evaluation_lag` more."""
        return self.config.num_evaluations + self.evaluation_lag

    def evaluation_in_chunk(self, chunk: int) -> int | None:
        """The curve point that chunk `chunk` (0-based) records, or None if it records none."""
        point = chunk - self.evaluation_lag
        return point if 0 <= point < self.config.num_evaluations else None

    def train(self, key: jax.Array, early_stop: jnp.ndarray | bool | None = None) -> TrainState:
        """The whole run: init, then every chunk in a scan.

        `early_stop` overrides the config's cost function and may be traced:
        `jax.vmap(training.train)(keys, flags)` trains both cost functions in one program.
        """
        state = self.init(key, early_stop)
        chunks = jnp.arange(self.num_chunks, dtype=jnp.int32)
        return jax.lax.scan(lambda s, i: (self.run_chunk(s, i), None), state, chunks)[0]


def seed_keys(cfg: TrainConfig) -> jax.Array:
    """One raw PRNG key per run: fold_in(PRNGKey(seed), i)."""
    base = jax.random.PRNGKey(cfg.seed)
    return jax.vmap(lambda i: jax.random.fold_in(base, i))(jnp.arange(cfg.seeds))


def td3_config(cfg: TrainConfig) -> td3.TD3Config:
    """TD3 hyperparameters from the run's config."""
    a = cfg.agent
    return td3.TD3Config(
        learning_rate=a.lr,
        discount=a.discount,
        exploration_noise=a.exploration_noise,
        batch_size=a.batch_size,
        tau=a.tau,
        policy_noise=a.policy_noise,
        noise_clip=a.noise_clip,
        policy_delay=a.policy_delay,
        actor_hidden=tuple(a.actor_hidden),
        critic_hidden=tuple(a.critic_hidden),
        buffer_capacity=cfg.buffer_size,
        random_steps=cfg.random_steps,
    )


def ddpg_config(cfg: TrainConfig) -> one_step_ddpg.OneStepDDPGConfig:
    """One-step DDPG hyperparameters from the run's config."""
    a = cfg.agent
    return one_step_ddpg.OneStepDDPGConfig(
        learning_rate=a.lr,
        batch_size=a.batch_size,
        num_updates=a.ddpg_updates,
        exploration_noise=a.exploration_noise,
        buffer_capacity=max(1, cfg.buffer_size // cfg.task.episode_steps),
        critic_hidden=tuple(a.critic_hidden),
        random_steps=cfg.random_steps,
    )


def _new_progress(cfg: TrainConfig, actor_params: dict) -> Progress:
    n = cfg.num_evaluations
    return Progress(
        env_steps=jnp.zeros((), jnp.int32),
        episodes=jnp.zeros((), jnp.int32),
        evaluations=jnp.zeros((), jnp.int32),
        eval_steps=jnp.zeros(n, jnp.int32),
        eval_returns=jnp.full(n, jnp.nan),
        eval_saturation=jnp.full(n, jnp.nan),
        train_returns=jnp.full(n, jnp.nan),
        best_return=jnp.array(-jnp.inf, jnp.float32),
        best_actor=actor_params,
        nonfinite_events=jnp.zeros((), jnp.int32),
    )


def _evaluate_and_record(
    state: TrainState, env: QuadrupedEnv, policy, cfg: TrainConfig
) -> TrainState:
    """End of a chunk: noise-free evaluation of the current actor, then one curve point."""
    key, eval_key = jax.random.split(state.key)
    actor_params = acting_params_function(cfg)(state.agent)
    result = evaluate(
        env, lambda x: policy(actor_params, x), eval_key, cfg.eval_episodes, state.early_stop
    )
    state = state.replace(key=key)
    return _record_evaluation(state, actor_params, result)


def _concat(a, b):
    """Two batches of a pytree (envs, episode results) as one, `a` first."""
    return jax.tree.map(lambda x, y: jnp.concatenate([x, y]), a, b)


def _split(tree, n: int):
    """A batched pytree's first `n` members and the rest."""
    return jax.tree.map(lambda x: x[:n], tree), jax.tree.map(lambda x: x[n:], tree)


def _chunk_train_return(state: TrainState) -> jax.Array:
    """Mean return of the training episodes finished in this chunk, nan if none."""
    mean = state.chunk_return / jnp.maximum(state.chunk_episodes, 1)
    return jnp.where(state.chunk_episodes > 0, mean, jnp.nan)


def _record_point(
    p: Progress, actor_params: dict, result: EpisodeResult, eval_steps, train_return
) -> Progress:
    """Append one curve point (the evaluation's `result`) and keep the best actor."""
    i = p.evaluations
    mean_return = jnp.mean(result.episode_return)
    better = mean_return > p.best_return
    return p.replace(
        evaluations=i + 1,
        eval_steps=p.eval_steps.at[i].set(eval_steps),
        eval_returns=p.eval_returns.at[i].set(mean_return),
        eval_saturation=p.eval_saturation.at[i].set(saturation(result)),
        train_returns=p.train_returns.at[i].set(train_return),
        best_return=jnp.maximum(mean_return, p.best_return),
        best_actor=jax.tree.map(
            lambda new, old: jnp.where(better, new, old), actor_params, p.best_actor
        ),
    )


def _record_evaluation(state: TrainState, actor_params: dict, result: EpisodeResult) -> TrainState:
    """Append the chunk's curve point and reset the chunk's training tallies."""
    p = state.progress
    progress = _record_point(p, actor_params, result, p.env_steps, _chunk_train_return(state))
    return state.replace(
        progress=progress, chunk_return=jnp.zeros(()), chunk_episodes=jnp.zeros(())
    )


def policy_function(cfg: TrainConfig) -> Callable[[dict, jnp.ndarray], jnp.ndarray]:
    """The deterministic actor of the run's algorithm: (actor params, actor input) -> action,
    at the run's network matmul precision."""
    policy = one_step_ddpg.policy if cfg.algorithm == "one_step_ddpg" else td3.policy
    return at_network_precision(cfg, policy)


def acting_params_function(cfg: TrainConfig) -> Callable[..., dict]:
    """agent state -> the actor params `policy_function(cfg)` acts with (what is evaluated and
    kept as the best actor: TD3's include its observation statistics)."""
    return one_step_ddpg.acting_params if cfg.algorithm == "one_step_ddpg" else td3.acting_params


def make_train(cfg: TrainConfig) -> Training:
    """Build the pure functions of a training run for `cfg` (see `config.validate`).

    Their matrix products run at `cfg.agent.matmul_precision`, except the env step's, which
    runs its physics at the highest precision by itself.
    """
    env = QuadrupedEnv(cfg.env)
    make = _make_td3 if cfg.algorithm == "td3" else _make_one_step_ddpg
    training = make(cfg, env)
    return dataclasses.replace(
        training,
        init=at_network_precision(cfg, training.init),
        run_chunk=at_network_precision(cfg, training.run_chunk),
    )


def at_network_precision(cfg: TrainConfig, function: Callable) -> Callable:
    """`function` traced with the run's network matmul precision as the default (the env step
    keeps its physics at the highest precision inside it)."""
    precision = NETWORK_PRECISIONS[cfg.agent.matmul_precision]

    @functools.wraps(function)
    def at_precision(*args, **kwargs):
        with jax.default_matmul_precision(precision):
            return function(*args, **kwargs)

    return at_precision


def _cost_function(cfg: TrainConfig, early_stop) -> jnp.ndarray:
    """The run's early_stop flag: the config's unless given (possibly traced)."""
    return jnp.asarray(cfg.early_stop if early_stop is None else early_stop, bool)


def _normalization(cfg: TrainConfig, normalize_observations) -> jnp.ndarray:
    """The run's normalize_observations flag: the config's unless given (possibly traced)."""
    value = (
        cfg.agent.normalize_observations
        if normalize_observations is None
        else normalize_observations
    )
    return jnp.asarray(value, bool)


def _buffer_dtype(cfg: TrainConfig):
    return None if cfg.buffer_dtype == "float32" else jnp.dtype(cfg.buffer_dtype)


def updates_per_iteration(cfg: TrainConfig) -> int:
    """Updates after each vectorized step (TD3) or round of episodes (one-step DDPG)."""
    return max(1, round(cfg.updates_per_step * cfg.num_envs))


def actor_step_period(cfg: TrainConfig) -> int | None:
    """Env iterations after which TD3's actor-step pattern repeats, or None if a chunk is not a
    whole number of them (then each run's step counter decides, as in `td3.update`)."""
    updates = updates_per_iteration(cfg)
    delay = cfg.agent.policy_delay
    period = delay // math.gcd(updates, delay)
    return period if (cfg.eval_every // cfg.num_envs) % period == 0 else None


def actor_step_flags(cfg: TrainConfig, position: jax.Array | int) -> jax.Array:
    """For each update of a TD3 iteration at `position` (its index mod `actor_step_period`):
    is it the n-th update since learning began with n % policy_delay == 0?

    Every run of a program starts learning at the same iteration and does the same number of
    updates per iteration, so this flag is shared by all runs: passed to `td3.update` unbatched,
    it lets a vmapped program skip the actor step instead of computing it and discarding it.
    """
    updates = updates_per_iteration(cfg)
    n = (position - first_learning_iteration(cfg)) * updates + jnp.arange(updates) + 1
    return n % cfg.agent.policy_delay == 0


def first_learning_iteration(cfg: TrainConfig) -> int:
    """TD3: the first env iteration whose env steps (counted after the step) reach
    `random_steps`, so that it updates."""
    return max(0, -(-cfg.random_steps // cfg.num_envs) - 1)


def updating_from_chunk(cfg: TrainConfig) -> int:
    """The first chunk every step of which updates: TD3's chunks before it are (partly) in the
    random phase and skip those updates. 0 for one-step DDPG, which updates after every round."""
    if cfg.algorithm != "td3":
        return 0
    return -(-first_learning_iteration(cfg) // (cfg.eval_every // cfg.num_envs))


def evaluation_slots(cfg: TrainConfig) -> int:
    """TD3's evaluations in flight with `overlap_evaluation` (0 without): chunks of training
    steps that one evaluation episode needs, which is also the lag of its curve point."""
    if not cfg.overlap_evaluation:
        return 0
    return -(-cfg.task.episode_steps // (cfg.eval_every // cfg.num_envs))


def td3_update(
    agent: td3.TD3State,
    buffer: lean_buffer.LeanBufferState,
    key: jax.Array,
    actor_step: jax.Array | bool | None,
    config: td3.TD3Config,
) -> tuple[td3.TD3State, dict[str, jax.Array]]:
    """One TD3 update on a batch sampled from `buffer` (`actor_step` as in `td3.update`)."""
    sample_key, noise_key = jax.random.split(key)
    batch, weight = lean_buffer.sample(buffer, sample_key, config.batch_size)
    return td3.update(agent, batch, noise_key, config, weight, actor_step)


def td3_updates(
    agent: td3.TD3State,
    buffer: lean_buffer.LeanBufferState,
    keys: jax.Array,
    actor_steps: jax.Array | None,
    config: td3.TD3Config,
) -> td3.TD3State:
    """One update per key, in sequence; `actor_steps` (one flag per key) or, if None, each
    run's step counter says which take the actor step."""

    def one(agent, key_and_flag):
        return td3_update(agent, buffer, *key_and_flag, config)

    return jax.lax.scan(one, agent, (keys, actor_steps))[0]


def _both(a: jax.Array | bool, b: jax.Array | bool) -> jax.Array | bool:
    """a & b, where a Python True adds no operation."""
    if a is True:
        return b
    return a if b is True else a & b


def td3_env_batch(state: TrainState) -> EnvState:
    """The envs one TD3 step steps as one batch: the run's training envs, then the envs of its
    evaluations in flight (slot by slot), if any."""
    if state.in_flight is None:
        return state.env_state
    evals = state.in_flight.env_state
    slots, episodes = evals.reward.shape
    return _concat(
        state.env_state,
        jax.tree.map(lambda x: x.reshape((slots * episodes,) + x.shape[2:]), evals),
    )


def _make_td3(cfg: TrainConfig, env: QuadrupedEnv) -> Training:
    agent_cfg = td3_config(cfg)
    n_envs = cfg.num_envs
    n_eval = cfg.eval_episodes
    iterations = cfg.eval_every // n_envs
    updates = updates_per_iteration(cfg)
    period = actor_step_period(cfg)
    slots = evaluation_slots(cfg)
    first_learning = first_learning_iteration(cfg)
    batch_step = jax.vmap(env.step)
    policy = policy_function(cfg)

    def init(
        key: jax.Array,
        early_stop: jnp.ndarray | bool | None = None,
        normalize_observations: jnp.ndarray | bool | None = None,
    ) -> TrainState:
        key, agent_key, env_key = jax.random.split(key, 3)
        early_stop = _cost_function(cfg, early_stop)
        agent = td3.init(agent_key, env.actor_input_size, env.action_size, agent_cfg)
        env_state = reset_batch(env, env_key, n_envs, early_stop)
        buffer = lean_buffer.init(
            agent_cfg.buffer_capacity,
            n_envs,
            env_state.obs[0],
            env.action_size,
            _buffer_dtype(cfg),
        )
        in_flight = None
        if slots:  # empty slots: stepped (their results unused) until a chunk's end fills them
            idle = reset_batch(env, env_key, n_eval, early_stop)
            in_flight = EvaluationsInFlight(
                env_state=jax.tree.map(lambda x: jnp.stack([x] * slots), idle),
                actor_params=jax.tree.map(
                    lambda x: jnp.stack([x] * slots), td3.acting_params(agent)
                ),
                episode_return=jnp.zeros((slots, n_eval)),
                length=jnp.zeros((slots, n_eval), jnp.int32),
                saturated=jnp.zeros((slots, n_eval)),
                alive=jnp.zeros((slots, n_eval), bool),
                eval_steps=jnp.zeros(slots, jnp.int32),
                train_return=jnp.full(slots, jnp.nan),
            )
        return TrainState(
            agent=agent,
            buffer=buffer,
            env_state=env_state,
            episode_return=jnp.zeros(n_envs),
            chunk_return=jnp.zeros(()),
            chunk_episodes=jnp.zeros(()),
            early_stop=early_stop,
            normalize_observations=_normalization(cfg, normalize_observations),
            key=key,
            progress=_new_progress(cfg, td3.acting_params(agent)),
            in_flight=in_flight,
        )

    def step_envs(
        state: TrainState, action: jax.Array
    ) -> tuple[EnvState, EvaluationsInFlight | None]:
        """The training envs' step, and the evaluations in flight stepped in the same batch."""
        if not slots:
            return batch_step(state.env_state, action), None
        f = state.in_flight
        eval_action = jax.vmap(lambda params, obs: policy(params, env.actor_input(obs)))(
            f.actor_params, f.env_state.obs
        )
        eval_action = eval_action.reshape(slots * n_eval, action.shape[-1])
        stepped = batch_step(td3_env_batch(state), jnp.concatenate([action, eval_action]))
        next_state, evals = _split(stepped, n_envs)
        evals = jax.tree.map(lambda x: x.reshape((slots, n_eval) + x.shape[1:]), evals)
        eval_saturated = saturated_fraction(
            eval_action.reshape(slots, n_eval, -1), env.policy.action_low
        )
        return next_state, f.replace(
            env_state=evals,
            episode_return=f.episode_return + jnp.where(f.alive, evals.reward, 0.0),
            length=f.length + f.alive.astype(jnp.int32),
            saturated=f.saturated + jnp.where(f.alive, eval_saturated, 0.0),
            alive=f.alive & ~evals.done,
        )

    def env_step(
        state: TrainState, chunk: jax.Array, iteration: jax.Array
    ) -> tuple[TrainState, dict]:
        key, act_key, random_key, reset_key, update_key = jax.random.split(state.key, 5)
        p = state.progress
        # Every run steps in lockstep, so the chunk and the iteration say where all of them are,
        # unbatched under vmap: what depends on that alone is decided once for the program.
        # The chunks after the last point's only step the evaluations still in flight.
        training = True if not slots else chunk < cfg.num_evaluations
        # this iteration's index in the run (p.env_steps / n_envs, in every chunk that trains)
        run_iteration = chunk * iterations + iteration
        obs = state.env_state.obs
        explore = td3.explore(
            td3.acting_params(state.agent), env.actor_input(obs), act_key, agent_cfg
        )
        uniform = td3.random_action(random_key, explore.shape)
        action = jnp.where(run_iteration * n_envs < cfg.random_steps, uniform, explore)
        next_state, in_flight = step_envs(state, action)
        buffer = lean_buffer.insert(
            state.buffer,
            next_obs=next_state.obs,
            action=action,
            reward=next_state.reward,
            terminated=next_state.terminated,
            first=state.env_state.steps == 0,
            valid=~next_state.nonfinite,
            active=training,
        )

        done = next_state.done
        episode_return = state.episode_return + next_state.reward
        fresh = reset_batch(env, reset_key, n_envs, state.early_stop)
        env_state = jax.tree.map(
            lambda new, old: jnp.where(done.reshape((-1,) + (1,) * (old.ndim - 1)), new, old),
            fresh,
            next_state,
        )
        env_steps = p.env_steps + n_envs

        keys = jax.random.split(update_key, updates)
        # Chunks start at multiples of `iterations`, so the position in the actor-step pattern
        # is the iteration's index in the chunk mod period: also shared by all runs.
        flags = None if period is None else actor_step_flags(cfg, iteration % period)
        # A real conditional (its predicate is unbatched): the random phase and the chunks that
        # only evaluate skip the updates. Without a random phase there is nothing to check.
        learning = True if cfg.random_steps == 0 else run_iteration >= first_learning
        # the observations acted on join the input statistics where this run normalizes
        counted = _both(training, state.normalize_observations).astype(jnp.float32)
        observed = td3.observe(state.agent, obs, jnp.full(n_envs, counted))
        agent = apply_if(
            _both(learning, training),
            lambda agent: td3_updates(agent, buffer, keys, flags, agent_cfg),
            observed,
        )

        # the buffer is gated where it is written, and the counters alone are selected: a
        # select over the whole buffer or progress would copy it each step
        def keep(new, old):
            return keep_if(training, new, old)

        state = state.replace(
            agent=agent,
            buffer=buffer,
            in_flight=in_flight,
            env_state=keep(env_state, state.env_state),
            episode_return=keep(jnp.where(done, 0.0, episode_return), state.episode_return),
            chunk_return=keep(
                state.chunk_return + jnp.sum(jnp.where(done, episode_return, 0.0)),
                state.chunk_return,
            ),
            chunk_episodes=keep(state.chunk_episodes + jnp.sum(done), state.chunk_episodes),
            key=keep(key, state.key),
            progress=p.replace(
                env_steps=keep(env_steps, p.env_steps),
                episodes=keep(p.episodes + jnp.sum(done).astype(jnp.int32), p.episodes),
                nonfinite_events=keep(
                    p.nonfinite_events + jnp.sum(next_state.nonfinite).astype(jnp.int32),
                    p.nonfinite_events,
                ),
            ),
        )
        return state, None

    def record_oldest_slot(state: TrainState, j: jax.Array, holds_point: jax.Array) -> Progress:
        """The point of slot j, which has run `slots` chunks (a whole episode), if it
        `holds_point` (the first `slots` chunks' slots are still empty)."""
        f = state.in_flight
        result = EpisodeResult(
            episode_return=f.episode_return[j],
            length=f.length[j],
            nonfinite=jnp.zeros(n_eval, bool),  # not used by a curve point
            fallen=jnp.zeros(n_eval, bool),
            saturated=f.saturated[j],
        )
        point = _record_point(
            state.progress,
            jax.tree.map(lambda x: x[j], f.actor_params),
            result,
            f.eval_steps[j],
            f.train_return[j],
        )
        return keep_if(holds_point, point, state.progress)

    def refill_slot(state: TrainState, j: jax.Array, eval_key: jax.Array, starting: jax.Array):
        """Slot j with a fresh evaluation of the current actor, where `starting`."""
        f = state.in_flight

        def put(slots_value, new):
            return jax.tree.map(
                lambda all_, x: all_.at[j].set(jnp.where(starting, x, all_[j])), slots_value, new
            )

        return f.replace(
            env_state=put(f.env_state, reset_batch(env, eval_key, n_eval, state.early_stop)),
            actor_params=put(f.actor_params, td3.acting_params(state.agent)),
            episode_return=put(f.episode_return, jnp.zeros(n_eval)),
            length=put(f.length, jnp.zeros(n_eval, jnp.int32)),
            saturated=put(f.saturated, jnp.zeros(n_eval)),
            alive=put(f.alive, jnp.ones(n_eval, bool)),
            eval_steps=put(f.eval_steps, state.progress.env_steps),
            train_return=put(f.train_return, _chunk_train_return(state)),
        )

    def rotate_evaluations(state: TrainState, chunk: jax.Array) -> TrainState:
        """The end of chunk `chunk` (0-based) with evaluations in flight: record the oldest
        slot's point, then refill that slot with the evaluation `_evaluate_and_record` would run
        (its key and starts)."""
        j = chunk % slots
        starting = chunk < cfg.num_evaluations
        key, eval_key = jax.random.split(state.key)
        return state.replace(
            key=jnp.where(starting, key, state.key),
            progress=record_oldest_slot(state, j, chunk >= slots),
            chunk_return=jnp.zeros(()),
            chunk_episodes=jnp.zeros(()),
            in_flight=refill_slot(state, j, eval_key, starting),
        )

    def run_chunk(state: TrainState, chunk: jax.Array | int) -> TrainState:
        chunk = jnp.asarray(chunk, jnp.int32)
        state = jax.lax.scan(
            lambda s, iteration: env_step(s, chunk, iteration), state, jnp.arange(iterations)
        )[0]
        if slots:
            return rotate_evaluations(state, chunk)
        return _evaluate_and_record(state, env, policy, cfg)

    return Training(cfg, env, init, run_chunk, policy, evaluation_lag=slots)


def _make_one_step_ddpg(cfg: TrainConfig, env: QuadrupedEnv) -> Training:
    agent_cfg = ddpg_config(cfg)
    n_envs = cfg.num_envs
    n_eval = cfg.eval_episodes
    updates = updates_per_iteration(cfg)
    policy = policy_function(cfg)

    def init(
        key: jax.Array,
        early_stop: jnp.ndarray | bool | None = None,
        normalize_observations: jnp.ndarray | bool | None = None,
    ) -> TrainState:
        key, agent_key = jax.random.split(key)
        early_stop = _cost_function(cfg, early_stop)
        agent = one_step_ddpg.init(agent_key, env.action_size, agent_cfg)
        return TrainState(
            agent=agent,
            buffer=one_step_ddpg.init_buffer(env.action_size, agent_cfg),
            env_state=None,
            episode_return=jnp.zeros(n_envs),
            chunk_return=jnp.zeros(()),
            chunk_episodes=jnp.zeros(()),
            early_stop=early_stop,
            normalize_observations=_normalization(cfg, normalize_observations),
            key=key,
            progress=_new_progress(cfg, agent.actor_params),
        )

    def start_round(state: TrainState) -> tuple[TrainState, EnvState, jax.Array, jax.Array]:
        """A round's episode starts and actions (one per episode, drawn from its v_d); the
        state's key is advanced, and the key of the round's updates returned."""
        key, reset_key, act_key, random_key, update_key = jax.random.split(state.key, 5)
        starts = reset_batch(env, reset_key, n_envs, state.early_stop)
        v_d = starts.velocity.values[:, :1]
        explore = one_step_ddpg.explore(state.agent.actor_params, v_d, act_key, agent_cfg)
        uniform = one_step_ddpg.random_action(random_key, explore.shape)
        action = jnp.where(state.progress.env_steps < cfg.random_steps, uniform, explore)
        return state.replace(key=key), starts, action, update_key

    def finish_round(
        state: TrainState, starts: EnvState, action: jax.Array, result, update_key: jax.Array
    ) -> TrainState:
        """Store the round's (v_d, a, R) tuples, update once per episode, count the round."""
        p = state.progress
        v_d = starts.velocity.values[:, :1]
        buffer = replay_buffer.insert(
            state.buffer, EpisodeTuple(v_d, action, result.episode_return), mask=~result.nonfinite
        )

        def one_update(agent, key):
            return one_step_ddpg.update(agent, buffer, key, agent_cfg)

        agent, _ = jax.lax.scan(one_update, state.agent, jax.random.split(update_key, updates))
        return state.replace(
            agent=agent,
            buffer=buffer,
            chunk_return=state.chunk_return + jnp.sum(result.episode_return),
            chunk_episodes=state.chunk_episodes + n_envs,
            progress=p.replace(
                env_steps=p.env_steps + jnp.sum(result.length),
                episodes=p.episodes + n_envs,
                nonfinite_events=p.nonfinite_events + jnp.sum(result.nonfinite).astype(jnp.int32),
            ),
        )

    def round_of_episodes(state: TrainState, active: jax.Array) -> TrainState:
        state, starts, action, update_key = start_round(state)
        _, result = run_episodes(env, starts, lambda _: action, active=active)
        return finish_round(state, starts, action, result, update_key)

    def round_needed(env_steps: jax.Array, evaluations: jax.Array) -> jax.Array:
        """A run with `evaluations` curve points recorded has not reached its next one."""
        return (env_steps < (evaluations + 1) * cfg.eval_every) & (
            evaluations < cfg.num_evaluations
        )

    def below_target(s: TrainState) -> jax.Array:
        return round_needed(s.progress.env_steps, s.progress.evaluations)

    def rounds_to_target(state: TrainState) -> TrainState:
        # The body gets the loop's own predicate: True wherever it runs unbatched; under vmap,
        # False for runs already at their target, whose round is computed and thrown away.
        return jax.lax.while_loop(
            below_target, lambda s: round_of_episodes(s, below_target(s)), state
        )

    # DDPG's rounds end where each run's episodes end, so it has no use for the chunk index
    def run_chunk(state: TrainState, chunk: jax.Array | int) -> TrainState:
        state = rounds_to_target(state)
        return _evaluate_and_record(state, env, policy, cfg)

    def evaluation_and_first_round(state: TrainState) -> TrainState:
        """The evaluation owed from the last chunk (if any) and this chunk's first round (if
        any) in one batch of episodes, with the keys `run_chunk` would draw in that order."""
        p = state.progress
        # the next point's env steps are reached and it is not yet recorded
        owed = (p.evaluations < cfg.num_evaluations) & ~round_needed(p.env_steps, p.evaluations)
        key, eval_key = jax.random.split(state.key)
        evaluated = state.replace(key=jnp.where(owed, key, state.key))
        eval_starts = reset_batch(env, eval_key, n_eval, state.early_stop)
        actor_params = one_step_ddpg.acting_params(state.agent)
        # the highly structured actor sees only v_d, constant over an episode: one action each
        eval_action = policy(actor_params, env.actor_input(eval_starts.obs))
        # the owed point counts as recorded for the round's target (its result comes after)
        active = round_needed(p.env_steps, p.evaluations + owed.astype(jnp.int32))
        after_round, starts, action, update_key = start_round(evaluated)
        _, result = run_episodes(
            env,
            _concat(eval_starts, starts),
            lambda _: jnp.concatenate([eval_action, action]),
            active=jnp.concatenate([jnp.full(n_eval, owed), jnp.full(n_envs, active)]),
        )
        eval_result, round_result = _split(result, n_eval)
        # start_round changed only the key, so the point is recorded on its state
        point = _record_evaluation(after_round, actor_params, eval_result)
        recorded = keep_if(owed, point, after_round)
        finished = finish_round(recorded, starts, action, round_result, update_key)
        return keep_if(active, finished, recorded.replace(key=evaluated.key))

    def run_chunk_overlapped(state: TrainState, chunk: jax.Array | int) -> TrainState:
        return rounds_to_target(evaluation_and_first_round(state))

    if cfg.overlap_evaluation:
        return Training(cfg, env, init, run_chunk_overlapped, policy, evaluation_lag=1)
    return Training(cfg, env, init, run_chunk, policy)
