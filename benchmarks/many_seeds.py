"""Many seeds, several study folders: each policy's rise steps and highest reward as
distributions with 95 % bootstrap intervals, their performance profiles, and the paper's claims
(rise steps about 1/3 of the structured policy's and 1/4 of the direct's; the order of highest
reward) tested against those intervals. `mjx_quad.analysis.study.seeds` does the work.

Reads folders written by `python benchmarks/rise_steps.py` (one or several policies each; the GPU
runs of `device_commands/many_seeds.sh` write one per policy) and writes seeds.md, seeds.json and
seeds.png to --out.

    python benchmarks/many_seeds.py results/seeds_highly_structured results/seeds_structured \\
        results/seeds_direct --out results/seeds
"""

from mjx_quad.analysis.study.seeds import main

if __name__ == "__main__":
    main()
