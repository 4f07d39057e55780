#!/bin/bash
# What MJX's line search costs: 2 line-search iterations per Newton iteration against the
# default 8, side by side on one card. Under vmap MJX's line search is a scan whose every trip
# runs (its lax.cond becomes a select), so its iterations are paid whether or not they converge.
# The hand-set trot runs 2-5 m/s at 0.005 x 2 with 2 of them and 1-5 m/s at 0.002 x 5 (CPU,
# benchmarks/trot_stability.py). First the env step (throughput.py), then one Table II chunk of
# the highly structured and the structured program (compile_time.py), each setting in its own process.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=
tp() {  # label, then throughput.py's flags
  local label=$1; shift
  local L=$(left); [ $L -lt 90 ] && { echo "skip $label (left $L s)"; return; }
  echo "=== $label (left $L s)"
  timeout $(( L - 5 )) python3 benchmarks/throughput.py --batch-sizes 1,256,16384 --repeats 3 \
    --native-max-batch 16 --out $OUT/tp_$label.json "$@" 2>&1 | grep -v "$F" | tail -n 9
}
chunk() {  # label, policy, envs per run, then compile_time.py's flags
  local label=$1 policy=$2 envs=$3; shift 3
  local L=$(left); [ $L -lt 100 ] && { echo "skip $label (left $L s)"; return; }
  echo "=== $label (left $L s)"
  timeout $(( L - 5 )) python3 benchmarks/compile_time.py --policies $policy --seeds 5 \
    --total-steps 3e5 --num-envs $envs --physics-dt 0.005 --substeps 2 --chunks 4 \
    --label $label --out $OUT/ct_$label.json "$@" 2>&1 | grep -v "$F" | tail -n 1
}
tp ls8 --physics-dt 0.005 --substeps 2 --ls-iterations 8
tp ls2 --physics-dt 0.005 --substeps 2 --ls-iterations 2
chunk hs_ls8 highly_structured 10 --ls-iterations 8
chunk hs_ls2 highly_structured 10 --ls-iterations 2
chunk st_ls8 structured 20 --ls-iterations 8
chunk st_ls2 structured 20 --ls-iterations 2
tp ls2_p0.002x5 --physics-dt 0.002 --substeps 5 --ls-iterations 2
ls -la $OUT
