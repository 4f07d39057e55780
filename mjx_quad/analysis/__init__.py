"""What is done with trained policies: the paper's evaluation (`evaluate`: disturbance test,
gait orbits; `rollout_plots`), the push sweep (`push_recovery`), seed statistics
(`seed_statistics`), rendering (`render`), the study behind Table II and Figures 3-5
(`study/`), and measurements of the hand-set controllers (`hand_set_trot`,
`structured_box_noise`).

May import `run`, `learn`, `sim` and the base modules; not the interop.
"""
