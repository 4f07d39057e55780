#!/bin/bash
# 1024 TD3 runs x 20 envs at one update per vectorized step (updates_per_step 0.05), with the
# width-1 run as its baseline and the profile of the parts; then, in what time is left, the
# structured Table II program at 5 updates per vectorized step (updates_per_step 0.25).
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=$PWD/runs/jax_cache
timeout $(( $(left) - 200 )) python3 benchmarks/train_throughput.py --algorithms td3 --seeds 1,1024 \
  --td3-envs 20 --updates-per-step 0.05 --chunk-steps 5000 --physics-dt 0.005 --substeps 2 \
  --repeats 2 --buffer-dtype bfloat16 --out $OUT/tp_1024x20.json > $OUT/tp.log 2>&1; echo "rc=$?"
grep -v "$F" $OUT/tp.log | tail -n 6
L=$(left); echo "left $L s"
[ $L -gt 120 ] && { timeout $(( L - 15 )) python3 benchmarks/rise_steps.py --policies structured --seeds 5 \
  --total-steps 3e5 --num-envs 20 --updates-per-step 0.25 --physics-dt 0.005 --substeps 2 \
  --out runs/utd025 > $OUT/utd025.log 2>&1; echo "rc=$?"; grep -v "$F" $OUT/utd025.log | grep -v "chunk " | tail -n 30; }
tar -czf $OUT/utd025.tgz -C runs utd025 2>/dev/null; ls -la $OUT
