"""Example 3: walk the shipped gait for 10 steps under the feedback-linearizing controller.

Run: ``python examples/03_walk_10_steps.py``. Writes the walk's figures (PNG) into
``example_output/`` (``BIPED_PIN_EXAMPLE_OUT`` overrides the folder). The hybrid simulator
integrates the full closed-loop Pinocchio dynamics, finds each touchdown as an event, applies the
impact map and checks the contact (friction cone, normal force) and the posture at every
integrator step.
"""

import os
from pathlib import Path

import numpy as np

import biped_pin
from biped_pin.views.plots import save_walk_figures

OUT = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example_output"))
OUT.mkdir(parents=True, exist_ok=True)

biped = biped_pin.ThreeLinkBiped()
gait = biped_pin.default_gait()
controller = biped_pin.FeedbackLinearization(biped, gait)  # kp = 25, kd = 10, eps = 0.25
print(controller)

# Start right after an impact on the periodic orbit of the zero dynamics.
orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
walk = biped_pin.simulate(biped, controller, x0, steps=10)
print(walk.summary())

# The simulation verifies what the gait design promised.
steps = walk.finished_steps
print(
    f"zero-dynamics fixed point dq1- = {orbit.dtheta_minus:.6f} rad/s, period {orbit.period:.6f} s"
)
print(f"worst stance friction ratio {max(s.friction_ratio.max() for s in steps):.3f} (mu = 0.6)")
print(f"worst impact friction ratio {max(s.impact.friction_ratio for s in steps):.3f}")
print(f"smallest normal force {min(s.grf[:, 1].min() for s in steps):.1f} N")
print(
    f"peak torque {max(s.peak_torque for s in steps):.2f} N m (limit {biped.params.max_torque} N m)"
)
print(f"touchdown heights {max(abs(s.swing_height_at_touchdown) for s in steps):.1e} m")

# A kicked start converges back to the orbit.
kicked = biped_pin.simulate(biped, controller, x0 + np.array([0, 0, 0, -0.1, 0.3, -0.2]), 10)
errors = [abs(s.dtheta_minus - orbit.dtheta_minus) for s in kicked.finished_steps]
print("kicked start, |dq1- - fixed point| per step:", " ".join(f"{e:.1e}" for e in errors))

# Figures: joint angles and velocities, phase portrait with the limit cycle, torques, ground
# reaction forces, constraint errors, Poincare analysis, Bezier curves, stick-figure strobe.
poincare = biped_pin.poincare_analysis(biped, controller)
files = save_walk_figures(OUT, biped, kicked, gait, poincare, orbit.slope)
print("wrote", ", ".join(sorted(p.name for p in files.values())), "to", OUT)
