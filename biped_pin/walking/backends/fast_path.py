"""The compiled backend's fast path: the common closed loop, compiled per robot shape.

The common case of a walk: the simulated robot is the controller's model, the gait's
coordinates are (theta, outputs) themselves and there is no torque limit
(:func:`plain_inputs` says when). There the integrator's stages and samples take this fast path
instead of the general closed loop of :mod:`~biped_pin.walking.backends.compiled`:

- the parameters in one flat vector and the scratch in one vector, instead of nested tuples of
  arrays whose loads and possible aliasing cost the general loop about a third of its time;
- the robot's shapes (bodies, joints, outputs, the Bezier polynomials' length) compiled in as
  constants, so that the loops unroll and every offset into the scratch is a constant (another
  2x).

The samples at accepted steps take a second function of it, which also forms the torques, the
ground reaction, the swing foot's and the hip's positions and the outputs, into the sample's row.

The per-shape code is a C callback (:func:`biped_pin._jit.c_callback`, cached on disk like the
kernels), called by the kernels through its address: the kernels are compiled once for every
robot, a new shape costs a few seconds once. The arithmetic is the general loop's in the same
order, so the walks are the same to the last bit (the tests check it).
"""

from __future__ import annotations

import math
import threading
from functools import cache

import numpy as np
from llvmlite import ir
from numba import carray, types
from numba.core import cgutils
from numba.extending import intrinsic

from ..._jit import c_callback, kernel

__all__ = [
    "N_LAYOUT",
    "CompiledClosedLoop",
    "call_fast_path",
    "fast_path_addresses",
    "plain_inputs",
]

_JIT = {"nogil": True, "error_model": "numpy"}

# Offsets into the flat parameter vector (see plain_inputs), then the shapes and the scratch
# length: the layout vector.
(
    L_A,
    L_A0,
    L_MASS,
    L_INERTIA,
    L_COM,
    L_SWING,
    L_HIP,
    L_PHYSICS,
    L_POWER,
    L_SCALARS,
    L_C,
    L_H0,
    L_NBOD,
    L_N,
    L_M,
    L_DEG1,
    L_SCRATCH,
) = range(17)
N_LAYOUT = 17
# Columns of a sample: t, x (2n), then the reference path's info tuple (8 + 3m: these, then the
# torques, the outputs and their rates).
I_FOOT_X, I_FOOT_Z, I_HIP_Z, I_FT, I_FN, I_SAT, I_FOOT_VZ, I_HIP_X = range(8)
N_INFO = 8


@kernel(**_JIT, inline="always")
def _scratch(nbod, n, m):
    """Offsets of the scratch's parts and its length (one layout for every function here).

    cos, sin and rate of each body's pitch, a point's Jacobian (2 x n), D (n x n), h, the
    outputs' a and b (m each), the ground-reaction matrix (2 x n) and bias (2), u (m).
    """
    wc, ws, wo, wJ = 0, nbod, 2 * nbod, 3 * nbod
    wD = wJ + 2 * n
    wh = wD + n * n
    wa = wh + n
    wb = wa + m
    wW = wb + m
    ww = wW + 2 * n
    wu = ww + 2
    return wc, ws, wo, wJ, wD, wh, wa, wb, wW, ww, wu, wu + m


@kernel(**_JIT, inline="always")
def _point(par, ov, lay, w, nbod, n):
    """A point's position [m], Jacobian (into the scratch) and velocity-product term [m/s^2].

    ``ov`` is the offset of the point's vectors (one per body, 2 each, [m]) in the parameters;
    as :func:`biped_pin.robot.planar_tree._point`, in the same order (internal).
    """
    oA = lay[L_A]
    wc, ws, wo, wJ = _scratch(nbod, n, 0)[:4]
    px = 0.0
    pz = 0.0
    drx = 0.0
    drz = 0.0
    for i in range(n):
        w[wJ + i] = 0.0
        w[wJ + n + i] = 0.0
    for b in range(nbod):
        vx = par[ov + 2 * b]
        vz = par[ov + 2 * b + 1]
        if vx == 0.0 and vz == 0.0:
            continue
        cb = w[wc + b]
        sb = w[ws + b]
        rx = cb * vx + sb * vz
        rz = -sb * vx + cb * vz
        px += rx
        pz += rz
        for i in range(n):
            aa = par[oA + b * n + i]
            if aa != 0.0:
                w[wJ + i] += rz * aa
                w[wJ + n + i] -= rx * aa
        w2 = w[wo + b] * w[wo + b]
        drx -= rx * w2
        drz -= rz * w2
    return px, pz, drx, drz


