"""Is a training run bit-reproducible on this device, and what does making it so cost?

`mjx_quad.run.reproducibility` does the work (its docstring says how).

    python benchmarks/determinism.py --seeds 2 --num-envs 4 --chunk-steps 40 --random-steps 40
    python benchmarks/determinism.py --policy structured --seeds 2 --num-envs 20 --out a.json
    XLA_FLAGS=--xla_gpu_deterministic_ops=true python benchmarks/determinism.py ... --against a.json
"""

from mjx_quad.run.reproducibility import main

if __name__ == "__main__":
    main()
