"""The compiled backend's fast path: the common closed loop, compiled per robot shape.

The common case of a walk: the simulated robot is the controller's model, the gait's
coordinates are (theta, outputs) themselves and there is no torque limit
(:func:`plain_inputs` says when). There the integrator's stages (all but one of a DOP853 step's
twelve evaluations) take this fast path instead of the general closed loop of
:mod:`~biped_pin.walking.backends.compiled`:

- the parameters in one flat vector and the scratch in one vector, instead of nested tuples of
  arrays whose loads and possible aliasing cost the general loop about a third of its time;
- the robot's shapes (bodies, joints, outputs, the Bezier polynomials' length) compiled in as
  constants, so that the loops unroll and the scratch stays in registers (another 2x).

The per-shape code is a C callback (:func:`biped_pin._jit.c_callback`, cached on disk like the
kernels), called by the kernels through its address: the kernels are compiled once for every
robot, a new shape costs a few seconds once. The arithmetic is the general loop's in the same
order, so the walks are the same to the last bit (the tests check it).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
from llvmlite import ir
from numba import carray, types
from numba.extending import intrinsic

from ..._jit import c_callback, kernel

__all__ = ["N_LAYOUT", "call_fast_path", "fast_path_address", "plain_inputs"]

_JIT = {"nogil": True, "error_model": "numpy"}

# Offsets into the flat parameter vector (see plain_inputs), then the shapes and the scratch
# length: the layout vector.
(
    L_A,
    L_A0,
    L_MASS,
    L_INERTIA,
    L_COM,
    L_GRAVITY,
    L_POWER,
    L_SCALARS,
    L_C,
    L_H0,
    L_NBOD,
    L_N,
    L_M,
    L_DEG1,
    L_SCRATCH,
) = range(15)
N_LAYOUT = 15


@kernel(**_JIT, inline="always")
def _shaped_closed_loop(par, lay, x, dx, w, nbod, n, m, deg1):
    """dx/dt of the common closed loop for nbod bodies, n joints, m outputs (internal).

    Only dx is formed: the torques and the ground reaction are not (the stages do not need them;
    the samples take the general loop).
    """
    oA, oa0, omass, oI, ocom = lay[L_A], lay[L_A0], lay[L_MASS], lay[L_INERTIA], lay[L_COM]
    opow, osc, oc, oH = lay[L_POWER], lay[L_SCALARS], lay[L_C], lay[L_H0]
    gravity = par[lay[L_GRAVITY]]
    theta_plus, inv_d, c0, kp, kd = (
        par[osc],
        par[osc + 1],
        par[osc + 2],
        par[osc + 3],
        par[osc + 4],
    )
    # Scratch: cos, sin and rate of each body's pitch, D (n x n), h, a point's Jacobian (2 x n),
    # the outputs' a and b (m each).
    wc = 0
    ws = nbod
    wo = 2 * nbod
    wD = 3 * nbod
    wh = wD + n * n
    wJ = wh + n
    wa = wJ + 2 * n
    wb = wa + m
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
        for j in range(n):
            w[wD + i * n + j] = 0.0
    for k in range(nbod):
        mk = par[omass + k]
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
    for i in range(n):
        dx[i] = x[n + i]
    dx[n] = ddtheta
    for j in range(m):
        dx[n + 1 + j] = w[wa + j] * ddtheta + w[wb + j]


def plain_inputs(tree_arrays: tuple, G: tuple, K: tuple, same: bool) -> tuple:
    """The fast path's inputs for a controller's model and gait.

    Args:
        tree_arrays: The controller's model as :attr:`PlanarTree.arrays`.
        G: The kernels' gait tuple (power series of the outputs, theta+ [rad], 1/delta theta
            [1/rad], delta theta [rad], c, phase offset [rad], H0, H0's inverse, identity).
        K: The kernels' gains tuple (kp [1/s^2], kd [1/s], u_max [N m]).
        same: Whether the simulated robot is the controller's model.

    Returns:
        ``(plain, parameters, layout)``: plain is False where the fast path does not apply
        (model mismatch, a torque limit, coordinates other than (theta, outputs)); the layout
        holds the offsets (L_A ... L_H0) into the flat parameters, the shapes (L_NBOD ... L_DEG1)
        and the scratch length (L_SCRATCH).
    """
    A, a0, mass, inertia, com = tree_arrays[:5]
    nbod, n = A.shape
    power = G[0]
    m, deg1 = power.shape
    plain = bool(same) and bool(G[8]) and math.isinf(K[2])
    parts = (
        A.ravel(),
        a0,
        mass,
        inertia,
        com.ravel(),
        np.array([tree_arrays[10]]),
        power.ravel(),
        np.array([G[1], G[2], G[5], K[0], K[1]]),
        G[4],
        G[6].ravel(),
    )
    layout = np.zeros(N_LAYOUT, dtype=np.int64)
    layout[: len(parts)] = np.cumsum([0] + [part.size for part in parts[:-1]])
    layout[L_NBOD], layout[L_N], layout[L_M], layout[L_DEG1] = nbod, n, m, deg1
    layout[L_SCRATCH] = 3 * nbod + n * n + 3 * n + 2 * m
    return plain, np.concatenate(parts).astype(float), layout


# The C signature of a shape's callback: (parameters, layout, x, dx, scratch).
_SIGNATURE = types.void(
    types.CPointer(types.float64),
    types.CPointer(types.int64),
    types.CPointer(types.float64),
    types.CPointer(types.float64),
    types.CPointer(types.float64),
)


@cache
def _callback(nbod: int, n: int, m: int, deg1: int, npar: int, nscratch: int):
    """The fast path for one shape, compiled (or loaded from the cache) once per process."""
    n2 = 2 * n

    def fast_path(par_p, lay_p, x_p, dx_p, w_p):  # pragma: no cover - compiled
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
        )

    return c_callback(_SIGNATURE, **_JIT)(fast_path)


def fast_path_address(par: np.ndarray, layout: np.ndarray) -> int:
    """The address of the fast path compiled for this layout's shape (compiled once a shape)."""
    return int(
        _callback(
            int(layout[L_NBOD]),
            int(layout[L_N]),
            int(layout[L_M]),
            int(layout[L_DEG1]),
            int(par.size),
            int(layout[L_SCRATCH]),
        ).address
    )


@intrinsic
def call_fast_path(typingctx, address, par, lay, x, dx, w):
    """Call the fast path at ``address`` on these (contiguous) arrays' data (in kernels)."""
    arrays = (par, lay, x, dx, w)
    if not isinstance(address, types.Integer) or not all(
        isinstance(a, types.Array) and a.layout == "C" for a in arrays
    ):
        return None

    def codegen(context, builder, signature, args):
        pointers = [
            context.make_array(ty)(context, builder, value=value).data
            for ty, value in zip(signature.args[1:], args[1:], strict=True)
        ]
        function = ir.FunctionType(ir.VoidType(), [p.type for p in pointers])
        target = builder.inttoptr(args[0], function.as_pointer())
        builder.call(target, pointers)
        return context.get_dummy_value()

    return types.void(address, par, lay, x, dx, w), codegen


@kernel(**_JIT)
def fast_closed_loop(address, par, lay, x, dx, w):
    """dx/dt by the fast path at ``address`` into dx (from Python: for tests and benchmarks)."""
    call_fast_path(address, par, lay, x, dx, w)
