"""The compiled backend: the whole hybrid walk in one Numba-compiled loop.

What the reference path (:mod:`biped_pin.walking.simulation`) does with Pinocchio, SciPy and
Python in every sample, this module does in machine code, step for step the same algorithm:

- the robot's stance dynamics and impact from :mod:`biped_pin.robot.planar_tree` (read from the
  robot's Pinocchio model at load time and checked against it there);
- the controller's closed loop (:class:`~biped_pin.FeedbackLinearization`, generic in the number
  of outputs, its torque limit, and model mismatch: the controller on its own model, the
  simulated robot on its own);
- a port of Hairer's DOP853 as SciPy's ``ode("dop853")`` runs it (same coefficients, initial
  step, error norm, step-size control with SciPy's factors, step limit), so both backends take
  the same steps to round-off;
- the watchers at every accepted step (touchdown crossing, falls, trips, the contact checks),
  touchdown located by Newton's method on re-integrations, the impact and the leg swap;
- the per-step figures (work, peak torque, friction ratio from every sample).

In the common case (the simulated robot is the controller's model, coordinates (theta, outputs),
no torque limit) the integrator's evaluations and the samples take
:mod:`~biped_pin.walking.backends.fast_path` instead, compiled per robot shape and called through
its address: the same figures to the last bit, walks 2.5-3x faster.

The kernels release the GIL: :func:`walk_batch` walks many starts in parallel threads. The first
use compiles the kernels (about 3 minutes on 2 cores) and caches them on disk (in the user's
cache directory, see :mod:`biped_pin._jit`); later processes load them in well under a second.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import _dop as _dop_module
from scipy.integrate._ivp import dop853_coefficients as _dop

from ..._jit import kernel
from ..._validation import as_state
from ...exceptions import ParameterError
from ...robot.impact import ImpactResult
from ...robot.planar_tree import (
    impact,
    planar_tree,
    stance_terms_ws,
    swing_state_ws,
    workspace,
)
from ..events import hermite_root, newton_update
from ..results import (
    RISING_FOOT_PENETRATION,
    STATUS_OF_FAILURE,
    BatchResult,
    Failure,
    WalkResult,
    WalkStatus,
    batch_tables,
    ended_walk,
    ending_of,
    impact_ending,
    make_step,
    walk_labels,
)
from .base import require_feedback_linearization
from .fast_path import (
    I_FN,
    I_FOOT_VZ,
    I_FOOT_X,
    I_FOOT_Z,
    I_FT,
    I_HIP_X,
    I_HIP_Z,
    I_SAT,
    L_SCRATCH,
    call_fast_path,
    fast_path_addresses,
    plain_inputs,
)

__all__ = [
    "NUMBA",
    "STATUS_CODES",
    "NumbaBackend",
    "compile_kernels",
    "walk_batch",
    "walk_kernel_inputs",
]

_JIT = {"nogil": True, "error_model": "numpy"}
_hermite_root = kernel(**_JIT, inline="always")(hermite_root)
_newton_update = kernel(**_JIT, inline="always")(newton_update)

# DOP853 (Hairer, Norsett and Wanner; SciPy's coefficient tables, as the Fortran code has them).
_STAGES = _dop.N_STAGES
_A = np.ascontiguousarray(_dop.A[:_STAGES, :_STAGES])
_B = np.ascontiguousarray(_dop.B)
_ER = np.ascontiguousarray(_dop.E5[:_STAGES])
# The 3rd-order error estimate's weights (Fortran's BHH1, BHH2, BHH3 on stages 1, 9 and 12).
_BHH1 = 0.244094488188976377952755905512
_BHH2 = 0.733846688281611857341361741547
_BHH3 = 0.220588235294117647058823529412e-01
# SciPy's ode("dop853") settings: safety 0.9, step ratio within [1/6, 1/0.3], beta 0.
_SAFE = 0.9
_FACC1 = 1.0 / 0.3
_FACC2 = 1.0 / 6.0
_EXPO1 = 1.0 / 8.0
# SciPy >= 1.15 runs ode("dop853") through a C translation of the Fortran code (an f2py module
# before that). Two details differ and both are followed here, so that the two backends take
# the same steps: the C code's rounding unit is the double epsilon (Fortran: 2.3e-16), and it
# divides a rejected step by 1/fac1 whatever the error (h * 0.3; Fortran:
# h / min(1/fac1, err^(1/8) / safe)).
_SCIPY_C_DOP = "f2py" not in (getattr(_dop_module, "__doc__", None) or "")
_UROUND = 2.220446049250313e-16 if _SCIPY_C_DOP else 2.3e-16
_NSTIFF = 1000  # stiffness test every this many accepted steps (the codes' default)
_STIFF_LIMIT = 6.1  # h |lambda| beyond this counts as stiff; 15 times in a row ends the run
_MAX_INTEGRATOR_STEPS = 200_000  # as the reference path (per integration)
_NEWTON_ITERATIONS = 30  # as the reference path
_CHUNKS_PER_THREAD = 4  # walk_batch's pieces of work per thread

# Outcomes of one walk (the kernels' status codes) and the failure codes behind them.
STATUS_CODES = {
    0: "completed",
    1: "fell",
    2: "stalled",
    3: "stance foot lifted",
    4: "stance foot slipped",
    5: "impact invalid",
    6: "integration failed",
    7: "time limit",
    8: "controller failed",  # not from the kernels (they run feedback linearization only)
}
# The failure codes of the reference path, as plain ints for the kernels.
F_NONE, F_HIP, F_LEAN, F_STANCE = (
    int(Failure.NONE),
    int(Failure.HIP),
    int(Failure.LEAN),
    int(Failure.STANCE),
)
F_ROCK, F_TRIP, F_LIFT, F_SLIP = (
    int(Failure.ROCK),
    int(Failure.TRIP),
    int(Failure.LIFT),
    int(Failure.SLIP),
)
F_INTEGRATOR, F_TIME_STEP, F_STALL = (
    int(Failure.INTEGRATOR),
    int(Failure.TIME_STEP),
    int(Failure.STALL),
)
F_IMPACT, F_TIME_WALK = int(Failure.IMPACT), int(Failure.TIME_WALK)
_STATUS_NAMES = tuple(STATUS_CODES.values())
_STATUS_OF = np.zeros(len(Failure), dtype=np.int64)
for _code, _status in STATUS_OF_FAILURE.items():
    _STATUS_OF[int(_code)] = _STATUS_NAMES.index(_status.value)

# Indices of the options vector.
(
    O_RTOL,
    O_ATOL,
    O_EVENT,
    O_STEP_TIME,
    O_MU,
    O_BAND_LO,
    O_BAND_HI,
    O_GROUND,
    O_HIP,
    O_LEAN,
    O_STANCE,
    O_FN,
    O_CHECKS,
    O_WALK_TIME,
    O_PHASE_GUARD,
    O_FULL,
) = range(16)
N_OPTIONS = 16
# Columns of the per-step table the kernel returns (then x_minus, x_plus, impulse, foot velocity
# and dqe_plus follow).
(
    S_FIRST,
    S_END,
    S_FOOT_X,
    S_PERIOD,
    S_LENGTH,
    S_SWING_H,
    S_DTHETA,
    S_WORK,
    S_PEAK,
    S_RATIO,
    S_TOUCHDOWN,
    S_IMPACT_OK,
) = range(12)
N_STEP_FIGURES = 12
# Columns of a sample: t, x (2n), then the reference path's info tuple (8 + 3m): I_* (fast_path).


# ------------------------------------------------------------------------------ the closed loop
@kernel(**_JIT, inline="always")
def _horner3(coeffs, s):
    """P(s), P'(s), P''(s) of a power series (highest degree first), as ``gait._horner3``."""
    p = coeffs[0]
    d = 0.0
    dd = 0.0
    for k in range(1, coeffs.shape[0]):
        dd = dd * s + d
        d = d * s + p
        p = p * s + coeffs[k]
    return p, d, 2.0 * dd


