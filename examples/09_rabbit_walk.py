"""Example 9: RABBIT, the 5-link walker with knees, designed, walked, proven stable, replayed.

Run: ``python examples/09_rabbit_walk.py``. Writes the walk's figures, ``rabbit_walk.html`` and
(with Chromium and playwright) a screenshot into ``example_output/`` (``BIPED_PIN_EXAMPLE_OUT``
overrides the folder). The same layers as the 3-link biped's: only the robot differs.
"""

import os
from pathlib import Path

import numpy as np

import biped_pin
from biped_pin.views.plots import save_walk_figures
from biped_pin.views.visualization import VisualizationError, export_walk_html, save_screenshot

OUT = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example_output"))
OUT.mkdir(parents=True, exist_ok=True)

rabbit = biped_pin.rabbit()
gait = biped_pin.rabbit_gait()  # the verified optimum of its shipped problem: order 5, 0.7 m/s
print(gait)
print("phase variable theta = pitch + q1_right + q2_right / 2 - pi (stance toe-to-hip line)")

# The hybrid zero dynamics: fixed point and stability in closed form.
orbit = biped_pin.ZeroDynamics(rabbit, gait).periodic_orbit()
print(orbit.message)
print(
    f"speed {orbit.speed:.3f} m/s, step {orbit.step_length:.3f} m, period {orbit.period:.3f} s, "
    f"peak torque {orbit.peak_torque:.1f} N m, cost of transport {orbit.cost_of_transport:.3f}"
)

# Walk 10 steps from a start 10 % too fast: the closed loop converges to the orbit.
controller = biped_pin.FeedbackLinearization(rabbit, gait)
x0 = gait.state(gait.theta_plus, 1.1 * orbit.dtheta_plus)
walk = biped_pin.simulate(rabbit, controller, x0, steps=10)
print(walk.summary())

# The full-order Poincare map: its largest eigenvalue is the zero dynamics' slope.
poincare = biped_pin.poincare_analysis(rabbit, controller)
moduli = np.sort(np.abs(poincare.eigenvalues))[::-1]
print(f"Poincare eigenvalue moduli: {np.array2string(moduli, precision=3)}")
print(f"zero-dynamics slope {orbit.slope:.6f}; stable: {poincare.stable}")

files = save_walk_figures(OUT, rabbit, walk, gait, poincare, orbit.slope, None)
for name, path in files.items():
    print(f"wrote {name}: {path}")
page = export_walk_html(rabbit, walk, OUT / "rabbit_walk.html")
print("wrote", page)
try:
    print("wrote", save_screenshot(page, OUT / "rabbit_walk_browser.png", delay=3.0))
except VisualizationError as exc:  # no Chromium or playwright here
    print(f"skipped the screenshot: {exc}")
