"""Example 11: the compiled backend. The same walk on both backends, then 500 kicked walks.

Run: ``python examples/11_compiled_backend.py``. The first run in a fresh environment compiles
the kernels (about a minute and a half); later runs load them from numba's disk cache.
"""

import time

import numpy as np

import biped_pin

for biped, gait in (
    (biped_pin.ThreeLinkBiped(), biped_pin.default_gait()),
    (biped_pin.rabbit(), biped_pin.rabbit_gait()),
):
    controller = biped_pin.FeedbackLinearization(biped, gait)
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    biped_pin.simulate(biped, controller, x0, 1, backend="numba")  # compile or load the kernels
    t0 = time.perf_counter()
    ref = biped_pin.simulate(biped, controller, x0, 10)
    t1 = time.perf_counter()
    fast = biped_pin.simulate(biped, controller, x0, 10, backend="numba")
    t2 = time.perf_counter()
    gap = np.abs(ref.x_minus() - fast.x_minus()).max()
    print(
        f"{biped.description.name}: 10 steps, pinocchio {1e3 * (t1 - t0):.0f} ms, numba "
        f"{1e3 * (t2 - t1):.1f} ms; touchdown states differ by {gap:.1e}; {fast.status.value}"
    )

# 500 walks from kicked starts of the 3-link biped, in parallel threads.
biped = biped_pin.ThreeLinkBiped()
gait = biped_pin.default_gait()
controller = biped_pin.FeedbackLinearization(biped, gait)
orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
rng = np.random.default_rng(0)
kicks = np.c_[np.zeros((500, 3)), rng.normal(0.0, 0.15, (500, 3))]
t0 = time.perf_counter()
batch = biped_pin.simulate_batch(biped, controller, x0 + kicks, steps=10)
print(
    f"500 kicked walks of 10 steps in {time.perf_counter() - t0:.2f} s: "
    f"{int(batch.completed.sum())} completed; the rest ended as "
    f"{sorted({s.value for s in batch.statuses if s.value != 'completed'})}"
)
