"""Many seeds, several study folders (`mjx_quad.analysis.study.seeds`): each policy's rise steps and
highest reward as distributions with 95 % bootstrap intervals, their performance profiles, and
the paper's claims (rise steps about 1/3 of the structured policy's and 1/4 of the direct's; the
order of highest reward) tested against those intervals.

Reads folders written by `python benchmarks/rise_steps.py` (one or several policies each; the GPU
runs of `device_commands/many_seeds.sh` write one per policy) and writes seeds.md, seeds.json and
seeds.png to --out.

    python benchmarks/many_seeds.py results/seeds_highly_structured results/seeds_structured \\
        results/seeds_direct --out results/seeds
"""

import argparse
from collections.abc import Sequence

from mjx_quad.analysis.study import COST_FUNCTIONS, seeds
from mjx_quad.errors import check_path_kind, exit_bad_input


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=" ".join(__doc__.split("\n\n")[0].split()))
    p.add_argument("folders", nargs="+", help="folders written by benchmarks/rise_steps.py")
    p.add_argument("--out", required=True, help="folder for seeds.md, seeds.json, seeds.png")
    p.add_argument("--cost-function", default="early_stop", choices=COST_FUNCTIONS)
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    try:
        check_path_kind("--out", args.out)
        for folder in args.folders:
            check_path_kind("", folder, "study folder")
        policies = seeds.load(args.folders, args.cost_function)
    except ValueError as problem:
        exit_bad_input(problem)
    text, out = seeds.write(policies, args.out)
    print(f"full results in {out}/seeds.json, figure {out}/seeds.png\n")
    print(text, end="")


if __name__ == "__main__":
    main()
