"""The planar tree's stance dynamics and impact as CasADi expressions, for exact derivatives.

:class:`~biped_pin.robot.planar_tree.PlanarTree` writes every point of a planar biped as
``p(q) = sum_b Rot(A_b q + a0_b) V_b``; here the same formulas are built symbolically (CasADi
``SX``), so that the gait optimizer gets exact first and second derivatives by automatic
differentiation instead of finite differences. The arithmetic follows the compiled kernels
term for term; the tests compare both (and so Pinocchio, which the tree is checked against at
load) to round-off.

Every function takes CasADi ``SX`` (or ``MX``) column vectors and returns expressions of the
same type; numbers may be passed too.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .planar_tree import PlanarTree

__all__ = [
    "SplitStance",
    "SurfaceProducts",
    "SymbolicFloating",
    "SymbolicImpact",
    "SymbolicStance",
    "SymbolicTree",
]


@dataclass(frozen=True)
class SymbolicStance:
    """Stance-phase terms at one state: ``D ddq + h = B u`` and the ground reaction
    ``W ddq + w`` [N] on the stance foot (all CasADi expressions)."""

    D: ca.SX
    h: ca.SX
    W: ca.SX
    w: ca.SX


@dataclass(frozen=True)
class SplitStance:
    """:class:`SymbolicStance` split by velocity: ``h = G + h_rate`` (gravity [N m] and the
    velocity-product terms, quadratic in dq) and ``w = w_rest + w_rate`` [N]."""

    D: ca.SX
    G: ca.SX
    h_rate: ca.SX
    W: ca.SX
    w_rest: ca.DM
    w_rate: ca.SX


@dataclass(frozen=True)
class SurfaceProducts:
    """The stance dynamics along a curve with tangent ``d1`` and curvature ``d2`` (see
    :meth:`SymbolicTree.surface_products`): ``D d1``, ``D d2``, the velocity-product term
    ``h_rate`` at ``dq = d1``, gravity ``G``, ``W d1``, ``W d2``, and the ground reaction's
    rest and velocity-product parts ``w_rest``, ``w_rate`` (all CasADi expressions)."""

    D_d1: ca.SX
    D_d2: ca.SX
    h_rate: ca.SX
    G: ca.SX
    W_d1: ca.SX
    W_d2: ca.SX
    w_rest: ca.DM
    w_rate: ca.SX


@dataclass(frozen=True)
class SymbolicFloating:
    """The unpinned (flight) dynamics in the extended coordinates ``qe = [p_x, p_z, q]``
    (the first leg's foot position [m], then the model's coordinates [rad]):
    ``De ddqe + he = Be u + Ee^T F`` with ``De = [[m I, W], [W^T, D]]`` and
    ``he = [w, h]`` (:class:`SymbolicStance`'s terms). ``F`` is a force on the first leg's
    foot: in flight it is zero, with the foot pinned it is the ground reaction; the velocity
    products do not involve ``dp`` (the dynamics is invariant under a translation).
    """

    De: ca.SX
    he: ca.SX


@dataclass(frozen=True)
class SymbolicImpact:
    """The rigid impact with leg swap (see :meth:`~biped_pin.PlanarBiped.impact_map`).

    Attributes:
        dq_plus: post-impact velocity after the leg swap [rad/s].
        impulse: ``[F_T, F_N]`` on the new stance foot [N s].
        swing_foot_velocity: velocity of the new swing foot right after impact [m/s].
    """

    dq_plus: ca.SX
    impulse: ca.SX
    swing_foot_velocity: ca.SX


class SymbolicTree:
    """A :class:`PlanarTree` whose points, dynamics and impact are CasADi expressions.

    Args:
        tree: the robot's planar tree (:func:`~biped_pin.robot.planar_tree.planar_tree`).
    """

    def __init__(self, tree: PlanarTree) -> None:
        self.tree = tree
        self.nq = tree.nq
        self._A = np.asarray(tree.angle_matrix, dtype=float)
        self._a0 = np.asarray(tree.angle_offset, dtype=float)

    # ---------------------------------------------------------------------------- kinematics
    def _angles(self, q) -> tuple[list, list]:
        """cos and sin of every body's world pitch (a list over bodies)."""
        c, s = [], []
        for b in range(self._A.shape[0]):
            th = self._a0[b] + _dot(self._A[b], q)
            c.append(ca.cos(th))
            s.append(ca.sin(th))
        return c, s

    def _point(self, V: np.ndarray, q, dq, trig=None):
        """Position [m], Jacobian (2 x n) [m/rad] and velocity-product term ``dJ/dt dq``
        [m/s^2] of the point with vectors ``V`` (bodies x 2)."""
        A = self._A
        c, s = trig if trig is not None else self._angles(q)
        pos = [0.0, 0.0]
        J = ca.SX.zeros(2, self.nq) if not isinstance(q, ca.MX) else ca.MX.zeros(2, self.nq)
        drift = [0.0, 0.0]
        for b in range(A.shape[0]):
            vx, vz = float(V[b, 0]), float(V[b, 1])
            if vx == 0.0 and vz == 0.0:
                continue
            rx = c[b] * vx + s[b] * vz
            rz = -s[b] * vx + c[b] * vz
            pos[0] += rx
            pos[1] += rz
            # d Rot / d theta v = (rz, -rx): a quarter turn of the rotated vector.
            row = ca.DM(A[b]).T
            J[0, :] += rz * row
            J[1, :] -= rx * row
            if dq is not None:
                om = _dot(A[b], dq)
                drift[0] -= rx * om * om
                drift[1] -= rz * om * om
        return ca.vertcat(pos[0], pos[1]), J, ca.vertcat(drift[0], drift[1])

    def swing_foot(self, q):
        """Swing-foot ``[x, z]`` from the stance foot [m]."""
        return self._point(self.tree.swing_foot, q, None)[0]

    def swing_foot_jacobian(self, q):
        """Jacobian (2 x n) of the swing foot [m/rad]."""
        return self._point(self.tree.swing_foot, q, None)[1]

    # ------------------------------------------------------------------------------ dynamics
    def stance(self, q, dq) -> SymbolicStance:
        """D, h, W and w at ``(q, dq)`` (the compiled ``stance_terms``, symbolically)."""
        split = self.stance_split(q, dq)
        return SymbolicStance(split.D, split.G + split.h_rate, split.W, split.w_rest + split.w_rate)

    def stance_split(self, q, dq) -> SplitStance:
        """The stance terms with the parts quadratic in ``dq`` apart from the rest (what the
        zero dynamics needs: ``h = G + h_rate`` and ``w = w_rest + w_rate``)."""
        t = self.tree
        n = self.nq
        trig = self._angles(q)
        zeros = ca.SX.zeros if not isinstance(q, ca.MX) else ca.MX.zeros
        D = zeros(n, n)
        G = zeros(n, 1)
        h_rate = zeros(n, 1)
        W = zeros(2, n)
        w_rate = zeros(2, 1)
        for k in range(len(t.mass)):
            m, inertia = float(t.mass[k]), float(t.inertia[k])
            if m != 0.0:
                _pos, J, drift = self._point(t.com[k], q, dq, trig)
                W += m * J
                G += (m * t.gravity) * J[1, :].T
                h_rate += m * (J.T @ drift)
                D += m * (J.T @ J)
                w_rate += m * drift
            if inertia != 0.0:
                a = self._A[k][:, None]
                D += inertia * ca.DM(a @ a.T)
        w_rest = ca.DM([0.0, t.total_mass * t.gravity])
        return SplitStance(D, G, h_rate, W, w_rest, w_rate)

    def surface_products(self, q, d1, d2) -> SurfaceProducts:
        """The stance dynamics along a curve ``q(theta)`` through ``q`` with tangent
        ``d1 = dq/dtheta`` and curvature ``d2 = d2q/dtheta2``, as the products the zero
        dynamics needs, without forming D or W (fewer operations than :meth:`stance_split`).

        Every point's Jacobian transpose acts through the bodies' pitch angles,
        ``J_k^T y = A^T sigma`` with ``sigma_b = (dRot(theta_b)/dtheta V_kb) . y``, so each
        product is one sum over the bodies and one map by the constant ``A^T``.
        """
        t = self.tree
        A = self._A
        nb = A.shape[0]
        c, s = self._angles(q)
        om = [_dot(A[b], d1) for b in range(nb)]
        al = [_dot(A[b], d2) for b in range(nb)]
        keys = ("D_d1", "D_d2", "h_rate", "G")
        sigma = {key: [0.0] * nb for key in keys}
        Wd1, Wd2, wr = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
        for k in range(len(t.mass)):
            m = float(t.mass[k])
            if m != 0.0:
                chain = []
                v1, v2, dr = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
                for b in range(nb):
                    vx, vz = float(t.com[k, b, 0]), float(t.com[k, b, 1])
                    if vx == 0.0 and vz == 0.0:
                        continue
                    rx = c[b] * vx + s[b] * vz
                    rz = -s[b] * vx + c[b] * vz
                    chain.append((b, rz, -rx))  # dRot/dtheta V: a quarter turn
                    v1[0] += rz * om[b]
                    v1[1] -= rx * om[b]
                    v2[0] += rz * al[b]
                    v2[1] -= rx * al[b]
                    dr[0] -= rx * om[b] * om[b]
                    dr[1] -= rz * om[b] * om[b]
                for b, tx, tz in chain:
                    sigma["D_d1"][b] += m * (tx * v1[0] + tz * v1[1])
                    sigma["D_d2"][b] += m * (tx * v2[0] + tz * v2[1])
                    sigma["h_rate"][b] += m * (tx * dr[0] + tz * dr[1])
                    sigma["G"][b] += (m * t.gravity) * tz
                for i in range(2):
                    Wd1[i] += m * v1[i]
                    Wd2[i] += m * v2[i]
                    wr[i] += m * dr[i]
            inertia = float(t.inertia[k])
            if inertia != 0.0:
                sigma["D_d1"][k] += inertia * om[k]
                sigma["D_d2"][k] += inertia * al[k]
        out = {}
        for key in keys:
            out[key] = ca.vertcat(*[_dot(A[:, i], sigma[key]) for i in range(self.nq)])
        return SurfaceProducts(
            D_d1=out["D_d1"],
            D_d2=out["D_d2"],
            h_rate=out["h_rate"],
            G=out["G"],
            W_d1=ca.vertcat(*Wd1),
            W_d2=ca.vertcat(*Wd2),
            w_rest=ca.DM([0.0, t.total_mass * t.gravity]),
            w_rate=ca.vertcat(*wr),
        )

    def floating(self, q, dq) -> SymbolicFloating:
        """:class:`SymbolicFloating` at ``(q, dq)``: the flight phase's dynamics."""
        st = self.stance(q, dq)
        De = ca.blockcat([[self.tree.total_mass * ca.DM.eye(2), st.W], [st.W.T, st.D]])
        return SymbolicFloating(De, ca.vertcat(st.w, st.h))

    def flight_acceleration(self, q, dq, u):
        """``ddqe`` of the free flight under the inputs ``u`` [N m]: the foot's acceleration
        [m/s^2], then ``ddq`` [rad/s^2]."""
        fl = self.floating(q, dq)
        B = ca.DM(np.asarray(self.tree.input_matrix, dtype=float))
        rhs = ca.vertcat(0.0, 0.0, B @ u) - fl.he
        return ca.solve(fl.De, rhs)

    def impact_from(self, q, dqe) -> SymbolicImpact:
        """Rigid inelastic impact of the swing foot from any extended velocity
        ``dqe = [dp_x, dp_z, dq]`` (touchdown from flight: the first leg's foot moves), then
        the leg swap. With ``dp = 0`` this is :meth:`impact`."""
        t = self.tree
        n = self.nq
        fl = self.floating(q, dqe[2 : 2 + n])
        E = self.swing_foot_jacobian(q)
        Ee = ca.horzcat(ca.DM.eye(2), E)
        Y = ca.solve(fl.De, Ee.T)
        F = ca.solve(Ee @ Y, -(Ee @ dqe))
        dqe_plus = dqe + Y @ F
        R = ca.DM(np.asarray(t.relabel, dtype=float))
        return SymbolicImpact(
            dq_plus=R @ dqe_plus[2 : 2 + n],
            impulse=F,
            swing_foot_velocity=dqe_plus[0:2],
        )

    def impact(self, q, dq) -> SymbolicImpact:
        """Rigid inelastic impact of the swing foot at ``(q, dq)``, then the leg swap."""
        t = self.tree
        n = self.nq
        st = self.stance(q, dq)
        E = self.swing_foot_jacobian(q)
        # Extended model: the stance foot's position (2) and q. De dqe+ = De dqe- + Ee^T F,
        # Ee dqe+ = 0 (the swing foot stops).
        De = ca.blockcat([[t.total_mass * ca.DM.eye(2), st.W], [st.W.T, st.D]])
        Ee = ca.horzcat(ca.DM.eye(2), E)
        dqe = ca.vertcat(0.0, 0.0, dq)
        Y = ca.solve(De, Ee.T)
        F = ca.solve(Ee @ Y, -(Ee @ dqe))
        dqe_plus = dqe + Y @ F
        R = ca.DM(np.asarray(t.relabel, dtype=float))
        return SymbolicImpact(
            dq_plus=R @ dqe_plus[2 : 2 + n],
            impulse=F,
            swing_foot_velocity=dqe_plus[0:2],
        )

    def relabel_position(self, q):
        """``R q + r``: the leg swap of a configuration [rad]."""
        t = self.tree
        return ca.DM(np.asarray(t.relabel, dtype=float)) @ q + ca.DM(t.relabel_offset)


def _dot(row: np.ndarray, v):
    """``row . v`` for a constant row, skipping zeros (smaller expressions)."""
    out = 0.0
    for i, a in enumerate(row):
        if a != 0.0:
            out += float(a) * v[i]
    return out
