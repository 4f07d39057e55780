"""The simulated task: the robot model and its physics (`robot`, `physics_backend`,
`integrator`), the controllers between an action and the joint torques (`controllers/`: leg
kinematics, the impedance law, the gait planner), the three policies' action spaces
(`policies`), the MJX env with its reward (`env`, `reward`), batched episodes (`rollout`), how
saturated an actor's outputs are (`saturation`) and gait metrics of a rollout (`gait_metrics`).

May import the base modules of `mjx_quad` (`errors`, `upstream_workarounds`) and nothing else of
the package: no learning, no run folder.
"""
