#!/bin/bash
# Session 5, GPU command L: TD3 at 1024 runs with and without the random-phase gate (this tree,
# chunk only); one-step DDPG at 10 runs x 1, 100, 1000 episodes (this tree, --random-steps 0 as
# 69a87e5 hard-codes); then, if time is left, DDPG 10 x 1 at commit 69a87e5 (before finished
# runs stopped holding the batch's rollouts).
set -u
START=$SECONDS
left() { echo $(( 520 - (SECONDS - START) )); }
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1
F="import warp\|import mujoco_warp"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
T="--algorithms td3 --seeds 1024 --td3-envs 1 --chunk-steps 500 --physics-dt 0.005 --substeps 2 --repeats 1 --buffer-dtype bfloat16 --skip-profile"
echo "=== TD3 1024, gate kept (--random-steps 1)"
timeout 130 python3 benchmarks/train_throughput.py $T --out $OUT/td3_1024_gate.json 2>&1 | grep -v "$F" | tail -n 1
echo "=== TD3 1024, no gate (--random-steps 0) (left $(left) s)"
timeout 130 python3 benchmarks/train_throughput.py $T --random-steps 0 --out $OUT/td3_1024_nogate.json 2>&1 | grep -v "$F" | tail -n 1
D="--algorithms ddpg --ddpg-seeds 10 --chunk-steps 1000 --physics-dt 0.005 --substeps 2 --repeats 1 --buffer-size 3000000"
echo "=== DDPG 10 x 1, 100, 1000 (left $(left) s)"
L=$(left)
timeout $(( L - 10 )) python3 benchmarks/train_throughput.py $D --random-steps 0 --ddpg-envs 1,100,1000 --out $OUT/ddpg_sweep.json 2>&1 | grep -v "$F" | tail -n 4
echo "=== DDPG 10 x 1 at 69a87e5 (left $(left) s)"
L=$(left); if [ $L -gt 150 ]; then
(cd .gpu/old && PYTHONPATH=/tmp/site:$PWD timeout $(( L - 5 )) python3 benchmarks/train_throughput.py $D --ddpg-envs 1 --out $OUT/ddpg_old.json 2>&1 | grep -v "$F" | tail -n 2)
fi
ls -la $OUT
