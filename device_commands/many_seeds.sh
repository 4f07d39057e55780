# Statistics over seeds: highly structured 256 seeds, structured and direct 64 each; early stop,
# 3e5 env steps, 20 envs per TD3 run (10 per DDPG run, the study's default); networks at TF32;
# then the push sweep of every seed's best actor
BUDGET=${BUDGET:-585}
source device_commands/setup.sh
timeout 190 python3 benchmarks/rise_steps.py --policies highly_structured --seeds 256 --cost-functions early_stop --total-steps 3e5 --out results/seeds_hs > results/seeds_hs.log 2>&1; grep -v warp results/seeds_hs.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -30
timeout 60 python3 benchmarks/push_sweep.py --study results/seeds_hs 2>&1 | grep -v warp | tail -12
pack many_seeds
timeout $(( $(left) - 75 )) python3 benchmarks/rise_steps.py --policies structured,direct --seeds 64 --cost-functions early_stop --total-steps 3e5 --num-envs 20 --matmul-precision tensorfloat32 --overlap-compile --out results/seeds_td3 > results/seeds_td3.log 2>&1; grep -v warp results/seeds_td3.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -40
pack many_seeds
timeout $(( $(left) - 10 )) python3 benchmarks/push_sweep.py --study results/seeds_td3 2>&1 | grep -v warp | tail -12
pack many_seeds