@kernel(**_JIT, inline="always")
def _horner(par, base, deg1, s):
    """P(s), P'(s) and P''(s)/2 of the power series at ``base`` (highest degree first)."""
    p = par[base]
    d = 0.0
    dd = 0.0
    for k in range(1, deg1):
        dd = dd * s + d
        d = d * s + p
        p = p * s + par[base + k]
    return p, d, dd


@kernel(**_JIT, inline="always")
def _shaped_closed_loop(par, lay, x, dx, w, nbod, n, m, deg1, full):
    """dx/dt [rad/s, rad/s^2] of the common closed loop: nbod bodies, n joints, m outputs.

    With ``full`` also the ground-reaction matrix and bias and the torques, into the scratch;
    the stages do not need them. The arithmetic of the general loop (``compiled._control`` and
    ``planar_tree.stance_terms_ws``), in the same order.
    """
    oA, oa0, omass, oI, ocom = lay[L_A], lay[L_A0], lay[L_MASS], lay[L_INERTIA], lay[L_COM]
    oph, opow, osc, oc, oH = lay[L_PHYSICS], lay[L_POWER], lay[L_SCALARS], lay[L_C], lay[L_H0]
    gravity, total = par[oph], par[oph + 1]
    theta_plus, inv_d, c0, kp, kd = (
        par[osc],
        par[osc + 1],
        par[osc + 2],
        par[osc + 3],
        par[osc + 4],
    )
    wc, ws, wo, wJ, wD, wh, wa, wb, wW, ww, wu, _ = _scratch(nbod, n, m)
    rate = 0.0
    th = 0.0
    for i in range(n):
        rate += par[oc + i] * x[n + i]
        th += par[oc + i] * x[i]
    s = (th + c0 - theta_plus) * inv_d
    for i in range(m):
        p, d, dd = _horner(par, opow + i * deg1, deg1, s)
        a = d * inv_d
        yi = -p
        dyi = -a * rate
        for j in range(n):
            yi += par[oH + i * n + j] * x[j]
            dyi += par[oH + i * n + j] * x[n + j]
        w[wa + i] = a
        w[wb + i] = 2.0 * dd * (inv_d * inv_d * rate * rate) - kp * yi - kd * dyi
    for b in range(nbod):
        pitch = par[oa0 + b]
        omega = 0.0
        for i in range(n):
            pitch += par[oA + b * n + i] * x[i]
            omega += par[oA + b * n + i] * x[n + i]
        w[wc + b] = math.cos(pitch)
        w[ws + b] = math.sin(pitch)
        w[wo + b] = omega
    for i in range(n):
        w[wh + i] = 0.0
        if full:
            w[wW + i] = 0.0
            w[wW + n + i] = 0.0
        for j in range(n):
            w[wD + i * n + j] = 0.0
    if full:
        w[ww] = 0.0
        w[ww + 1] = total * gravity
    for k in range(nbod):
        mk = par[omass + k]
        inert = par[oI + k]
        if mk != 0.0:
            _, _, drx, drz = _point(par, ocom + 2 * nbod * k, lay, w, nbod, n)
            for i in range(n):
                jx = w[wJ + i]
                jz = w[wJ + n + i]
                if full:
                    w[wW + i] += mk * jx
                    w[wW + n + i] += mk * jz
                w[wh + i] += mk * (jx * drx + jz * (drz + gravity))
                for j in range(i, n):
                    w[wD + i * n + j] += mk * (jx * w[wJ + j] + jz * w[wJ + n + j])
            if full:
                w[ww] += mk * drx
                w[ww + 1] += mk * drz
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
    for i in range(n):
        dx[i] = x[n + i]
    dx[n] = ddtheta
    for j in range(m):
        dx[n + 1 + j] = w[wa + j] * ddtheta + w[wb + j]
    if full:
        for i in range(m):
            acc = 0.0
            for j in range(n):
                acc += w[wD + (1 + i) * n + j] * dx[n + j]
            w[wu + i] = acc + w[wh + 1 + i]


