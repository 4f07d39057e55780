#!/bin/bash
# Is one GPU executable bit-reproducible, and does --xla_gpu_deterministic_ops make runs so, at
# what cost? benchmarks/determinism.py compiles the structured program once per process (no cache
# of any kind, so each process autotunes for itself) and runs 3 chunks from one initial state
# 3 times; --against compares a second process with the first. Session 13 found three cold
# compiles of one short run giving three different curves from the first evaluation on.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=
ARGS=${ARGS:-"--policy structured --seeds 2 --num-envs 20 --chunks 3 --repeats 3 --physics-dt 0.005 --substeps 2"}
DET=--xla_gpu_deterministic_ops=true
once() {  # label, XLA_FLAGS, then the script's extra flags
  local label=$1 flags=$2; shift 2
  local L=$(left); [ $L -lt 100 ] && { echo "skip $label (left $L s)"; return; }
  echo "=== $label (left $L s)"
  XLA_FLAGS=$flags timeout $(( L - 10 )) python3 benchmarks/determinism.py $ARGS \
    --out $OUT/det_$label.json "$@" 2>&1 | grep -v "$F" | tail -n 5
}
once default_1 ""
once default_2 "" --against $OUT/det_default_1.json
once deterministic_1 "$DET" --against $OUT/det_default_1.json
once deterministic_2 "$DET" --against $OUT/det_deterministic_1.json
ls -la $OUT
