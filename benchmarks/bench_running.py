"""The running closed loop's costs: the flight law, the Poincare map, the period update.

Run: ``python benchmarks/bench_running.py``.

1. The flight controller's acceleration map: ``flight_acceleration_map`` (one CRBA and one
   RNEA) against the baseline of ``nu + 1`` calls of ``flight_acceleration`` (what the
   controller did before), per evaluation, on RABBIT's shipped running gait.
2. ``running_poincare`` with the flight reference continued past the flight's end (the
   package's law) against the baseline law that holds the touchdown posture there: wall time,
   Newton iterations and the largest eigenvalue (the hold's map has a kink at its fixed point,
   so its Newton method converges slowly and its central-difference Jacobian is an average).
3. ``design_period_update`` (from the map of 2) and 20 steps of ``simulate_running``.

Every figure is measured in this run, on this machine.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

import biped_pin
from biped_pin.hzd.collocation import bezier_terms
from biped_pin.robot.flight import flight_acceleration, flight_acceleration_map

REPEATS = 300  # evaluations timed in part 1


@dataclass(frozen=True)
class HeldFlight(biped_pin.RunningController):
    """The baseline flight law: past the flight's duration the touchdown posture h(1) is
    held at rest (the law before the continuation)."""

    def flight_outputs(self, q, dq, t_flight):
        T = self.flight_domain.duration
        if t_flight <= T:
            return super().flight_outputs(q, dq, t_flight)
        alpha = self.flight_alpha
        h, _, _ = bezier_terms(alpha, 1.0, alpha.shape[1] - 1)
        H0 = np.asarray(self.gait.outputs.H0, dtype=float)
        return H0 @ q - h, H0 @ dq, np.zeros(len(h))


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main() -> None:
    robot = biped_pin.rabbit()
    gait = biped_pin.shipped_hybrid_gait("rabbit", "running")
    flight = gait.domains[1]
    qe, dqe = flight.x[: robot.nq + 2, 2], flight.x[robot.nq + 2 :, 2]
    nu = robot.nu

    def baseline():
        a0 = flight_acceleration(robot, qe, dqe, np.zeros(nu))
        return a0, np.column_stack(
            [flight_acceleration(robot, qe, dqe, e) - a0 for e in np.eye(nu)]
        )

    a_map, A_map = flight_acceleration_map(robot, qe, dqe)
    a_old, A_old = baseline()
    _, t_map = timed(lambda: [flight_acceleration_map(robot, qe, dqe) for _ in range(REPEATS)])
    _, t_old = timed(lambda: [baseline() for _ in range(REPEATS)])
    print("1. The flight law's acceleration map (RABBIT)")
    print(
        f"  flight_acceleration_map: {1e6 * t_map / REPEATS:.0f} us; {nu + 1} x "
        f"flight_acceleration (baseline): {1e6 * t_old / REPEATS:.0f} us; "
        f"speed-up {t_old / t_map:.2f}x; largest difference "
        f"{max(np.abs(a_map - a_old).max(), np.abs(A_map - A_old).max()):.1e}"
    )

    print("2. The Poincare map of the shipped running gait")
    held = HeldFlight(robot, gait)
    ours, t_ours = timed(lambda: biped_pin.running_poincare(robot, gait))
    old, t_held = timed(lambda: biped_pin.running_poincare(robot, gait, controller=held))
    print(
        f"  continued flight reference: {t_ours:.1f} s, {ours.iterations} Newton iterations, "
        f"largest |eigenvalue| {ours.spectral_radius:.4f}"
    )
    print(
        f"  held touchdown posture (baseline): {t_held:.1f} s, {old.iterations} Newton "
        f"iterations, largest |eigenvalue| {old.spectral_radius:.4f}; ratio "
        f"{t_held / t_ours:.1f}x"
    )

    print("3. The period update and a run")
    design, t_design = timed(lambda: biped_pin.design_period_update(robot, gait, poincare=ours))
    run, t_run = timed(lambda: biped_pin.simulate_running(robot, gait, steps=20, record=False))
    print(
        f"  design_period_update (the map given): {t_design:.1f} s, largest |eigenvalue| "
        f"{design.spectral_radius:.4f}; 20 steps of simulate_running: {t_run:.1f} s "
        f"({run.status}), {t_design / t_run:.1f}x a 20-step run"
    )


if __name__ == "__main__":
    main()
