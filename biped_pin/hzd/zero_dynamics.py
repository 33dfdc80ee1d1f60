"""Exact zero dynamics of a Bezier gait and its closed-form restricted Poincare map.

In the coordinates ``z = H q + z0 = [theta, y_a]`` (the phase variable and the actuated
coordinates; see :class:`~biped_pin.hzd.gait.OutputMap`) the surface is
``z = Phi(theta) = [theta, h(s(theta))]``, and the inputs act on the actuated coordinates only,
so the first row of ``D_z ddz + C_z dz + G_z = [0; u]`` is unactuated. With ``dz = Phi' dtheta``
and ``ddz = Phi' ddtheta + Phi'' dtheta^2`` it gives

    ddtheta = -a(theta) dtheta^2 - b(theta),
    a = (D_1 . Phi'' + [C(z, Phi') Phi']_1) / (D_1 . Phi'),    b = G_1 / (D_1 . Phi'),

with every coupling term kept (D_1 is the first row of D_z). With ``w = dtheta^2``,
``dw/dtheta = 2 ddtheta`` is linear in w, so over one step (s from 0 to 1,
``dtheta = delta ds``, ``delta = theta- - theta+``)

    w(s) = Psi(s) (w+ - I(s)),   Psi(s) = exp(-int_0^s 2 delta a),   I(s) = int_0^s 2 delta b / Psi,

and one step maps ``w+`` to ``w- = Psi(1) w+ - Psi(1) I(1)`` affinely. The impact gives
``dtheta+ = k dtheta-`` (k from the impact map of the unit surface velocity), so
``w+ = k^2 w-`` and the fixed point ``w-* = -Psi(1) I(1) / (1 - Psi(1) k^2)`` and the slope
``Psi(1) k^2`` of the restricted Poincare map (the eigenvalue of the hybrid zero dynamics) come
in closed form (Westervelt, Grizzle, Koditschek 2003). The integrals are Chebyshev quadratures,
accurate to round-off for the smooth integrands of a Bezier gait. The same code serves every
robot: the 3-link biped (z = q, theta = q1) and RABBIT alike.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._chebyshev import ChebyshevGrid
from .._jit import kernel
from .._repr import compact_repr
from .._validation import as_vector
from ..exceptions import GaitError, ParameterError
from ..robot.model import PlanarBiped as _Robot
from ..robot.planar_tree import planar_tree, surface_kernel
from .bezier import bernstein
from .gait import BezierGait

if TYPE_CHECKING:
    from ..robot.model import PlanarBiped

__all__ = ["DEFAULT_NODES", "PeriodicOrbit", "SurfaceTerms", "ZeroDynamics"]

#: Chebyshev nodes of the step quadratures (degree 47 interpolation: round-off accuracy for
#: Bezier gaits of order <= 8 on this robot; tests compare against brute-force integration).
DEFAULT_NODES = 48
#: Most Chebyshev nodes a step may use (beyond, round-off grows and memory runs out).
MAX_NODES = 4096
#: Default number of samples of the orbit returned to users (uniform in s, ends included).
DEFAULT_SAMPLES = 101
# Dense grid [-] on which w(s) > 0 is checked (stall detection).
_STALL_CHECK_POINTS = 401
_TOUCHDOWN = np.array([1.0])  # the phase s at touchdown, as an array of phases


@dataclass(frozen=True)
class SurfaceTerms:
    """Coefficients of the zero dynamics at phases ``s`` (arrays over s).

    The torque and the ground reaction force are affine in ``w = dtheta^2`` on the surface:
    ``u = u0 + u1 w``, ``F = f0 + f1 w``.
    """

    s: np.ndarray
    q: np.ndarray  # (N, nq) rad
    dq_dtheta: np.ndarray  # (N, nq) dq/dtheta on the surface (model coordinates)
    a: np.ndarray  # (N,) 1/rad
    b: np.ndarray  # (N,) 1/s^2
    u0: np.ndarray  # (N, nu) N m
    u1: np.ndarray  # (N, nu) N m s^2
    f0: np.ndarray  # (N, 2) N
    f1: np.ndarray  # (N, 2) N s^2
    denominator: np.ndarray  # (N,) D_1 . Phi' in z coordinates [kg m^2]
    swing_foot: np.ndarray  # (N, 2) m

    def __repr__(self) -> str:
        return compact_repr(self)


@dataclass(frozen=True)
class PeriodicOrbit:
    """The periodic orbit of the hybrid zero dynamics (or why there is none).

    Scalars are NaN when ``exists`` is False. Arrays are sampled on ``s`` (uniform in [0, 1]).

    Attributes:
        exists: True when a periodic orbit exists (it may still be unstable: see ``stable``).
        message: what was found, in words.
        dtheta_minus: phase-variable rate at touchdown [rad/s] (its sign: theta- - theta+).
        dtheta_plus: phase-variable rate right after impact [rad/s].
        impact_gain: k with ``dtheta+ = k dtheta-`` [-].
        slope: slope of the restricted Poincare map, the eigenvalue of the hybrid zero dynamics [-].
        step_map: ``(A, c)`` of the affine step ``w- = A w+ + c`` [-, rad^2/s^2].
        period: step duration [s].
        step_length: distance from the stance foot to the swing foot at touchdown [m].
        speed: average walking speed ``step_length / period`` [m/s].
        cost: integral of ``|u|^2 dt`` over the step divided by the step length [N^2 m s].
        cost_of_transport: mechanical cost of transport ``int sum |u_i dq_i| dt / (m g L)`` [-].
        peak_torque: max ``|u_i|`` over the step [N m].
        min_normal_force: min of the stance foot's normal force over the step [N].
        max_friction_ratio: max of ``|F_T| / F_N`` over the step [-].
        impact_impulse: ``[F_T, F_N]`` of the touchdown impulse [N s].
        impact_friction_ratio: ``|F_T| / F_N`` of the impulse [-].
        liftoff_velocity: vertical velocity of the new swing foot right after impact [m/s].
        s, t: phase [-] and time since impact [s] of the samples.
        q, dq: configurations [rad] and velocities [rad/s], shape (N, nq).
        u: torques [N m], shape (N, nu).
        grf: ground reaction force ``[F_T, F_N]`` on the stance foot [N], shape (N, 2).
        swing_height: swing-foot height [m], shape (N,).
        swing_x: swing-foot horizontal position relative to the stance foot [m], shape (N,).
    """

    exists: bool
    message: str
    dtheta_minus: float = math.nan
    dtheta_plus: float = math.nan
    impact_gain: float = math.nan
    slope: float = math.nan
    step_map: tuple[float, float] = (math.nan, math.nan)
    period: float = math.nan
    step_length: float = math.nan
    speed: float = math.nan
    cost: float = math.nan
    cost_of_transport: float = math.nan
    peak_torque: float = math.nan
    min_normal_force: float = math.nan
    max_friction_ratio: float = math.nan
    impact_impulse: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    impact_friction_ratio: float = math.nan
    liftoff_velocity: float = math.nan
    s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    dq: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    u: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    grf: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    swing_height: np.ndarray = field(default_factory=lambda: np.zeros(0))
    swing_x: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __repr__(self) -> str:
        return compact_repr(
            self, "exists", "dtheta_minus", "period", "step_length", "speed", "slope", "message"
        )

    @property
    def stable(self) -> bool:
        """True when the orbit exists and ``|slope| < 1``."""
        return bool(self.exists and abs(self.slope) < 1.0)

    def figures(self) -> dict:
        """The scalar figures as a JSON-ready dict."""
        keys = (
            "dtheta_minus",
            "dtheta_plus",
            "impact_gain",
            "slope",
            "period",
            "step_length",
            "speed",
            "cost",
            "cost_of_transport",
            "peak_torque",
            "min_normal_force",
            "max_friction_ratio",
            "impact_friction_ratio",
            "liftoff_velocity",
        )
        out = {"exists": self.exists, "stable": self.stable, "message": self.message}
        out.update({k: float(getattr(self, k)) for k in keys})
        out["impact_impulse"] = [float(v) for v in self.impact_impulse]
        return out


@functools.lru_cache(maxsize=32)
def _bernstein_bases(order: int, phases: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bernstein bases of orders M, M - 1 and M - 2 (for h, dh/ds, d2h/ds2) at the phases
    packed in ``phases`` (a float64 buffer): the grids a ZeroDynamics uses are few and fixed,
    so the optimizer's many gaits of one order share them."""
    s = np.frombuffer(phases, dtype=float)
    bases = tuple(bernstein(max(order - k, 0), s) for k in range(3))
    for basis in bases:
        basis.flags.writeable = False
    return bases


