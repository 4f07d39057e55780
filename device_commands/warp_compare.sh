# MJX-JAX against MJX-Warp on one GPU, each pair side by side in this one command:
# `bash device_commands/warp_compare.sh` (after the three warp chunk runs, see warp.sh).
# 1. the env's throughput, both implementations; 2. the hand-set trot grid under Warp at 2-4
# solver iterations and under JAX at 4; 3. a 10-seed highly structured study under each.
BUDGET=${BUDGET:-580}
source device_commands/setup.sh
source device_commands/warp.sh
for impl in warp jax; do
  timeout 100 python3 benchmarks/throughput.py --batch-sizes 1,256,4096,16384 --steps 100 --repeats 3 \
    --native-max-batch 4096 --physics-impl $impl --out results/throughput_$impl.json 2>&1 | tail -12
done
for it in 2 3 4; do
  timeout 60 python3 benchmarks/trot_stability.py --physics-impl warp --solver-iterations $it \
    --out results/trot_warp_$it.json 2>&1 | tail -4
done
timeout 60 python3 benchmarks/trot_stability.py --physics-impl jax --out results/trot_jax_4.json 2>&1 | tail -4
for impl in warp jax; do
  timeout $(( ($(left) - 20) / 2 )) python3 benchmarks/rise_steps.py --policies highly_structured \
    --seeds 10 --num-envs 10 --total-steps 3e5 --matmul-precision tensorfloat32 --physics-impl $impl \
    --out results/hs_$impl > results/hs_$impl.log 2>&1
  grep -E "rise|highest|COT|compile|wall" results/hs_$impl.log | head -14
done
mkdir -p results/back && cp results/*.json results/hs_*/results.json results/back/ 2>/dev/null
for impl in warp jax; do cp results/hs_$impl/results.json results/back/hs_$impl.json 2>/dev/null; done
tar czf $OUT/warp_compare.tgz -C results back; ls -la $OUT
