#!/bin/bash
# The same question at 1024 TD3 runs, where the matmuls are 100 x larger: chunk time of
# train_throughput.py with the default and with cuBLAS-only GEMMs, one process each.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=
run() {  # label, then env assignments
  local label=$1; shift
  local L=$(left); [ $L -lt 150 ] && { echo "skip $label (left $L s)"; return; }
  echo "=== $label (left $L s)"
  env "$@" timeout $(( L > 260 ? 260 : L - 5 )) python3 benchmarks/train_throughput.py \
    --algorithms td3 --seeds 1024 --td3-envs 1 --chunk-steps 200 --physics-dt 0.005 --substeps 2 \
    --repeats 3 --buffer-dtype bfloat16 --skip-profile --out $OUT/td3_1024_$label.json \
    > $OUT/td3_1024_$label.log 2>&1; echo "rc=$?"
  grep -v "$F" $OUT/td3_1024_$label.log | tail -n 3
}
run default
run cublas_only XLA_FLAGS=--xla_gpu_enable_triton_gemm=false
ls -la $OUT
