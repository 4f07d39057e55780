#!/bin/bash
# Chunk cost of cuBLAS-only GEMMs (XLA_FLAGS=--xla_gpu_enable_triton_gemm=false) against the
# default, 8 chunks each of the direct Table II program, one process each, alternating so that a
# drift of the machine shows in both. Session 11's 3 chunks could not resolve its 2 %.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=
mkdir -p $OUT/ct
run() {  # label, then env assignments
  local label=$1; shift
  local L=$(left); [ $L -lt 130 ] && { echo "skip $label (left $L s)"; return; }
  echo "=== $label (left $L s)"
  env "$@" timeout $(( L > 170 ? 170 : L - 5 )) python3 benchmarks/compile_time.py --policies direct \
    --seeds 5 --total-steps 3e5 --num-envs 20 --physics-dt 0.005 --substeps 2 --chunks 8 \
    --label $label --out $OUT/ct/$label.json 2>&1 | grep -v "$F" | tail -n 1
}
run default_1
run cublas_only_1 XLA_FLAGS=--xla_gpu_enable_triton_gemm=false
run default_2
run cublas_only_2 XLA_FLAGS=--xla_gpu_enable_triton_gemm=false
tar -czf $OUT/ct.tgz -C $OUT ct && rm -rf $OUT/ct
ls -la $OUT
