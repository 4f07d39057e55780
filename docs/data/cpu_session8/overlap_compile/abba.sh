cd /work/main
C="--policies direct,highly_structured --seeds 1 --total-steps 1e4 --eval-every 5000 --num-envs 10 --physics-dt 0.005 --substeps 2"
for run in seq1:"" ovl1:--overlap-compile ovl2:--overlap-compile seq2:""; do
  name=${run%%:*}; flag=${run#*:}
  s=$SECONDS
  env -u JAX_COMPILATION_CACHE_DIR python benchmarks/rise_steps.py $C $flag --out /tmp/s8/rs_$name > /tmp/s8/rs_$name.log 2>&1
  echo "$name rc=$? shell_wall=$((SECONDS-s))s"
done
