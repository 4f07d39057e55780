# The highly structured policy with each planner gait (trot, pace, bound, pronk, learned offsets):
# 32 seeds each, early stop, the networks at TF32; the speeds each reaches.
# `bash device_commands/gaits.sh <gaits> [env steps per run]`: one program per gait, one after
# another. At 1e5 steps a gait took about 150 s on an H200 (3.4 s per 5000-step chunk, 65 s of
# training; compile and the speed and disturbance tests the rest), so three gaits fit one
# command: `gaits.sh trot,pace,bound`, then `gaits.sh pronk,learned`.
[ -n "$1" ] || { echo "usage: bash device_commands/gaits.sh <gaits, e.g. trot,pace,bound> [env steps]"; exit 2; }
GAITS=$1
STEPS=${2:-1e5}
BUDGET=${BUDGET:-585}
source device_commands/setup.sh
timeout $(( $(left) - 15 )) python3 benchmarks/gaits.py --gaits $GAITS --seeds 32 --total-steps $STEPS \
  --matmul-precision tensorfloat32 --out results/gaits > results/gaits.log 2>&1
grep -v warp results/gaits.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -30
pack gaits
