"""Compile time of the Table II programs, and what the XLA flags and JAX's cache do to it.

`mjx_quad.analysis.compile_timing` does the work (its docstring says how).

    python benchmarks/compile_time.py --policies direct --seeds 5 --physics-dt 0.005 --substeps 2
    JAX_COMPILATION_CACHE_DIR=/tmp/jaxcache python benchmarks/compile_time.py ...   # twice
    XLA_FLAGS=--xla_gpu_autotune_level=0 python benchmarks/compile_time.py ...
"""

from mjx_quad.analysis.compile_timing import main

if __name__ == "__main__":
    main()
