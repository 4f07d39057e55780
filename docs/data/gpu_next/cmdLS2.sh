#!/bin/bash
# The TD3 side of 2 line-search iterations (session 14 measured the env step and the highly
# structured policy): the structured Table II program whole at 2 (does TD3 still learn, and
# what does its training take?), then one direct chunk at 8 and at 2, side by side.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=
L=$(left)
echo "=== structured, 2 line-search iterations (left $L s)"
timeout $(( L - 190 )) python3 benchmarks/rise_steps.py --policies structured --seeds 5 \
  --total-steps 3e5 --num-envs 20 --physics-dt 0.005 --substeps 2 --ls-iterations 2 \
  --out $OUT/st_ls2 2>&1 | grep -v "$F" | tail -n 22
chunk() {  # label, then compile_time.py's flags
  local label=$1; shift
  local L=$(left); [ $L -lt 100 ] && { echo "skip $label (left $L s)"; return; }
  echo "=== $label (left $L s)"
  timeout $(( L - 5 )) python3 benchmarks/compile_time.py --policies direct --seeds 5 \
    --total-steps 3e5 --num-envs 20 --physics-dt 0.005 --substeps 2 --chunks 3 \
    --label $label --out $OUT/ct_$label.json "$@" 2>&1 | grep -v "$F" | tail -n 1
}
chunk direct_ls8 --ls-iterations 8
chunk direct_ls2 --ls-iterations 2
rm -f $OUT/st_ls2/best_actors.npz; tar -czf $OUT/st_ls2.tgz -C $OUT st_ls2 && rm -rf $OUT/st_ls2
ls -la $OUT
