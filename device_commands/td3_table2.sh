# TD3 Table II: structured, then direct, 10 seeds x (both cost functions, raw observations) + 10
# early-stop seeds with normalized observations; 20 envs per run; networks at TF32
BUDGET=${BUDGET:-565}
source device_commands/setup.sh
timeout $(( $(left) - 20 )) python3 benchmarks/rise_steps.py --policies structured,direct --seeds 10 --total-steps 3e5 --num-envs 20 --compare-normalization --matmul-precision tensorfloat32 --out results/table2_td3 > results/table2_td3.log 2>&1; grep -v warp results/table2_td3.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -75
pack td3_table2
