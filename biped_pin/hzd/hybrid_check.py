"""The verification of a collocated hybrid gait: its closed loop re-integrated densely.

The collocation discretizes, in every domain, the closed loop of feedback linearization of the
domain's virtual constraints (``ddy + 2 r dy + r^2 y = 0``). :func:`reintegrate` integrates that
ODE with SciPy's DOP853 at a tight tolerance from the gait's first point through every domain
and reset (continuity at lift-off, the rigid impact at touchdown is not needed: the cycle ends
there), and compares it with the collocation points. :func:`dense_margins` evaluates every path
constraint of the program on the dense trajectory.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from .._repr import compact_repr
from .collocation import bezier_terms

__all__ = [
    "DenseTrajectory",
    "closed_loop_function",
    "dense_margins",
    "margin_scales",
    "reintegrate",
    "violated_phases",
]

#: Tolerances of the re-integration [-] (relative and absolute).
RTOL = 1e-12
ATOL = 1e-12


@dataclass(frozen=True)
class DenseTrajectory:
    """A gait's closed loop integrated densely, domain by domain.

    Attributes:
        t: per domain, times from its start [s].
        x: per domain, states (stance ``[q, dq]``, flight ``[p, q, dp, dq]``), (dims, samples).
        u: per domain, inputs [N m]; grf: per domain, ``[F_T, F_N]`` [N] (zero in flight).
        error: the largest distance of the integration from the collocation's mesh nodes (the
            intervals' ends), over every state entry [rad, rad/s, m, m/s].
    """

    t: tuple = field(repr=False)
    x: tuple = field(repr=False)
    u: tuple = field(repr=False)
    grf: tuple = field(repr=False)
    error: float = math.nan

    def __repr__(self) -> str:
        return compact_repr(self)


def closed_loop_function(tree, omap, B: np.ndarray, kind: str, order: int, rate: float):
    """The closed loop of one domain as a CasADi function.

    Stance: ``(q, dq, alpha, [theta_0, theta_1]) -> (A, b, W, w)`` with ``A [a; u] = b`` the
    dynamics and the outputs' convergence, ``W a + w`` the ground reaction. Flight:
    ``(q, dq, alpha, s, T) -> (A, b)`` over ``[ap; a; u]``.
    """
    n = tree.nq
    nu = B.shape[1]
    m = omap.H0.shape[0]
    q, dq = ca.SX.sym("q", n), ca.SX.sym("dq", n)
    alpha = ca.reshape(ca.SX.sym("alpha", m * (order + 1)), m, order + 1)
    H0 = ca.DM(np.asarray(omap.H0, dtype=float))
    Bd = ca.DM(B)
    if kind == "stance":
        ends = ca.SX.sym("ends", 2)
        st = tree.stance(q, dq)
        c = ca.DM(np.asarray(omap.c, dtype=float))
        delta = ends[1] - ends[0]
        s = (ca.dot(c, q) + omap.phase_offset - ends[0]) / delta
        ds = ca.dot(c, dq) / delta
        h, dh, ddh = bezier_terms(alpha, s, order)
        y = H0 @ q - h
        dy = H0 @ dq - dh * ds
        # ddy = (H0 - dh c^T / delta) a - ddh ds^2 = -2 r dy - r^2 y
        Hy = H0 - dh @ c.T / delta
        A = ca.blockcat([[st.D, -Bd], [Hy, ca.DM.zeros(m, nu)]])
        b = ca.vertcat(-st.h, ddh * ds**2 - 2 * rate * dy - rate**2 * y)
        return ca.Function("stance_loop", [q, dq, ca.vec(alpha), ends], [A, b, st.W, st.w])
    s, T = ca.SX.sym("s"), ca.SX.sym("T")
    fl = tree.floating(q, dq)
    h, dh, ddh = bezier_terms(alpha, s, order)
    y = H0 @ q - h
    dy = H0 @ dq - dh / T
    Hy = ca.horzcat(ca.DM.zeros(m, 2), H0)
    Bz = ca.vertcat(ca.DM.zeros(2, nu), Bd)
    A = ca.blockcat([[fl.De, -Bz], [Hy, ca.DM.zeros(m, nu)]])
    b = ca.vertcat(-fl.he, ddh / T**2 - 2 * rate * dy - rate**2 * y)
    return ca.Function("flight_loop", [q, dq, ca.vec(alpha), s, T], [A, b])


def _stance_rhs(fn, alpha, ends, n):
    def rhs(_t, x):
        A, b, _, _ = fn(x[:n], x[n:], alpha, ends)
        sol = np.linalg.solve(np.asarray(A), np.asarray(b).ravel())
        return np.concatenate([x[n:], sol[:n]])

    return rhs


def _flight_rhs(fn, alpha, T, n):
    def rhs(t, x):
        q, dq = x[2 : 2 + n], x[4 + n :]
        s = min(max(t / T, 0.0), 1.0)
        A, b = fn(q, dq, alpha, s, T)
        sol = np.linalg.solve(np.asarray(A), np.asarray(b).ravel())
        return np.concatenate([x[2 + n :], sol[: n + 2]])

    return rhs


def reintegrate(nlp, gait, samples: int) -> DenseTrajectory:
    """Integrate the closed loop of ``gait`` (a :class:`~biped_pin.hzd.hybrid_gait.HybridGait`
    of ``nlp``'s program) from its first point through its domains.

    Args:
        nlp: the :class:`~biped_pin.hzd.collocation.HybridCollocation` it was solved with.
        gait: the solution.
        samples: dense samples per domain.
    """
    n = nlp.n
    B = np.asarray(nlp.biped.input_matrix, dtype=float)
    ts, xs, us, grfs = [], [], [], []
    error = 0.0
    x_start = np.asarray(gait.domains[0].x[:, 0], dtype=float)
    for d, dg in zip(nlp.domains, gait.domains, strict=True):
        fn = closed_loop_function(nlp.tree, nlp.omap, B, d.kind, d.order, nlp.rate)
        alpha = np.asarray(dg.alpha, dtype=float).ravel(order="F")
        T = dg.duration
        t_dense = np.union1d(np.linspace(0.0, T, samples), dg.t)
        if d.kind == "stance":
            ends = np.array([dg.theta_start, dg.theta_end])
            rhs = _stance_rhs(fn, alpha, ends, n)
        else:
            rhs = _flight_rhs(fn, alpha, T, n)
        sol = solve_ivp(
            rhs, (0.0, T), x_start, method="DOP853", t_eval=t_dense, rtol=RTOL, atol=ATOL
        )
        X = sol.y
        if X.shape[1] != t_dense.size:  # the integration stopped early
            return DenseTrajectory(tuple(ts), tuple(xs), tuple(us), tuple(grfs), math.inf)
        # The mesh nodes (interval ends): where a collocation's states are accurate to its
        # order (Radau's interior points to a lower one).
        nodes = np.arange(0, d.points, d.per_interval)
        at_nodes = np.searchsorted(t_dense, dg.t[nodes])
        error = max(error, float(np.max(np.abs(X[:, at_nodes] - dg.x[:, nodes]))))
        U = np.zeros((B.shape[1], t_dense.size))
        F = np.zeros((2, t_dense.size))
        for k in range(t_dense.size):
            if d.kind == "stance":
                A, b, W, w = fn(X[:n, k], X[n:, k], alpha, ends)
                sol_k = np.linalg.solve(np.asarray(A), np.asarray(b).ravel())
                U[:, k] = sol_k[n:]
                F[:, k] = np.asarray(W) @ sol_k[:n] + np.asarray(w).ravel()
            else:
                s = min(max(t_dense[k] / T, 0.0), 1.0)
                A, b = fn(X[2 : 2 + n, k], X[4 + n :, k], alpha, s, T)
                U[:, k] = np.linalg.solve(np.asarray(A), np.asarray(b).ravel())[n + 2 :]
        ts.append(t_dense)
        xs.append(X)
        us.append(U)
        grfs.append(F)
        # Continuity into the next domain (lift-off: the foot where it was, at rest).
        end = X[:, -1]
        if d.guard == "liftoff":
            x_start = np.concatenate([[0.0, 0.0], end[:n], [0.0, 0.0], end[n:]])
    return DenseTrajectory(tuple(ts), tuple(xs), tuple(us), tuple(grfs), error)


def violated_phases(nlp, gait, samples: int, tol: float) -> tuple[float, ...]:
    """The stance phases [-] where a kinematic limit (joint, clearance) is violated by more
    than ``tol`` on the domain's virtual-constraint surface ``q(s) = H^-1 [theta(s) - c0;
    h(s)]`` at ``samples`` phases (the motion lies on it): the local minima of each violated
    margin, what a refinement adds to the program's slots."""
    design = nlp.design
    n = nlp.n
    qs = ca.SX.sym("q", n)
    swing = ca.Function("swing", [qs], [nlp.tree.swing_foot(qs)])
    Hi = np.asarray(nlp.omap.Hinv, dtype=float)
    found: list[float] = []
    for d, dg in zip(nlp.domains, gait.domains, strict=True):
        if d.kind != "stance":
            continue
        s = np.linspace(0.0, 1.0, samples)
        theta = dg.theta_start + (dg.theta_end - dg.theta_start) * s - nlp.omap.phase_offset
        h = np.array([np.asarray(bezier_terms(dg.alpha, float(v), d.order)[0]).ravel() for v in s])
        q = Hi @ np.vstack([theta, h.T])
        curves = []
        for kk, lo, hi in design.joint_limits:
            angle = design.generic_matrix[kk] @ q - design.generic_offset[kk]
            curves += [angle - lo, hi - angle]
        height = np.asarray(swing.map(q.shape[1])(q))[1]
        if d.guard == "touchdown":
            lo, hi = design.scuff_band
            need = np.where((s <= lo) | (s >= hi), design.required_clearance(s), -np.inf)
            curves.append(height - need)
        else:  # running: the swing foot stays above the floor from touchdown to lift-off
            curves.append(height - nlp.clearance_floor)
        for c in curves:
            interior = np.arange(1, c.size - 1)
            minima = interior[(c[interior] <= c[interior - 1]) & (c[interior] <= c[interior + 1])]
            found += [float(s[i]) for i in minima if c[i] < -tol and 0 < s[i] < 1]
    return tuple(sorted(set(round(v, 12) for v in found)))


