"""Training driven from the host: the command line (`cli_config`, `train_command`, behind
`python -m mjx_quad.train`), the validation every training config passes through, the study's and
the benchmarks' too (`validation`), the run folder and what it holds (`run_folder`, `checkpoints`,
`curves`, `curve_plots`), the loop over a program's chunks (`chunk_loop`), sharding over devices
(`sharding`), JAX's compilation cache (`compilation_cache`), the cycle collector's thresholds
for tracing (`garbage_collection`), what every measurement shares (`measuring`), and the checks
of a training program's reproducibility and throughput (`reproducibility`,
`training_throughput`, `chunk_profile`).

May import `learn`, `sim` and the base modules; not the analysis or the interop.
"""
