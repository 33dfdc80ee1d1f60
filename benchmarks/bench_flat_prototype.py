"""Design experiment for issue 10's batch target: the fast path with the shapes compiled in.

Run: ``python benchmarks/bench_flat_prototype.py`` (compiles the prototypes, about 30 s).

The compiled backend's integrator stages run the common closed loop on one flat parameter
vector and one scratch vector (``compiled._plain_closed_loop``), with the robot's shapes
(bodies, joints, outputs, Bezier degree) read from its layout vector at run time. This
experiment runs the same DOP853 port (same coefficients and step control, no watchers) over
the shipped gait's first step three ways: the kernel's ``_integrate_to``; this port with the
package's fast path; and this port with the fast path's own source recompiled with the shapes
as compile-time constants (the loops then unroll and the scratch stays in registers). It prints
whether the end states are bitwise the kernel's and the times side by side (best of 50, same
run). It is not part of the package: it measures what compiling the kernels per robot shape
would gain (and a per-shape compile is what stands in its way: see the README). Its integrator
is a deliberate copy of the kernel's ``_dop853`` loop without the watchers.
"""

from __future__ import annotations

import inspect
import math
import sys
import time

import numba as nb
import numpy as np

import biped_pin
from biped_pin.hzd.gait import default_scuff_band
from biped_pin.walking.backends import compiled

J = {"nogil": True, "error_model": "numpy", "cache": False}
SHAPES = "    nbod, n, m, deg1 = lay[L_NBOD], lay[L_N], lay[L_M], lay[L_DEG1]\n"


def specialized(layout: np.ndarray):
    """The package's fast path recompiled with this layout's shapes as constants."""
    source = inspect.getsource(compiled._plain_closed_loop.py_func)
    if SHAPES not in source:
        raise RuntimeError("the fast path's shape line changed: update this experiment")
    nbod, n, m, deg1 = (
        int(layout[k]) for k in (compiled.L_NBOD, compiled.L_N, compiled.L_M, compiled.L_DEG1)
    )
    source = source.replace(SHAPES, f"    nbod, n, m, deg1 = {nbod}, {n}, {m}, {deg1}\n")
    source = source[source.index("def ") :]
    namespace = dict(vars(compiled))
    exec(compile(source, "<specialized fast path>", "exec"), namespace)
    return nb.njit(**J, inline="always")(namespace["_plain_closed_loop"])


_STAGES = compiled._STAGES
_A = compiled._A
_B = compiled._B
_ER = compiled._ER
_BHH1, _BHH2, _BHH3 = compiled._BHH1, compiled._BHH2, compiled._BHH3
_SAFE, _FACC1, _FACC2, _EXPO1, _UROUND = (
    compiled._SAFE,
    compiled._FACC1,
    compiled._FACC2,
    compiled._EXPO1,
    compiled._UROUND,
)
_SCIPY_C_DOP = compiled._SCIPY_C_DOP


