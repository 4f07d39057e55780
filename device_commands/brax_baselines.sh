# brax's own PPO and SAC on the MJX env (BraxQuadruped), scored with our evaluation return
# (benchmarks/brax_baselines.py), one seed each. First PPO and SAC at 3e5 env steps on the
# structured and direct policies, the four runs side by side on the one GPU (each compiles for
# minutes on the host's CPU cores; their wall times are those of four runs sharing the card);
# then PPO alone at brax's budget (PPO_STEPS, brax's locomotion settings: 4096 envs). The JSON
# is rewritten after every curve point, so a run cut off by its timeout keeps its curve.
BUDGET=${BUDGET:-570}
PPO_STEPS=${PPO_STEPS:-3e7}
T3E5=${T3E5:-300}
source device_commands/setup.sh
run() { name=$1; t=$2; shift 2; timeout $t python3 benchmarks/brax_baselines.py "$@" --out results/brax_$name.json > results/brax_$name.log 2>&1; }
export XLA_PYTHON_CLIENT_PREALLOCATE=false
for a in ppo sac; do for p in structured direct; do run ${a}_3e5_$p $T3E5 --algorithms $a --policies $p --total-steps 3e5 & done; done; wait
for f in results/brax_*_3e5_*.log; do echo "== $f"; grep -v warp $f | tail -4; done
pack brax_baselines
unset XLA_PYTHON_CLIENT_PREALLOCATE
run ppo_budget $(( $(left) - 15 )) --algorithms ppo --policies structured,direct --total-steps $PPO_STEPS
grep -v warp results/brax_ppo_budget.log | tail -8
pack brax_baselines
