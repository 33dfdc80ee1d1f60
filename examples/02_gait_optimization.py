"""Example 2: design an energy-optimal, impact-invariant gait and inspect its periodic orbit.

Run: ``python examples/02_gait_optimization.py``. Solves the default GaitProblem (the same one
that produced the shipped gait) with IPOPT on exact derivatives, checks every constraint on 2001
phases and walks the gait 10 steps (``success`` needs all three), prints every constraint's worst
margin and what decides the optimum, and saves the gait as JSON next to the script's working
directory (``BIPED_PIN_EXAMPLE_OUT`` overrides the folder).
"""

import os
from pathlib import Path

import biped_pin

biped = biped_pin.ThreeLinkBiped()
problem = biped_pin.GaitProblem()  # torque^2 per metre, |slope| <= 0.8, mu = 0.6, ...
print(problem)


def progress(report: biped_pin.IterationReport) -> None:
    print(
        f"  {report.stage} iteration {report.iteration:3d}: cost {report.cost:10.4f}, "
        f"tightest constraint '{report.worst_constraint}' margin {report.worst_margin:+.3g}"
    )


result = biped_pin.optimize_gait(biped, problem, callback=progress)
print(result.message)
print(f"success {result.success} (failed: {result.failed or 'nothing'})")
print(f"cost {result.cost:.3f} N^2 m s in {result.iterations} iterations, {result.wall_time:.2f} s")
print("active constraints (what decides the optimum):", "; ".join(result.active))
print("worst margin of every constraint over 2001 phases:")
for c in result.constraints:
    print(
        f"  {c.name:48s} {c.value:10.4f} {c.unit:10s} {c.kind} {c.bound:8.3f}  "
        f"margin {c.margin:+.4f}"
    )

orbit = result.orbit
print(
    f"orbit: dq1- = {orbit.dtheta_minus:.4f} rad/s, period {orbit.period:.4f} s, "
    f"step {orbit.step_length:.4f} m, speed {orbit.speed:.4f} m/s, slope {orbit.slope:.4f}"
)
# Impact invariance holds by construction; check it anyway.
residual = biped_pin.impact_invariance_residual(biped, result.gait)
print(f"impact invariance residual: {residual.max_abs:.2e}")

out = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "."))
path = out / "optimized_gait.json"
biped_pin.save_gait(path, result.gait, biped)
again = biped_pin.load_gait(path)
print(
    f"saved {path} and read it back; same coefficients: {(again.alpha == result.gait.alpha).all()}"
)
