#!/bin/bash
# TD3 with fewer updates per env step: the Table II programs (5 seeds x both cost functions x 20
# envs per run, 3e5 env steps) at updates_per_step 0.05, one update per vectorized step of 20 envs
# instead of 20. Does the rise step change, and what does the program cost? The UTD-1 programs
# are sessions 2 and 3 (docs/PERFORMANCE.md, "Table II programs"). POLICIES, UTD, BATCH and NAME
# override the defaults.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
export JAX_COMPILATION_CACHE_DIR=$PWD/runs/jax_cache
NAME=${NAME:-utd005}
timeout $(( $(left) - 15 )) python3 benchmarks/rise_steps.py --policies ${POLICIES:-structured,direct} \
  --seeds 5 --total-steps 3e5 --num-envs 20 --updates-per-step ${UTD:-0.05} --batch-size ${BATCH:-100} \
  --physics-dt 0.005 --substeps 2 --out runs/$NAME > $OUT/$NAME.log 2>&1; echo "rc=$?"
grep -v "$F" $OUT/$NAME.log | grep -v "chunk " | tail -n 40
tar -czf $OUT/$NAME.tgz -C runs $NAME; ls -la $OUT
