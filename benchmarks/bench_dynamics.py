"""Per-call time of the Pinocchio dynamics against a sympy-lambdified model, in one run.

Run: ``python benchmarks/bench_dynamics.py``. Prints microseconds per call for each function of
the package beside the same quantity from the independent symbolic model of the test suite
(``tests/symbolic_reference.py``, lambdified with common-subexpression elimination), and the ratio
lambdified / package (> 1 means the package is faster). Each figure is the best of several
repeats of many calls, so background load inflates neither side much.
"""

from __future__ import annotations

import sys
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import biped_pin

from symbolic_reference import derive, impact_kkt

REPEATS = 7  # timing repeats; the best one is reported
TARGET_FORWARD_DYNAMICS_US = 10.0  # issue target, microseconds per call


def per_call_us(fn, number: int) -> float:
    """Best-of-REPEATS time of one call to ``fn`` [us]."""
    return min(timeit.repeat(fn, number=number, repeat=REPEATS)) / number * 1e6


def main() -> int:
    biped = biped_pin.ThreeLinkBiped()
    sym = derive()
    q = np.array([0.1, -0.2, np.pi - 0.2])
    dq = np.array([-1.0, 0.5, 0.3])
    u = np.array([10.0, -5.0])
    x_minus = np.array([-0.25, 0.5, np.pi + 0.25, -1.2, 1.5, 1.2])
    cases = [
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
    print(f"{'function':<18} {'biped-pin [us]':>15} {'lambdified [us]':>16} {'ratio':>7}")
    results = {}
    for name, ours, theirs in cases:
        number = 2000
        t_ours = per_call_us(ours, number)
        t_theirs = per_call_us(theirs, number)
        results[name] = (t_ours, t_theirs)
        print(f"{name:<18} {t_ours:>15.2f} {t_theirs:>16.2f} {t_theirs / t_ours:>6.1f}x")
    fd, fd_sym = results["forward_dynamics"]
    ok = fd <= TARGET_FORWARD_DYNAMICS_US and fd < fd_sym
    print(
        f"\nforward_dynamics: {fd:.2f} us per call (target <= {TARGET_FORWARD_DYNAMICS_US} us and "
        f"faster than lambdified): {'met' if ok else 'NOT met'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
