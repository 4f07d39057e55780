# env throughput at the default physics; TD3 and one-step DDPG training throughput (networks at
# TF32)
BUDGET=${BUDGET:-480}
source device_commands/setup.sh
timeout 130 python3 benchmarks/throughput.py --batch-sizes 1,16,256,16384 --repeats 3 --out results/throughput_default.json 2>&1 | grep -v warp | tail -14
pack throughput
timeout 170 python3 benchmarks/train_throughput.py --algorithms td3,ddpg --seeds 1,1024 --ddpg-seeds 4096 --repeats 3 --matmul-precision tensorfloat32 --max-seconds 90 --out results/train_throughput.json 2>&1 | grep -v warp | tail -12
pack throughput