def integrator(rhs):
    """The kernel's DOP853 from (t0, x0) to t1 without watchers, on this closed loop."""

    @nb.njit(**J)
    def integrate(par, off, t0, x0, t1, rtol, atol, nsteps_out, w):
        n2 = x0.shape[0]
        k = np.empty((_STAGES, n2))
        y1 = np.empty(n2)
        ynew = np.empty(n2)
        y = x0.copy()
        t = t0
        posneg = 1.0 if t1 - t0 >= 0.0 else -1.0
        hmax = abs(t1 - t0)
        rhs(par, off, y, k[0], w)
        dnf = 0.0
        dny = 0.0
        for i in range(n2):
            sk = atol + rtol * abs(y[i])
            dnf += (k[0, i] / sk) ** 2
            dny += (y[i] / sk) ** 2
        h = 1.0e-6 if dnf <= 1e-10 or dny <= 1e-10 else math.sqrt(dny / dnf) * 0.01
        h = min(h, hmax)
        h = abs(h) * posneg
        for i in range(n2):
            y1[i] = y[i] + h * k[0, i]
        rhs(par, off, y1, k[1], w)
        der2 = 0.0
        for i in range(n2):
            sk = atol + rtol * abs(y[i])
            der2 += ((k[1, i] - k[0, i]) / sk) ** 2
        der2 = math.sqrt(der2) / h
        der12 = max(abs(der2), math.sqrt(dnf))
        h1 = max(1.0e-6, abs(h) * 1.0e-3) if der12 <= 1e-15 else (0.01 / der12) ** (1.0 / 8.0)
        h = min(100.0 * abs(h), h1, hmax) * posneg
        reject = False
        last = False
        need_k0 = False
        nacc = 0
        while True:
            if (t + 1.01 * h - t1) * posneg > 0.0:
                h = t1 - t
                last = True
            for st in range(0 if need_k0 else 1, _STAGES):
                if st == 0:
                    src = y
                else:
                    for i in range(n2):
                        acc = 0.0
                        for j in range(st):
                            a = _A[st, j]
                            if a != 0.0:
                                acc += a * k[j, i]
                        y1[i] = y[i] + h * acc
                    src = y1
                rhs(par, off, src, k[st], w)
            need_k0 = False
            err = 0.0
            err2 = 0.0
            for i in range(n2):
                inc = 0.0
                for j in range(_STAGES):
                    bj = _B[j]
                    if bj != 0.0:
                        inc += bj * k[j, i]
                ynew[i] = y[i] + h * inc
                sk = atol + rtol * max(abs(y[i]), abs(ynew[i]))
                e3 = inc - _BHH1 * k[0, i] - _BHH2 * k[8, i] - _BHH3 * k[11, i]
                err2 += (e3 / sk) ** 2
                e5 = 0.0
                for j in range(_STAGES):
                    ej = _ER[j]
                    if ej != 0.0:
                        e5 += ej * k[j, i]
                err += (e5 / sk) ** 2
            deno = err + 0.01 * err2
            if deno <= 0.0:
                deno = 1.0
            err = abs(h) * err * math.sqrt(1.0 / (n2 * deno))
            fac11 = err**_EXPO1
            fac = max(_FACC2, min(_FACC1, fac11 / _SAFE))
            hnew = h / fac
            if err <= 1.0:
                nacc += 1
                need_k0 = True
                y[:] = ynew
                t = t + h
                if last:
                    nsteps_out[0] = nacc
                    return y
                if abs(hnew) > hmax:
                    hnew = posneg * hmax
                if reject:
                    hnew = posneg * min(abs(hnew), abs(h))
                reject = False
            else:
                hnew = h / _FACC1 if _SCIPY_C_DOP else h / min(_FACC1, fac11 / _SAFE)
                reject = True
                last = False
            h = hnew

    return integrate


REPEAT = 50


def _best(fn) -> float:
    best = math.inf
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> int:
    robot = biped_pin.ThreeLinkBiped()
    gait = biped_pin.default_gait()
    controller = biped_pin.FeedbackLinearization(robot, gait)
    orbit = biped_pin.ZeroDynamics(robot, gait).periodic_orbit()
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    opts = biped_pin.SimulationOptions(scuff_band=default_scuff_band(robot))
    P = compiled.walk_kernel_inputs(robot, controller, opts)
    plain, par, layout = P[8], P[9], P[10]
    if not plain:
        raise RuntimeError("the shipped gait should take the fast path")
    period = biped_pin.simulate(robot, controller, x0, 1).steps[0].period  # [s]
    t1 = 0.999 * period  # just before touchdown
    steps = np.zeros(1, dtype=np.int64)
    scratch = np.empty(layout[compiled.L_SCRATCH])
    Z = compiled._make_workspace(P)
    runs = {
        "the kernel": lambda: compiled._integrate_to(P, Z, 0.0, x0, t1)[1],
    }
    for name, rhs in (
        ("the port, the package's fast path", compiled._plain_closed_loop),
        ("the port, shapes compiled in", specialized(layout)),
    ):
        integrate = integrator(rhs)
        runs[name] = lambda f=integrate: f(
            par, layout, 0.0, x0, t1, opts.rtol, opts.atol, steps, scratch
        )
    ends = {name: run() for name, run in runs.items()}
    same = all(np.array_equal(end, ends["the kernel"]) for end in ends.values())
    times = {name: _best(run) for name, run in runs.items()}
    base = times["the kernel"]
    print(f"one step of the shipped gait ({steps[0]} integrator steps), best of {REPEAT}:")
    for name, seconds in times.items():
        print(f"  {name}: {seconds * 1e3:.3f} ms ({base / seconds:.2f}x the kernel)")
    print(f"end states bitwise the kernel's: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
