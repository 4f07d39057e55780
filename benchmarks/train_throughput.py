"""Training throughput versus the number of vmapped runs, with the profile that bounds it.

`mjx_quad.run.training_throughput` does the work (its docstring says how).

    python benchmarks/train_throughput.py                       # small default on a CPU
    python benchmarks/train_throughput.py --seeds 1,8,64,256,1024 --ddpg-envs 1,10,100,1000
"""

from mjx_quad.run.training_throughput import main

if __name__ == "__main__":
    main()
