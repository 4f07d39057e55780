"""The simulated task: the robot model and its physics (`robot`, `physics_backend`,
`integrator`), the controllers between an action and the joint torques (`controllers/`), the
policies' action spaces and decoders (`policies`), the MJX env and its reward terms (`env`,
`reward`), batched episodes (`rollout`), how saturated an actor's outputs are (`saturation`) and
the gait metrics of a rollout (`gait_metrics`).

May import the base modules (`mjx_quad.errors`, `mjx_quad.upstream_workarounds`) and nothing else
of the package: it knows no learning algorithm, command line or run folder.
"""