@kernel(**_JIT, inline="always")
def _shaped_sample(par, lay, x, row, dx, w, nbod, n, m, deg1):
    """A sample of the common closed loop: dx/dt, and x and the info tuple into ``row[1:]``.

    As ``compiled._sample`` (the same figures in the same order): the swing foot's position
    and height rate, the hip's position, the ground reaction [N], no saturation, the torques
    [N m], the outputs [rad] and their rates [rad/s].
    """
    _shaped_closed_loop(par, lay, x, dx, w, nbod, n, m, deg1, True)
    _, _, _, wJ, _, _, _, _, wW, ww, wu, _ = _scratch(nbod, n, m)
    ft = w[ww]
    fn = w[ww + 1]
    for j in range(n):
        ft += w[wW + j] * dx[n + j]
        fn += w[wW + n + j] * dx[n + j]
    foot_x, foot_z, _, _ = _point(par, lay[L_SWING], lay, w, nbod, n)
    foot_vz = 0.0
    for i in range(n):
        foot_vz += w[wJ + n + i] * x[n + i]
    hip_x, hip_z, _, _ = _point(par, lay[L_HIP], lay, w, nbod, n)
    base = 1 + 2 * n
    for i in range(2 * n):
        row[1 + i] = x[i]
    row[base + I_FOOT_X] = foot_x
    row[base + I_FOOT_Z] = foot_z
    row[base + I_HIP_Z] = hip_z
    row[base + I_FT] = ft
    row[base + I_FN] = fn
    row[base + I_SAT] = 0.0
    row[base + I_FOOT_VZ] = foot_vz
    row[base + I_HIP_X] = hip_x
    osc, oc, oH = lay[L_SCALARS], lay[L_C], lay[L_H0]
    theta_plus, c0, delta = par[osc], par[osc + 2], par[osc + 5]
    th = 0.0
    rate = 0.0
    for i in range(n):
        th += par[oc + i] * x[i]
        rate += par[oc + i] * x[n + i]
    s = (th + c0 - theta_plus) / delta
    rate = rate / delta
    for i in range(m):
        p, d, _ = _horner(par, lay[L_POWER] + i * deg1, deg1, s)
        row[base + N_INFO + i] = w[wu + i]
        yi = -p
        dyi = 0.0
        for j in range(n):
            yi += par[oH + i * n + j] * x[j]
            dyi += par[oH + i * n + j] * x[n + j]
        row[base + N_INFO + m + i] = yi
        row[base + N_INFO + 2 * m + i] = dyi - d * rate


def plain_inputs(tree_arrays: tuple, G: tuple, K: tuple, same: bool) -> tuple:
    """The fast path's inputs for a controller's model and gait.

    Args:
        tree_arrays: The controller's model as :attr:`PlanarTree.arrays`.
        G: The kernels' gait tuple (power series of the outputs, theta+ [rad], 1/delta theta
            [1/rad], delta theta [rad], c, phase offset [rad], H0, the inverse of [c; H0],
            whether that is the identity).
        K: The kernels' gains tuple (kp [1/s^2], kd [1/s], u_max [N m]).
        same: Whether the simulated robot is the controller's model.

    Returns:
        ``(plain, parameters, layout)``: plain is False where the fast path does not apply
        (model mismatch, a torque limit, coordinates other than (theta, outputs)); the layout
        holds the offsets (L_A ... L_H0) into the flat parameters, the shapes (L_NBOD ... L_DEG1)
        and the scratch length (L_SCRATCH).
    """
    A, a0, mass, inertia, com, swing, hip = tree_arrays[:7]
    nbod, n = A.shape
    power = G[0]
    m, deg1 = power.shape
    # The fast path forms dx as (theta, outputs) = q and one torque per output: it needs the
    # coordinates to be the identity, with n - 1 outputs and as many motors.
    B = tree_arrays[7]
    plain = bool(same) and bool(G[8]) and math.isinf(K[2]) and m == n - 1 == B.shape[1]
    parts = (
        A.ravel(),
        a0,
        mass,
        inertia,
        com.ravel(),
        swing.ravel(),
        hip.ravel(),
        np.array([tree_arrays[10], tree_arrays[11]]),  # gravity [m/s^2], total mass [kg]
        power.ravel(),
        np.array([G[1], G[2], G[5], K[0], K[1], G[3]]),
        G[4],
        G[6].ravel(),
    )
    layout = np.zeros(N_LAYOUT, dtype=np.int64)
    layout[: len(parts)] = np.cumsum([0] + [part.size for part in parts[:-1]])
    layout[L_NBOD], layout[L_N], layout[L_M], layout[L_DEG1] = nbod, n, m, deg1
    layout[L_SCRATCH] = _scratch.py_func(nbod, n, m)[-1]
    return plain, np.concatenate(parts).astype(float), layout


