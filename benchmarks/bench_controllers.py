"""The controllers' cost: one evaluation and a 10-step walk, beside feedback linearization.

Run: ``python benchmarks/bench_controllers.py``.

For the 3-link biped and RABBIT on their shipped gaits, in one run: the time of one
``control(x)`` call at states along the orbit (feedback linearization's law from its Lie
derivatives, the CLF-QP's quadratic program with quadprog, the joint PD), and of a 10-step
``simulate`` on the reference (pinocchio) backend from the orbit. Ratios are against feedback
linearization measured in the same run (> 1: slower than it). Best of several repeats.
"""

from __future__ import annotations

import sys
import timeit

import numpy as np

import biped_pin

REPEATS = 5
STEPS = 10
WALK_REPEATS = 3


def main() -> int:
    robots = {
        "3-link": (biped_pin.ThreeLinkBiped(), biped_pin.default_gait()),
        "RABBIT": (biped_pin.rabbit(), biped_pin.rabbit_gait()),
    }
    print(f"{'robot':8s} {'controller':8s} {'control(x)':>12s} {'ratio':>7s} "
          f"{'10-step walk':>13s} {'ratio':>7s}  status")  # fmt: skip
    for name, (biped, gait) in robots.items():
        orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
        states = [np.r_[orbit.q[k], orbit.dq[k]] for k in range(0, orbit.s.size, 5)]
        x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
        controllers = {
            "fl": biped_pin.FeedbackLinearization(biped, gait),
            "clf-qp": biped_pin.ClfQp(biped, gait),
            "pd": biped_pin.JointPD(biped, gait),
        }
        base_eval = base_walk = None
        for label, c in controllers.items():

            def evaluate(c=c, states=states):
                for x in states:
                    c.control(x)

            t_eval = min(timeit.repeat(evaluate, number=1, repeat=REPEATS)) / len(states)
            walks = timeit.repeat(
                lambda c=c, b=biped, x=x0: biped_pin.simulate(b, c, x, STEPS),
                number=1,
                repeat=WALK_REPEATS,
            )
            t_walk = min(walks)
            status = biped_pin.simulate(biped, c, x0, STEPS).status.value
            base_eval = base_eval or t_eval
            base_walk = base_walk or t_walk
            print(
                f"{name:8s} {label:8s} {t_eval * 1e6:9.1f} us {t_eval / base_eval:6.1f}x "
                f"{t_walk:11.3f} s {t_walk / base_walk:6.1f}x  {status}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