@kernel(**_JIT, inline="always")
def _surface(G, s, hv, dhv, ddhv):
    power = G[0]
    for i in range(power.shape[0]):
        hv[i], dhv[i], ddhv[i] = _horner3(power[i], s)


@kernel(**_JIT, inline="always")
def _control(Tc, G, K, x, ddq, u, W_):
    """The controller's closed loop on its own model: ddq and u; returns saturated.

    ``W_`` is the workspace: (D, h, W, w, planar ws, hv, dhv, ddhv, a, b, ddz, y, dy, rhs).
    """
    theta_plus, inv_d, c, c0, H0, Hinv, identity = G[1], G[2], G[4], G[5], G[6], G[7], G[8]
    kp, kd, u_max = K
    D, hq, Wm, wv, ws, hv, dhv, ddhv, a, b, ddz, y, dy, tmp = W_
    n = c.shape[0]
    m = H0.shape[0]
    q = x[:n]
    dq = x[n:]
    rate = 0.0
    th = 0.0
    for i in range(n):
        rate += c[i] * dq[i]
        th += c[i] * q[i]
    s = (th + c0 - theta_plus) * inv_d
    _surface(G, s, hv, dhv, ddhv)
    for i in range(m):
        a[i] = dhv[i] * inv_d
        yi = -hv[i]
        dyi = -a[i] * rate
        for j in range(n):
            yi += H0[i, j] * q[j]
            dyi += H0[i, j] * dq[j]
        y[i] = yi
        dy[i] = dyi
        b[i] = ddhv[i] * (inv_d * inv_d * rate * rate) - kp * yi - kd * dyi
    stance_terms_ws(Tc, q, dq, D, hq, Wm, wv, ws)
    if identity:
        Dz = D
        hz = hq
    else:
        Dz = Hinv.T @ D @ Hinv
        hz = Hinv.T @ hq
    num = 0.0
    den = 0.0
    for j in range(m):
        num += Dz[0, 1 + j] * b[j]
        den += Dz[0, 1 + j] * a[j]
    ddtheta = -(num + hz[0]) / (Dz[0, 0] + den)
    ddz[0] = ddtheta
    for j in range(m):
        ddz[1 + j] = a[j] * ddtheta + b[j]
    for i in range(m):
        acc = 0.0
        for j in range(n):
            acc += Dz[1 + i, j] * ddz[j]
        u[i] = acc + hz[1 + i]
    if identity:
        for i in range(n):
            ddq[i] = ddz[i]
    else:
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += Hinv[i, j] * ddz[j]
            ddq[i] = acc
    if u_max < math.inf:
        big = 0.0
        for i in range(m):
            big = max(big, abs(u[i]))
        if big > u_max:
            B = Tc[7]
            for i in range(m):
                u[i] = min(max(u[i], -u_max), u_max)
            for i in range(n):
                acc = -hq[i]
                for j in range(m):
                    acc += B[i, j] * u[j]
                tmp[i] = acc
            ddq[:] = np.linalg.solve(D, tmp)
            return True
    return False


@kernel(**_JIT, inline="always")
def _closed_loop(P, x, dx, u, W_, Wsim):
    """dx/dt of the simulated robot under the controller; returns saturated.

    With model mismatch (``same`` False) the controller computes u on its model and the
    simulated robot's dynamics move; ``Wsim`` then holds the simulated robot's D, h, W, w.
    """
    T, Tc, same, G, K = P[0], P[1], P[2], P[3], P[4]
    n = G[4].shape[0]
    ddq = dx[n:]
    sat = _control(Tc, G, K, x, ddq, u, W_)
    for i in range(n):
        dx[i] = x[n + i]
    if not same:
        D, hq, Wm, wv, ws = Wsim[0], Wsim[1], Wsim[2], Wsim[3], Wsim[4]
        stance_terms_ws(T, x[:n], x[n:], D, hq, Wm, wv, ws)
        B = T[7]
        rhs = Wsim[5]
        for i in range(n):
            acc = -hq[i]
            for j in range(u.shape[0]):
                acc += B[i, j] * u[j]
            rhs[i] = acc
        dx[n:] = np.linalg.solve(D, rhs)
    return sat


