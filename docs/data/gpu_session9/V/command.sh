#!/bin/bash
# Next GPU command (written in session 8): TD3 at 2048 runs (does it fit? the memory limit #5
# asks for), then one-step DDPG at 10 runs x 1000 parallel episodes. ~420 s.
set -u
START=$SECONDS
left() { echo $(( 480 - (SECONDS - START) )); }
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1
F="import warp\|import mujoco_warp\|WARNING: Target"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
echo "=== TD3 2048, chunk only"
timeout 230 python3 benchmarks/train_throughput.py --algorithms td3 --td3-envs 1 --chunk-steps 500 \
  --physics-dt 0.005 --substeps 2 --repeats 1 --buffer-dtype bfloat16 --skip-profile --seeds 2048 \
  --out $OUT/td3_2048.json > $OUT/td3_2048.log 2>&1; echo "rc=$?"; grep -v "$F" $OUT/td3_2048.log | tail -n 3
echo "=== DDPG 10 x 1000 (left $(left) s)"
L=$(left); [ $L -gt 60 ] && timeout $L python3 benchmarks/train_throughput.py --algorithms ddpg \
  --ddpg-seeds 10 --ddpg-envs 1000 --chunk-steps 1000 --physics-dt 0.005 --substeps 2 --repeats 1 \
  --buffer-size 3000000 --random-steps 0 --out $OUT/ddpg_10x1000.json 2>&1 | grep -v "$F" | tail -n 3
ls $OUT
