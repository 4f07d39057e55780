#!/bin/bash
# One-step DDPG at 10 runs x 1000 parallel episodes per run (chunk only), logged with the stage
# lines train_throughput.py prints after its compile and its warm-up chunk.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
timeout $(( $(left) - 10 )) python3 benchmarks/train_throughput.py --algorithms ddpg \
  --ddpg-seeds 10 --ddpg-envs 1000 --chunk-steps 1000 --physics-dt 0.005 --substeps 2 --repeats 1 \
  --buffer-size 3000000 --random-steps 0 --skip-profile --out $OUT/ddpg_10x1000.json \
  > $OUT/ddpg_10x1000.log 2>&1; echo "rc=$?"
grep -v "$F" $OUT/ddpg_10x1000.log | tail -n 6