@kernel(**_JIT)
def _sample(P, x, row, dx, u, W_, Wsim, foot, wflat):
    """One sample: t is set by the caller; x and the reference path's info tuple into ``row``.

    The common closed loop takes the fast path (the same figures to the last bit).
    """
    if P[8]:
        call_fast_path(P[12], (P[9], P[10], x, row, dx, wflat))
        return
    T, same, G = P[0], P[2], P[3]
    theta_plus, delta, c, c0, H0 = G[1], G[3], G[4], G[5], G[6]
    n = c.shape[0]
    m = H0.shape[0]
    sat = _closed_loop(P, x, dx, u, W_, Wsim)
    if same:
        Wm, wv = W_[2], W_[3]
    else:
        Wm, wv = Wsim[2], Wsim[3]
    ft = wv[0]
    fn = wv[1]
    for j in range(n):
        ft += Wm[0, j] * dx[n + j]
        fn += Wm[1, j] * dx[n + j]
    swing_state_ws(T, x[:n], x[n:], foot, Wsim[4])
    base = 1 + 2 * n
    for i in range(2 * n):
        row[1 + i] = x[i]
    row[base + I_FOOT_X] = foot[0]
    row[base + I_FOOT_Z] = foot[1]
    row[base + I_HIP_Z] = foot[3]
    row[base + I_FT] = ft
    row[base + I_FN] = fn
    row[base + I_SAT] = 1.0 if sat else 0.0
    row[base + I_FOOT_VZ] = foot[2]
    row[base + I_HIP_X] = foot[4]
    th = 0.0
    rate = 0.0
    for i in range(n):
        th += c[i] * x[i]
        rate += c[i] * x[n + i]
    s = (th + c0 - theta_plus) / delta
    rate = rate / delta
    hv, dhv, ddhv = W_[5], W_[6], W_[7]
    _surface(G, s, hv, dhv, ddhv)
    for i in range(m):
        row[base + 8 + i] = u[i]
        yi = -hv[i]
        dyi = 0.0
        for j in range(n):
            yi += H0[i, j] * x[j]
            dyi += H0[i, j] * x[n + j]
        row[base + 8 + m + i] = yi
        row[base + 8 + 2 * m + i] = dyi - dhv[i] * rate


@kernel(**_JIT, inline="always")
def _phase(G, x):
    return _phase_at(_phase_terms(G), x)


@kernel(**_JIT, inline="always")
def _phase_terms(G):
    """(c, phase offset, theta+, delta theta) of the gait tuple: what the phase reads."""
    return G[4], G[5], G[1], G[3]


@kernel(**_JIT, inline="always")
def _phase_at(ph, x):
    """The phase at x from ph = (c, phase offset, theta+, delta theta)."""
    c, c0, theta_plus, delta = ph
    th = 0.0
    for i in range(c.shape[0]):
        th += c[i] * x[i]
    return (th + c0 - theta_plus) / delta


@kernel(**_JIT)
def _guard(P, x, foot, ws):
    """(guard value, its time derivative): positive before touchdown."""
    T, G, opts = P[0], P[3], P[5]
    c, delta = G[4], G[3]
    n = c.shape[0]
    if opts[O_PHASE_GUARD] != 0.0:
        rate = 0.0
        for i in range(n):
            rate += c[i] * x[n + i]
        return 1.0 - _phase(G, x), -rate / delta
    swing_state_ws(T, x[:n], x[n:], foot, ws)
    return foot[1], foot[2]


@kernel(**_JIT, inline="always")
def _armed(P, x, row):
    return _armed_at(P[5], _phase(P[3], x), x, row)


@kernel(**_JIT, inline="always")
def _armed_at(opts, s, x, row):
    """Whether a guard crossing at this sample (phase s) is a touchdown."""
    if opts[O_PHASE_GUARD] != 0.0:
        return True
    return row[1 + x.shape[0] + I_FOOT_X] > 0.0 and s > opts[O_BAND_HI]


@kernel(**_JIT)
def _failure(P, x, row):
    """(failure code, its figure) of a sample, as ``_StepRunner.failure``."""
    return _failure_at(P[5], P[6], P[7], _phase(P[3], x), x, row)


@kernel(**_JIT, inline="always")
def _failure_at(opts, lean, lean0, s, x, row):
    """:func:`_failure` with its inputs unpacked (s: the sample's phase)."""
    n2 = x.shape[0]
    n = n2 // 2
    base = 1 + n2
    foot_z = row[base + I_FOOT_Z]
    hip_z = row[base + I_HIP_Z]
    ft = row[base + I_FT]
    fn = row[base + I_FN]
    foot_vz = row[base + I_FOOT_VZ]
    hip_x = row[base + I_HIP_X]
    tilt = lean0
    for i in range(n):
        tilt += lean[i] * x[i]
    stance_angle = math.atan2(hip_x, hip_z)
    if hip_z < opts[O_HIP]:
        return F_HIP, hip_z
    if abs(tilt) > opts[O_LEAN]:
        return F_LEAN, tilt
    if abs(stance_angle) > opts[O_STANCE]:
        return F_STANCE, stance_angle
    foot_guard = opts[O_PHASE_GUARD] == 0.0
    if foot_guard and s < 0.0 and foot_z < -opts[O_GROUND]:
        return F_ROCK, s
    rising_out = foot_vz > 0.0 and foot_z > -RISING_FOOT_PENETRATION
    if foot_guard and s < opts[O_BAND_LO] and foot_z < -opts[O_GROUND] and not rising_out:
        return F_TRIP, s
    if opts[O_CHECKS] == 0.0:
        return F_NONE, 0.0
    if fn < opts[O_FN]:
        return F_LIFT, fn
    if abs(ft) > opts[O_MU] * fn:
        return F_SLIP, abs(ft) / fn
    return F_NONE, 0.0


# ------------------------------------------------------------------------------ DOP853
@kernel(**_JIT)
def _rhs(P, x, out, W_, Wsim, u, wflat):
    """dx/dt of the closed loop into out, by the fast path where it applies."""
    if P[8]:
        call_fast_path(P[11], (P[9], P[10], x, out, wflat))
    else:
        _closed_loop(P, x, out, u, W_, Wsim)


@kernel(**_JIT)
def _grow(buf, count):
    if count < buf.shape[0]:
        return buf
    bigger = np.empty((2 * buf.shape[0], buf.shape[1]))
    bigger[: buf.shape[0]] = buf
    return bigger


