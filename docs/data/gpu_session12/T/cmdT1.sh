#!/bin/bash
# Structured TD3, one env per run (the paper's protocol), 5 seeds x 3e5 steps, early stop, through
# the CLI so that cmdT2.sh can resume it: ~17 min of training in all, more than one command.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=$PWD/runs/jax_cache
timeout $(( $(left) - 20 )) python3 -m mjx_quad.train policy=structured seeds=5 num_envs=1 \
  total_steps=3e5 physics.physics_dt=0.005 physics.substeps=2 progress=false \
  out_dir=runs/td3_1env > $OUT/td3_1env_part1.log 2>&1; echo "rc=$?"
grep -v "$F" $OUT/td3_1env_part1.log | tail -n 4
ls runs/td3_1env runs/td3_1env/checkpoints 2>&1 | tail -n 12
