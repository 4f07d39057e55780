#!/bin/bash
# TD3's overlapped evaluation (session 15): the structured and direct Table II programs' chunks
# with the evaluation at the chunk's end (--no-overlap-evaluation) and overlapped (the default:
# 4 evaluations in flight beside the 20 training envs of each run), alternating processes.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=
ct() {  # policy, label, then compile_time.py's extra flags
  local policy=$1 label=$2; shift 2
  local L=$(left); [ $L -lt 90 ] && { echo "skip $policy $label (left $L s)"; return; }
  echo "=== $policy $label (left $L s)"
  timeout $(( L - 5 )) python3 benchmarks/compile_time.py --policies $policy --seeds 5 \
    --total-steps 3e5 --num-envs 20 --physics-dt 0.005 --substeps 2 --chunks 6 \
    --label $label --out $OUT/ct_${policy}_$label.json "$@" 2>&1 | grep -v "$F" | grep "chunks\|Error\|error"
}
ct structured at_end_1 --no-overlap-evaluation
ct structured overlap_1
ct direct at_end_1 --no-overlap-evaluation
ct direct overlap_1
ct structured at_end_2 --no-overlap-evaluation
ct structured overlap_2
ls -la $OUT
