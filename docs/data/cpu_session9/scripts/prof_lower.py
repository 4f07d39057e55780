import cProfile
import pstats
import sys
import time

sys.argv = [
    "x",
    "--policies",
    "direct",
    "--seeds",
    "1",
    "--total-steps",
    "200",
    "--eval-every",
    "200",
    "--num-envs",
    "10",
    "--episode-steps",
    "200",
    "--physics-dt",
    "0.005",
    "--substeps",
    "2",
    "--chunks",
    "1",
]
sys.path.insert(0, "<tree>")
import jax  # noqa: E402

from benchmarks import compile_time, rise_steps  # noqa: E402
from mjx_quad.sharding import shapes_only, sharded_programs  # noqa: E402

args = compile_time.parse_args(sys.argv[1:])
training, keys, flags = rise_steps.policy_program(args, "direct")
init, chunk, _ = sharded_programs(training, keys, flags)
state = jax.block_until_ready(init(keys, flags))
shapes = shapes_only(state)
pr = cProfile.Profile()
t = time.perf_counter()
pr.enable()
traced = chunk.trace(shapes)
t1 = time.perf_counter()
lowered = traced.lower()
pr.disable()
t2 = time.perf_counter()
print(f"trace {t1 - t:.1f} s, lower {t2 - t1:.1f} s")
pr.dump_stats("/tmp/s9/lower.prof")
st = pstats.Stats(pr)
st.sort_stats("cumulative").print_stats(60)
