# A planner policy (highly_structured or residual) at Table II's protocol with the trot: 32 seeds,
# early stop, 3e5 env steps, the networks at TF32; the speeds it reaches up to 5 m/s (COT and the
# disturbance test beside them), then the push sweep of every seed's best actor.
# `bash device_commands/planner_policy.sh <policy>`; the two policies on the same seeds (--seed 0).
case "$1" in
  highly_structured|residual) ;;
  *) echo "usage: bash device_commands/planner_policy.sh highly_structured|residual"; exit 2 ;;
esac
BUDGET=${BUDGET:-585}
source device_commands/setup.sh
out=results/planner_$1
timeout $(( $(left) - 70 )) python3 benchmarks/gaits.py --policy $1 --gaits trot --seeds 32 \
  --total-steps 3e5 --speeds 1,2,3,4,4.5,5 --matmul-precision tensorfloat32 --out $out \
  > $out.log 2>&1
grep -v warp $out.log | grep -v "chunk  *[0-9]*[1-9]/" | tail -20
timeout $(( $(left) - 10 )) python3 benchmarks/push_sweep.py --study $out/trot 2>&1 | grep -v warp | tail -14
# what comes back: the gait table and JSON, the study's results.json (curves, table, evaluation),
# the push sweep and the figures; not the actors
mkdir -p results/back && cp $out/gaits.* $out/trot/results.json $out/trot/push_sweep.json \
  $out/trot/*.png $out.log results/back/ 2>/dev/null
tar czf $OUT/planner_$1.tgz -C results back; ls -la $OUT
