#!/bin/bash
# The overlapped evaluation (session 15, `overlap_evaluation=true`) in one call: each Table II
# program's chunk with the evaluation at the chunk's end (the default) and overlapped
# (--overlap-evaluation), one process each, side by side; then, with what is left, the highly
# structured policy's learning curve and rise time, overlapped, on session 3's settings cut at
# 1.5e5 steps (its 111 s rise came at evaluation 22).
# compile_time.py runs TD3's 2 random-phase chunks first and times 4 chunks after them.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=
ct() {  # policy, envs per run, label, then compile_time.py's extra flags
  local policy=$1 envs=$2 label=$3; shift 3
  local L=$(left); [ $L -lt 90 ] && { echo "skip $policy $label (left $L s)"; return; }
  echo "=== $policy $label (left $L s)"
  timeout $(( L - 5 )) python3 benchmarks/compile_time.py --policies $policy --seeds 5 \
    --total-steps 3e5 --num-envs $envs --physics-dt 0.005 --substeps 2 --chunks 4 \
    --label $label --out $OUT/ct_${policy}_$label.json "$@" 2>&1 | grep -v "$F" | grep "chunks\|Error\|error"
}
ct highly_structured 10 at_end
ct highly_structured 10 overlap --overlap-evaluation
ct structured 20 at_end
ct structured 20 overlap --overlap-evaluation
ct direct 20 at_end
ct direct 20 overlap --overlap-evaluation
L=$(left)
if [ $L -gt 150 ]; then
  echo "=== rise, overlapped (left $L s)"
  timeout $(( L - 10 )) python3 benchmarks/rise_steps.py --policies highly_structured --seeds 5 \
    --total-steps 1.5e5 --num-envs 10 --physics-dt 0.005 --substeps 2 --overlap-evaluation \
    --out $OUT/hs_overlap 2>&1 | grep -v "$F" | tail -n 40
  rm -f $OUT/hs_overlap/best_actors.npz; tar -czf $OUT/hs_overlap.tgz -C $OUT hs_overlap && rm -rf $OUT/hs_overlap
fi
ls -la $OUT
