#!/bin/bash
# Call 3, on the machine of calls 1 and 2 (typed inline in the device call; kept here as run):
# the highly structured policy learning at 2 line-search iterations, early stop, 5 seeds x 1.5e5
# env steps, then throughput.py at 0.002 s x 5 with 2 line-search iterations (cut at batch 16384).
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1
timeout 250 python3 benchmarks/rise_steps.py --policies highly_structured --seeds 5 --total-steps 1.5e5 \
  --num-envs 10 --cost-functions early_stop --physics-dt 0.005 --substeps 2 --ls-iterations 2 \
  --out $OUT/hs_ls2 2>&1 | grep -v "warp\|WARNING: Target" | tail -n 22
timeout 110 python3 benchmarks/throughput.py --batch-sizes 1,256,16384 --repeats 3 --native-max-batch 16 \
  --physics-dt 0.002 --substeps 5 --ls-iterations 2 --out $OUT/tp_ls2_p0.002x5.json 2>&1 \
  | grep -v "warp\|WARNING: Target" | tail -n 9
