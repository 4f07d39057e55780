# A planner policy (highly_structured or residual) at Table II's protocol: 32 seeds, early stop,
# 3e5 env steps, the networks at TF32, MJX-Warp where the warp chunks came; for each gait of $2
# (default: trot) the speeds it reaches up to 5 m/s (COT and the disturbance test beside them),
# then the push sweep of the first gait's best actors.
# `bash device_commands/planner_policy.sh <policy> [gaits]`; both policies on the same seeds.
case "$1" in
  highly_structured|residual) ;;
  *) echo "usage: bash device_commands/planner_policy.sh highly_structured|residual [gaits]"; exit 2 ;;
esac
GAITS=${2:-trot}
BUDGET=${BUDGET:-585}
source device_commands/setup.sh
out=results/planner_$1
timeout $(( $(left) - 70 )) python3 benchmarks/gaits.py --policy $1 --gaits $GAITS --seeds 32 \
  --total-steps 3e5 --speeds 1,2,3,4,4.5,5 --matmul-precision tensorfloat32 --out $out \
  > $out.log 2>&1
grep -v warp $out.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -20
timeout $(( $(left) - 10 )) python3 benchmarks/push_sweep.py --study $out/${GAITS%%,*} 2>&1 | grep -v warp | tail -14
# what comes back: the gait table and JSON, each gait's results.json (curves, table, evaluation),
# the first gait's push sweep and the figures; not the actors
mkdir -p results/back && cp $out/gaits.* $out.log results/back/ 2>/dev/null
for g in ${GAITS//,/ }; do
  mkdir -p results/back/$g && cp $out/$g/results.json $out/$g/push_sweep.json $out/$g/*.png \
    results/back/$g/ 2>/dev/null
done
tar czf $OUT/planner_$1.tgz -C results back; ls -la $OUT