@kernel(**_JIT)
def _dop853(P, Z, t0, x0, t1, watch, rec, nrec, have_prev, prev_g):
    """Integrate from (t0, x0) to t1 as SciPy's ode("dop853") does.

    With ``watch`` every accepted step (and the start) is sampled into ``rec`` and checked:
    a touchdown crossing or a failure stops the integration there.

    Returns ``(flag, t, x, rec, nrec, code, figure, have_prev, prev_g)`` with flag 0: reached
    t1; 1: guard crossed between the last recorded sample and (t, x); 2: failure ``code``;
    -1: the integrator failed at t.
    """
    opts = P[5]
    rtol, atol = opts[O_RTOL], opts[O_ATOL]
    W_, Wsim, u, foot, k, y1 = Z[0], Z[1], Z[2], Z[3], Z[4], Z[5]
    dx = Z[6]
    plain, par, lay, address, wflat = P[8], P[9], P[10], P[11], Z[7]
    # What the fast path's watcher reads, taken out of the tuples once (outside the loop).
    lean, lean0, sample, ph = P[6], P[7], P[12], _phase_terms(P[3])
    n2 = x0.shape[0]
    y = x0.copy()
    t = t0
    posneg = 1.0 if t1 - t0 >= 0.0 else -1.0
    hmax = abs(t1 - t0)
    _rhs(P, y, k[0], W_, Wsim, u, wflat)
    # Initial step (HINIT, order 8).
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
    _rhs(P, y1, k[1], W_, Wsim, u, wflat)
    der2 = 0.0
    for i in range(n2):
        sk = atol + rtol * abs(y[i])
        der2 += ((k[1, i] - k[0, i]) / sk) ** 2
    der2 = math.sqrt(der2) / h
    der12 = max(abs(der2), math.sqrt(dnf))
    h1 = max(1.0e-6, abs(h) * 1.0e-3) if der12 <= 1e-15 else (0.01 / der12) ** (1.0 / 8.0)
    h = min(100.0 * abs(h), h1, hmax) * posneg

    facold = 1.0e-4
    reject = False
    last = False
    nstep = 0
    naccept = 0
    iasti = 0
    nonsti = 0
    hlamb = 0.0
    need_k0 = False
    ynew = np.empty(n2)
    pending = watch  # a sample to take and check: the start, then each accepted step's end
    finished = False
    while True:
        if pending:
            pending = False
            if plain:
                flag, nrec, rec, code, fig, have_prev, prev_g = _watch_plain(
                    opts,
                    lean,
                    lean0,
                    ph,
                    par,
                    lay,
                    sample,
                    t,
                    y,
                    rec,
                    nrec,
                    have_prev,
                    prev_g,
                    dx,
                    wflat,
                )
            else:
                flag, nrec, rec, code, fig, have_prev, prev_g = _watch(
                    P, t, y, rec, nrec, have_prev, prev_g, dx, u, W_, Wsim, foot, wflat
                )
            if flag != 0:
                return flag, t, y, rec, nrec, code, fig, have_prev, prev_g
            if naccept > 0:
                # The sample evaluated f(y) (the same closed loop, so the same bits): it is the
                # next step's first stage.
                k[0, :] = dx
                need_k0 = False
        if finished:
            return 0, t, y, rec, nrec, F_NONE, 0.0, have_prev, prev_g
        if nstep > _MAX_INTEGRATOR_STEPS:
            return -1, t, y, rec, nrec, F_INTEGRATOR, 0.0, have_prev, prev_g
        if 0.1 * abs(h) <= abs(t) * _UROUND:
            return -1, t, y, rec, nrec, F_INTEGRATOR, 0.0, have_prev, prev_g
        if (t + 1.01 * h - t1) * posneg > 0.0:
            h = t1 - t
            last = True
        nstep += 1
        # One call site of the (inlined) closed loop for every stage: the first stage of a step
        # after an accepted one (f at the new state, FSAL) is evaluated here, not at acceptance.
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
            if plain:
                call_fast_path(address, (par, lay, src, k[st], wflat))
            else:
                _closed_loop(P, src, k[st], u, W_, Wsim)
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
            facold = max(err, 1.0e-4)
            naccept += 1
            need_k0 = True  # the next step's first stage, f(ynew), at its start
            if naccept % _NSTIFF == 0 or iasti > 0:  # stiffness detection (needs f(ynew) now)
                _rhs(P, ynew, k[0], W_, Wsim, u, wflat)
                need_k0 = False
                stnum = 0.0
                stden = 0.0
                for i in range(n2):
                    stnum += (k[0, i] - k[11, i]) ** 2
                    stden += (ynew[i] - y1[i]) ** 2
                if stden > 0.0:
                    hlamb = abs(h) * math.sqrt(stnum / stden)
                if hlamb > _STIFF_LIMIT:
                    nonsti = 0
                    iasti += 1
                    if iasti == 15:
                        return -1, t, y, rec, nrec, F_INTEGRATOR, 0.0, have_prev, prev_g
                else:
                    nonsti += 1
                    if nonsti == 6:
                        iasti = 0
            y[:] = ynew
            t = t + h
            pending = watch  # sampled (and maybe stopped) at the loop's top, before anything else
            finished = last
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
    return 0, t, y, rec, nrec, F_NONE, facold, have_prev, prev_g  # unreachable


@kernel(**_JIT)
def _watch(P, t, y, rec, nrec, have_prev, prev_g, dx, u, W_, Wsim, foot, wflat):
    """The reference path's ``solout``: crossing first, then failures, then record."""
    rec = _grow(rec, nrec)
    row = rec[nrec]
    row[0] = t
    _sample(P, y, row, dx, u, W_, Wsim, foot, wflat)
    return _watched(P[5], P[6], P[7], _phase(P[3], y), y, rec, nrec, have_prev, prev_g)


@kernel(**_JIT)
def _watch_plain(
    opts, lean, lean0, ph, par, lay, address, t, y, rec, nrec, have_prev, prev_g, dx, w
):
    """:func:`_watch` on the fast path: the same outcome, without the parameter tuple.

    A call that takes the kernels' parameter tuple costs more than the fast path's sample
    itself; this one takes only what the sample and its checks read.
    """
    rec = _grow(rec, nrec)
    row = rec[nrec]
    row[0] = t
    call_fast_path(address, (par, lay, y, row, dx, w))
    return _watched(opts, lean, lean0, _phase_at(ph, y), y, rec, nrec, have_prev, prev_g)


