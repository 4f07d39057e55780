"""Table II and Figures 3-5 of the paper by one command: `mjx_quad.analysis.study` does the work.

python benchmarks/rise_steps.py                 # the protocol docs/RESULTS.md reports
python benchmarks/rise_steps.py --help          # every flag
"""

from mjx_quad.analysis.study import main

if __name__ == "__main__":
    main()