def _outputs_at(alpha: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """h, dh/ds and d2h/ds2 [rad] at phases s (1-D), each (m, len(s)): the Bezier formulas of
    :mod:`biped_pin.hzd.bezier` on cached bases."""
    order = alpha.shape[1] - 1
    b0, b1, b2 = _bernstein_bases(order, np.ascontiguousarray(s, dtype=float).tobytes())
    h = alpha @ b0
    dh = (order * np.diff(alpha, axis=1)) @ b1 if order >= 1 else np.zeros_like(h)
    ddh = (order * (order - 1) * np.diff(alpha, n=2, axis=1)) @ b2 if order >= 2 else 0.0 * h
    return h, dh, ddh


@kernel(nogil=True)
def _surface_algebra(Hi, d1, d2, D, h_rest, h_moving, W, w_rest, w_moving):  # pragma: no cover
    """The zero-dynamics coefficients from the dynamics at the nodes (see surface_terms), in
    z = H q coordinates: one loop over the nodes instead of numpy calls on tiny arrays."""
    n, nq = d1.shape
    a, bb, den = np.empty(n), np.empty(n), np.empty(n)
    u0, u1 = np.empty((n, nq - 1)), np.empty((n, nq - 1))
    f0, f1 = np.empty((n, 2)), np.empty((n, 2))
    Dz = np.empty((nq, nq))
    G, quad, along, tau = np.empty(nq), np.empty(nq), np.empty(nq), np.empty(nq)
    Wz = np.empty((2, nq))
    for k in range(n):
        # D_z = Hi^T D Hi, G = Hi^T h(rest), quad = Hi^T (h(moving) - h(rest)), W_z = W Hi.
        for i in range(nq):
            G[i] = 0.0
            quad[i] = 0.0
            for r in range(nq):
                G[i] += Hi[r, i] * h_rest[k, r]
                quad[i] += Hi[r, i] * (h_moving[k, r] - h_rest[k, r])
            for j in range(nq):
                acc = 0.0
                for r in range(nq):
                    row = 0.0
                    for c in range(nq):
                        row += D[k, r, c] * Hi[c, j]
                    acc += Hi[r, i] * row
                Dz[i, j] = acc
        for i in range(2):
            for j in range(nq):
                acc = 0.0
                for r in range(nq):
                    acc += W[k, i, r] * Hi[r, j]
                Wz[i, j] = acc
        d0 = 0.0
        e0 = 0.0
        for j in range(nq):
            d0 += Dz[0, j] * d1[k, j]
            e0 += Dz[0, j] * d2[k, j]
        den[k] = d0
        a[k] = (e0 + quad[0]) / d0
        bb[k] = G[0] / d0
        for j in range(nq):
            along[j] = d2[k, j] - d1[k, j] * a[k]
        # tau = D (Phi' ddtheta + Phi'' w) + quad w + G with ddtheta = -a w - b: u0 + u1 w.
        for i in range(nq):
            t0 = 0.0
            t1 = 0.0
            for j in range(nq):
                t0 += Dz[i, j] * d1[k, j]
                t1 += Dz[i, j] * along[j]
            tau[i] = G[i] - t0 * bb[k]
            if i > 0:
                u0[k, i - 1] = tau[i]
                u1[k, i - 1] = t1 + quad[i]
        for i in range(2):
            g0 = 0.0
            g1 = 0.0
            for j in range(nq):
                g0 += Wz[i, j] * (-d1[k, j] * bb[k])
                g1 += Wz[i, j] * along[j]
            f0[k, i] = g0 + w_rest[k, i]
            f1[k, i] = g1 + w_moving[k, i] - w_rest[k, i]
    return a, bb, u0, u1, f0, f1, den


def _tree_arrays(biped) -> tuple | None:
    """The robot's compiled planar tree, or None (not a loaded robot: the Pinocchio path)."""
    if not isinstance(biped, _Robot):
        return None
    return planar_tree(biped).arrays


class ZeroDynamics:
    """The zero dynamics of ``gait`` on ``biped``: a 2-D system in ``(theta, dtheta)``.

    Args:
        biped: the robot (one degree of underactuation: n coordinates, n - 1 inputs).
        gait: its Bezier gait (need not be impact invariant; then the restricted map projects the
            post-impact state onto the surface through dtheta+ only, and ``invariance`` says how
            far off that is).
        nodes: Chebyshev nodes of the step quadratures.

    Attributes:
        grid: the Chebyshev grid of the step.
        node_terms: the surface terms (:meth:`surface_terms`) at the grid's nodes.
        q_minus: the touchdown posture [rad].
        touchdown_tangent: ``dq/dtheta`` at touchdown [-].
        unit_impact: the impact of the touchdown state ``[q_minus, touchdown_tangent]`` (the
            impact is linear in the velocity: scale it by dtheta-).
        impact_gain: ``dtheta+ / dtheta-`` through the impact [-].

    Raises:
        GaitError: when the gait's coordinates or outputs are not the robot's.
    """

    def __init__(self, biped: PlanarBiped, gait: BezierGait, nodes: int = DEFAULT_NODES) -> None:
        if not isinstance(gait, BezierGait):
            raise GaitError(f"gait must be a BezierGait, got {type(gait).__name__}")
        gait.outputs.check_robot(biped, "ZeroDynamics")
        if not isinstance(nodes, int) or isinstance(nodes, bool) or not 8 <= nodes <= MAX_NODES:
            raise ParameterError(f"nodes must be an integer from 8 to {MAX_NODES}, got {nodes!r}")
        self.biped = biped
        self.gait = gait
        self._Hinv = gait.outputs.Hinv
        self._tree = _tree_arrays(biped)
        # Walking forward, the phase variable moves from theta+ to theta-: dtheta has this sign.
        self.direction = 1.0 if gait.delta_theta > 0 else -1.0
        self.grid = ChebyshevGrid(nodes)
        self.node_terms = self.surface_terms(self.grid.nodes)
        den = self.node_terms.denominator
        self._singular = bool(np.any(den * den[0] <= 0) or not np.isfinite(den).all())
        # Impact of the unit surface velocity at touchdown: dtheta+ = k dtheta- (linear).
        n = biped.nq
        hq, dh, _ = _outputs_at(gait.alpha, _TOUCHDOWN)
        self.q_minus = self._Hinv @ np.r_[gait.theta_minus - gait.outputs.phase_offset, hq[:, 0]]
        # dq/dtheta at s = 1
        self.touchdown_tangent = self._Hinv @ np.r_[1.0, dh[:, 0] / gait.delta_theta]
        self.unit_impact = biped.impact_map(np.r_[self.q_minus, self.touchdown_tangent])
        self.impact_gain = float(gait.outputs.c @ self.unit_impact.x_plus[n:])
        with np.errstate(all="ignore"):  # a singular gait gives inf/nan, reported by `singular`
            self._step_map = self._integrate_step(self.node_terms)
        if not all(np.isfinite(self._step_map[k]) for k in ("A", "c")):
            self._singular = True

    @property
    def singular(self) -> bool:
        """True when ``D_1 . dz/dtheta`` vanishes on the step: the zero dynamics are undefined."""
        return self._singular

    # ------------------------------------------------------------------ pointwise quantities
    def surface_terms(self, s: np.ndarray) -> SurfaceTerms:
        """Zero-dynamics coefficients, torque and force terms at phases ``s``."""
        g = self.gait
        Hi = self._Hinv
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if s.ndim != 1:
            s = s.reshape(-1)
        delta = g.delta_theta
        theta = g.theta_plus + s * delta
        hq, dh, ddh = _outputs_at(g.alpha, s)
        n = s.size
        z = np.column_stack([theta - g.outputs.phase_offset, hq.T])
        d1 = np.column_stack([np.ones(n), (dh / delta).T])  # Phi' in z
        d2 = np.column_stack([np.zeros(n), (ddh / delta**2).T])  # Phi'' in z
        q = z @ Hi.T
        dq = d1 @ Hi.T
        dynamics = self._node_dynamics(q, dq)
        foot = dynamics[-1]
        a, bb, u0, u1, f0, f1, den = _surface_algebra(
            np.ascontiguousarray(Hi), d1, d2, *dynamics[:-1]
        )
        return SurfaceTerms(s, q, dq, a, bb, u0, u1, f0, f1, den, foot)

    def _node_dynamics(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, ...]:
        """D and h at rest and moving along the surface, the ground-reaction map and the swing
        foot at the configurations q (rows), from the compiled planar tree when the robot has
        one (the same numbers to round-off, without Python in the loop), else from Pinocchio."""
        b = self.biped
        n, nq = q.shape
        D = np.empty((n, nq, nq))
        h_rest, h_moving = np.empty((n, nq)), np.empty((n, nq))
        W = np.empty((n, 2, nq))
        w_rest, w_moving = np.empty((n, 2)), np.empty((n, 2))
        foot = np.empty((n, 2))
        arrays = self._tree
        if arrays is not None:
            surface_kernel(
                arrays,
                np.ascontiguousarray(q),
                np.ascontiguousarray(dq),
                D,
                h_rest,
                h_moving,
                W,
                w_rest,
                w_moving,
                foot,
            )
            return D, h_rest, h_moving, W, w_rest, w_moving, foot
        zero = np.zeros(nq)
        for i in range(n):
            rest = b.stance_dynamics_unchecked(q[i], zero)
            foot[i] = b.swing_foot_after_stance()  # same configuration: reuse the kinematics
            moving = b.stance_dynamics_unchecked(q[i], dq[i])
            D[i], h_rest[i], W[i], w_rest[i] = rest.D, rest.h, rest.grf_matrix, rest.grf_bias
            h_moving[i], w_moving[i] = moving.h, moving.grf_bias
        return D, h_rest, h_moving, W, w_rest, w_moving, foot

    def interpolated_terms(self, s: np.ndarray) -> SurfaceTerms:
        """:meth:`surface_terms` at phases ``s``, interpolated from the Chebyshev nodes.

        The terms are smooth in s, so the degree ``nodes - 1`` interpolant is accurate to
        round-off; the configuration and its derivative come from the gait exactly.
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        nt = self.node_terms
        # All the node terms in one (terms, nodes) stack: one fit and one evaluation.
        fields = ("a", "b", "u0", "u1", "f0", "f1", "denominator", "swing_foot")
        columns = [np.asarray(getattr(nt, f)).reshape(nt.s.size, -1) for f in fields]
        stack = np.concatenate(columns, axis=1).T
        values = self.grid.at(self.grid.coefficients(stack), s).T
        parts, start = {}, 0
        for f, col in zip(fields, columns, strict=True):
            width = col.shape[1]
            part = values[:, start : start + width]
            parts[f] = part[:, 0] if np.ndim(getattr(nt, f)) == 1 else part
            start += width
        q, d1 = self._surface_kinematics(s)
        return SurfaceTerms(s=s, q=q, dq_dtheta=d1, **parts)

    def _surface_kinematics(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """q [rad] and dq/dtheta [-] on the surface at phases s (1-D), each (len(s), nq)."""
        g = self.gait
        theta = g.theta_plus + s * g.delta_theta
        hq, dh, _ = _outputs_at(g.alpha, s)
        Hi = self._Hinv
        q = np.column_stack([theta - g.outputs.phase_offset, hq.T]) @ Hi.T
        d1 = np.column_stack([np.ones(s.size), (dh / g.delta_theta).T]) @ Hi.T
        return q, d1

    def surface_configurations(self, s: np.ndarray) -> np.ndarray:
        """Configurations q [rad] of the gait at phases ``s`` (1-D), shape (len(s), nq):
        ``gait.configuration`` on the zero dynamics' cached Bezier bases."""
        return self._surface_kinematics(np.atleast_1d(np.asarray(s, dtype=float)))[0]

    def swing_positions(self, s: np.ndarray) -> np.ndarray:
        """Swing-foot ``[x, z]`` [m] from the stance foot at phases ``s``, shape (len(s), 2),
        interpolated from the nodes (accurate to round-off)."""
        coefficients = self.grid.coefficients(self.node_terms.swing_foot.T)
        s = np.atleast_1d(np.asarray(s, dtype=float))
        return np.asarray(self.grid.at(coefficients, s)).T

    def swing_heights(self, s: np.ndarray) -> np.ndarray:
        """Swing-foot heights [m] at phases ``s``, interpolated from the nodes (accurate to
        round-off: the height is smooth in s)."""
        coefficients = self.grid.coefficients(self.node_terms.swing_foot[:, 1])
        return np.asarray(self.grid.at(coefficients, np.atleast_1d(np.asarray(s, dtype=float))))

    def _point(self, theta: float, dtheta: float) -> tuple[SurfaceTerms, float]:
        """Validated (theta, dtheta) and the surface terms there."""
        tv, dv = as_vector([theta, dtheta], 2, "(theta, dtheta)")
        return self.surface_terms(np.array([self.gait.phase_of_theta(tv)])), float(dv)

    def acceleration(self, theta: float, dtheta: float) -> float:
        """``ddtheta`` [rad/s^2] of the zero dynamics at ``(theta, dtheta)``."""
        terms, dtheta = self._point(theta, dtheta)
        return float(-terms.a[0] * dtheta**2 - terms.b[0])

    def rhs(self, t: float, z: np.ndarray) -> np.ndarray:
        """``d/dt [theta, dtheta]`` for ``scipy.integrate.solve_ivp``."""
        return np.array([z[1], self.acceleration(z[0], z[1])])

    def state(self, theta: float, dtheta: float) -> np.ndarray:
        """Full state ``[q, dq]`` on the surface."""
        return self.gait.state(theta, dtheta)

    def torque(self, theta: float, dtheta: float) -> np.ndarray:
        """Inputs u [N m] that hold the robot on the surface at ``(theta, dtheta)``."""
        terms, dtheta = self._point(theta, dtheta)
        return terms.u0[0] + terms.u1[0] * dtheta**2

    def ground_reaction(self, theta: float, dtheta: float) -> np.ndarray:
        """Ground reaction ``[F_T, F_N]`` [N] on the stance foot at ``(theta, dtheta)``."""
        terms, dtheta = self._point(theta, dtheta)
        return terms.f0[0] + terms.f1[0] * dtheta**2

    # -------------------------------------------------------------------------- the step map
    def _integrate_step(self, terms: SurfaceTerms) -> dict:
        delta = self.gait.delta_theta
        lnpsi = -self.grid.cumulative_integral(2.0 * delta * terms.a)
        psi_nodes = np.exp(self.grid.at(lnpsi, self.grid.nodes))
        I = self.grid.cumulative_integral(2.0 * delta * terms.b / psi_nodes)
        psi1 = float(np.exp(self.grid.at(lnpsi, 1.0)))
        I1 = float(self.grid.at(I, 1.0))
        return {"lnpsi": lnpsi, "I": I, "A": psi1, "c": -psi1 * I1}

    @property
    def step_map(self) -> tuple[float, float]:
        """``(A, c)`` with ``w- = A w+ + c`` over one continuous phase, ``w = dtheta^2``."""
        return self._step_map["A"], self._step_map["c"]

    def w_along_step(self, w_plus: float, s: np.ndarray) -> np.ndarray:
        """``w(s) = dtheta^2`` [rad^2/s^2] along the step from ``w+`` (negative: stalled)."""
        sm = self._step_map
        psi = np.exp(self.grid.at(sm["lnpsi"], s))
        return psi * (w_plus - self.grid.at(sm["I"], s))

    def restricted_map(self, dtheta_minus: float) -> float:
        """One step of the restricted Poincare map: touchdown rate -> next touchdown rate.

        Returns NaN when the robot stalls (dtheta reaches zero) during the step.

        Raises:
            ParameterError: for a rate that is not finite or moves the phase backward.
        """
        if isinstance(dtheta_minus, (bool, str)) or not (
            isinstance(dtheta_minus, (int, float, np.floating))
            and math.isfinite(dtheta_minus)
            and dtheta_minus * self.direction > 0
        ):
            sign = "positive" if self.direction > 0 else "negative"
            raise ParameterError(
                f"dtheta_minus must be a finite {sign} rate [rad/s] (the phase variable moves "
                f"from theta+ to theta-), got {dtheta_minus!r}"
            )
        w_plus = (self.impact_gain * dtheta_minus) ** 2
        w = self.w_along_step(w_plus, self.grid.uniform(_STALL_CHECK_POINTS))
        if np.min(w) <= 0.0:
            return math.nan
        return self.direction * math.sqrt(w[-1])

    # ------------------------------------------------------------------------ periodic orbit
    def periodic_orbit(self, n_samples: int = DEFAULT_SAMPLES) -> PeriodicOrbit:
        """The fixed point of the restricted Poincare map, in closed form, and its orbit.

        Args:
            n_samples: number of samples of the orbit (uniform in s, both ends included).
        """
        if not isinstance(n_samples, int) or n_samples < 2:
            raise ParameterError(f"n_samples must be an integer >= 2, got {n_samples!r}")
        return self._orbit(self.grid.uniform(n_samples))

    def _orbit(
        self, s_samples: np.ndarray, sample_terms: SurfaceTerms | None = None
    ) -> PeriodicOrbit:
        gait = self.gait
        if self._singular:
            return PeriodicOrbit(
                False,
                "no orbit: D_1 . dz/dtheta changes sign along the step, so the zero dynamics are "
                "singular (the gait asks the unactuated joint for an impossible motion)",
            )
        A, c = self.step_map
        k = self.impact_gain
        lam = A * k**2
        if abs(1.0 - lam) < 1e-14:
            return PeriodicOrbit(
                False, "no orbit: the restricted map has slope 1 (no isolated fixed point)"
            )
        w_minus = c / (1.0 - lam)
        if not w_minus > 0.0:
            return PeriodicOrbit(
                False,
                f"no orbit: the restricted map's fixed point has dtheta-^2 = {w_minus:.4g} <= 0; "
                "the step cannot be repeated with the robot moving forward",
                impact_gain=k,
                slope=lam,
                step_map=(A, c),
            )
        w_plus = k**2 * w_minus
        dense = self.grid.uniform(_STALL_CHECK_POINTS)
        w_dense = self.w_along_step(w_plus, dense)
        if np.min(w_dense) <= 0.0:
            s_stall = float(dense[np.argmax(w_dense <= 0.0)])
            return PeriodicOrbit(
                False,
                f"no orbit: dtheta reaches zero at s = {s_stall:.3f}; the robot stalls and falls "
                "back",
                impact_gain=k,
                slope=lam,
                step_map=(A, c),
            )
        dtheta_minus = self.direction * math.sqrt(w_minus)
        dtheta_plus = k * dtheta_minus
        delta = gait.delta_theta
        # Time: dt = |delta| ds / sqrt(w); quadratures on the Chebyshev nodes.
        w_nodes = self.w_along_step(w_plus, self.grid.nodes)
        inv_rate = abs(delta) / np.sqrt(w_nodes)
        t_series = self.grid.cumulative_integral(inv_rate)
        period = float(self.grid.at(t_series, 1.0))
        nt = self.node_terms
        u_nodes = nt.u0 + nt.u1 * w_nodes[:, None]
        qb_rate = nt.dq_dtheta * (self.direction * np.sqrt(w_nodes))[:, None]  # dq on the orbit
        power = np.abs(u_nodes * (self.biped.input_matrix.T @ qb_rate.T).T).sum(axis=1)
        energy_u2 = float(
            self.grid.at(self.grid.cumulative_integral((u_nodes**2).sum(1) * inv_rate), 1.0)
        )
        work = float(self.grid.at(self.grid.cumulative_integral(power * inv_rate), 1.0))
        step_length = float(self.biped.swing_foot_position(self.q_minus)[0])
        # The impact is linear in the pre-impact velocity: the unit impact scaled by dtheta-.
        impulse = dtheta_minus * self.unit_impact.impulse
        normal = impulse[1]
        impact_ratio = abs(impulse[0]) / normal if normal > 0 else math.inf
        # Samples along the orbit.
        st = sample_terms if sample_terms is not None else self.interpolated_terms(s_samples)
        w_s = self.w_along_step(w_plus, st.s)
        rate = self.direction * np.sqrt(np.maximum(w_s, 0.0))
        u = st.u0 + st.u1 * w_s[:, None]
        grf = st.f0 + st.f1 * w_s[:, None]
        fn = grf[:, 1]
        ratio = np.where(fn > 0, np.abs(grf[:, 0]) / np.where(fn > 0, fn, 1.0), np.inf)
        t = self.grid.at(t_series, st.s)
        weight = self.biped.total_mass * self.biped.gravity
        return PeriodicOrbit(
            exists=True,
            message=(
                f"periodic orbit with dtheta- = {dtheta_minus:.6g} rad/s, slope {lam:.4g} "
                f"({'stable' if abs(lam) < 1 else 'unstable'})"
            ),
            dtheta_minus=dtheta_minus,
            dtheta_plus=dtheta_plus,
            impact_gain=k,
            slope=lam,
            step_map=(A, c),
            period=period,
            step_length=step_length,
            speed=step_length / period,
            cost=energy_u2 / step_length,
            cost_of_transport=work / (weight * step_length),
            peak_torque=float(np.abs(u).max()),
            min_normal_force=float(fn.min()),
            max_friction_ratio=float(ratio.max()),
            impact_impulse=impulse,
            impact_friction_ratio=float(impact_ratio),
            liftoff_velocity=float(dtheta_minus * self.unit_impact.swing_foot_velocity[1]),
            s=st.s.copy(),
            t=t,
            q=st.q.copy(),
            dq=st.dq_dtheta * rate[:, None],
            u=u,
            grf=grf,
            swing_height=st.swing_foot[:, 1].copy(),
            swing_x=st.swing_foot[:, 0].copy(),
        )

    def step_integral(self, values: np.ndarray) -> float:
        """``int_0^1 f ds`` of samples at the Chebyshev nodes."""
        return float(self.grid.at(self.grid.cumulative_integral(values), 1.0))

    def __repr__(self) -> str:
        return f"ZeroDynamics(gait={self.gait!r})"