@kernel(**_JIT, inline="always")
def _watched(opts, lean, lean0, s, y, rec, nrec, have_prev, prev_g):
    """The watcher's decision on the sample in ``rec[nrec]`` (s: its phase)."""
    row = rec[nrec]
    n2 = y.shape[0]
    g_now = 1.0 - s if opts[O_PHASE_GUARD] != 0.0 else row[1 + n2 + I_FOOT_Z]
    if have_prev and prev_g > 0.0 >= g_now and _armed_at(opts, s, y, row):
        return 1, nrec, rec, F_NONE, 0.0, have_prev, prev_g  # row nrec is scratch
    code, fig = _failure_at(opts, lean, lean0, s, y, row)
    if code != F_NONE:
        return 2, nrec + 1, rec, code, fig, have_prev, prev_g
    return 0, nrec + 1, rec, F_NONE, 0.0, True, g_now


@kernel(**_JIT)
def _integrate_to(P, Z, ta, xa, t):
    if t == ta:
        return True, xa.copy()
    dummy = np.empty((1, 1))
    flag, _, x, _, _, _, _, _, _ = _dop853(P, Z, ta, xa, t, False, dummy, 0, False, 0.0)
    return flag == 0, x


@kernel(**_JIT)
def _locate(P, Z, ta, xa, tb, xb):
    """Touchdown in (ta, tb]: Newton with re-integration from (ta, xa); (ok, t, x).

    As the reference path's ``locate``: started at the guard's Hermite root, stopped when the
    next update is within the event tolerance.
    """
    foot, ws = Z[3], Z[1][4]  # the simulated robot's scratch
    tol = P[5][O_EVENT]
    ga, ra = _guard(P, xa, foot, ws)
    gb, rb = _guard(P, xb, foot, ws)
    lo = ta
    hi = tb
    t = ta + (tb - ta) * _hermite_root(ga, ra, gb, rb, tb - ta)
    ok, x = _integrate_to(P, Z, ta, xa, t)
    if not ok:
        return False, t, x
    for _ in range(_NEWTON_ITERATIONS):
        g, rate = _guard(P, x, foot, ws)
        t, lo, hi, done = _newton_update(t, g, rate, lo, hi, ta, tol)
        if done:
            break
        ok, x = _integrate_to(P, Z, ta, xa, t)
        if not ok:
            return False, t, x
        if hi - lo <= tol:
            break
    return True, t, x


@kernel(**_JIT)
def _run_phase(P, Z, t0, x0, rec):
    """One continuous phase (``_StepRunner.run``): (kind, code, figure, t, x, rec, nrec).

    kind 1: touchdown at (t, x), its sample the last row of rec; kind 2: failure.
    """
    opts = P[5]
    walk_ends = opts[O_WALK_TIME] < t0 + opts[O_STEP_TIME]
    t_limit = min(t0 + opts[O_STEP_TIME], opts[O_WALK_TIME])
    nrec = 0
    t_start = t0
    x_start = x0.copy()
    have_prev = False
    prev_g = 0.0
    while True:
        flag, t, x, rec, nrec, code, fig, have_prev, prev_g = _dop853(
            P, Z, t_start, x_start, t_limit, True, rec, nrec, have_prev, prev_g
        )
        if flag == 0:
            if walk_ends:
                return 2, F_TIME_WALK, 0.0, t_limit, x, rec, nrec
            return 2, F_STALL, 0.0, t_limit, x, rec, nrec
        if flag == -1:
            return 2, F_INTEGRATOR, 0.0, t, x, rec, nrec
        if flag == 2:
            return 2, code, fig, t, x, rec, nrec
        ta = rec[nrec - 1, 0]
        xa = rec[nrec - 1, 1 : 1 + x.shape[0]].copy()
        tb, xb = t, x
        ok, t_event, x_event = _locate(P, Z, ta, xa, tb, xb)
        if not ok:
            return 2, F_INTEGRATOR, 0.0, t_event, x_event, rec, nrec
        rec = _grow(rec, nrec)
        row = rec[nrec]
        row[0] = t_event
        _sample(P, x_event, row, Z[6], Z[2], Z[0], Z[1], Z[3], Z[7])
        if _armed(P, x_event, row):
            code, fig = _failure(P, x_event, row)
            nrec += 1
            if code != F_NONE:
                return 2, code, fig, t_event, x_event, rec, nrec
            return 1, F_NONE, 0.0, t_event, x_event, rec, nrec
        # Not a touchdown (legs crossing, or behind the stance foot): go on from the sample
        # after the zero; the guard must be crossed from above again.
        have_prev = False
        t_start = tb
        x_start = xb


@kernel(**_JIT)
def _step_figures(P, rec, nrec, figs):
    """Work, peak torque and worst friction ratio from every sample (``record`` in simulate)."""
    B = P[0][7]
    n, m = B.shape
    base = 1 + 2 * n
    work = 0.0
    peak = 0.0
    worst = -math.inf
    prev_p = 0.0
    for r in range(nrec):
        row = rec[r]
        pw = 0.0
        for i in range(m):
            ui = row[base + 8 + i]
            rate = 0.0
            for j in range(n):
                rate += row[1 + n + j] * B[j, i]
            pw += abs(ui * rate)
            peak = max(peak, abs(ui))
        if r > 0:
            work += (row[0] - rec[r - 1, 0]) * (pw + prev_p) / 2.0
        prev_p = pw
        fn = row[base + I_FN]
        ratio = abs(row[base + I_FT]) / fn if fn > 0 else math.inf
        worst = max(worst, ratio)
    figs[S_WORK] = work if nrec > 1 else 0.0
    figs[S_PEAK] = peak if nrec > 0 else math.nan
    figs[S_RATIO] = worst if nrec > 0 else math.nan


@kernel(**_JIT)
def _make_workspace(P):
    T = P[0]
    nbod, n = T[0].shape
    m = T[7].shape[1]
    Wc = (
        np.empty((n, n)),
        np.empty(n),
        np.empty((2, n)),
        np.empty(2),
        workspace(P[1][0].shape[0], n),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(n),
        np.empty(m),
        np.empty(m),
        np.empty(n),
    )
    Wsim = (
        np.empty((n, n)),
        np.empty(n),
        np.empty((2, n)),
        np.empty(2),
        workspace(nbod, n),
        np.empty(n),
    )
    return (
        Wc,
        Wsim,
        np.empty(m),
        np.empty(5),
        np.empty((_STAGES, 2 * n)),
        np.empty(2 * n),
        np.empty(2 * n),
        np.empty(P[10][L_SCRATCH]),
    )


