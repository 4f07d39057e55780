# Statistics over seeds, in two commands: `bash device_commands/many_seeds.sh highly_structured`
# (256 seeds) and `bash device_commands/many_seeds.sh td3` (structured and direct, 64 seeds each,
# as two processes sharing the GPU); early stop, 3e5 env steps, networks at TF32, then the push
# sweep of every seed's best actor
BUDGET=${BUDGET:-585}
source device_commands/setup.sh
common="--cost-functions early_stop --total-steps 3e5 --matmul-precision tensorfloat32"
if [ "$1" = highly_structured ]; then
  timeout $(( $(left) - 60 )) python3 benchmarks/rise_steps.py --policies highly_structured --seeds 256 $common --out results/seeds_hs > results/seeds_hs.log 2>&1
  grep -v warp results/seeds_hs.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -30
  pack many_seeds_hs
  timeout $(( $(left) - 10 )) python3 benchmarks/push_sweep.py --study results/seeds_hs 2>&1 | grep -v warp | tail -14
  pack many_seeds_hs
else
  export XLA_PYTHON_CLIENT_MEM_FRACTION=0.45
  for p in structured direct; do
    timeout $(( $(left) - 45 )) python3 benchmarks/rise_steps.py --policies $p --seeds 64 --num-envs 20 $common --out results/seeds_$p > results/seeds_$p.log 2>&1 &
  done
  wait
  for p in structured direct; do grep -v warp results/seeds_$p.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -20; done
  pack many_seeds_td3
  for p in structured direct; do
    timeout $(( ($(left) - 10) / 2 )) python3 benchmarks/push_sweep.py --study results/seeds_$p 2>&1 | grep -v warp | tail -14
  done
  pack many_seeds_td3
fi
