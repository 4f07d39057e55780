# MJX-JAX against MJX-Warp on one GPU, side by side in one command:
# `bash device_commands/warp_compare.sh` (after the three warp chunk runs, see warp.sh).
# 1. the env's throughput under each implementation (with native MuJoCo on the host's cores);
# 2. the hand-set trot grid under Warp at 2-4 solver iterations and under JAX at 4.
BUDGET=${BUDGET:-580}
source device_commands/setup.sh
[ -d /tmp/wstore ] || { echo "no warp chunks in /tmp/wstore: run the three warp chunk runs first"; exit 1; }
for impl in warp jax; do
  timeout 230 python3 benchmarks/throughput.py --batch-sizes 1,256,4096,16384,65536 --steps 100 \
    --repeats 3 --native-max-batch 4096 --physics-impl $impl --out results/throughput_$impl.json \
    2>&1 | grep -v "iterations limit\|warn_overflow" | tail -14
done
for it in 2 3 4; do
  timeout 40 python3 benchmarks/trot_stability.py --physics-impl warp --solver-iterations $it \
    --out results/trot_warp_$it.json 2>&1 | tail -2
done
timeout 40 python3 benchmarks/trot_stability.py --physics-impl jax --out results/trot_jax_4.json 2>&1 | tail -2
mkdir -p $OUT/back && cp results/*.json $OUT/back/ && ls -la $OUT/back
