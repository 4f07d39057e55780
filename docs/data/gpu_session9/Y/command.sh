#!/bin/bash
# GPU command (written in session 9): the direct Table II program's trace + lower, XLA compile
# and two chunks, before (.gpu/head = 5f37a26) and after (this tree: the env step batched once
# over the runs' merged envs, batching.merged_vmap), no JAX cache, in the order head, new, head,
# new; then new once more with the CUDA driver's JIT cache off (why XLA's compile varied
# 28-74 s in session 8). ~520 s.
set -u
START=$SECONDS
left() { echo $(( 570 - (SECONDS - START) )); }
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=
F="import warp\|import mujoco_warp\|WARNING: Target"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
P="--policies direct --seeds 5 --total-steps 3e5 --num-envs 20 --physics-dt 0.005 --substeps 2 --chunks 2"
mkdir -p $OUT/ct
run() {  # label, dir, then env assignments
  local label=$1 dir=$2; shift 2
  local L=$(left); [ $L -lt 60 ] && { echo "skip $label (left $L s)"; return; }
  echo "=== $label (left $L s) driver cache: $(du -sh ~/.nv/ComputeCache 2>/dev/null | cut -f1)"
  ( cd $dir && env "$@" timeout $(( L > 140 ? 140 : L )) python3 benchmarks/compile_time.py $P \
      --label $label --out $OUT/ct/$label.json 2>&1 | grep -v "$F" | tail -n 1 )
}
run head1 .gpu/head
run new1 .
run head2 .gpu/head
run new2 .
run new3_no_driver_cache . CUDA_CACHE_DISABLE=1
tar -czf $OUT/ct.tgz -C $OUT ct && rm -rf $OUT/ct
ls -la $OUT
