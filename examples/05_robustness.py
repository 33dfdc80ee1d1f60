"""Example 5: how robust is the shipped gait? Kicks, model mismatch, basin of attraction.

Run: ``python examples/05_robustness.py``. All walks run in parallel on every core; the basin
figure goes to ``example_output/basin.png``.
"""

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import biped_pin
from biped_pin.views.plots import plot_basin

OUT = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example_output"))
OUT.mkdir(parents=True, exist_ok=True)

biped = biped_pin.ThreeLinkBiped()
gait = biped_pin.default_gait()
controller = biped_pin.FeedbackLinearization(biped, gait)

# (i) velocity kicks at impact: offsets of dq1 [rad/s] (negative is forward, faster).
kicks = np.zeros((7, 6))
kicks[:, 3] = np.linspace(-0.3, 0.3, 7)
study = biped_pin.kick_study(biped, controller, kicks, steps=20)
print("velocity kicks on dq1 at impact:")
for kick, trial in zip(kicks[:, 3], study.trials, strict=True):
    print(
        f"  {kick:+.2f} rad/s: {trial.status:20s} steps {trial.steps_completed:2d}, "
        f"convergence ratio {trial.rate:.3f}"
    )

# (ii) model mismatch: the controller keeps the design model, the robot differs.
variants = {
    "torso mass +20%": biped_pin.BipedParameters(torso_mass=12.0),
    "torso mass -20%": biped_pin.BipedParameters(torso_mass=8.0),
    "leg mass +20%": biped_pin.BipedParameters(leg_mass=6.0),
    "torso length +20%": biped_pin.BipedParameters(torso_length=0.6),
}
mismatch = biped_pin.mismatch_study(biped, controller, variants, steps=20)
print("model mismatch:")
for label, trial in zip(mismatch.labels, mismatch.trials, strict=True):
    last = trial.dtheta_minus[-1] if trial.dtheta_minus.size else float("nan")
    print(f"  {label:18s}: {trial.status:20s} settles at dq1- = {last:.4f} rad/s")

# (iii) basin of attraction on a grid of (dq1, q3) offsets of the post-impact state.
done = []
basin = biped_pin.basin_of_attraction(
    biped, controller, points=(9, 7), steps=12, progress=lambda k, n: done.append(k)
)
print(f"basin: {basin.fraction_converged:.0%} of {basin.converged.size} starts converge")
for row, q3 in zip(basin.converged, basin.values[1], strict=True):
    print(f"  q3 {q3:+.2f}: " + "".join("#" if c else "." for c in row))
fig = Figure(figsize=(6.5, 4.5))
plot_basin(fig.subplots(), basin)
fig.tight_layout()
fig.savefig(OUT / "basin.png", dpi=150)
print("wrote", OUT / "basin.png")