@kernel(**_JIT)
def walk_kernel(P, x0, t0, foot_x0, k0, steps, samples, nsamples):
    """Walk ``steps`` steps from the post-impact state x0 at time t0 (step numbers from k0).

    Returns ``(status, code, figure, failed_step, failed_time, table, n_steps, samples,
    nsamples)``: the per-step table (see the S_ columns, then x_minus, x_plus, impulse, new swing
    foot velocity, dqe_plus) and every recorded sample (all with ``O_FULL``, else each step's
    first and last).
    """
    T, opts = P[0], P[5]
    n = T[0].shape[1]
    n2 = 2 * n
    m = T[7].shape[1]
    width = 1 + n2 + 8 + 3 * m
    Z = _make_workspace(P)
    rec = np.empty((256, width))
    ncol = N_STEP_FIGURES + 4 * n + 4 + n + 2
    table = np.full((steps, ncol), np.nan)
    x = x0.copy()
    foot_x = foot_x0
    t = t0
    full = opts[O_FULL] != 0.0
    for k in range(steps):
        figs = table[k]
        if t >= opts[O_WALK_TIME]:
            return 7, F_TIME_STEP, 0.0, k0 + k, t, table, k, samples, nsamples
        figs[S_FOOT_X] = foot_x
        figs[S_TOUCHDOWN] = 0.0
        figs[S_IMPACT_OK] = 0.0
        row = rec[0]
        row[0] = t
        _sample(P, x, row, Z[6], Z[2], Z[0], Z[1], Z[3], Z[7])
        code, fig = _failure(P, x, row)
        x_end = x
        if code != F_NONE:
            nrec = 1
            kind = 2
            t_end = t
        else:
            kind, code, fig, t_end, x_end, rec, nrec = _run_phase(P, Z, t, x, rec)
            if kind == 2 and nrec == 0:
                row = rec[0]
                row[0] = t
                _sample(P, x, row, Z[6], Z[2], Z[0], Z[1], Z[3], Z[7])
                nrec = 1
        _step_figures(P, rec, nrec, figs)
        # Into the walk's record: every sample, or the step's ends.
        first = nsamples
        if full or nrec <= 2:
            for r in range(nrec):
                samples = _grow(samples, nsamples)
                samples[nsamples] = rec[r]
                nsamples += 1
        else:
            for r in (0, nrec - 1):
                samples = _grow(samples, nsamples)
                samples[nsamples] = rec[r]
                nsamples += 1
        figs[S_FIRST] = first
        figs[S_END] = nsamples
        if kind == 2:
            return _STATUS_OF[code], code, fig, k0 + k, t_end, table, k + 1, samples, nsamples
        ev = rec[nrec - 1]
        x_minus = x_end
        x_plus, impulse, foot_v, dqe_plus = impact(T, x_minus)
        base = 1 + n2
        figs[S_PERIOD] = t_end - t
        figs[S_LENGTH] = ev[base + I_FOOT_X]
        figs[S_SWING_H] = ev[base + I_FOOT_Z]
        c = P[3][4]
        rate = 0.0
        for i in range(n):
            rate += c[i] * x_minus[n + i]
        figs[S_DTHETA] = rate
        figs[S_TOUCHDOWN] = 1.0
        o = N_STEP_FIGURES
        figs[o : o + n2] = x_minus
        figs[o + n2 : o + 2 * n2] = x_plus
        figs[o + 2 * n2 : o + 2 * n2 + 2] = impulse
        figs[o + 2 * n2 + 2 : o + 2 * n2 + 4] = foot_v
        figs[o + 2 * n2 + 4 : o + 2 * n2 + 4 + n + 2] = dqe_plus
        fn, ft = impulse[1], impulse[0]
        valid = fn > 0 and abs(ft) <= opts[O_MU] * fn and foot_v[1] >= 0.0
        figs[S_IMPACT_OK] = 1.0 if valid else 0.0
        if opts[O_CHECKS] != 0.0 and not valid:
            return 5, F_IMPACT, 0.0, k0 + k, t_end, table, k + 1, samples, nsamples
        foot_x += ev[base + I_FOOT_X]
        t = t_end
        x = x_plus
    return 0, F_NONE, 0.0, -1, t, table, steps, samples, nsamples


@kernel(**_JIT)
def _walk_many(P, X0, steps, statuses, tables, counts, finals):
    """Walks from each row of X0 (touchdowns recorded only); outputs per walk."""
    width = 1 + X0.shape[1] + 8 + 3 * P[0][7].shape[1]
    for i in range(X0.shape[0]):
        samples = np.empty((2, width))
        status, code, fig, fk, ft, table, k, samples, _ns = walk_kernel(
            P, X0[i], 0.0, 0.0, 0, steps, samples, 0
        )
        statuses[i, 0] = status
        statuses[i, 1] = code
        statuses[i, 2] = fk
        finals[i, 0] = fig
        finals[i, 1] = ft
        tables[i] = table
        counts[i] = k


