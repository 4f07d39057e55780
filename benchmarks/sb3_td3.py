"""Stable-Baselines3's TD3 on the Gymnasium env beside the package's TD3, on the CPU.

`mjx_quad.interop.sb3_baseline` does the work (its docstring says how).

    python benchmarks/sb3_td3.py --policies structured --total-steps 2e4 --eval-every 1e4
    python benchmarks/sb3_td3.py --total-steps 1e5 --eval-every 1e4      # both policies
"""

from mjx_quad.interop.sb3_baseline import main

if __name__ == "__main__":
    main()
