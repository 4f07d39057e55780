#!/bin/bash
# Next GPU command (written in session 7, not run): the direct Table II program's trace+lower,
# compile and two chunks before (.gpu/head = 512f51f) and after (this tree) the jitted env step
# + shape-only lowering, side by side; then the persistent cache and XLA's autotuning off.
# Then run .gpu/cmdN.sh (TD3 1/64/256/2048, DDPG 10x1000) as its own command.
set -u
START=$SECONDS
left() { echo $(( 560 - (SECONDS - START) )); }
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1
F="import warp\|import mujoco_warp"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
nproc
P="--policies direct --seeds 5 --total-steps 3e5 --num-envs 20 --physics-dt 0.005 --substeps 2 --chunks 2"
mkdir -p $OUT/ct
run() {  # label, dir, then env assignments
  local label=$1 dir=$2; shift 2
  local L=$(left); [ $L -lt 40 ] && { echo "skip $label (left $L s)"; return; }
  echo "=== $label (left $L s)"
  ( cd $dir && env "$@" timeout $(( L > 130 ? 130 : L )) python3 benchmarks/compile_time.py $P \
      --label $label --out $OUT/ct/$label.json 2>&1 | grep -v "$F" | tail -n 4 )
}
run new . JAX_COMPILATION_CACHE_DIR=/tmp/jaxcache
run head .gpu/head JAX_COMPILATION_CACHE_DIR=
run new_cache_warm . JAX_COMPILATION_CACHE_DIR=/tmp/jaxcache
run new_autotune0 . JAX_COMPILATION_CACHE_DIR= XLA_FLAGS=--xla_gpu_autotune_level=0
run head_again .gpu/head JAX_COMPILATION_CACHE_DIR=
tar -czf $OUT/ct.tgz -C $OUT ct && rm -rf $OUT/ct
ls -la $OUT