# ------------------------------------------------------------------------------ Python side
def walk_kernel_inputs(biped, controller, opts, addresses: bool = True) -> tuple:
    """The kernels' parameter tuple for a robot, its controller and resolved options.

    It holds the addresses of the fast path's compiled functions: valid in this process only
    (build it where the kernels run, never pickle it to another process). With
    ``addresses=False`` they are 0 and nothing is compiled for them.
    """
    tree = planar_tree(biped)
    design = planar_tree(controller.biped)
    gait = controller.gait
    omap = gait.outputs
    power = np.array(gait.power_series, dtype=float)
    G = (
        np.ascontiguousarray(power),
        float(gait.theta_plus),
        float(1.0 / gait.delta_theta),
        float(gait.delta_theta),
        np.ascontiguousarray(np.array(omap.c, dtype=float)),
        float(omap.phase_offset),
        np.ascontiguousarray(np.array(omap.H0, dtype=float)),
        np.ascontiguousarray(np.array(omap.Hinv, dtype=float)),
        bool(controller.outputs_are_coordinates),
    )
    kp_eff, kd_eff = controller.effective_gains
    K = (
        float(kp_eff),
        float(kd_eff),
        math.inf if controller.u_max is None else float(controller.u_max),
    )
    band = opts.scuff_band
    hip = opts.min_hip_height * float(biped.hip_position(biped.standing_configuration())[1])
    vector = np.zeros(N_OPTIONS)
    vector[O_RTOL] = opts.rtol
    vector[O_ATOL] = opts.atol
    vector[O_EVENT] = opts.event_tolerance
    vector[O_STEP_TIME] = opts.max_step_duration
    vector[O_MU] = opts.mu
    vector[O_BAND_LO], vector[O_BAND_HI] = band
    vector[O_GROUND] = opts.ground_tolerance
    vector[O_HIP] = hip
    vector[O_LEAN] = opts.max_torso_lean
    vector[O_STANCE] = opts.max_stance_angle
    vector[O_FN] = opts.min_normal_force
    vector[O_CHECKS] = 1.0 if opts.contact_checks else 0.0
    vector[O_WALK_TIME] = opts.max_walk_duration
    vector[O_PHASE_GUARD] = 1.0 if opts.guard == "phase" else 0.0
    vector[O_FULL] = 1.0 if opts.record == "full" else 0.0
    same = controller.biped is biped
    plain, par, layout = plain_inputs(design.arrays, G, K, same)
    # The fast path compiled for this robot's shape (a C callback, cached like the kernels).
    stage, sample = fast_path_addresses(par, layout) if plain and addresses else (0, 0)
    return (
        tree.arrays,
        design.arrays,
        bool(same),
        G,
        K,
        vector,
        np.ascontiguousarray(tree.lean),
        float(tree.lean_offset),
        plain,
        par,
        layout,
        stage,
        sample,
    )


def compile_kernels(biped, controller, opts) -> None:
    """Compile (or load from the disk cache) the kernels for these argument types."""
    P = walk_kernel_inputs(biped, controller, opts)
    n = biped.nq
    width = 1 + 2 * n + 8 + 3 * biped.nu
    x0 = np.zeros(2 * n)
    walk_kernel(P, x0, 0.0, 0.0, 0, 1, np.empty((2, width)), 0)


