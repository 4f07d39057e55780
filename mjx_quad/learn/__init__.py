"""Learning: a training run's settings (`config.TrainConfig`), the agents (`agents/`), their
training loops (`loops/`), the table of algorithms that maps each name to its config, loop,
policies and rules (`algorithms`), a whole run as pure functions of a PRNG key (`make_train`), the
deterministic actor of a trained run (`acting.policy_function`) and the leafwise choices under a
traced flag that vmapped runs need (`masking`).

May import `sim` and the base modules; not the command line, the run folder, the analysis or the
interop.
"""
