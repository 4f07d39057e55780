#!/bin/bash
# Session 6, GPU command N: the widths #5 still owes. TD3 at 1, 64, 256 vmapped runs (with the
# per-part profile: env step, fused update, evaluation), TD3 at 2048 runs (chunk only: does it
# fit?), then one-step DDPG at 10 runs x 1000 parallel episodes.
set -u
START=$SECONDS
left() { echo $(( 545 - (SECONDS - START) )); }
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1
F="import warp\|import mujoco_warp"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
T="--algorithms td3 --td3-envs 1 --chunk-steps 500 --physics-dt 0.005 --substeps 2 --repeats 1 --buffer-dtype bfloat16"
echo "=== TD3 1, 64, 256 with profile"
timeout 370 python3 benchmarks/train_throughput.py $T --seeds 1,64,256 --out $OUT/td3_1_64_256.json 2>&1 | grep -v "$F" | tail -n 6
echo "=== TD3 2048, chunk only (left $(left) s)"
L=$(left); timeout $(( L > 170 ? 170 : L )) python3 benchmarks/train_throughput.py $T --seeds 2048 --skip-profile --out $OUT/td3_2048.json 2>&1 | grep -v "$F" | tail -n 3
nvidia-smi --query-gpu=memory.used --format=csv,noheader
echo "=== DDPG 10 x 1000 (left $(left) s)"
L=$(left); if [ $L -gt 60 ]; then
timeout $L python3 benchmarks/train_throughput.py --algorithms ddpg --ddpg-seeds 10 --ddpg-envs 1000 \
  --chunk-steps 1000 --physics-dt 0.005 --substeps 2 --repeats 1 --buffer-size 3000000 --random-steps 0 \
  --out $OUT/ddpg_10x1000.json 2>&1 | grep -v "$F" | tail -n 3
fi
ls -la $OUT
