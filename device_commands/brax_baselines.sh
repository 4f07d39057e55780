# brax's own PPO and SAC on the MJX env (BraxQuadruped), scored with our evaluation return
# (benchmarks/brax_baselines.py), one run at a time (runs sharing the card slow each other down),
# MJX-Warp where the warp chunks came (as our runs). `bash device_commands/brax_baselines.sh 3e5`:
# PPO and SAC at 3e5 env steps on the structured and direct policies, SEEDS (5) seeds each, an
# equal share of the time each; `... budget`: PPO at brax's budget (PPO_STEPS, brax's locomotion
# settings: 4096 envs), one seed on each policy. The JSON is rewritten after every
# curve point, so a run cut off by its timeout keeps its curve. brax 0.14 on jax 0.11 needs
# `upstream_workarounds.restore_device_put_replicated`, which the script calls.
case "$1" in
  3e5|budget) ;;
  *) echo "usage: bash device_commands/brax_baselines.sh 3e5|budget"; exit 2 ;;
esac
BUDGET=${BUDGET:-570}
PPO_STEPS=${PPO_STEPS:-3e7}
SEEDS=${SEEDS:-5}
source device_commands/setup.sh
run() { name=$1; t=$2; shift 2; timeout $t python3 benchmarks/brax_baselines.py "$@" --out results/brax_$name.json > results/brax_$name.log 2>&1; grep -v warp results/brax_$name.log | tail -4; }
if [ "$1" = 3e5 ]; then
  runs="ppo:structured ppo:direct sac:structured sac:direct"; steps=3e5; seeds=$SEEDS
else
  runs="ppo:structured ppo:direct"; steps=$PPO_STEPS; seeds=1
fi
n=$(wc -w <<< "$runs")
for r in $runs; do  # each run an equal share of the time left
  a=${r%:*}; p=${r#*:}
  run ${a}_$1_$p $(( ($(left) - 15) / n )) --algorithms $a --policies $p --total-steps $steps --seeds $seeds
  n=$(( n - 1 ))
done
pack brax_$1 results/brax_*_$1_*
