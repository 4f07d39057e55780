# The highly structured policy with each planner gait (trot, pace, bound, pronk, learned offsets):
# 32 seeds each, early stop, 3e5 env steps; the speeds each reaches
BUDGET=${BUDGET:-585}
source device_commands/setup.sh
timeout $(( $(left) - 15 )) python3 benchmarks/gaits.py --gaits trot,pace,bound,pronk,learned --seeds 32 --total-steps 3e5 --out results/gaits > results/gaits.log 2>&1; grep -v warp results/gaits.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -30
pack gaits
