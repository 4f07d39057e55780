#!/bin/bash
# Session 5, GPU command I: TD3 at 1, 1024, 256, 64 vmapped runs (shared actor-step flag vs counter
# timed in the same run); then one-step DDPG, 10 runs x 1, 100, 1000 parallel episodes.
set -u
START=$SECONDS
left() { echo $(( 585 - (SECONDS - START) )); }
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1
F="import warp\|import mujoco_warp"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
echo "=== TD3 widths 1, 1024, 256, 64"
timeout 360 python3 benchmarks/train_throughput.py --algorithms td3 --seeds 1,1024,256,64 --td3-envs 1 \
  --chunk-steps 1000 --physics-dt 0.005 --substeps 2 --repeats 2 --buffer-dtype bfloat16 \
  --out $OUT/td3_sweep.json 2>&1 | grep -v "$F" | tee $OUT/td3_log.txt | tail -8
nvidia-smi --query-gpu=name,memory.used --format=csv,noheader
echo "=== one-step DDPG, 10 runs x 1, 100, 1000 episodes (left $(left) s)"
L=$(left); if [ $L -gt 60 ]; then
timeout $L python3 benchmarks/train_throughput.py --algorithms ddpg --ddpg-seeds 10 --ddpg-envs 1,100,1000 \
  --chunk-steps 1000 --physics-dt 0.005 --substeps 2 --repeats 2 --buffer-size 3000000 \
  --max-seconds $(( L - 90 )) --out $OUT/ddpg_sweep.json 2>&1 | grep -v "$F" | tee $OUT/ddpg_log.txt | tail -7
fi
ls -la $OUT
