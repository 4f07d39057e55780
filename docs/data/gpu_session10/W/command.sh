#!/bin/bash
# Session 10: is XLA's slow first compile per program, and is it the autotuner? The direct
# Table II program (JAX cache off) at 20 envs twice, then at 25 envs (an HLO this machine has
# not seen), at 40 envs with XLA_FLAGS=--xla_gpu_autotune_level=0, at 50 envs again with the
# defaults. After each process: the files it wrote outside $OUT (what persists between them).
BUDGET=560; source .gpu/common.sh
export JAX_COMPILATION_CACHE_DIR=
mkdir -p $OUT/ct
run() {  # label, num_envs, then env assignments
  local label=$1 envs=$2; shift 2
  local L=$(left); [ $L -lt 70 ] && { echo "skip $label (left $L s)"; return; }
  touch /tmp/marker_$label; sleep 1
  echo "=== $label (left $L s)"
  env "$@" timeout $(( L > 150 ? 150 : L - 5 )) python3 benchmarks/compile_time.py --policies direct \
    --seeds 5 --total-steps 3e5 --num-envs $envs --physics-dt 0.005 --substeps 2 --chunks 2 \
    --label $label --out $OUT/ct/$label.json 2>&1 | grep -v "$F" | tail -n 1
  echo "--- written outside \$OUT since $label started:"
  find / -xdev -newer /tmp/marker_$label -type f -not -path "$OUT/*" -not -path "/proc/*" \
    -not -path "/sys/*" -not -path "/tmp/marker_*" 2>/dev/null | head -n 15
}
run e20_first 20
run e20_again 20
run e25_new 25
run e40_autotune0 40 XLA_FLAGS=--xla_gpu_autotune_level=0
run e50_new 50
tar -czf $OUT/ct.tgz -C $OUT ct && rm -rf $OUT/ct
ls -la $OUT
