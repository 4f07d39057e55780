"""Every setting of a training run, one documented field each (the command line's schema).

The defaults are the paper's protocol (Table III, docs/MODEL.md §7) except where a field says
otherwise. `python -m mjx_quad.train key=value ...` overrides any field, nested ones with dots
(`td3.learning_rate=3e-4`, `physics.substeps=2`). The two algorithms' hyperparameters are
their own config types, `td3` and `ddpg`, used by the agents as they are.
"""

import dataclasses

from mjx_quad.learn.agents.one_step_ddpg import OneStepDDPGConfig
from mjx_quad.learn.agents.td3 import TD3Config
from mjx_quad.learn.algorithms import algorithm_of
from mjx_quad.sim.env import EnvConfig, TaskConfig
from mjx_quad.sim.policies import PolicySpec, get_policy
from mjx_quad.sim.robot import PhysicsConfig

# matmul_precision -> what `jax.default_matmul_precision` is set to around the networks
NETWORK_PRECISIONS = {
    "highest": "highest",
    "tensorfloat32": "tensorfloat32",
    "bfloat16": "BF16_BF16_F32",  # a dot algorithm: bf16 tensor cores on a GPU, float32 sums
}


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """A training run of one policy, vmapped over `seeds` independent runs."""

    policy: str = "highly_structured"  # direct | structured | residual (TD3) | highly_structured
    early_stop: bool = True  # the paper's second cost function: end episodes on a fall
    seeds: int = 1  # independent runs trained at once (vmapped)
    seed: int = 0  # base PRNG seed; run i uses fold_in(PRNGKey(seed), i)
    total_steps: int = 300_000  # env control steps per run (summed over its parallel envs)
    num_envs: int = 1  # parallel episodes per run (1 is the paper's protocol)
    updates_per_step: float = 1.0  # TD3: updates per env step; DDPG: updates per finished episode
    random_steps: int = 10_000  # env steps of uniform random actions at the start
    buffer_size: int = 300_000  # replay capacity per run in transitions (DDPG: /1000 episodes)
    buffer_dtype: str = "float32"  # storage dtype of the replay buffer's floats (or bfloat16)
    eval_every: int = 5_000  # env steps between evaluations
    eval_episodes: int = 10  # noise-free evaluation episodes (parallel, fresh v_d draws)
    # matmul precision of the networks (the physics always runs at highest): highest (true
    # float32), tensorfloat32 (TF32 tensor cores on a GPU) or bfloat16 (bf16 inputs, float32
    # sums); the CPU computes all three in float32
    matmul_precision: str = "highest"
    td3: TD3Config = TD3Config()  # TD3's hyperparameters (direct and structured policies)
    ddpg: OneStepDDPGConfig = OneStepDDPGConfig()  # one-step DDPG's (highly structured policy)
    task: TaskConfig = TaskConfig()
    physics: PhysicsConfig = PhysicsConfig()
    out_dir: str = ""  # run folder; empty means runs/<policy>-<date>-<time>
    overwrite: bool = False  # allow writing into an existing run folder
    resume: str = ""  # run folder to continue from its latest checkpoint
    progress: bool = True  # show a progress bar

    @property
    def env(self) -> EnvConfig:
        """The environment this run trains on."""
        return EnvConfig(
            policy=self.policy, early_stop=self.early_stop, task=self.task, physics=self.physics
        )

    @property
    def policy_spec(self) -> PolicySpec:
        """The policy's action size, range and output names, as its env builds them."""
        return get_policy(self.policy, self.task.gait)

    @property
    def algorithm(self) -> str:
        """The algorithm that trains the policy (`algorithms.ALGORITHMS`): td3 for the direct and
        structured policies, one_step_ddpg for the highly structured."""
        return algorithm_of(self.policy)

    @property
    def buffer_episodes(self) -> int:
        """One-step DDPG's buffer: the episode tuples `buffer_size` env steps make."""
        return self.buffer_size // self.task.episode_steps

    @property
    def num_evaluations(self) -> int:
        """Points on the learning curve (one per `eval_every` env steps)."""
        return self.total_steps // self.eval_every
