#!/bin/bash
# One-step DDPG's overlapped evaluation (session 15): the highly structured Table II program's
# chunk with the evaluation at the chunk's end (--no-overlap-evaluation) and overlapped (the
# default), two processes each, alternating; then its learning curve and rise time, overlapped,
# with session 3's settings cut at 1.5e5 steps (its 111 s rise came at evaluation 22).
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=
ct() {  # label, then compile_time.py's extra flags
  local label=$1; shift
  local L=$(left); [ $L -lt 100 ] && { echo "skip $label (left $L s)"; return; }
  echo "=== $label (left $L s)"
  timeout $(( L - 5 )) python3 benchmarks/compile_time.py --policies highly_structured --seeds 5 \
    --total-steps 3e5 --num-envs 10 --physics-dt 0.005 --substeps 2 --chunks 6 \
    --label $label --out $OUT/ct_$label.json "$@" 2>&1 | grep -v "$F" | grep "chunks\|Error\|error"
}
ct at_end_1 --no-overlap-evaluation
ct overlap_1
ct at_end_2 --no-overlap-evaluation
ct overlap_2
L=$(left)
echo "=== rise, overlapped (left $L s)"
timeout $(( L - 5 )) python3 benchmarks/rise_steps.py --policies highly_structured --seeds 5 \
  --total-steps 1.5e5 --num-envs 10 --physics-dt 0.005 --substeps 2 \
  --out $OUT/hs_overlap 2>&1 | grep -v "$F" | tail -n 40
rm -f $OUT/hs_overlap/best_actors.npz; tar -czf $OUT/hs_overlap.tgz -C $OUT hs_overlap && rm -rf $OUT/hs_overlap
ls -la $OUT
