#!/bin/bash
# Session 10: TD3 at 1536 vmapped runs (the last width before 2048 ran out of memory), then
# one-step DDPG at 10 runs x 1000 parallel episodes, chunk only, each logged to a file.
BUDGET=565; source .gpu/common.sh
echo "=== TD3 1536"
timeout 220 python3 benchmarks/train_throughput.py --algorithms td3 --td3-envs 1 --chunk-steps 500 \
  --physics-dt 0.005 --substeps 2 --repeats 1 --buffer-dtype bfloat16 --skip-profile --seeds 1536 \
  --out $OUT/td3_1536.json > $OUT/td3_1536.log 2>&1; echo "rc=$?"; grep -v "$F" $OUT/td3_1536.log | tail -n 4
L=$(( $(left) - 10 )); echo "=== DDPG 10 x 1000 (left $L s)"
[ $L -gt 60 ] && { timeout $L python3 benchmarks/train_throughput.py --algorithms ddpg \
  --ddpg-seeds 10 --ddpg-envs 1000 --chunk-steps 1000 --physics-dt 0.005 --substeps 2 --repeats 1 \
  --buffer-size 3000000 --random-steps 0 --skip-profile --out $OUT/ddpg_10x1000.json \
  > $OUT/ddpg_10x1000.log 2>&1; echo "rc=$?"; grep -v "$F" $OUT/ddpg_10x1000.log | tail -n 4; }
ls $OUT
