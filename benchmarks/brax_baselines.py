"""brax's own PPO and SAC on the MJX quadruped (`mjx_quad.interop.brax_env.BraxQuadruped`), scored
as Table II scores our runs: rise step, highest reward and wall time.

`mjx_quad.interop.brax_baseline` does the work (its docstring says how).

    python benchmarks/brax_baselines.py --algorithms ppo,sac --policies direct,structured \
        --total-steps 3e5 --seeds 1 --out results/brax_baselines.json
"""

from mjx_quad.interop.brax_baseline import main

if __name__ == "__main__":
    main()
