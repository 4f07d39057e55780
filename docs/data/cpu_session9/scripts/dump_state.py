import sys
import time

root, out, policy = sys.argv[1], sys.argv[2], sys.argv[3]
sys.path.insert(0, root)
import jax  # noqa: E402
import numpy as np  # noqa: E402

from benchmarks import compile_time, rise_steps  # noqa: E402
from mjx_quad.sharding import shapes_only, sharded_programs  # noqa: E402

args = compile_time.parse_args(
    [
        "--policies",
        policy,
        "--seeds",
        "2",
        "--total-steps",
        "400",
        "--eval-every",
        "200",
        "--num-envs",
        "4",
        "--episode-steps",
        "200",
        "--physics-dt",
        "0.005",
        "--substeps",
        "2",
        "--chunks",
        "1",
    ]
)
training, keys, flags = rise_steps.policy_program(args, policy)
init, chunk, _ = sharded_programs(training, keys, flags)
state = init(keys, flags)
t = time.perf_counter()
c = chunk.lower(shapes_only(state)).compile()
print("compile", time.perf_counter() - t)
for _ in range(2):
    state = c(state)
leaves = [np.asarray(x) for x in jax.tree.leaves(jax.device_get(state))]
np.savez(out, *leaves)
print(policy, "returns", np.asarray(state.progress.eval_returns))
