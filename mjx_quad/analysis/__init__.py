"""What is done with trained policies and programs: the paper's evaluation (`evaluate`:
disturbance test and gait orbits, drawn by `rollout_plots`), the push sweep (`push_recovery`),
seed statistics (`seed_statistics`), rendering (`render`), the study behind Table II and its
follow-ups (`study/`), the study programs' compile times (`compile_timing`), and measurements
of the hand-set controllers (`hand_set_trot`, `structured_box_noise`).

May import `run`, `learn`, `sim` and the base modules; not the interop.
"""
