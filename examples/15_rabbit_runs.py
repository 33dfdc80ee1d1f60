"""Example 15: RABBIT runs: a stance-flight gait by full-order collocation, run on Pinocchio,
proven stable by its full-order Poincare map, given an event-based period update (proven stable
too), checked in MuJoCo, plotted and replayed.

Run: ``python examples/15_rabbit_runs.py``. Writes the run's figures and ``rabbit_run.html`` into
``example_output/`` (``BIPED_PIN_EXAMPLE_OUT`` overrides the folder). About a minute: the
collocation 10-20 s, the Poincare map and the period update about 15 s, MuJoCo about 15 s.
"""

import os
import sys
from pathlib import Path

import biped_pin
from biped_pin.hzd.hybrid_gait import shipped_collocation

OUT = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example_output"))
OUT.mkdir(parents=True, exist_ok=True)

rabbit = biped_pin.rabbit()

# 1. Design: the shipped running problem (1.0 m/s, mu 0.7, a flight of at least 0.06 s) from the
#    built-in start, verified by a dense re-integration and a 10-step run on Pinocchio.
problem, settings = shipped_collocation("rabbit", "running")
design = biped_pin.optimize_running_gait(rabbit, problem, settings)
c, gait = design.collocation, design.gait
print(design.message)
print(
    f"running at {gait.speed:.3f} m/s: period {gait.period:.4f} s, stance "
    f"{gait.domains[0].duration:.4f} s, flight {gait.flight_time:.4f} s, step "
    f"{gait.step_length:.3f} m, cost {gait.cost:.1f} N^2 m s"
)
print(
    f"collocation: {c.iterations} iterations, {c.solve_time:.1f} s; defects {c.max_defect:.1e}; "
    f"re-integration off the nodes by {c.reintegration_error:.1e}"
)
biped_pin.save_hybrid_gait(OUT / "rabbit_running.json", gait, rabbit)

# 2. Twenty steps on Pinocchio: lift-off where the normal force crosses zero, a ballistic flight.
run = biped_pin.simulate_running(rabbit, gait, steps=20)
print(run.summary().splitlines()[-1])
spread = max(abs(s.period - gait.period) for s in run.steps)
print(f"20 steps: every period within {spread:.1e} s of the gait's")

# 3. Stability: the full-order Poincare map at the closed loop's fixed point.
poincare = biped_pin.running_poincare(rabbit, gait)
moduli = " ".join(f"{abs(v):.4f}" for v in poincare.eigenvalues[:4])
print(f"stable: {poincare.stable}; largest eigenvalue moduli {moduli}")

# 3b. The period update: between steps the flight's touchdown posture moves to hold the period
#     (soft ground takes energy the rigid model keeps); the augmented map proves it stable.
regulation = biped_pin.design_period_update(rabbit, gait, poincare=poincare)
print(
    f"period update: stable {regulation.stable}, largest |eigenvalue| "
    f"{regulation.spectral_radius:.4f} (without it {poincare.spectral_radius:.4f})"
)

# 4. MuJoCo (soft contact, time constant 0.002 s), when installed.
try:
    from biped_pin.mujoco import mujoco_run
except ImportError:
    print("MuJoCo is not installed (pip install 'biped-pin[mujoco]'): no cross-check")
else:
    check = mujoco_run(rabbit, gait, steps=10, update=regulation.update)
    print(
        f"MuJoCo: {check.status}, {len(check.steps)} steps, periods within "
        f"{check.max_period_deviation:.1%} of the gait's"
    )

# 5. Figures (domain phases, ground forces with the flight gaps, the centre of mass path) and
#    the browser replay with the flight.
from biped_pin.views.running_plots import save_running_figures  # noqa: E402
from biped_pin.views.visualization import export_run_html  # noqa: E402

short = biped_pin.simulate_running(rabbit, gait, steps=4)
for path in save_running_figures(OUT, short, gait=gait):
    print(f"wrote {path}")
print(f"wrote {export_run_html(rabbit, short, OUT / 'rabbit_run.html')}")
ok = design.success and run.completed and poincare.stable and regulation.stable
sys.exit(0 if ok else 1)
