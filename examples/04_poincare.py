"""Example 4: prove the walk stable with the full-order Poincare map.

Run: ``python examples/04_poincare.py``. Newton's method finds the fixed point of the return map
on the touchdown section; the eigenvalues of its Jacobian (central differences restricted to the
section) decide stability. For an exactly impact-invariant gait under a fast controller, one
eigenvalue is the slope of the restricted Poincare map of the zero dynamics and the others are
nearly zero. Writes ``example_output/poincare.png`` (``BIPED_PIN_EXAMPLE_OUT`` overrides).
"""

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import biped_pin
from biped_pin.views.plots import plot_eigenvalues, plot_poincare_convergence

OUT = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example_output"))
OUT.mkdir(parents=True, exist_ok=True)

biped = biped_pin.ThreeLinkBiped()
gait = biped_pin.default_gait()
controller = biped_pin.FeedbackLinearization(biped, gait)
orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()

# Start Newton's method away from the orbit, without warm-up steps.
guess = gait.pre_impact_state(1.1 * orbit.dtheta_minus) + np.array([0, 0, 0.02, 0, 0.1, -0.1])
result = biped_pin.poincare_analysis(biped, controller, x_minus=guess, warmup_steps=0)
print(result.message)
print("Newton history |P(x) - x|:", " ".join(f"{h:.1e}" for h in result.history))
print("eigenvalues:", np.array2string(result.eigenvalues, precision=4))
print(f"|lambda| max {result.spectral_radius:.6f}; zero-dynamics slope {orbit.slope:.6f}")
print(
    "stable:", result.stable, f"({result.map_evaluations} one-step walks, {result.wall_time:.2f} s)"
)

fig = Figure(figsize=(10.0, 4.5))
left, right = fig.subplots(1, 2)
plot_poincare_convergence(left, result)
plot_eigenvalues(right, result, orbit.slope)
fig.tight_layout()
fig.savefig(OUT / "poincare.png", dpi=150)
print("wrote", OUT / "poincare.png")
