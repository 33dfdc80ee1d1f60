"""Per-call time of the package's dynamics against sympy-lambdified models, for both robots.

Run: ``python benchmarks/bench_dynamics.py``. For the 3-link biped and RABBIT, prints microseconds
per call of each function of the package beside the same quantity from the test suite's
independent symbolic model (``tests/symbolic_reference.py`` and ``tests/rabbit_reference.py``,
lambdified with common-subexpression elimination), measured in the same run, and the ratio
lambdified / package (> 1 means the package is faster). Each figure is the best of several
repeats of many calls.

Since 0.2 every robot goes through the floating-base model with the stance foot held (projected
stance dynamics, impulse dynamics on the floating model). The 0.1 release computed the 3-link
biped on a fixed-base model rooted at the stance foot; its figures, measured on the same kind of
machine, are printed beside for reference (they are not re-measured: that path no longer exists).
"""

from __future__ import annotations

import sys
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import biped_pin

import rabbit_reference
from symbolic_reference import derive, impact_kkt

REPEATS = 7  # timing repeats; the best one is reported
NUMBER = 2000  # calls per repeat
#: 0.1's figures for the 3-link biped on the pinned fixed-base model [us] (README of 0.1).
RELEASE_0_1_US = {
    "mass_matrix": 3.4,
    "coriolis_matrix": 11.5,
    "gravity_vector": 1.9,
    "forward_dynamics": 6.1,
}


def per_call_us(fn) -> float:
    """Best-of-REPEATS time of one call to ``fn`` [us]."""
    return min(timeit.repeat(fn, number=NUMBER, repeat=REPEATS)) / NUMBER * 1e6


def three_link_cases():
    biped = biped_pin.ThreeLinkBiped()
    sym = derive()
    q = np.array([0.1, -0.2, np.pi - 0.2])
    dq = np.array([-1.0, 0.5, 0.3])
    u = np.array([10.0, -5.0])
    x_minus = np.array([-0.25, 0.5, np.pi + 0.25, -1.2, 1.5, 1.2])
    return [
        ("mass_matrix", lambda: biped.mass_matrix(q), lambda: sym.D(*q)),
        ("coriolis_matrix", lambda: biped.coriolis_matrix(q, dq), lambda: sym.C(*q, *dq)),
        ("gravity_vector", lambda: biped.gravity_vector(q), lambda: sym.G(*q)),
        (
            "forward_dynamics",
            lambda: biped.forward_dynamics(q, dq, u),
            lambda: sym.forward_dynamics(q, dq, u),
        ),
        ("impact_map", lambda: biped.impact_map(x_minus), lambda: impact_kkt(sym, x_minus)),
    ]


def rabbit_cases():
    robot = biped_pin.rabbit()
    ref = rabbit_reference
    q = np.array([0.05, 3.0, 0.3, 3.4, 0.2])
    dq = np.array([0.3, -1.0, 0.5, 1.2, -0.4])
    u = np.array([10.0, -5.0, 3.0, 1.0])
    tau = robot.input_matrix @ u
    return [
        ("mass_matrix", lambda: robot.mass_matrix(q), lambda: ref.mass_matrix(q)),
        (
            "coriolis_matrix",
            lambda: robot.coriolis_matrix(q, dq),
            lambda: ref.coriolis_matrix(q, dq),
        ),
        ("gravity_vector", lambda: robot.gravity_vector(q), lambda: ref.gravity_vector(q)),
        (
            "forward_dynamics",
            lambda: robot.forward_dynamics(q, dq, u),
            lambda: ref.forward_dynamics(q, dq, tau),
        ),
        ("impact_map", lambda: robot.impact_map(np.r_[q, dq]), lambda: ref.impact(q, dq)),
    ]


def main() -> int:
    for title, cases in (("3-link biped", three_link_cases()), ("RABBIT", rabbit_cases())):
        print(f"\n{title}")
        print(
            f"{'function':<18} {'biped-pin [us]':>15} {'lambdified [us]':>16} {'ratio':>7}"
            f"   {'0.1 pinned [us]':>15}"
        )
        for name, ours, theirs in cases:
            t_ours, t_theirs = per_call_us(ours), per_call_us(theirs)
            old = RELEASE_0_1_US.get(name) if title == "3-link biped" else None
            old_text = f"{old:>15.1f}" if old is not None else f"{'-':>15}"
            print(
                f"{name:<18} {t_ours:>15.2f} {t_theirs:>16.2f} {t_theirs / t_ours:>6.1f}x"
                f"   {old_text}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
