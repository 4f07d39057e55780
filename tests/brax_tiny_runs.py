"""One tiny brax PPO and one tiny SAC run through `benchmarks/brax_baselines.py`, both on the
structured policy, pickled (with their policies, by cloudpickle) to the path given: the suite
runs this in a background process (tests/conftest.py) while other tests run, since brax's
compiles take minutes, and tests/test_brax_baselines.py reads the result.

    python tests/brax_tiny_runs.py OUT.pkl
"""

import sys
from pathlib import Path

import cloudpickle

REPO_ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO_ROOT))

from benchmarks import brax_baselines as bb  # noqa: E402

EPISODE_STEPS = 20
TINY_PPO = {
    "num_envs": 8,
    "batch_size": 8,
    "unroll_length": 5,
    "num_minibatches": 2,
    "num_updates_per_batch": 1,
    "policy_hidden_layer_sizes": (8,),
    "value_hidden_layer_sizes": (8,),
    "run_evals": False,  # brax's evaluator would compile the env step once more
}
TINY_SAC = {
    "num_envs": 4,
    "grad_updates_per_step": 4,
    "batch_size": 8,
    "hidden_layer_sizes": (8,),
    "min_replay_size": 40,
    "max_replay_size": 1000,
    "num_eval_envs": 1,
}


def tiny_runs() -> dict:
    """algorithm -> `run_one`'s result, its last point's policy and brax's final params kept."""
    ppo_hp = bb.hyperparameters("ppo", 400) | TINY_PPO
    sac_hp = bb.hyperparameters("sac", 200) | TINY_SAC
    return {
        "ppo": bb.run_one("ppo", "structured", 400, 0, ppo_hp, EPISODE_STEPS, True, 3, True),
        "sac": bb.run_one("sac", "structured", 200, 0, sac_hp, EPISODE_STEPS, True, 3, True),
    }


if __name__ == "__main__":
    Path(sys.argv[1]).write_bytes(cloudpickle.dumps(tiny_runs()))
