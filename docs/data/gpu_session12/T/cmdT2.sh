#!/bin/bash
# The second half of cmdT1.sh's run, resumed from its newest checkpoint; then the run folder
# without its checkpoints comes back.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=$PWD/runs/jax_cache
[ -d runs/td3_1env ] || { echo "runs/td3_1env is gone: the machine was not held between calls"; exit 3; }
timeout $(( $(left) - 30 )) python3 -m mjx_quad.train resume=runs/td3_1env progress=false \
  > $OUT/td3_1env_part2.log 2>&1; echo "rc=$?"
grep -v "$F" $OUT/td3_1env_part2.log | tail -n 4
tar -czf $OUT/td3_1env.tgz --exclude=checkpoints --exclude=damaged_checkpoints -C runs td3_1env
ls -la $OUT
