"""Does the hand-set trot still run under these physics settings? (no learning involved)

`mjx_quad.analysis.hand_set_trot` does the work (its docstring says how).

    python benchmarks/trot_stability.py --solver-iterations 2 --ls-iterations 2
"""

from mjx_quad.analysis.hand_set_trot import main

if __name__ == "__main__":
    main()
