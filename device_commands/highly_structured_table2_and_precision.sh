# highly structured Table II (10 seeds, both cost functions); TD3 update time per precision;
# the env step's trajectory on the GPU against the CPU's
BUDGET=${BUDGET:-555}
source device_commands/setup.sh
timeout 330 python3 benchmarks/rise_steps.py --policies highly_structured --seeds 10 --total-steps 3e5 --out results/table2_hs 2>&1 | grep -v warp | tail -42
pack highly_structured_table2_and_precision
timeout 110 python3 benchmarks/update_precision.py --runs 1,20,256,1024 --out results/update_precision.json 2>&1 | grep -v warp | tail -8
pack highly_structured_table2_and_precision
JAX_PLATFORMS=cpu timeout 60 python3 benchmarks/physics_precision.py --steps 1000 --out results/precision_cpu.json 2>&1 | grep -v warp
for v in unset highest; do
  if [ $v = unset ]; then env -u JAX_DEFAULT_MATMUL_PRECISION timeout 45 python3 benchmarks/physics_precision.py --reference results/precision_cpu.json --out results/precision_gpu_$v.json 2>&1 | grep -v warp;
  else JAX_DEFAULT_MATMUL_PRECISION=highest timeout 45 python3 benchmarks/physics_precision.py --reference results/precision_cpu.json --out results/precision_gpu_$v.json 2>&1 | grep -v warp; fi
done
timeout $(( $(left) - 10 )) python3 benchmarks/physics_precision.py --physics-precision tensorfloat32 --reference results/precision_cpu.json --out results/precision_gpu_tf32physics.json 2>&1 | grep -v warp
pack highly_structured_table2_and_precision
