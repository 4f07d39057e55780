#!/bin/bash
# The direct Table II program's first compile (no cache of any kind: JAX_COMPILATION_CACHE_DIR
# empty, which now also turns off XLA's autotuning cache) with XLA's default autotuning, with
# level 1 (fewer checks), with level 1 and Triton GEMMs off together, and with Triton GEMMs off
# alone (cuBLAS only). XLA compile against chunk time, one process each.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh  # as it ran: docs/data/gpu_session10/common.sh
export JAX_COMPILATION_CACHE_DIR=
mkdir -p $OUT/ct
run() {  # label, then env assignments
  local label=$1; shift
  local L=$(left); [ $L -lt 100 ] && { echo "skip $label (left $L s)"; return; }
  echo "=== $label (left $L s)"
  env "$@" timeout $(( L > 140 ? 140 : L - 5 )) python3 benchmarks/compile_time.py --policies direct \
    --seeds 5 --total-steps 3e5 --num-envs 20 --physics-dt 0.005 --substeps 2 --chunks 3 \
    --label $label --out $OUT/ct/$label.json 2>&1 | grep -v "$F" | tail -n 1
  ls xla_gpu_per_fusion_autotune_cache_dir 2>/dev/null && echo "autotuning cache written to the CWD"
}
run default
run autotune1 XLA_FLAGS=--xla_gpu_autotune_level=1
run both "XLA_FLAGS=--xla_gpu_autotune_level=1 --xla_gpu_enable_triton_gemm=false"
run cublas_only XLA_FLAGS=--xla_gpu_enable_triton_gemm=false
tar -czf $OUT/ct.tgz -C $OUT ct && rm -rf $OUT/ct
ls -la $OUT
