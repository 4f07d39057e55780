"""How much joint torque TD3's exploration noise makes through each structured box, next to the
direct policy's 100 sigma N*m (no stepping, no learning).

`mjx_quad.analysis.structured_box_noise` does the work (its docstring says how).

    python benchmarks/structured_torque_noise.py --sigma 0.1 --draws 20000
"""

from mjx_quad.analysis.structured_box_noise import main

if __name__ == "__main__":
    main()