# The C signatures of a shape's callbacks: (parameters, layout, x, dx, scratch) for the stages,
# (parameters, layout, x, row, dx, scratch) for the samples.
_F64 = types.CPointer(types.float64)
_STAGE_SIGNATURE = types.void(_F64, types.CPointer(types.int64), _F64, _F64, _F64)
_SAMPLE_SIGNATURE = types.void(_F64, types.CPointer(types.int64), _F64, _F64, _F64, _F64)


# The kernels hold only the callbacks' addresses: a callback must live as long as the process,
# and two threads asking for a new shape at once must not compile two (the cache would keep one
# and drop the other while its address is in use).
_CALLBACKS_LOCK = threading.Lock()


def _callbacks(nbod: int, n: int, m: int, deg1: int, npar: int, nscratch: int) -> tuple:
    """The fast path for one shape, compiled (or loaded from the disk cache) once per process."""
    with _CALLBACKS_LOCK:
        return _compile_callbacks(nbod, n, m, deg1, npar, nscratch)


@cache
def _compile_callbacks(nbod: int, n: int, m: int, deg1: int, npar: int, nscratch: int) -> tuple:
    """(stage, sample) C callbacks with these shapes compiled in (under the lock)."""
    n2 = 2 * n
    width = 1 + n2 + N_INFO + 3 * m

    def stage(par_p, lay_p, x_p, dx_p, w_p):  # pragma: no cover - compiled
        _shaped_closed_loop(
            carray(par_p, (npar,)),
            carray(lay_p, (N_LAYOUT,)),
            carray(x_p, (n2,)),
            carray(dx_p, (n2,)),
            carray(w_p, (nscratch,)),
            nbod,
            n,
            m,
            deg1,
            False,
        )

    def sample(par_p, lay_p, x_p, row_p, dx_p, w_p):  # pragma: no cover - compiled
        _shaped_sample(
            carray(par_p, (npar,)),
            carray(lay_p, (N_LAYOUT,)),
            carray(x_p, (n2,)),
            carray(row_p, (width,)),
            carray(dx_p, (n2,)),
            carray(w_p, (nscratch,)),
            nbod,
            n,
            m,
            deg1,
        )

    return (
        c_callback(_STAGE_SIGNATURE, **_JIT)(stage),
        c_callback(_SAMPLE_SIGNATURE, **_JIT)(sample),
    )


def fast_path_addresses(par: np.ndarray, layout: np.ndarray) -> tuple[int, int]:
    """The addresses of the stage and sample functions compiled for this layout's shape.

    Each shape is compiled once (a few seconds) and cached on disk like the kernels. The
    addresses are valid in this process only (never pickle them to another).
    """
    stage, sample = _callbacks(
        int(layout[L_NBOD]),
        int(layout[L_N]),
        int(layout[L_M]),
        int(layout[L_DEG1]),
        int(par.size),
        int(layout[L_SCRATCH]),
    )
    return int(stage.address), int(sample.address)


