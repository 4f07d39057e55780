# The highly structured policy with each planner gait (trot, pace, bound, pronk, learned offsets):
# 32 seeds each, early stop, the networks at TF32, MJX-Warp where the warp chunks came; the speeds
# each reaches. `bash device_commands/gaits.sh <gaits> [env steps per run]`: one program per gait,
# one after another. At 3e5 steps under MJX-Warp on an H200 a gait took 15-19 s to compile and
# 104-178 s to train and evaluate (the falling gaits the slowest), so two gaits fit one command:
# `gaits.sh pace,bound 3e5`, then `gaits.sh pronk,learned 3e5` (the trot: planner_policy.sh).
[ -n "$1" ] || { echo "usage: bash device_commands/gaits.sh <gaits, e.g. trot,pace,bound> [env steps]"; exit 2; }
GAITS=$1
STEPS=${2:-1e5}
BUDGET=${BUDGET:-585}
source device_commands/setup.sh
timeout $(( $(left) - 15 )) python3 benchmarks/gaits.py --gaits $GAITS --seeds 32 --total-steps $STEPS \
  --matmul-precision tensorfloat32 --out results/gaits > results/gaits.log 2>&1
grep -v warp results/gaits.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -30
pack gaits
