# The speed targets' open rows (docs/PERFORMANCE.md), MJX-Warp after warp.sh's chunks unless named,
# most wanted first, each part in its own time slot:
# 1. where a control step's time goes at batch 1 and 256 (env_step_parts.py);
# 2. TD3 training throughput at 1 and 64 runs with the chunk's profile (the update's FLOPs and
#    bytes), under Warp, then under MJX-JAX (no profile);
# 3. env throughput at 16 384 and 65 536 envs under each implementation, native MuJoCo on the
#    host's cores at 16 384 (the earlier sweeps ran out of their slots before these batches).
BUDGET=${BUDGET:-585}
source device_commands/setup.sh
[ -d /tmp/wstore ] || { echo "no warp chunks in /tmp/wstore: run the three warp chunk runs first"; exit 1; }
timeout 110 python3 benchmarks/env_step_parts.py --batch-sizes 1,256 --out results/env_step_parts.json 2>&1 | grep -v warp | tail -8
timeout 100 python3 benchmarks/train_throughput.py --algorithms td3 --seeds 1,64 --repeats 3 \
  --matmul-precision tensorfloat32 --physics-impl warp --out results/train_throughput_warp.json 2>&1 | grep -v warp | tail -4
for impl in warp jax; do
  timeout $(( ($(left) - 60) / 2 )) python3 benchmarks/throughput.py --batch-sizes 16384,65536 --steps 100 --repeats 3 \
    --policies direct,structured,highly_structured --native-max-batch 16384 --physics-impl $impl \
    --out results/throughput_large_$impl.json 2>&1 | grep -v "iterations limit\|warn_overflow" | tail -6
done
timeout $(( $(left) - 10 )) python3 benchmarks/train_throughput.py --algorithms td3 --seeds 1,64 --repeats 3 \
  --matmul-precision tensorfloat32 --physics-impl jax --skip-profile --out results/train_throughput_jax.json 2>&1 | grep -v warp | tail -4
mkdir -p $OUT/back && cp results/env_step_parts.json results/throughput_large_*.json results/train_throughput_*.json $OUT/back/; ls -la $OUT/back
