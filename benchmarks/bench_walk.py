"""The 10-step walk and the Poincare analysis, beside a baseline timed in the same run.

Run: ``python benchmarks/bench_walk.py``.

- biped-pin: ``simulate`` of the shipped gait for 10 steps at the default tolerances
  (DOP853, rtol 1e-9, atol 1e-10), touchdown by the foot guard, on the default backend
  (``"scipy"``: the compiled fast path's right-hand side) and on the reference
  (``"pinocchio"``: Pinocchio's algorithms in every sample).
- baseline: the same controller law (u = LgLfh^-1 (v - L2fh)) and the same guard on the
  sympy-lambdified D, C, G of the test suite's independent model (``tests/symbolic_reference``),
  integrated by ``scipy.integrate.solve_ivp`` (DOP853) at the same tolerances, with solve_ivp's
  terminal event for touchdown and the symbolic KKT impact.
- the Poincare analysis of the shipped gait (default settings).

Ratios are baseline / biped-pin.
"""

from __future__ import annotations

import sys
import timeit
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import biped_pin

from symbolic_reference import derive, impact_kkt

REPEATS = 5
STEPS = 10
TARGET_WALK_MS = 50.0
TARGET_POINCARE_S = 0.5


def baseline_walk(sym, gait, controller, x0, rtol, atol, steps=STEPS):
    """The controller on lambdified D, C, G with solve_ivp; returns the touchdown rates."""
    kp = controller.kp / controller.epsilon**2
    kd = controller.kd / controller.epsilon
    B = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    inv_d = 1.0 / gait.delta_theta
    band = 0.6  # the foot guard is armed past the mid-stance band, as in biped-pin

    def rhs(t, x):
        q, dq = x[:3], x[3:]
        s = (q[0] - gait.theta_plus) * inv_d
        h, dh, ddh = gait.h(s), gait.dh(s), gait.ddh(s)
        y = q[1:] - h
        dy = dq[1:] - dh * inv_d * dq[0]
        D = sym.D(*q)
        H = sym.C(*q, *dq) @ dq + sym.G(*q)
        Dinv = np.linalg.inv(D)
        J = np.column_stack([-dh * inv_d, np.eye(2)])
        LgLfh = J @ Dinv @ B
        L2fh = -J @ Dinv @ H - ddh * inv_d**2 * dq[0] ** 2
        u = np.linalg.solve(LgLfh, -kp * y - kd * dy - L2fh)
        return np.concatenate([dq, Dinv @ (B @ u - H)])

    def touchdown(t, x):
        s = (x[0] - gait.theta_plus) * inv_d
        z = np.cos(x[0]) - np.cos(x[0] + x[1])  # r = 1 m
        return z if s > band else 1.0

    touchdown.terminal = True
    touchdown.direction = -1
    x, t0, rates = np.array(x0, dtype=float), 0.0, []
    for _ in range(steps):
        sol = solve_ivp(
            rhs, (t0, t0 + 3.0), x, method="DOP853", rtol=rtol, atol=atol, events=touchdown
        )
        x_minus = sol.y_events[0][0]
        rates.append(x_minus[3])
        _, _, x = impact_kkt(sym, x_minus)
        t0 = sol.t_events[0][0]
    return np.array(rates)


def main() -> int:
    biped = biped_pin.ThreeLinkBiped()
    gait = biped_pin.default_gait()
    controller = biped_pin.FeedbackLinearization(biped, gait)
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    opts = biped_pin.SimulationOptions()
    sym = derive()

    def ours():
        return biped_pin.simulate(biped, controller, x0, steps=STEPS)

    def reference():
        return biped_pin.simulate(biped, controller, x0, steps=STEPS, backend="pinocchio")

    def base():
        return baseline_walk(sym, gait, controller, x0, opts.rtol, opts.atol)

    ours()  # the fast path's callbacks compiled or loaded before the timing
    t_ours = min(timeit.repeat(ours, number=1, repeat=REPEATS))
    t_ref = min(timeit.repeat(reference, number=1, repeat=REPEATS))
    t_base = min(timeit.repeat(base, number=1, repeat=2))
    walk = ours()
    ours_rates = np.array([s.dtheta_minus for s in walk.steps])
    diff = float(np.abs(ours_rates - base()).max())
    print(f"{STEPS}-step walk of the shipped gait (rtol {opts.rtol:g}, atol {opts.atol:g})")
    print(
        f"  biped-pin:                                 {t_ours * 1e3:9.1f} ms ({walk.status.value})"
    )
    print(f"  reference (backend='pinocchio'):           {t_ref * 1e3:9.1f} ms")
    print(f"  baseline (lambdified sympy + solve_ivp):   {t_base * 1e3:9.1f} ms")
    print(f"  reference ratio {t_base / t_ref:.1f}x")
    print(f"  ratio {t_base / t_ours:.1f}x; touchdown rates agree to {diff:.1e} rad/s")
    met = t_ours * 1e3 <= TARGET_WALK_MS and t_base / t_ours >= 10
    print(f"  targets (<= {TARGET_WALK_MS} ms, >= 10x): {'met' if met else 'NOT met'}")

    def poincare():
        return biped_pin.poincare_analysis(biped, controller)

    t_p = min(timeit.repeat(poincare, number=1, repeat=3))
    res = poincare()
    print("Poincare analysis of the shipped gait (default settings)")
    print(f"  {t_p:.3f} s, {res.map_evaluations} one-step walks; {res.message}")
    print(f"  eigenvalue moduli: {np.array2string(np.abs(res.eigenvalues), precision=3)}")
    print(f"  target <= {TARGET_POINCARE_S} s: {'met' if t_p <= TARGET_POINCARE_S else 'NOT met'}")

    # RABBIT: the same walk and analysis, timed beside the 3-link robot's in this run.
    rabbit = biped_pin.rabbit()
    rgait = biped_pin.rabbit_gait()
    rcontroller = biped_pin.FeedbackLinearization(rabbit, rgait)
    rorbit = biped_pin.ZeroDynamics(rabbit, rgait).periodic_orbit()
    rx0 = rgait.state(rgait.theta_plus, rorbit.dtheta_plus)

    def rabbit_walk():
        return biped_pin.simulate(rabbit, rcontroller, rx0, steps=STEPS)

    t_r = min(timeit.repeat(rabbit_walk, number=1, repeat=REPEATS))
    rwalk = rabbit_walk()
    rhs = sum(len(s.t) for s in rwalk.steps)
    print(f"RABBIT: {STEPS}-step walk of its shipped gait (same tolerances)")
    print(
        f"  biped-pin: {t_r * 1e3:9.1f} ms ({rwalk.status.value}), {t_r / t_ours:.1f}x the "
        f"3-link walk's time; {rhs} accepted integrator steps"
    )

    def rabbit_poincare():
        return biped_pin.poincare_analysis(rabbit, rcontroller)

    t_rp = min(timeit.repeat(rabbit_poincare, number=1, repeat=2))
    rres = rabbit_poincare()
    print(f"RABBIT: Poincare analysis, {t_rp:.3f} s ({t_rp / t_p:.1f}x the 3-link one)")
    print(f"  eigenvalue moduli: {np.array2string(np.abs(rres.eigenvalues), precision=3)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
