#!/bin/bash
# Session 8: what cmdT/cmdN left unmeasured: compile_time "new" with a cold cache, then TD3 64 and
# 256 runs without the per-part profile (chunk compile + run only), then 2048 if time is left.
set -u
START=$SECONDS
left() { echo $(( 450 - (SECONDS - START) )); }
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1
F="import warp\|import mujoco_warp\|WARNING: Target"
nvidia-smi --query-gpu=name --format=csv,noheader
echo "=== compile_time new, no cache"
JAX_COMPILATION_CACHE_DIR= timeout 140 python3 benchmarks/compile_time.py --policies direct --seeds 5 --total-steps 3e5 --num-envs 20 --physics-dt 0.005 --substeps 2 --chunks 2 --label new_nocache --out $OUT/ct_new_nocache.json 2>&1 | grep -v "$F" | tail -n 3
T="--algorithms td3 --td3-envs 1 --chunk-steps 500 --physics-dt 0.005 --substeps 2 --repeats 1 --buffer-dtype bfloat16 --skip-profile"
for S in 64 256 2048; do
  L=$(left); [ $L -lt 60 ] && { echo "skip $S (left $L)"; continue; }
  echo "=== TD3 $S (left $L s)"
  timeout $L python3 benchmarks/train_throughput.py $T --seeds $S --out $OUT/td3_$S.json 2>&1 | grep -v "$F" | tail -n 2
done
ls $OUT
