#!/bin/bash
# Ran as `M_LIMIT=240 bash .gpu/cmdM.sh` at commit b64e3a6 (the --concurrent flag, removed after this run), on an NVIDIA H200.
# Session 6, GPU command M: the whole Table II protocol (3 policies x 5 seeds x 3e5 env steps,
# both cost functions, evaluations, disturbance tests, figures) with the three programs trained
# at the same time in three processes on one card (rise_steps.py --concurrent).
set -u
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
nvidia-smi --query-gpu=timestamp,utilization.gpu,memory.used --format=csv -l 5 > $OUT/smi.csv &
SMI=$!
W=/tmp/t2
timeout ${M_LIMIT:-470} python3 benchmarks/rise_steps.py --concurrent --seeds 5 --total-steps 3e5 --num-envs 10 \
  --physics-dt 0.005 --substeps 2 --out $W 2>&1 | grep -v "import warp\|import mujoco_warp" | tail -n 40
echo "rc=${PIPESTATUS[0]}"
pkill -f "benchmarks/rise_steps.py" ; sleep 1
kill $SMI
for p in direct structured highly_structured; do echo "== $p"; tail -n 3 $W/$p.log; done
tar czf $OUT/table2_concurrent.tgz -C /tmp t2
ls -la $OUT
