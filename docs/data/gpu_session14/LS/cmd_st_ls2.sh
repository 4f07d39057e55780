#!/bin/bash
# Call 2, before DET/cmdDet.sh, on the machine of call 1: the structured chunk at 2 line-search
# iterations that cmdLS.sh had no time left for (typed inline in the device call; kept here as run).
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=
timeout 130 python3 benchmarks/compile_time.py --policies structured --seeds 5 --total-steps 3e5 \
  --num-envs 20 --physics-dt 0.005 --substeps 2 --chunks 4 --label st_ls2 \
  --out $OUT/ct_st_ls2.json --ls-iterations 2 2>&1 | grep -v "warp\|WARNING: Target" | tail -n 1
BUDGET=440 bash docs/data/gpu_session14/DET/cmdDet.sh   # it ran from docs/data/gpu_next/ then
