# env throughput at the default physics; TD3 and one-step DDPG training throughput (networks at
# TF32); TD3's chunk at Table II's width with and without overlap_evaluation
BUDGET=${BUDGET:-480}
source device_commands/setup.sh
timeout 130 python3 benchmarks/throughput.py --batch-sizes 1,16,256,16384 --repeats 3 --out results/throughput_default.json 2>&1 | grep -v warp | tail -14
pack throughput_and_overlap
timeout 170 python3 benchmarks/train_throughput.py --algorithms td3,ddpg --seeds 1,1024 --ddpg-seeds 4096 --repeats 3 --matmul-precision tensorfloat32 --max-seconds 90 --out results/train_throughput.json 2>&1 | grep -v warp | tail -12
pack throughput_and_overlap
for ov in off on; do
  flag=""; div=2; [ $ov = on ] && { flag=--overlap-evaluation; div=1; }
  timeout $(( ($(left) - 10) / div )) python3 benchmarks/train_throughput.py --algorithms td3 --seeds 30 --td3-envs 20 --repeats 3 --skip-profile --matmul-precision tensorfloat32 $flag --out results/overlap_$ov.json 2>&1 | grep -v warp | tail -4
done
pack throughput_and_overlap
