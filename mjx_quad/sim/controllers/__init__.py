"""The controllers between a policy's action and the joint torques: leg kinematics
(`kinematics`), the polar impedance law (`impedance`) and the gait planner of the highly
structured policy (`planner`).

Part of `sim`: may import `sim`'s robot model and the base modules, nothing above.
"""
