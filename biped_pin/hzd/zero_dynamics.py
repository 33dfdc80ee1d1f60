"""Exact zero dynamics of a Bezier gait and its closed-form restricted Poincare map.

On the constraint surface ``q = Phi(q1) = [q1, h(s(q1))]`` the first (unactuated) row of
``D ddq + C dq + G = B u`` gives, with ``dq = Phi' dq1`` and ``ddq = Phi' ddq1 + Phi'' dq1^2``,

    ddq1 = -a(q1) dq1^2 - b(q1),
    a = (D_1 . Phi'' + [C(q, Phi') Phi']_1) / (D_1 . Phi'),    b = G_1 / (D_1 . Phi'),

with every coupling term kept (D_1 is the first row of D). With ``w = dq1^2``,
``dw/dq1 = 2 ddq1`` is linear in w, so over one step (s from 0 to 1, ``dq1 = delta ds``,
``delta = q1- - q1+``)

    w(s) = Psi(s) (w+ - I(s)),   Psi(s) = exp(-int_0^s 2 delta a),   I(s) = int_0^s 2 delta b / Psi,

and one step maps ``w+`` to ``w- = Psi(1) w+ - Psi(1) I(1)`` affinely. The impact gives
``dq1+ = k dq1-`` (k from the impact map of the unit surface velocity), so ``w+ = k^2 w-`` and the
fixed point ``w-* = -Psi(1) I(1) / (1 - Psi(1) k^2)`` and the slope ``Psi(1) k^2`` of the restricted
Poincare map (the eigenvalue of the hybrid zero dynamics) come in closed form (Westervelt,
Grizzle, Koditschek 2003). The integrals are Chebyshev quadratures, accurate to round-off for the
smooth integrands of a Bezier gait.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._chebyshev import ChebyshevGrid
from .._validation import as_vector
from ..exceptions import ParameterError
from .gait import BezierGait, require_two_outputs

if TYPE_CHECKING:
    from ..robot.model import PlanarBiped

__all__ = ["DEFAULT_NODES", "PeriodicOrbit", "SurfaceTerms", "ZeroDynamics"]

#: Chebyshev nodes of the step quadratures (degree 47 interpolation: round-off accuracy for
#: Bezier gaits of order <= 8 on this robot; tests compare against brute-force integration).
DEFAULT_NODES = 48
#: Default number of samples of the orbit returned to users (uniform in s, ends included).
DEFAULT_SAMPLES = 101
# Dense grid [-] on which w(s) > 0 is checked (stall detection).
_STALL_CHECK_POINTS = 401


@dataclass(frozen=True)
class SurfaceTerms:
    """Coefficients of the zero dynamics at phases ``s`` (arrays over s).

    The torque and the ground reaction force are affine in ``w = dq1^2`` on the surface:
    ``u = u0 + u1 w``, ``F = f0 + f1 w``.
    """

    s: np.ndarray
    q: np.ndarray  # (N, nq) rad
    dq_dq1: np.ndarray  # (N, nq) Phi'
    a: np.ndarray  # (N,) 1/rad
    b: np.ndarray  # (N,) 1/s^2
    u0: np.ndarray  # (N, nu) N m
    u1: np.ndarray  # (N, nu) N m s^2
    f0: np.ndarray  # (N, 2) N
    f1: np.ndarray  # (N, 2) N s^2
    denominator: np.ndarray  # (N,) D_1 . Phi'  [kg m^2]
    swing_foot: np.ndarray  # (N, 2) m


@dataclass(frozen=True)
class PeriodicOrbit:
    """The periodic orbit of the hybrid zero dynamics (or why there is none).

    Scalars are NaN when ``exists`` is False. Arrays are sampled on ``s`` (uniform in [0, 1]).

    Attributes:
        exists: True when a periodic orbit exists (it may still be unstable: see ``stable``).
        message: what was found, in words.
        dq1_minus: stance-leg rate at touchdown [rad/s] (< 0 walking forward).
        dq1_plus: stance-leg rate right after impact [rad/s].
        impact_gain: k with ``dq1+ = k dq1-`` [-].
        slope: slope of the restricted Poincare map, the eigenvalue of the hybrid zero dynamics [-].
        step_map: ``(A, c)`` of the affine step ``w- = A w+ + c`` [-, rad^2/s^2].
        period: step duration [s].
        step_length: distance from the stance foot to the swing foot at touchdown [m].
        speed: average walking speed ``step_length / period`` [m/s].
        cost: integral of ``|u|^2 dt`` over the step divided by the step length [N^2 m s].
        cost_of_transport: mechanical cost of transport ``int sum |u_i dq_i| dt / (m g L)`` [-].
        peak_torque: max |u_i| over the step [N m].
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
    dq1_minus: float = math.nan
    dq1_plus: float = math.nan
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
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    dq: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    u: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    grf: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    swing_height: np.ndarray = field(default_factory=lambda: np.zeros(0))
    swing_x: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def stable(self) -> bool:
        """True when the orbit exists and ``|slope| < 1``."""
        return bool(self.exists and abs(self.slope) < 1.0)

    def figures(self) -> dict:
        """The scalar figures as a JSON-ready dict."""
        keys = (
            "dq1_minus", "dq1_plus", "impact_gain", "slope", "period", "step_length", "speed",
            "cost", "cost_of_transport", "peak_torque", "min_normal_force",
            "max_friction_ratio", "impact_friction_ratio", "liftoff_velocity",
        )  # fmt: skip
        out = {"exists": self.exists, "stable": self.stable, "message": self.message}
        out.update({k: float(getattr(self, k)) for k in keys})
        out["impact_impulse"] = [float(v) for v in self.impact_impulse]
        return out


