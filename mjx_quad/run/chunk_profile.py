"""A training chunk's parts, each timed alone at the chunk's width (`profile`): one batched env
step, one fused TD3 (or one-step DDPG) update vmapped over the runs, and one evaluation, with
XLA's counts of the floating-point operations and of the bytes read and written of one TD3
update (`benchmarks/train_throughput.py` reports them beside the whole chunk's time,
`training_throughput`).
"""

import functools
import statistics
import time

import jax
import jax.numpy as jnp

from mjx_quad.learn.acting import at_network_precision
from mjx_quad.learn.agents import one_step_ddpg
from mjx_quad.learn.algorithms import V_D_INPUT
from mjx_quad.learn.make_train import Training, td3_update, td3_updates
from mjx_quad.sim.rollout import evaluate

PROFILE_STEPS = 50  # env steps or updates per timed profile call


def _time_call(fn, args, repeats: int) -> float:
    compiled = jax.jit(fn).lower(*args).compile()
    jax.block_until_ready(compiled(*args))
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        jax.block_until_ready(compiled(*args))
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def costs(fn, args) -> tuple[float, float]:
    """XLA's counts of floating-point operations and of bytes read and written in one call of
    `fn` (nan where not reported)."""
    cost = jax.jit(fn).lower(*args).compile().cost_analysis()
    if isinstance(cost, list | tuple):  # older jax: one dict per program
        cost = cost[0] if cost else {}
    cost = cost or {}
    return float(cost.get("flops", float("nan"))), float(cost.get("bytes accessed", float("nan")))


def _td3_update_costs(agent, buffer, key, cfg) -> dict:
    """XLA's FLOPs and bytes of one TD3 update vmapped over the runs: the critic-only and the
    critic-and-actor update, averaged as trained (XLA's cost analysis counts a loop body once,
    whatever its trip count, so one update is counted alone). The buffer's storage is cut to
    one batch: XLA counts a gather's whole operand as read, where the update reads only the
    batch it samples."""
    agent_cfg = cfg.td3
    delay, capacity, batch = agent_cfg.policy_delay, cfg.buffer_size, agent_cfg.batch_size
    one_batch = jax.tree.map(
        lambda x: x[:, :batch] if x.ndim >= 2 and x.shape[1] == capacity else x, buffer
    )
    critic_only, with_actor = (
        costs(
            jax.vmap(lambda a, b, k, f=f: td3_update(a, b, k, f, agent_cfg)),
            (agent, one_batch, key),
        )
        for f in (False, True)
    )
    return {
        "update_flops": ((delay - 1) * critic_only[0] + with_actor[0]) / delay,
        "update_bytes": ((delay - 1) * critic_only[1] + with_actor[1]) / delay,
        "update_counter_flops": with_actor[0],
    }


def profile(training: Training, state, repeats: int) -> dict:
    """Seconds of one batched env step, one vmapped update and one evaluation, timed alone, and
    the floating-point operations and bytes of one vmapped TD3 update.

    TD3's updates are timed as the trainer runs them (the actor step on every `policy_delay`-th
    update, told by a flag shared by all runs) and, for comparison, as a per-run step counter
    would run them under vmap (`update_counter_s`: the actor step computed on every update and
    discarded where it is not due).
    """
    cfg, env = training.config, training.env
    agent, buffer = state.agent, state.buffer
    keys = jax.vmap(jax.random.split, in_axes=(0, None))(state.key, PROFILE_STEPS)
    result = {}
    if cfg.algorithm == "td3":
        agent_cfg = cfg.td3

        delay = agent_cfg.policy_delay
        flags = jnp.arange(PROFILE_STEPS) % delay == delay - 1
        shared = jax.vmap(functools.partial(td3_updates, config=agent_cfg), (0, 0, 0, None))
        shared = at_network_precision(cfg, shared)
        update_s = _time_call(shared, (agent, buffer, keys, flags), repeats) / PROFILE_STEPS
        counter = at_network_precision(
            cfg, jax.vmap(lambda a, b, k: td3_updates(a, b, k, None, agent_cfg))
        )
        result["update_counter_s"] = (
            _time_call(counter, (agent, buffer, keys), repeats) / PROFILE_STEPS
        )
        result |= _td3_update_costs(agent, buffer, keys[:, 0], cfg)
        env_states = state.env_state
        action = jnp.zeros(env_states.obs.shape[:-1] + (env.action_size,))
    else:
        agent_cfg = cfg.ddpg

        def updates(agent, buffer, keys):
            body = lambda a, k: one_step_ddpg.update(a, buffer, k, agent_cfg, V_D_INPUT)  # noqa: E731
            return jax.lax.scan(body, agent, keys)[0]

        vmapped = at_network_precision(cfg, jax.vmap(updates))
        update_s = _time_call(vmapped, (agent, buffer, keys), repeats) / PROFILE_STEPS
        # one-step DDPG's update is itself a loop of critic and actor steps: not counted
        result["update_flops"] = result["update_bytes"] = float("nan")
        reset = jax.vmap(jax.vmap(env.reset))
        env_keys = jax.vmap(jax.random.split, in_axes=(0, None))(state.key, cfg.num_envs)
        env_states = reset(env_keys)
        action = jnp.full(env_states.obs.shape[:-1] + (env.action_size,), 0.5)

    def env_steps(states, action):
        step = jax.vmap(jax.vmap(env.step))
        return jax.lax.scan(lambda s, _: (step(s, action), None), states, None, PROFILE_STEPS)[0]

    def evaluations(agent, key):
        def one(params, k, early_stop):
            act = lambda x: training.policy(params, x)  # noqa: E731
            return evaluate(env, act, k, cfg.eval_episodes, early_stop).length

        return jax.vmap(one)(agent.actor_params, key, state.early_stop)

    env_s = _time_call(env_steps, (env_states, action), repeats) / PROFILE_STEPS
    eval_s = _time_call(evaluations, (agent, state.key), repeats)
    return result | {
        "env_step_s": env_s,
        "update_s": update_s,
        "evaluation_s": eval_s,
        "update_tflops_per_s": result["update_flops"] / update_s / 1e12,
        "update_gbytes_per_s": result["update_bytes"] / update_s / 1e9,
    }
