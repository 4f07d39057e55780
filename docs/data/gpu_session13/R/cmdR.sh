#!/bin/bash
# Is a GPU training run bit-reproducible? The same short structured TD3 run three times: twice
# compiled cold (no cache of any kind, so XLA autotunes each time) and once from the first run's
# executable cache. The curves of each pair are compared at the end.
BUDGET=${BUDGET:-560}; source docs/data/gpu_next/common.sh
ARGS=${ARGS:-"policy=structured seeds=2 num_envs=1 total_steps=2e4 eval_every=5000 physics.physics_dt=0.005 physics.substeps=2 progress=false"}
once() {  # label, cache folder ('' = none)
  echo "=== $1 (left $(left) s)"
  JAX_COMPILATION_CACHE_DIR=$2 timeout -k 10 $(( $(left) - 30 )) python3 -m mjx_quad.train $ARGS \
    out_dir=runs/repro_$1 2>&1 | grep -v "$F" | tail -n 1
  cp runs/repro_$1/curves.json $OUT/curves_$1.json
}
once cold_a ""
once cold_b ""
once cached_1 $PWD/runs/repro_cache
once cached_2 $PWD/runs/repro_cache
python3 - <<'PY'
import json, os
out = os.environ["OUT"]
load = lambda label: json.load(open(f"{out}/curves_{label}.json"))["eval_returns"]
for a, b in [("cold_a", "cold_b"), ("cached_1", "cached_2"), ("cold_a", "cached_1")]:
    x, y = load(a), load(b)
    print(f"{a} vs {b}: {'identical' if x == y else 'differ'}; first evaluations {x[0][:2]} {y[0][:2]}")
PY
