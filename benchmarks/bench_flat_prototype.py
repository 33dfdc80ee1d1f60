"""Design experiment for issue 10's batch target: the kernel's integrator on flat arrays.

Run: ``python benchmarks/bench_flat_prototype.py`` (compiles the prototype, about 20 s).

The compiled backend passes its robot, gait and scratch data as nested tuples of arrays. This
prototype packs the parameters of the common closed loop (the simulated robot is the
controller's model, coordinates (theta, outputs), no torque limit) into ONE float array with
an offset table and the scratch into ONE array, and runs the same DOP853 port (same
coefficients and step control, no watchers) over the shipped gait's first step. It prints
whether its end state is bitwise the kernel's ``_integrate_to`` and the two times side by side
(best of 50, same run). It is not part of the package: it measures what a flat-array kernel
would gain before anyone rewrites the kernels. Its integrator is a deliberate copy of the
kernel's ``_dop853`` loop (without the watchers) with the data access changed; the rewrite
replaces both.
"""

from __future__ import annotations

import math
import sys
import time

import numba as nb
import numpy as np

import biped_pin
from biped_pin.hzd.gait import default_scuff_band
from biped_pin.walking.backends import compiled

J = {"nogil": True, "error_model": "numpy", "cache": False}


def pack(P):
    """(flat parameters, offsets) of the kernels' parameter tuple P."""
    T, G, K = P[1], P[3], P[4]
    A, a0, mass, inertia, com = T[0], T[1], T[2], T[3], T[4]
    nbod, n = A.shape
    power = G[0]
    m, deg1 = power.shape
    parts = [
        A.ravel(),
        a0,
        mass,
        inertia,
        com.ravel(),
        np.array([T[10], T[11]]),
        power.ravel(),
        np.array([G[1], G[2], G[5], K[0], K[1]]),
        G[4],
        G[6].ravel(),
    ]
    off = np.zeros(len(parts) + 4, dtype=np.int64)
    o = 0
    for i, p_ in enumerate(parts):
        off[i] = o
        o += p_.size
    off[len(parts)] = nbod
    off[len(parts) + 1] = n
    off[len(parts) + 2] = m
    off[len(parts) + 3] = deg1
    return np.concatenate(parts), off


