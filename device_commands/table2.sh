# Table II as one command: `bash device_commands/table2.sh`. rise_steps.py at its defaults (the
# protocol docs/RESULTS.md reports: 10 seeds x 3e5 steps, both cost functions, TD3 at one env
# per run in one padded program of both TD3 policies, one-step DDPG at 10, networks at TF32),
# plus the authors' energy term as an early-stop group; the highly structured program first,
# then the padded one. Brings back results.json, the tables, the figures and
# the log, or the partial curves of a program cut off by the time limit.
BUDGET=${BUDGET:-590}
source device_commands/setup.sh
name=table2
t0=$SECONDS
timeout $(( $(left) - 12 )) python3 \
  benchmarks/rise_steps.py --policies highly_structured,direct,structured \
  --variants energy=1e-4 --out results/$name > results/$name.log 2>&1
echo "rise_steps.py: exit $?, wall $(( SECONDS - t0 )) s" | tee -a results/$name.log
grep -v warp results/$name.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -70
mkdir -p results/back && cp results/$name/results.json results/$name/*.md results/$name/*.png \
  results/$name.log results/back/ 2>/dev/null
cp results/$name/partial_*.json results/back/ 2>/dev/null
tar czf $OUT/$name.tgz -C results back; ls -la $OUT