def margin_scales(nlp) -> dict[str, float]:
    """The scale of each dense margin's unit (what a tolerance is relative to): the robot's
    weight [N] for forces, the limit [N m] for torques, 1 rad for joints, 1 m for heights."""
    weight = nlp.biped.total_mass * nlp.biped.gravity
    u_max = np.asarray(nlp.design.u_max, dtype=float)
    scales = {f"torque:{m}": float(u) for m, u in zip(nlp.design.motor_names, u_max, strict=True)}
    for d in nlp.domains:
        scales[f"{d.name}.friction"] = scales[f"{d.name}.normal_force"] = weight
    return scales


def dense_margins(nlp, gait, dense: DenseTrajectory) -> dict[str, float]:
    """Each path constraint's smallest margin on the dense trajectory, in its unit (negative:
    violated), keyed like the program's rows (``"stance.friction"``, ``"torque:<motor>"``,
    ``"joint:<joint>"``, ...); :func:`margin_scales` gives each one's scale."""
    design = nlp.design
    p = design.problem
    tree = nlp.tree
    n = nlp.n
    margins: dict[str, float] = {}

    def note(key, value):
        margins[key] = min(margins.get(key, math.inf), float(np.min(value)))

    u_max = np.asarray(design.u_max, dtype=float)
    qs = ca.SX.sym("q", n)
    swing = ca.Function("swing", [qs], [tree.swing_foot(qs)])
    generic = design.generic_matrix
    offset = design.generic_offset
    gnames = nlp.biped.description.generic_names
    for d, dg, X, U, F in zip(nlp.domains, gait.domains, dense.x, dense.u, dense.grf, strict=True):
        tau = np.asarray(design.motor_matrix) @ U
        for j, name in enumerate(design.motor_names):
            note(f"torque:{name}", u_max[j] - np.abs(tau[j]))
        q = X[:n] if d.kind == "stance" else X[2 : 2 + n]
        feet = np.asarray(swing.map(q.shape[1])(q))
        for kk, lo, hi in design.joint_limits:
            angle = generic[kk] @ q - offset[kk]
            note(f"joint:{gnames[kk]}", np.minimum(angle - lo, hi - angle))
        if d.kind == "stance":
            fn_, ft = F[1], F[0]
            note(f"{d.name}.friction", p.mu * fn_ - np.abs(ft))
            floor = p.min_normal_force if d.guard == "touchdown" else 0.0
            note(f"{d.name}.normal_force", fn_ - floor)
            s = (np.asarray(nlp.omap.c) @ q + nlp.omap.phase_offset - dg.theta_start) / (
                dg.theta_end - dg.theta_start
            )
            inner = (s > 1e-9) & (s < 1 - 1e-9)
            if d.guard == "touchdown":
                lo, hi = design.scuff_band
                outside = inner & ((s <= lo) | (s >= hi))
                need = np.asarray(design.required_clearance(s[outside]), dtype=float)
                if need.size:
                    note(f"{d.name}.clearance", feet[1, outside] - need)
            elif inner.any():
                note(f"{d.name}.clearance", feet[1, inner] - nlp.clearance_floor)
        else:
            lead = X[1] + feet[1]
            note(f"{d.name}.lead_height", lead[1:-1])
            note(f"{d.name}.trail_height", X[1, 1:])
    return margins