@intrinsic
def call_fast_path(typingctx, address, arrays):
    """Call the function at ``address`` on these contiguous arrays' data (in kernels)."""
    if not isinstance(address, types.Integer) or not isinstance(arrays, types.BaseTuple):
        return None
    # The C signatures: float64 arrays but the layout (int64), the second; all 1-D, contiguous.
    wanted = [types.float64] * len(arrays)
    if len(arrays) > 1:
        wanted[1] = types.int64
    for array, dtype in zip(arrays, wanted, strict=True):
        if not (isinstance(array, types.Array) and array.ndim == 1 and array.layout == "C"):
            return None
        if array.dtype != dtype:
            return None

    def codegen(context, builder, signature, args):
        values = cgutils.unpack_tuple(builder, args[1], len(signature.args[1]))
        pointers = [
            context.make_array(ty)(context, builder, value=value).data
            for ty, value in zip(signature.args[1], values, strict=True)
        ]
        function = ir.FunctionType(ir.VoidType(), [p.type for p in pointers])
        target = builder.inttoptr(args[0], function.as_pointer())
        builder.call(target, pointers)
        return context.get_dummy_value()

    return types.void(address, arrays), codegen


@kernel(**_JIT)
def _fast_closed_loop(address, par, lay, x, dx, w):
    """dx/dt by the stage function at ``address`` into dx (from Python: for the tests)."""
    if address == 0:
        raise ValueError("no fast path at address 0")
    call_fast_path(address, (par, lay, x, dx, w))


@kernel(**_JIT)
def _fast_sample(address, par, lay, x, row, dx, w):
    """A sample by the sample function at ``address`` (from Python: for the tests)."""
    if address == 0:
        raise ValueError("no fast path at address 0")
    call_fast_path(address, (par, lay, x, row, dx, w))


class CompiledClosedLoop:
    """The fast path's stage and sample functions called from Python (the ``"scipy"``
    backend's right-hand side and samples), through ctypes on buffers made once.

    Args:
        parameters: the flat parameters of :func:`plain_inputs`.
        layout: its layout.
        n: the robot's coordinates.
        m: its inputs.
    """

    def __init__(self, parameters: np.ndarray, layout: np.ndarray, n: int, m: int) -> None:
        import ctypes

        stage, sample = _callbacks(
            int(layout[L_NBOD]),
            int(layout[L_N]),
            int(layout[L_M]),
            int(layout[L_DEG1]),
            int(parameters.size),
            int(layout[L_SCRATCH]),
        )
        self._n2 = 2 * n
        # The buffers the C functions read and write: they must outlive every call.
        self._par = np.ascontiguousarray(parameters, dtype=float)
        self._lay = np.ascontiguousarray(layout, dtype=np.int64)
        self._x = np.zeros(2 * n)
        self._dx = np.zeros(2 * n)
        self._row = np.zeros(1 + 2 * n + 8 + 3 * m)
        self._w = np.zeros(int(layout[L_SCRATCH]))
        double = ctypes.POINTER(ctypes.c_double)
        ptr = [a.ctypes.data_as(double) for a in (self._par, self._x, self._dx, self._w)]
        lay = self._lay.ctypes.data_as(ctypes.POINTER(ctypes.c_int64))
        row = self._row.ctypes.data_as(double)
        stage_c, sample_c = stage.ctypes, sample.ctypes
        par, x, dx, w = ptr
        self._stage = lambda: stage_c(par, lay, x, dx, w)
        self._sample = lambda: sample_c(par, lay, x, row, dx, w)

    def rhs(self, x: np.ndarray) -> np.ndarray:
        """dx/dt [rad/s, rad/s^2] of the closed loop at ``x`` (a new array)."""
        self._x[:] = x
        self._stage()
        return self._dx.copy()

    def sample(self, x: np.ndarray) -> tuple:
        """The reference's sample tuple at ``x``: (foot_x, foot_z, hip_z, grf_T, grf_N,
        saturated, foot_vz, hip_x, *u, *y, *dy) [m, N, m/s, N m, rad, rad/s]."""
        self._x[:] = x
        self._sample()
        return tuple(self._row[1 + self._n2 :].tolist())
