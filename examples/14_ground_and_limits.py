"""Example 14: how far each controller walks on uneven ground and with weaker motors.

Run: ``python examples/14_ground_and_limits.py`` (a quick look: the 3-link biped, coarse grids)
or ``python examples/14_ground_and_limits.py --full`` (the table of docs/guide/simulation.md:
both robots, steps down and up from 1 mm to 3 cm, slopes from -5 to +5 degrees, torque limits
down to 10 % of the orbit's peak; about half an hour on two cores). Prints a markdown table and
writes ``studies_<robot>.png`` into ``example_output/`` (``BIPED_PIN_EXAMPLE_OUT`` overrides it).

Every walk starts on the shipped gait's orbit, right after an impact; the ledge is crossed in
the third step. Feedback linearization's ``u_max`` clips its inputs u; the CLF-QP's and the
PD's limit the motors' torques (the same for RABBIT; the 3-link biped's inputs are the report's
coordinates' torques).
"""

import math
import os
import sys
from pathlib import Path

import numpy as np

import biped_pin
from biped_pin.views.plots import save_studies_figure

OUT = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example_output"))
OUT.mkdir(parents=True, exist_ok=True)
FULL = "--full" in sys.argv[1:]
WORKERS = 2
STEPS = 10 if FULL else 4  # steps of the ground walks
LIMIT_STEPS = 20 if FULL else 4  # steps of the torque-limit walks (the 20)
HEIGHTS = np.arange(1, 31) * 1e-3 if FULL else np.array([0.002, 0.006, 0.012])  # m
ANGLES = np.arange(-5, 6) if FULL else np.array([-1.0, 1.0])  # degrees
FRACTIONS = np.arange(10, 0, -1) / 10 if FULL else np.array([1.0, 0.5])  # of the orbit's peak

robots = {"3-link": (biped_pin.ThreeLinkBiped(), biped_pin.default_gait())}
if FULL and "--three-link" not in sys.argv[1:]:  # --three-link: the 3-link biped alone
    robots["RABBIT"] = (biped_pin.rabbit(), biped_pin.rabbit_gait())

print("| robot | controller | step down | step up | slopes walked [deg] | smallest u_max [N m] |")
print("|---|---|---|---|---|---|")
for name, (biped, gait) in robots.items():
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    controllers = {
        "fl": biped_pin.FeedbackLinearization(biped, gait),
        "clf-qp": biped_pin.ClfQp(biped, gait),
        "pd": biped_pin.JointPD(biped, gait),
    }
    if not FULL:
        del controllers["clf-qp"]  # one QP per integrator stage: the slow one, in --full only
    ledges, slopes, limits = {}, {}, {}
    for label, c in controllers.items():
        down = biped_pin.largest_ledge(biped, c, "down", HEIGHTS, STEPS, workers=WORKERS)
        up = biped_pin.largest_ledge(biped, c, "up", HEIGHTS, STEPS, workers=WORKERS)
        terrains = [biped_pin.Slope(math.radians(a)) for a in ANGLES]
        slope = biped_pin.terrain_study(biped, c, terrains, STEPS, workers=WORKERS)
        peak = orbit.peak_torque
        limit = biped_pin.torque_limit_study(
            biped, c, FRACTIONS * peak, LIMIT_STEPS, workers=WORKERS
        )
        ledges[label], slopes[label], limits[label] = (down, up), slope, limit
        walked = [float(a) for a, ok in zip(ANGLES, slope.survived, strict=True) if ok]
        span = f"{min(walked):+g} to {max(walked):+g}" if walked else "none"
        print(
            f"| {name} | {label} | {down.largest * 1000:.0f} mm ({down.failure_status or '-'}) "
            f"| {up.largest * 1000:.0f} mm ({up.failure_status or '-'}) | {span} "
            f"| {limit.smallest:.3g} ({limit.smallest / peak:.0%} of {peak:.3g}) |"
        )
    path = save_studies_figure(OUT, ledges, slopes, limits, STEPS)
    stem = name.lower().replace("-", "_")
    path.replace(OUT / f"studies_{stem}.png")
