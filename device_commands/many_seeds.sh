# Statistics over seeds, one command per policy: `bash device_commands/many_seeds.sh <policy>`
# (highly_structured: 256 seeds; structured, direct: 64 seeds, 20 envs per run); early stop,
# 3e5 env steps, networks at TF32, MJX-Warp where the warp chunks came, then the push sweep of
# every seed's best actor. One policy per command: two training processes sharing the H100 each
# ran 2.3x slower than alone.
case "$1" in
  highly_structured) seeds=256; envs=10 ;;
  structured|direct) seeds=64; envs=20 ;;
  *) echo "usage: bash device_commands/many_seeds.sh highly_structured|structured|direct"; exit 2 ;;
esac
BUDGET=${BUDGET:-585}
source device_commands/setup.sh
timeout $(( $(left) - 60 )) python3 benchmarks/rise_steps.py --policies $1 --seeds $seeds \
  --num-envs $envs --cost-functions early_stop --total-steps 3e5 --matmul-precision tensorfloat32 \
  --out results/seeds_$1 > results/seeds_$1.log 2>&1
grep -v warp results/seeds_$1.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -30
timeout $(( $(left) - 10 )) python3 benchmarks/push_sweep.py --study results/seeds_$1 2>&1 | grep -v warp | tail -14
# what comes back (the whole folder is tens of MB at 64 seeds): results.json as
# docs/data/seeds_<policy>/ keeps it, the curves without the evaluation (its figures are in the
# table and the log; benchmarks/many_seeds.py recomputes the table from the curves), the table,
# the push sweep, the figures and the log
mkdir -p results/back && python3 -c "import json, sys; d = json.load(open(sys.argv[1]))
for p in d['policies'].values(): p.pop('evaluation', None); p.pop('table', None)
json.dump(d, open(sys.argv[2], 'w'))" results/seeds_$1/results.json results/back/results.json
cp results/seeds_$1/*.png results/seeds_$1/*.md results/seeds_$1/push_sweep.json results/seeds_$1.log results/back/ 2>/dev/null
tar czf $OUT/many_seeds_$1.tgz -C results back; ls -la $OUT
