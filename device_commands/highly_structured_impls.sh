# The 10-seed highly structured study (both cost functions, 3e5 env steps, 10 envs per run,
# networks at TF32) under MJX-Warp and then MJX-JAX, the same seeds, in one command:
# `bash device_commands/highly_structured_impls.sh` (after the three warp chunk runs, see warp.sh).
BUDGET=${BUDGET:-580}
source device_commands/setup.sh
[ -d /tmp/wstore ] || { echo "no warp chunks in /tmp/wstore: run the three warp chunk runs first"; exit 1; }
for impl in warp jax; do
  timeout $(( $(left) - 20 )) python3 benchmarks/rise_steps.py --policies highly_structured \
    --seeds 10 --num-envs 10 --total-steps 3e5 --matmul-precision tensorfloat32 --physics-impl $impl \
    --out results/hs_$impl > results/hs_$impl.log 2>&1
  grep -E "rise|highest|COT|compile|wall" results/hs_$impl.log | head -14
  mkdir -p $OUT/back && cp results/hs_$impl/results.json $OUT/back/hs_$impl.json
done
ls -la $OUT/back
