# The highly structured policy with each planner gait (trot, pace, bound, pronk, learned offsets):
# 32 seeds each, early stop, the networks at TF32; the speeds each reaches.
# `bash device_commands/gaits.sh [gaits] [env steps per run]`, by default all five at 1e5 steps:
# one program per gait, one after another, so that all five fit one command (estimated from the
# 256-seed trot run: at most 5.5 s per 5000-step chunk and 25 s of compile; its median seed
# reaches 700 by 0.4e5 steps). Split the gaits over two commands for 3e5 steps.
GAITS=${1:-trot,pace,bound,pronk,learned}
STEPS=${2:-1e5}
BUDGET=${BUDGET:-585}
source device_commands/setup.sh
timeout $(( $(left) - 15 )) python3 benchmarks/gaits.py --gaits $GAITS --seeds 32 --total-steps $STEPS \
  --matmul-precision tensorfloat32 --out results/gaits > results/gaits.log 2>&1
grep -v warp results/gaits.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -30
pack gaits
