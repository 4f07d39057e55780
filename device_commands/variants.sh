# Table II's columns and variants of single settings, each policy one program of traced groups:
# `bash device_commands/variants.sh <policies> <variants> [num_envs] [seeds]`, e.g.
#   bash device_commands/variants.sh structured box=wide,noise=0.05,damping=implicit,energy=1e-4
# 3e5 env steps, both cost functions at the defaults, then one early-stop group per variant,
# networks at TF32, the physics at physics.impl=auto (MJX-Warp where warp.sh found warp-lang).
# Brings back results.json, the tables, the figures and the log (the best actors stay: 1.5 MB
# a TD3 seed).
BUDGET=${BUDGET:-570}
source device_commands/setup.sh
policies=$1; variants=$2; envs=${3:-20}; seeds=${4:-10}
name=variants_${policies//,/_}_$envs
timeout $(( $(left) - 15 )) python3 benchmarks/rise_steps.py --policies $policies --seeds $seeds \
  --num-envs $envs --total-steps 3e5 --variants "$variants" --matmul-precision tensorfloat32 \
  --out results/$name > results/$name.log 2>&1
grep -v warp results/$name.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -60
mkdir -p results/back && cp results/$name/results.json results/$name/*.md results/$name/*.png \
  results/$name.log results/back/ 2>/dev/null
cp results/$name/partial_*.json results/back/ 2>/dev/null
tar czf $OUT/$name.tgz -C results back; ls -la $OUT