def walk_batch(
    biped, controller, starts: np.ndarray, steps: int, opts, threads: int | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Walk each row of ``starts`` in parallel threads (the kernels release the GIL).

    Returns ``(statuses (N, 3): status code, failure code and the step that ended the walk;
    tables (N, steps, columns); counts (N,): steps recorded; finals (N, 2): failure figure and
    end time)``.
    """
    X0 = np.ascontiguousarray(np.asarray(starts, dtype=float))
    if X0.ndim != 2 or X0.shape[1] != 2 * biped.nq:
        raise ParameterError(f"starts must have shape (N, {2 * biped.nq}), got {X0.shape}")
    P = walk_kernel_inputs(biped, controller, opts)
    n = biped.nq
    N = X0.shape[0]
    ncol = N_STEP_FIGURES + 4 * n + 4 + n + 2
    statuses = np.zeros((N, 3), dtype=np.int64)
    tables = np.full((N, steps, ncol), np.nan)
    counts = np.zeros(N, dtype=np.int64)
    finals = np.zeros((N, 2))
    count = threads if threads is not None else (os.cpu_count() or 1)
    count = max(1, min(int(count), N))
    if count == 1 or N < 2:
        _walk_many(P, X0, steps, statuses, tables, counts, finals)
        return statuses, tables, counts, finals
    # More chunks than threads, handed out as threads free up: walks differ in length (a fall
    # ends one early), and equal halves left one thread idle at the end.
    pieces = min(N, count * _CHUNKS_PER_THREAD)
    bounds = np.linspace(0, N, pieces + 1).astype(int)

    def chunk(i: int) -> None:
        lo, hi = bounds[i], bounds[i + 1]
        _walk_many(
            P, X0[lo:hi], steps, statuses[lo:hi], tables[lo:hi], counts[lo:hi], finals[lo:hi]
        )

    with ThreadPoolExecutor(max_workers=count) as pool:
        list(pool.map(chunk, range(pieces)))
    return statuses, tables, counts, finals


def _status_code_check() -> None:
    """The kernels' status numbers name the reference path's statuses."""
    for name in STATUS_CODES.values():
        WalkStatus(name)


_status_code_check()


def simulate_compiled(biped, controller, x0, steps, opts, perturbation) -> WalkResult:
    """:func:`~biped_pin.simulate` on the compiled backend (arguments already validated)."""
    P = walk_kernel_inputs(biped, controller, opts)
    n, m = biped.nq, biped.nu
    n2 = 2 * n
    width = 1 + n2 + 8 + 3 * m
    done = []
    samples = np.empty((64, width))
    nsamples = 0
    t0, foot_x, x = 0.0, 0.0, np.array(x0, dtype=float)
    # Without a perturbation the whole walk is one kernel call; with one, a call per step.
    chunk = steps if perturbation is None else 1
    k = 0
    while k < steps:
        count = min(chunk, steps - k)
        status, code, fig, fk, ft, table, taken, samples, nsamples = walk_kernel(
            P, x, t0, foot_x, k, count, samples, nsamples
        )
        for j in range(taken):
            done.append(_table_step(table[j], k + j, samples, n, m))
        if status != 0:
            if code == F_IMPACT:
                last = done[-1]
                ending = impact_ending(last.impact, ft, opts)
                done[-1] = _replace_plus(last)
            else:
                ending = ending_of(code, fig, ft, opts)
            return ended_walk(done, ending, int(fk), opts, biped, controller)
        k += count
        last = done[-1]
        t0 = float(last.t[-1])
        foot_x = last.stance_foot_x + last.step_length
        x = last.x_plus
        if perturbation is not None and k < steps:
            x = as_state(perturbation(k - 1, x.copy()), n, "perturbed state")
    return WalkResult(
        status=WalkStatus.COMPLETED,
        message=f"walked {steps} step{'s' if steps != 1 else ''}",
        steps=done,
        failed_step=None,
        failed_time=None,
        options=opts,
        **walk_labels(biped, controller),
    )


def _replace_plus(step):
    return replace(step, x_plus=None)


def _table_step(figs: np.ndarray, index: int, samples: np.ndarray, n: int, m: int):
    """A :class:`~biped_pin.walking.simulation.Step` from a row of the kernel's step table."""
    n2 = 2 * n
    rows = samples[int(figs[S_FIRST]) : int(figs[S_END])]
    t = rows[:, 0].copy()
    x = rows[:, 1 : 1 + n2].copy()
    info = rows[:, 1 + n2 :].copy()
    extra = {}
    if figs[S_TOUCHDOWN] != 0.0:
        o = N_STEP_FIGURES
        x_minus = figs[o : o + n2].copy()
        x_plus = figs[o + n2 : o + 2 * n2].copy()
        impact_result = ImpactResult(
            x_minus=x_minus.copy(),
            x_plus=x_plus,
            impulse=figs[o + 2 * n2 : o + 2 * n2 + 2].copy(),
            swing_foot_velocity=figs[o + 2 * n2 + 2 : o + 2 * n2 + 4].copy(),
            dqe_plus=figs[o + 2 * n2 + 4 : o + 2 * n2 + 4 + n + 2].copy(),
        )
        extra = {
            "period": float(figs[S_PERIOD]),
            "x_minus": x_minus,
            "x_plus": x_plus.copy(),
            "impact": impact_result,
            "step_length": float(figs[S_LENGTH]),
            "swing_height_at_touchdown": float(figs[S_SWING_H]),
            "dtheta_minus": float(figs[S_DTHETA]),
        }
    figures = (float(figs[S_WORK]), float(figs[S_PEAK]), float(figs[S_RATIO]))
    return make_step(index, t, x, info, m, float(figs[S_FOOT_X]), figures, extra)


def _batch_result(biped, opts, steps: int, raw: tuple, name: str) -> BatchResult:
    """The :class:`BatchResult` of :func:`walk_batch`'s tables (their one decoder)."""
    codes, tables, counts, finals = raw
    n = biped.nq
    n2 = 2 * n
    N = tables.shape[0]
    out = batch_tables(N, steps, n2)
    completed = np.zeros(N, dtype=int)
    end_time = np.full(N, np.nan)
    statuses: list[WalkStatus] = []
    messages: list[str] = []
    o = N_STEP_FIGURES
    for i in range(N):
        taken = int(counts[i])
        table = tables[i, :taken]
        done = table[:, S_TOUCHDOWN] != 0.0
        if opts.contact_checks:
            done &= table[:, S_IMPACT_OK] != 0.0
        k = int(done.sum())
        completed[i] = k
        out["x_minus"][i, :k] = table[:k, o : o + n2]
        out["x_plus"][i, :k] = table[:k, o + n2 : o + 2 * n2]
        out["dtheta_minus"][i, :k] = table[:k, S_DTHETA]
        out["period"][i, :k] = table[:k, S_PERIOD]
        out["step_length"][i, :k] = table[:k, S_LENGTH]
        status, code = int(codes[i, 0]), int(codes[i, 1])
        end_time[i] = finals[i, 1]
        if status == 0:
            statuses.append(WalkStatus.COMPLETED)
            messages.append(f"walked {steps} step{'s' if steps != 1 else ''}")
            continue
        if code == int(Failure.IMPACT):
            ending = impact_ending(_table_impact(table[taken - 1], n), finals[i, 1], opts)
        else:
            ending = ending_of(code, finals[i, 0], finals[i, 1], opts)
        failed_step = int(codes[i, 2])
        statuses.append(ending.status)
        messages.append(
            f"{ending.status.value} at step {failed_step}, t = {ending.t:.4f} s: {ending.reason}"
        )
    return BatchResult(
        tuple(statuses), tuple(messages), completed, **out, end_time=end_time, backend=name
    )


def _table_impact(figs: np.ndarray, n: int) -> ImpactResult:
    """The impact of a row of the kernels' step table."""
    o, n2 = N_STEP_FIGURES, 2 * n
    return ImpactResult(
        x_minus=figs[o : o + n2].copy(),
        x_plus=figs[o + n2 : o + 2 * n2].copy(),
        impulse=figs[o + 2 * n2 : o + 2 * n2 + 2].copy(),
        swing_foot_velocity=figs[o + 2 * n2 + 2 : o + 2 * n2 + 4].copy(),
        dqe_plus=figs[o + 2 * n2 + 4 : o + 2 * n2 + 4 + n + 2].copy(),
    )


@kernel(nogil=True)
def _control_kernel(P, x, dx, u, W) -> None:  # pragma: no cover - compiled
    """The compiled controller from Python: u [N m] into ``u`` at state ``x``."""
    _closed_loop(P, x, dx, u, W[0], W[1])


@dataclass(frozen=True)
class NumbaBackend:
    """The whole hybrid closed loop compiled (see :mod:`biped_pin.walking.backends`).

    Attributes:
        name: ``"numba"``.
        description: one line on what it is.
        parallel: True (batches in parallel threads).
    """

    name: str = "numba"
    description: str = "the whole closed loop compiled (numba), batches in parallel threads"
    parallel: bool = True

    def check(self, biped, controller, options) -> None:
        """Feedback linearization on flat ground only (ParameterError otherwise)."""
        require_feedback_linearization(self.name, controller)
        if not options.terrain.flat:
            raise ParameterError(
                f"the {self.name} backend walks on flat ground only, not on "
                f"{options.terrain.describe()} (use backend='pinocchio')"
            )

    def walk(self, biped, controller, x0, steps, options, perturbation) -> WalkResult:
        """The walk in one kernel call (a call per step with a perturbation)."""
        return simulate_compiled(biped, controller, x0, steps, options, perturbation)

    def walk_batch(self, biped, controller, starts, steps, options, threads) -> BatchResult:
        """The walks in parallel threads, ``threads`` of them (None: one per core)."""
        raw = walk_batch(biped, controller, starts, steps, options, threads)
        return _batch_result(biped, options, steps, raw, self.name)

    def control_law(self, biped, controller, options):
        """The compiled controller (the same law as ``FeedbackLinearization.closed_loop``,
        tested equal to it)."""
        P = walk_kernel_inputs(biped, controller, options)
        W = _make_workspace(P)
        dx, u = np.empty(2 * biped.nq), np.empty(biped.nu)

        def law(x: np.ndarray) -> tuple[np.ndarray, str]:
            _control_kernel(P, np.ascontiguousarray(x, dtype=float), dx, u, W)
            return u.copy(), ""

        return law


#: The compiled backend.
NUMBA = NumbaBackend()
