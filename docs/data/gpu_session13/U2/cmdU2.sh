#!/bin/bash
# The structured Table II program at one update per vectorized step of 20 envs with a 20 x larger
# minibatch (2000: as many sampled transitions per env step as the paper's 20 updates of 100), then
# 1024 TD3 runs x 20 envs at one update per vectorized step, with the width-1 run as its baseline.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=$PWD/runs/jax_cache
timeout $(( $(left) - 270 )) python3 benchmarks/rise_steps.py --policies structured --seeds 5 \
  --total-steps 3e5 --num-envs 20 --updates-per-step 0.05 --batch-size 2000 --physics-dt 0.005 \
  --substeps 2 --out runs/utd005_b2000 > $OUT/utd005_b2000.log 2>&1; echo "rc=$?"
grep -v "$F" $OUT/utd005_b2000.log | grep -v "chunk " | tail -n 30
tar -czf $OUT/utd005_b2000.tgz -C runs utd005_b2000 2>/dev/null
L=$(left); echo "left $L s"
timeout $(( L - 10 )) python3 benchmarks/train_throughput.py --algorithms td3 --seeds 1,1024 \
  --td3-envs 20 --updates-per-step 0.05 --chunk-steps 5000 --physics-dt 0.005 --substeps 2 \
  --repeats 2 --buffer-dtype bfloat16 --skip-profile --out $OUT/tp_1024x20.json > $OUT/tp.log 2>&1; echo "rc=$?"
grep -v "$F" $OUT/tp.log | tail -n 6; ls -la $OUT