@nb.njit(**J, inline="always")
def rhs(par, off, x, dx, w):
    """dx/dt of the common closed loop, the kernel's arithmetic in the same order."""
    oA, oa0, om_, oI, ocom, og, opow, osc, oc, oH = (
        off[0],
        off[1],
        off[2],
        off[3],
        off[4],
        off[5],
        off[6],
        off[7],
        off[8],
        off[9],
    )
    nbod, n, m, deg1 = off[10], off[11], off[12], off[13]
    gravity = par[og]
    theta_plus = par[osc]
    inv_d = par[osc + 1]
    c0 = par[osc + 2]
    kp = par[osc + 3]
    kd = par[osc + 4]
    # Scratch layout in w: c, s, om (nbod each), D (n*n), h (n), J (2n), a, b (m), ddz (n).
    wc = 0
    ws = nbod
    wo = 2 * nbod
    wD = 3 * nbod
    wh = wD + n * n
    wJ = wh + n
    wa = wJ + 2 * n
    wb = wa + m
    wz = wb + m
    rate = 0.0
    th = 0.0
    for i in range(n):
        rate += par[oc + i] * x[n + i]
        th += par[oc + i] * x[i]
    s = (th + c0 - theta_plus) * inv_d
    for i in range(m):
        base = opow + i * deg1
        p = par[base]
        d = 0.0
        dd = 0.0
        for k in range(1, deg1):
            dd = dd * s + d
            d = d * s + p
            p = p * s + par[base + k]
        hv = p
        dhv = d
        ddhv = 2.0 * dd
        a = dhv * inv_d
        yi = -hv
        dyi = -a * rate
        for j in range(n):
            yi += par[oH + i * n + j] * x[j]
            dyi += par[oH + i * n + j] * x[n + j]
        w[wa + i] = a
        w[wb + i] = ddhv * (inv_d * inv_d * rate * rate) - kp * yi - kd * dyi
    for b in range(nbod):
        t_ = par[oa0 + b]
        wv = 0.0
        for i in range(n):
            t_ += par[oA + b * n + i] * x[i]
            wv += par[oA + b * n + i] * x[n + i]
        w[wc + b] = math.cos(t_)
        w[ws + b] = math.sin(t_)
        w[wo + b] = wv
    for i in range(n):
        w[wh + i] = 0.0
        for j in range(n):
            w[wD + i * n + j] = 0.0
    for k in range(nbod):
        mk = par[om_ + k]
        inert = par[oI + k]
        if mk != 0.0:
            drx = 0.0
            drz = 0.0
            for i in range(n):
                w[wJ + i] = 0.0
                w[wJ + n + i] = 0.0
            for b in range(nbod):
                vx = par[ocom + (k * nbod + b) * 2]
                vz = par[ocom + (k * nbod + b) * 2 + 1]
                if vx == 0.0 and vz == 0.0:
                    continue
                cb = w[wc + b]
                sb = w[ws + b]
                rx = cb * vx + sb * vz
                rz = -sb * vx + cb * vz
                for i in range(n):
                    aa = par[oA + b * n + i]
                    if aa != 0.0:
                        w[wJ + i] += rz * aa
                        w[wJ + n + i] -= rx * aa
                w2 = w[wo + b] * w[wo + b]
                drx -= rx * w2
                drz -= rz * w2
            for i in range(n):
                jx = w[wJ + i]
                jz = w[wJ + n + i]
                w[wh + i] += mk * (jx * drx + jz * (drz + gravity))
                for j in range(i, n):
                    w[wD + i * n + j] += mk * (jx * w[wJ + j] + jz * w[wJ + n + j])
        if inert != 0.0:
            for i in range(n):
                ai = par[oA + k * n + i]
                if ai != 0.0:
                    for j in range(i, n):
                        w[wD + i * n + j] += inert * ai * par[oA + k * n + j]
    for i in range(n):
        for j in range(i + 1, n):
            w[wD + j * n + i] = w[wD + i * n + j]
    num = 0.0
    den = 0.0
    for j in range(m):
        num += w[wD + 1 + j] * w[wb + j]
        den += w[wD + 1 + j] * w[wa + j]
    ddtheta = -(num + w[wh]) / (w[wD] + den)
    w[wz] = ddtheta
    for j in range(m):
        w[wz + 1 + j] = w[wa + j] * ddtheta + w[wb + j]
    for i in range(n):
        dx[i] = x[n + i]
        dx[n + i] = w[wz + i]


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


@nb.njit(**J)
def integrate(par, off, t0, x0, t1, rtol, atol, nsteps_out):
    """The kernel's DOP853 from (t0, x0) to t1 without watchers."""
    n2 = x0.shape[0]
    w = np.empty(512)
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
    par, off = pack(P)
    period = biped_pin.simulate(robot, controller, x0, 1).steps[0].period  # [s]
    t1 = 0.999 * period  # just before touchdown
    steps = np.zeros(1, dtype=np.int64)
    flat = integrate(par, off, 0.0, x0, t1, opts.rtol, opts.atol, steps)
    Z = compiled._make_workspace(P)
    _, kernel = compiled._integrate_to(P, Z, 0.0, x0, t1)
    same = np.array_equal(flat, kernel)
    t_flat = _best(lambda: integrate(par, off, 0.0, x0, t1, opts.rtol, opts.atol, steps))
    t_kernel = _best(lambda: compiled._integrate_to(P, Z, 0.0, x0, t1))
    print(
        f"one step of the shipped gait ({steps[0]} integrator steps): flat arrays "
        f"{t_flat * 1e3:.3f} ms, the kernel {t_kernel * 1e3:.3f} ms, ratio "
        f"{t_kernel / t_flat:.2f}x; end states bitwise the same: {same}"
    )
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
