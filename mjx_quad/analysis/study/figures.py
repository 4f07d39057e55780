"""The paper's Figures 3-5 from a study's results: learning curves under both cost functions,
velocity tracking in the disturbance test, and the joints' gait orbits."""

from pathlib import Path

import numpy as np

from mjx_quad.analysis import evaluate, rollout_plots
from mjx_quad.analysis.study.protocol import POLICIES
from mjx_quad.run import curve_plots


def figures(results: dict, out: Path) -> None:
    """Fig. 3 (learning curves, both cost functions), Fig. 4 (tracking), Fig. 5 (orbits)."""
    policies = [p for p in POLICIES if p in results["policies"]]
    panels = {}
    for name, title in (("no_early_stop", "no early stop"), ("early_stop", "early stop")):
        curves_ = {}
        for p in policies:
            r = results["policies"][p]
            if name in r["runs"]:
                returns = np.array(r["runs"][name]["eval_returns"], float)
                curves_[p] = (np.array(r["table"][name]["steps"]), returns)
        if curves_:
            panels[title] = curves_
    curve_plots.learning_curve_panels(panels, out / "fig3_learning_curves.png")
    config = evaluate.DisturbanceConfig()
    tracking, orbits = {}, {}
    for p in policies:
        # stored results may keep the evaluation's summary without its rollouts
        roll = (results["policies"][p].get("evaluation") or {}).get("rollout")
        if roll is None:
            continue
        v = np.array(roll["forward_velocity"])
        seeds = v.shape[0]
        tracking[p] = {
            "time": np.tile(roll["time"], (seeds, 1)),
            "forward_velocity": v,
            "desired_velocity": np.tile(roll["desired_velocity"], (seeds, 1)),
            "fallen": np.array(roll["fallen"]),
        }
        orbits[p] = {
            "time": np.array([roll["gait_time"]]),
            "joints": np.array([roll["gait_joints"]]),
        }
    if tracking:
        rollout_plots.disturbance_tracking(tracking, config, out / "fig4_disturbance.png")
        rollout_plots.joint_orbits(orbits, config, out / "fig5_orbits.png")