class ZeroDynamics:
    """The zero dynamics of ``gait`` on ``biped``: a 2-D system in ``(q1, dq1)``.

    Args:
        biped: the robot.
        gait: its Bezier gait (need not be impact invariant; then the restricted map projects the
            post-impact state onto the surface through dq1+ only, and ``invariance`` says how far
            off that is).
        nodes: Chebyshev nodes of the step quadratures.
    """

    def __init__(self, biped: PlanarBiped, gait: BezierGait, nodes: int = DEFAULT_NODES) -> None:
        require_two_outputs(biped, "ZeroDynamics")
        if not isinstance(nodes, int) or nodes < 8:
            raise ParameterError(f"nodes must be an integer >= 8, got {nodes!r}")
        self.biped = biped
        self.gait = gait
        self.grid = ChebyshevGrid(nodes)
        self._node_terms = self.surface_terms(self.grid.nodes)
        den = self._node_terms.denominator
        self._singular = bool(np.any(den * den[0] <= 0) or not np.isfinite(den).all())
        # Impact of the unit surface velocity at touchdown: dq1+ = k dq1- (linear in dq1-).
        tangent = gait.velocity(gait.q1_minus, 1.0)
        self._unit_impact = biped.impact_map(np.r_[gait.configuration(gait.q1_minus), tangent])
        self.impact_gain = float(self._unit_impact.x_plus[3])
        with np.errstate(all="ignore"):  # a singular gait gives inf/nan, reported by `singular`
            self._step_map = self._integrate_step(self._node_terms)
        if not all(np.isfinite(self._step_map[k]) for k in ("A", "c")):
            self._singular = True

    @property
    def singular(self) -> bool:
        """True when ``D_1 . dq/dq1`` vanishes on the step: the zero dynamics are undefined."""
        return self._singular

    # ------------------------------------------------------------------ pointwise quantities
    def surface_terms(self, s: np.ndarray) -> SurfaceTerms:
        """Zero-dynamics coefficients, torque and force terms at phases ``s``."""
        b = self.biped
        g = self.gait
        s = np.atleast_1d(np.asarray(s, dtype=float))
        delta = g.delta_q1
        q1 = g.q1_plus + s * delta
        hq, dh, ddh = g.h(s), g.dh(s), g.ddh(s)
        n = s.size
        q = np.column_stack([q1, hq.T])
        d1 = np.column_stack([np.ones(n), (dh / delta).T])  # Phi'
        d2 = np.column_stack([np.zeros(n), (ddh / delta**2).T])  # Phi''
        a = np.empty(n)
        bb = np.empty(n)
        den = np.empty(n)
        u0 = np.empty((n, 2))
        u1 = np.empty((n, 2))
        f0 = np.empty((n, 2))
        f1 = np.empty((n, 2))
        foot = np.empty((n, 2))
        B = b.input_matrix
        zero = np.zeros(b.nq)
        for i in range(n):
            # Stance dynamics at rest (gravity only) and moving along the surface at unit rate.
            rest = b._stance_terms(q[i], zero)
            moving = b._stance_terms(q[i], d1[i])
            D, G = rest.D, rest.h
            quad = moving.h - G  # C(q, Phi') Phi'
            den[i] = D[0] @ d1[i]
            a[i] = (D[0] @ d2[i] + quad[0]) / den[i]
            bb[i] = G[0] / den[i]
            # tau = D (Phi' ddq1 + Phi'' w) + quad w + G with ddq1 = -a w - b: affine in w.
            tau0 = G - D @ d1[i] * bb[i]
            tau1 = D @ (d2[i] - d1[i] * a[i]) + quad
            u0[i] = B.T @ tau0
            u1[i] = B.T @ tau1
            # Ground reaction = the stance constraint's force, affine in w as well: f0 at w = 0
            # (ddq = -Phi' b), f1 the part proportional to w (its velocity part is quadratic).
            f0[i] = rest.grf_matrix @ (-d1[i] * bb[i]) + rest.grf_bias
            f1[i] = rest.grf_matrix @ (d2[i] - d1[i] * a[i]) + moving.grf_bias - rest.grf_bias
            foot[i] = b.swing_foot_position(q[i])
        return SurfaceTerms(s, q, d1, a, bb, u0, u1, f0, f1, den, foot)

    def interpolated_terms(self, s: np.ndarray) -> SurfaceTerms:
        """:meth:`surface_terms` at phases ``s``, interpolated from the Chebyshev nodes.

        The terms are smooth in s, so the degree ``nodes - 1`` interpolant is accurate to
        round-off; the configuration and its derivative come from the gait exactly.
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        nt = self._node_terms
        g = self.gait

        def interp(values: np.ndarray) -> np.ndarray:
            coeffs = self.grid.coefficients(np.asarray(values).T)
            return np.asarray(self.grid.evaluate(coeffs, s)).T

        q = g.configuration(g.q1_plus + s * g.delta_q1).reshape(-1, 3)
        d1 = np.column_stack([np.ones(s.size), (g.dh(s) / g.delta_q1).T])
        return SurfaceTerms(
            s=s,
            q=q,
            dq_dq1=d1,
            a=interp(nt.a),
            b=interp(nt.b),
            u0=interp(nt.u0),
            u1=interp(nt.u1),
            f0=interp(nt.f0),
            f1=interp(nt.f1),
            denominator=interp(nt.denominator),
            swing_foot=interp(nt.swing_foot),
        )

    def _point(self, q1: float, dq1: float) -> tuple[SurfaceTerms, float]:
        """Validated (q1, dq1) and the surface terms there."""
        q1v, dq1v = as_vector([q1, dq1], 2, "(q1, dq1)")
        return self.surface_terms(np.array([self.gait.phase_of_q1(q1v)])), float(dq1v)

    def acceleration(self, q1: float, dq1: float) -> float:
        """``ddq1`` [rad/s^2] of the zero dynamics at ``(q1, dq1)``."""
        terms, dq1 = self._point(q1, dq1)
        return float(-terms.a[0] * dq1**2 - terms.b[0])

    def rhs(self, t: float, z: np.ndarray) -> np.ndarray:
        """``d/dt [q1, dq1]`` for ``scipy.integrate.solve_ivp``."""
        return np.array([z[1], self.acceleration(z[0], z[1])])

    def state(self, q1: float, dq1: float) -> np.ndarray:
        """Full state ``[q, dq]`` on the surface."""
        return self.gait.state(q1, dq1)

    def torque(self, q1: float, dq1: float) -> np.ndarray:
        """Torque u [N m] that holds the robot on the surface at ``(q1, dq1)``."""
        terms, dq1 = self._point(q1, dq1)
        return terms.u0[0] + terms.u1[0] * dq1**2

    def ground_reaction(self, q1: float, dq1: float) -> np.ndarray:
        """Ground reaction ``[F_T, F_N]`` [N] on the stance foot at ``(q1, dq1)``."""
        terms, dq1 = self._point(q1, dq1)
        return terms.f0[0] + terms.f1[0] * dq1**2

    # -------------------------------------------------------------------------- the step map
    def _integrate_step(self, terms: SurfaceTerms) -> dict:
        delta = self.gait.delta_q1
        lnpsi = -self.grid.cumulative_integral(2.0 * delta * terms.a)
        psi_nodes = np.exp(self.grid.evaluate(lnpsi, self.grid.nodes))
        I = self.grid.cumulative_integral(2.0 * delta * terms.b / psi_nodes)
        psi1 = float(np.exp(self.grid.evaluate(lnpsi, 1.0)))
        I1 = float(self.grid.evaluate(I, 1.0))
        return {"lnpsi": lnpsi, "I": I, "A": psi1, "c": -psi1 * I1}

    @property
    def step_map(self) -> tuple[float, float]:
        """``(A, c)`` with ``w- = A w+ + c`` over one continuous phase, ``w = dq1^2``."""
        return self._step_map["A"], self._step_map["c"]

    def w_along_step(self, w_plus: float, s: np.ndarray) -> np.ndarray:
        """``w(s) = dq1^2`` [rad^2/s^2] along the step from ``w+`` (negative: stalled)."""
        sm = self._step_map
        psi = np.exp(self.grid.evaluate(sm["lnpsi"], s))
        return psi * (w_plus - self.grid.evaluate(sm["I"], s))

    def restricted_map(self, dq1_minus: float) -> float:
        """One step of the restricted Poincare map: touchdown rate -> next touchdown rate.

        Returns NaN when the robot stalls (dq1 reaches zero) during the step.
        """
        if not (math.isfinite(dq1_minus) and dq1_minus < 0):
            raise ParameterError(
                f"dq1_minus must be a finite negative rate [rad/s], got {dq1_minus}"
            )
        w_plus = (self.impact_gain * dq1_minus) ** 2
        w = self.w_along_step(w_plus, np.linspace(0.0, 1.0, _STALL_CHECK_POINTS))
        if np.min(w) <= 0.0:
            return math.nan
        return -math.sqrt(w[-1])

    # ------------------------------------------------------------------------ periodic orbit
    def periodic_orbit(self, n_samples: int = DEFAULT_SAMPLES) -> PeriodicOrbit:
        """The fixed point of the restricted Poincare map, in closed form, and its orbit.

        Args:
            n_samples: number of samples of the orbit (uniform in s, both ends included).
        """
        if not isinstance(n_samples, int) or n_samples < 2:
            raise ParameterError(f"n_samples must be an integer >= 2, got {n_samples!r}")
        return self._orbit(np.linspace(0.0, 1.0, n_samples))

    def _orbit(
        self, s_samples: np.ndarray, sample_terms: SurfaceTerms | None = None
    ) -> PeriodicOrbit:
        gait = self.gait
        if self._singular:
            return PeriodicOrbit(
                False,
                "no orbit: D_1 . dq/dq1 changes sign along the step, so the zero dynamics are "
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
                f"no orbit: the restricted map's fixed point has dq1-^2 = {w_minus:.4g} <= 0; the "
                "step cannot be repeated with the robot moving forward",
                impact_gain=k,
                slope=lam,
                step_map=(A, c),
            )
        w_plus = k**2 * w_minus
        dense = np.linspace(0.0, 1.0, _STALL_CHECK_POINTS)
        w_dense = self.w_along_step(w_plus, dense)
        if np.min(w_dense) <= 0.0:
            s_stall = float(dense[np.argmax(w_dense <= 0.0)])
            return PeriodicOrbit(
                False,
                f"no orbit: dq1 reaches zero at s = {s_stall:.3f}; the robot stalls and falls back",
                impact_gain=k,
                slope=lam,
                step_map=(A, c),
            )
        dq1_minus = -math.sqrt(w_minus)
        dq1_plus = k * dq1_minus
        delta = gait.delta_q1
        # Time: dt = |delta| ds / sqrt(w); quadratures on the Chebyshev nodes.
        w_nodes = self.w_along_step(w_plus, self.grid.nodes)
        inv_rate = abs(delta) / np.sqrt(w_nodes)
        t_series = self.grid.cumulative_integral(inv_rate)
        period = float(self.grid.evaluate(t_series, 1.0))
        nt = self._node_terms
        u_nodes = nt.u0 + nt.u1 * w_nodes[:, None]
        qb_rate = nt.dq_dq1 * (-np.sqrt(w_nodes))[:, None]  # dq along the orbit
        power = np.abs(u_nodes * (self.biped.input_matrix.T @ qb_rate.T).T).sum(axis=1)
        energy_u2 = float(
            self.grid.evaluate(self.grid.cumulative_integral((u_nodes**2).sum(1) * inv_rate), 1.0)
        )
        work = float(self.grid.evaluate(self.grid.cumulative_integral(power * inv_rate), 1.0))
        x_minus = gait.pre_impact_state(dq1_minus)
        step_length = float(self.biped.swing_foot_position(x_minus[:3])[0])
        impact = self.biped.impact_map(x_minus)
        # Samples along the orbit.
        st = sample_terms if sample_terms is not None else self.interpolated_terms(s_samples)
        w_s = self.w_along_step(w_plus, st.s)
        rate = -np.sqrt(np.maximum(w_s, 0.0))
        u = st.u0 + st.u1 * w_s[:, None]
        grf = st.f0 + st.f1 * w_s[:, None]
        fn = grf[:, 1]
        ratio = np.where(fn > 0, np.abs(grf[:, 0]) / np.where(fn > 0, fn, 1.0), np.inf)
        t = self.grid.evaluate(t_series, st.s)
        weight = self.biped.total_mass * self.biped.gravity
        return PeriodicOrbit(
            exists=True,
            message=(
                f"periodic orbit with dq1- = {dq1_minus:.6g} rad/s, slope {lam:.4g} "
                f"({'stable' if abs(lam) < 1 else 'unstable'})"
            ),
            dq1_minus=dq1_minus,
            dq1_plus=dq1_plus,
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
            impact_impulse=impact.impulse,
            impact_friction_ratio=impact.friction_ratio,
            liftoff_velocity=float(impact.swing_foot_velocity[1]),
            s=st.s.copy(),
            t=t,
            q=st.q.copy(),
            dq=st.dq_dq1 * rate[:, None],
            u=u,
            grf=grf,
            swing_height=st.swing_foot[:, 1].copy(),
            swing_x=st.swing_foot[:, 0].copy(),
        )

    def _integral(self, values: np.ndarray) -> float:
        """``int_0^1 f ds`` of samples at the Chebyshev nodes."""
        return float(self.grid.evaluate(self.grid.cumulative_integral(values), 1.0))

    def __repr__(self) -> str:
        return f"ZeroDynamics(gait={self.gait!r})"
