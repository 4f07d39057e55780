"""The agents, free of the task: Flax networks (`networks`), replay buffers (`replay_buffer`, and
`lean_buffer`, TD3's, which stores each observation once), running observation statistics
(`normalization`), TD3 (`td3`) and one-step DDPG (`one_step_ddpg`), with the transition types
they share (`types`). What they need of the task (the observation's varying entry, the scale of
the bandit's input) comes in as arguments.

Part of `learn`: may import `learn.masking` and the base modules; not the env or the loops.
"""
