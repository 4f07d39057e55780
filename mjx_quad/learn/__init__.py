"""Learning: a training run's config (`config.TrainConfig`), the agents (`agents/`: networks,
replay buffers, TD3, one-step DDPG), their training loops (`loops/`: one per algorithm and what
they share), the deterministic actor of a run (`acting`) and `make_train.make_train`, a whole
run as pure functions of a PRNG key.

May import `sim` and the base modules; not the command line, the run folder or the analysis.
"""
