"""The training loops, one module per algorithm (`td3_loop`, `ddpg_loop`), and what they share
(`common`: the learning curve, the chunk contract, recording a curve point).
`mjx_quad.learn.make_train` is the entry point: `make_train(cfg)`.

Part of `learn`: may import the agents, `learn.config`, `learn.acting`, `sim` and the base
modules.
"""
