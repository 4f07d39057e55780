"""A planner policy (highly structured or residual) trained with each planner gait; see
`mjx_quad.analysis.study.gait_study`.

python benchmarks/gaits.py --gaits trot,pace,bound,pronk,learned --seeds 32 --total-steps 3e5
python benchmarks/gaits.py --policy residual --gaits trot --speeds 1,2,3,4,4.5,5
"""

from mjx_quad.analysis.study.gait_study import main

if __name__ == "__main__":
    main()
