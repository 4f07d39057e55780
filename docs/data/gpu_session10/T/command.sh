#!/bin/bash
# Session 10: structured TD3 at ONE env per run (the paper's protocol), 5 seeds, early stop,
# 3e5 steps, to compare its curve and rise steps with the 20-envs-per-run program of session 2.
# A cut-off run leaves partial_structured.json with the curves so far.
BUDGET=560; source .gpu/common.sh
D=$OUT/td3_1env; mkdir -p $D
timeout $(( $(left) - 15 )) python3 benchmarks/rise_steps.py --policies structured --seeds 5 \
  --total-steps 3e5 --num-envs 1 --cost-functions early_stop --physics-dt 0.005 --substeps 2 \
  --out $D > $OUT/td3_1env.log 2>&1; echo "rc=$?"
grep -v "$F" $OUT/td3_1env.log | tail -n 6
ls $D
