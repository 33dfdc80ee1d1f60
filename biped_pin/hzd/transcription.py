"""The gait design problem as a smooth nonlinear program with exact derivatives (CasADi).

The same problem as :func:`~biped_pin.hzd.optimization.evaluate_gait_constraints`, written
symbolically so that CasADi differentiates it exactly: the touchdown posture, the impact map
with leg swap and the impact-invariant coefficients ``alpha[:, 0:2]``
(:meth:`~biped_pin.BezierGait.impact_invariant`), the zero dynamics at the Chebyshev nodes
(:class:`~biped_pin.ZeroDynamics`), its closed-form restricted Poincare map and every
constraint and cost, through the planar tree's dynamics
(:class:`~biped_pin.robot.symbolic.SymbolicTree`).

Two reformulations keep the program smooth where the closed form is not:

- the swing foot's touchdown height is an equality constraint with all touchdown outputs free
  (the numeric decoding solves one of them by Newton's method instead);
- the fixed point ``w- = dtheta-^2`` of the restricted map is a variable with the fixed-point
  equation ``w- = Psi(1) k^2 w- + c`` as a constraint (instead of ``c / (1 - Psi(1) k^2)``,
  which has a pole at slope 1).

Costs with absolute values (the cost of transport: positive and negative power both cost)
use slack variables at the nodes, ``|P| = P+ + P-`` with ``P+, P- >= 0`` (the quadrature
weights are positive, so a minimum has ``P+ P- = 0``): exact, and smooth.

Every row of the constraint vector has a name (what :class:`NLPRow` records), so a solver's
worst violation can be reported in words.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.polynomial import chebyshev as cheb

from .._chebyshev import ChebyshevGrid
from ..robot.planar_tree import planar_tree
from ..robot.symbolic import SymbolicTree
from .bezier import bernstein

__all__ = ["ENDS", "SLOTS", "NLPRow", "ReducedOrderNLP"]

#: The rates in the objective are clipped at this fraction of the stall bound (only infeasible
#: iterates reach it; a feasible gait has dtheta^2 >= min_speed_squared everywhere) [-].
RATE_CLIP = 0.5
#: Free phases of a program (set per solve): where refinements add constraint points.
SLOTS = 20
#: The step's ends [-], where the path constraints that need the dynamics are imposed besides
#: the Chebyshev nodes (first-kind nodes are interior).
ENDS = np.array([0.0, 1.0])


@dataclass(frozen=True)
class NLPRow:
    """A block of constraint rows: ``lower <= g[start:stop] <= upper`` (scaled by ``scale``).

    Attributes:
        key: what the dense check's margin of the same constraint is keyed by (``"friction"``,
            ``"torque:<joint>"``, ``"joint:<joint>"``, ...).
        name: what is constrained, in words.
        start: first row.
        stop: one past the last row.
        scale: the rows are the physical quantity divided by this [unit].
        unit: the unit of the physical quantity.
        phases: the phases [-] of a path constraint's rows (empty for point constraints).
    """

    key: str
    name: str
    start: int
    stop: int
    scale: float
    unit: str
    phases: tuple[float, ...] = ()


class ReducedOrderNLP:
    """The reduced-order (zero dynamics) gait problem of a design, as a CasADi program.

    Variables ``X = [theta-, interior (row-major), touchdown outputs (all m), w-, slacks]``;
    the first ``1 + m (M - 2)`` entries and the touchdown outputs but the solved one are the
    decision vector of :class:`~biped_pin.hzd.optimization.GaitDesign` (``x``).

    Parameters ``P = [mu, slot phases]``: the friction coefficient and :data:`SLOTS` phases
    [-] where every path constraint is imposed besides the fixed ones (the Chebyshev nodes and
    the step's ends for the dynamics, uniform phases for the kinematics). A refinement puts the
    phases the dense check found violated into the slots (:meth:`slot_phases`): the program is
    built once and serves every refinement and every speed of a library.

    Args:
        design: the problem resolved for its robot.
        slots: how many free phases.
    """

    def __init__(self, design, slots: int = SLOTS) -> None:
        self.design = design
        p = design.problem
        self.biped = biped = design.biped
        self.tree = SymbolicTree(planar_tree(biped))
        self.omap = design.omap
        self.n, self.m, self.M = n, m, M = design.n, design.m, design.M
        self.grid = grid = ChebyshevGrid(p.nodes)
        self.n_slots = slots
        self.objective = p.objective
        N = grid.n
        self.n_head = head = 1 + m * (M - 2) + m  # theta-, interior, touchdown outputs
        self.n_vars = n_vars = head + 1  # and w-
        self.slacks = 2 * N * biped.nu if p.objective != "torque_squared" else 0
        # The program is an MX graph over SX functions (the touchdown and impact, one phase's
        # dynamics, one phase's swing foot), each built and differentiated once and mapped
        # over the phases: far smaller derivatives to build than one SX graph of it all.
        X = ca.MX.sym("X", n_vars + self.slacks)
        self.X = X
        self.P = P = ca.MX.sym("P", 1 + slots)
        mu = P[0]
        sigma = P[1:]  # the slots' phases
        touchdown = self._touchdown_function()
        td = touchdown(X[:head])
        alpha, theta_p, delta, k = td[0], td[1], td[2], td[3]
        impulse_unit, liftoff_unit, foot_rate_unit, foot_minus = td[4], td[5], td[6], td[7]
        w_minus = X[head]
        direction = design.direction_sign
        # Dynamics at the nodes, the step's ends (first-kind Chebyshev nodes are interior) and
        # the slots.
        s_fixed = np.concatenate([grid.nodes, ENDS])
        self.dynamic_phases = s_fixed
        terms = self._surface_terms(alpha, theta_p, delta, s_fixed, sigma)
        a, b = terms["a"], terms["b"]  # (1, S)
        # Closed-form step map on the Chebyshev grid (ZeroDynamics._integrate_step), with each
        # "samples -> antiderivative series -> values" chain folded into one matrix.
        cumulative = np.asarray(grid.cumulative_matrix)  # (N, N + 1)
        at_fixed = np.hstack([grid.node_basis[: N + 1], cheb.chebvander(2.0 * ENDS - 1.0, N).T])
        L = ca.horzcat(
            ca.DM(cumulative @ at_fixed), ca.DM(cumulative) @ _chebyshev_basis(sigma, N)
        )  # samples at the nodes -> int_0^s at every phase, (N, S)
        weights = cumulative.sum(axis=1)  # int_0^1 f ds = weights . f (all > 0: Fejer)
        end = ca.DM(weights[:, None])
        rate_a = 2.0 * delta * a[:, :N]
        lnpsi = -(rate_a @ L)  # (1, S)
        psi = ca.exp(lnpsi)
        integrand = 2.0 * delta * b[:, :N] / psi[:, :N]
        I_s = integrand @ L
        psi1 = ca.exp(-(rate_a @ end))
        c_map = -psi1 * (integrand @ end)
        lam = psi1 * k**2
        w_plus = k**2 * w_minus
        w = psi * (w_plus - I_s)  # dtheta^2 at s_dyn, (1, S)
        w_pos = ca.fmax(w[:, :N], RATE_CLIP * p.min_speed_squared)
        inv_rate = ca.fabs(delta) / ca.sqrt(w_pos)  # dt/ds [s], (1, N)
        period = inv_rate @ end
        step_length = foot_minus[0]
        speed = step_length / period
        u = terms["u0"] + terms["u1"] * ca.repmat(w, biped.nu, 1)  # (nu, S)
        grf = terms["f0"] + terms["f1"] * ca.repmat(w, 2, 1)  # (2, S) [F_T; F_N]
        dtheta_m = direction * ca.sqrt(w_minus)
        slope = p.ground_slope
        cs, sn = math.cos(slope), math.sin(slope)
        to_ground = ca.DM([[cs, sn], [-sn, cs]])
        grf = to_ground @ grf
        impulse = to_ground @ impulse_unit * dtheta_m
        liftoff = (to_ground @ liftoff_unit)[1] * dtheta_m
        foot_rate = to_ground @ foot_rate_unit * dtheta_m
        fn, ft = grf[1, :], grf[0, :]
        # Kinematic path constraints (clearance, joint limits) at their phases and the slots.
        clearance_s = np.asarray(design.clearance_phases(), dtype=float)
        limit_s = np.asarray(design.limit_phases(), dtype=float)
        self.clearance_phases, self.limit_phases = clearance_s, limit_s
        qs = ca.SX.sym("q", n)
        foot_q = self.tree.swing_foot(qs)
        above = ca.Function("height", [qs], [foot_q[1] - math.tan(slope) * foot_q[0]])
        q_clear = ca.horzcat(
            self._configurations(alpha, theta_p, delta, clearance_s),
            self._configurations(alpha, theta_p, delta, None, sigma),
        )
        height = above.map(q_clear.shape[1])(q_clear)
        q_lim = ca.horzcat(
            self._configurations(alpha, theta_p, delta, limit_s),
            self._configurations(alpha, theta_p, delta, None, sigma),
        )
        # Rows: each with a key (what the dense check calls it), a scale and its bounds.
        force_scale = biped.total_mass * biped.gravity
        u_max = np.asarray(design.u_max, dtype=float)
        tau = ca.DM(design.motor_matrix) @ u  # motor torques (nu, S)
        self.rows: list[NLPRow] = []
        self._bounds: list = []
        g = []
        inf = math.inf

        def add(key, name, expr, bounds, scale=1.0, unit="-", phases=()):
            expr = ca.vec(expr)
            start = sum(e.shape[0] for e in g)
            g.append(expr / scale)
            self.rows.append(
                NLPRow(key, name, start, start + expr.shape[0], scale, unit, tuple(phases))
            )
            self._bounds.append(bounds)

        def at_least(value):
            return lambda pr, t, key: (value(pr) + t.get(key, 0.0), inf)

        height_minus = foot_minus[1] - math.tan(slope) * foot_minus[0]
        add("touchdown", "touchdown height", height_minus, lambda pr, t, k: (0.0, 0.0), 0.1, "m")
        add(
            "fixed_point",
            "fixed point of the restricted map",
            lam * w_minus + c_map - w_minus,
            lambda pr, t, k: (0.0, 0.0),
        )
        add(
            "slope",
            "|slope| of the restricted Poincare map",
            lam,
            lambda pr, t, k: (-pr.max_slope + t.get(k, 0), pr.max_slope - t.get(k, 0)),
        )
        add("step_length", "step length", step_length, at_least(lambda pr: 0.0), 0.1, "m")
        add(
            "liftoff",
            "new swing foot lift-off velocity",
            liftoff,
            at_least(lambda pr: 0.0),
            1.0,
            "m/s",
        )
        add(
            "impact_normal",
            "impact normal impulse",
            impulse[1],
            at_least(lambda pr: 0.0),
            10.0,
            "N s",
        )
        add(
            "impact_friction",
            "impact friction",
            ca.vertcat(mu * impulse[1] - impulse[0], mu * impulse[1] + impulse[0]),
            at_least(lambda pr: 0.0),
            10.0,
            "N s",
        )
        add(
            "touchdown_speed",
            "swing foot touchdown speed (downward)",
            -foot_rate[1],
            lambda pr, t, k: (
                pr.min_touchdown_speed + t.get(k, 0.0),
                inf if pr.max_touchdown_speed is None else pr.max_touchdown_speed - t.get(k, 0.0),
            ),
            1.0,
            "m/s",
        )

        def swing(pr, t, key):
            v = pr.max_touchdown_swing_speed
            return (-inf, inf) if v is None else (-v + t.get(key, 0.0), v - t.get(key, 0.0))

        add(
            "touchdown_swing",
            "swing foot horizontal speed at touchdown",
            foot_rate[0],
            swing,
            1.0,
            "m/s",
        )
        # A path row's phases: the fixed ones, then the slots (NaN: set per solve).
        slot_tags = tuple([math.nan] * slots)
        phases = tuple(float(v) for v in s_fixed) + slot_tags
        add(
            "stall",
            "min dtheta^2 along the step (no stall)",
            w,
            at_least(lambda pr: pr.min_speed_squared),
            1.0,
            "rad^2/s^2",
            phases,
        )
        add(
            "normal_force",
            "min stance normal force",
            fn,
            at_least(lambda pr: pr.min_normal_force),
            force_scale,
            "N",
            phases,
        )
        # The friction cone with mu as a parameter (a tightening lowers it).
        add(
            "friction",
            "stance friction",
            ca.vertcat(mu * fn - ft, mu * fn + ft),
            at_least(lambda pr: 0.0),
            force_scale,
            "N",
            phases + phases,
        )
        for j, motor in enumerate(design.motor_names):
            key = f"torque:{motor}"
            add(
                key,
                f"motor {motor} torque",
                tau[j, :],
                lambda pr, t, k, j=j: (
                    -u_max[j] * (1 - t.get(k, 0.0)),
                    u_max[j] * (1 - t.get(k, 0.0)),
                ),
                float(u_max[j]),
                "N m",
                phases,
            )
        generic = design.generic_matrix
        offset = design.generic_offset
        names = biped.description.generic_names
        for kk, lo, hi in design.joint_limits:
            add(
                f"joint:{names[kk]}",
                f"{names[kk]} within [{lo:g}, {hi:g}] rad",
                ca.DM(generic[kk][None, :]) @ q_lim - offset[kk],
                lambda pr, t, k, lo=lo, hi=hi: (lo + t.get(k, 0.0), hi - t.get(k, 0.0)),
                1.0,
                "rad",
                tuple(limit_s.tolist()) + slot_tags,
            )
        needed = np.asarray(design.required_clearance(clearance_s), dtype=float)
        lo_band, hi_band = design.scuff_band

        def clearance(pr, t, key):
            # At a slot inside the band, or at the step's ends, there is nothing to clear.
            at = np.asarray(t.get("_slots", ()), dtype=float)
            outside = ((at <= lo_band) | (at >= hi_band)) & (at > 0) & (at < 1)
            extra = np.where(outside, design.required_clearance(at), -inf)
            return np.r_[needed, extra] + t.get(key, 0.0), inf

        add(
            "clearance",
            "swing-foot clearance",
            height,
            clearance,
            0.01,
            "m",
            tuple(clearance_s.tolist()) + slot_tags,
        )

        def speed_band(pr, t, key):
            v = pr.target_speed
            tol = pr.speed_tolerance - t.get(key, 0.0)
            return (-inf, inf) if v is None else (v - tol, v + tol)

        add("speed", "speed", speed, speed_band, 1.0, "m/s")
        # Cost.
        u_n = u[:, :N]
        if p.objective == "torque_squared":
            cost = (ca.sum1(u_n**2) * inv_rate) @ end / step_length
        else:
            rates = terms["dq"][:, :N] * ca.repmat(direction * ca.sqrt(w_pos), n, 1)  # (n, N)
            if p.objective == "cost_of_transport":
                # Each input's power u_i (B^T dq)_i [W] (ZeroDynamics' cost of transport).
                power = u_n * (ca.DM(biped.input_matrix.T) @ rates)
            else:
                # Each motor's electrical power: tau_j omega_j + R_j (tau_j / (N_j K_j))^2 [W].
                omega = ca.DM(design.joint_rate_matrix) @ rates
                loss = ca.repmat(ca.DM(design.copper_loss), 1, N)
                power = tau[:, :N] * omega + loss * tau[:, :N] ** 2
            slack = X[n_vars:]
            plus = ca.reshape(slack[: N * biped.nu], biped.nu, N)
            minus = ca.reshape(slack[N * biped.nu :], biped.nu, N)
            add(
                "power",
                "power split",
                plus - minus - power,
                lambda pr, t, k: (0.0, 0.0),
                force_scale,
                "W",
            )
            paid = plus + minus if p.objective == "cost_of_transport" else plus
            cost = (ca.sum1(paid) * inv_rate) @ end / (force_scale * step_length)
            self._power = ca.Function("power", [X, P], [power])
        self.cost = cost
        self.g = ca.vertcat(*g)
        self.figures = ca.Function(
            "figures",
            [X, P],
            [cost, lam, w_minus, period, step_length, speed, k, self.g],
            ["X", "P"],
            ["cost", "slope", "w_minus", "period", "step_length", "speed", "impact_gain", "g"],
        )

    # --------------------------------------------------------------------------- sub-functions
    def _touchdown_function(self) -> ca.Function:
        """``[theta-, interior, touchdown outputs]`` -> the impact-invariant coefficients
        (:meth:`~biped_pin.BezierGait.impact_invariant`) and the touchdown's figures, per unit
        touchdown rate: alpha, theta+, delta, k, the impulse, the new swing foot's velocity,
        the swing foot's velocity before impact and its position."""
        m, M = self.m, self.M
        omap = self.omap
        head = ca.SX.sym("head", self.n_head)
        theta_m = head[0]
        interior = ca.reshape(head[1 : 1 + m * (M - 2)], M - 2, m).T  # row-major per output
        last = head[1 + m * (M - 2) :]
        Hi = _constant(omap.Hinv)
        H0 = _constant(omap.H0)
        c = _constant(np.asarray(omap.c, dtype=float))
        c0 = float(omap.phase_offset)
        q_minus = Hi @ ca.vertcat(theta_m - c0, last)
        q_plus = self.tree.relabel_position(q_minus)
        theta_p = ca.dot(c, q_plus) + c0
        delta = theta_m - theta_p
        alpha0 = H0 @ q_plus
        tangent = Hi @ ca.vertcat(1.0, M * (last - interior[:, -1]) / delta)  # dq/dtheta at s=1
        unit = self.tree.impact(q_minus, tangent)
        k = ca.dot(c, unit.dq_plus)  # dtheta+ = k dtheta-
        alpha1 = alpha0 + (delta / M) * (H0 @ unit.dq_plus) / k
        alpha = ca.horzcat(alpha0, alpha1, interior, last)
        foot_rate = self.tree.swing_foot_jacobian(q_minus) @ tangent
        return ca.Function(
            "touchdown",
            [head],
            [
                alpha,
                theta_p,
                delta,
                k,
                unit.impulse,
                unit.swing_foot_velocity,
                foot_rate,
                self.tree.swing_foot(q_minus),
            ],
        )

    # ------------------------------------------------------------------------- surface terms
    def _configurations(self, alpha, theta_p, delta, s: np.ndarray | None, sigma=None):
        """q (n x len(s)) on the surface at phases s, or at the symbolic phases sigma."""
        M = self.M
        if s is not None:
            B0, row = ca.DM(bernstein(M, s)), ca.DM(s[None, :])
        else:
            B0, row = _bernstein_basis(sigma, M), ca.transpose(sigma)
        h = alpha @ B0
        theta = theta_p + delta * row - self.omap.phase_offset
        return ca.DM(self.omap.Hinv) @ ca.vertcat(theta, h)

    def _surface_terms(self, alpha, theta_p, delta, s: np.ndarray, sigma) -> dict:
        """The zero dynamics' coefficients at phases s and the symbolic phases sigma
        (ZeroDynamics.surface_terms)."""
        M = self.M
        B0 = ca.horzcat(ca.DM(bernstein(M, s)), _bernstein_basis(sigma, M))
        B1 = ca.horzcat(ca.DM(bernstein(M - 1, s)), _bernstein_basis(sigma, M - 1))
        B2 = ca.horzcat(ca.DM(bernstein(M - 2, s)), _bernstein_basis(sigma, M - 2))
        phases = ca.horzcat(ca.DM(s[None, :]), ca.transpose(sigma))
        diff1 = alpha[:, 1:] - alpha[:, :-1]
        diff2 = diff1[:, 1:] - diff1[:, :-1]
        h = alpha @ B0
        dh = M * (diff1 @ B1)
        ddh = M * (M - 1) * (diff2 @ B2)
        theta = theta_p + delta * phases - self.omap.phase_offset
        count = phases.shape[1]
        node = self._node_function().map(count, "thread", 2)
        values = node(theta, h, dh, ddh, ca.repmat(delta, 1, count))
        keys = ("a", "b", "u0", "u1", "f0", "f1", "den", "dq")
        return dict(zip(keys, values, strict=True))

    def _node_function(self) -> ca.Function:
        """One phase's zero-dynamics terms (ZeroDynamics.surface_terms) as a CasADi function of
        (theta - c0, h, dh/ds, d2h/ds2, delta), built once and called at every phase."""
        m = self.m
        Hi = _constant(self.omap.Hinv)
        theta, delta = ca.SX.sym("theta"), ca.SX.sym("delta")
        h, dh, ddh = ca.SX.sym("h", m), ca.SX.sym("dh", m), ca.SX.sym("ddh", m)
        d1 = ca.vertcat(1.0, dh / delta)  # dz/dtheta
        d2 = ca.vertcat(0.0, ddh / delta**2)  # d2z/dtheta2
        q = Hi @ ca.vertcat(theta, h)
        dq = Hi @ d1
        sp = self.tree.surface_products(q, dq, Hi @ d2)
        # In z = H q coordinates (D_z = Hi^T D Hi, ...): only products with d1, d2 are needed.
        Dd1 = Hi.T @ sp.D_d1
        Dd2 = Hi.T @ sp.D_d2
        quad = Hi.T @ sp.h_rate
        Gz = Hi.T @ sp.G
        den = Dd1[0]
        a = (Dd2[0] + quad[0]) / den
        b = Gz[0] / den
        tau0 = Gz - Dd1 * b  # u = u0 + u1 w with ddtheta = -a w - b
        tau1 = Dd2 - Dd1 * a + quad
        f0 = -sp.W_d1 * b + sp.w_rest
        f1 = sp.W_d2 - sp.W_d1 * a + sp.w_rate
        return ca.Function(
            "surface_terms",
            [theta, h, dh, ddh, delta],
            [a, b, tau0[1:], tau1[1:], f0, f1, den, dq],
        )

    # ------------------------------------------------------------------------------ helpers
    def full_vector(self, x: np.ndarray, last_solved: float, w_minus: float) -> np.ndarray:
        """``X`` of a design's decision vector ``x``, its solved touchdown output and w-."""
        d = self.design
        head = 1 + self.m * (self.M - 2)
        free = np.asarray(x[head:], dtype=float)
        last = np.insert(free, d.k, last_solved)
        X = np.concatenate([np.asarray(x[:head], dtype=float), last, [w_minus]])
        if self.slacks:
            X = np.concatenate([X, self._initial_slacks(X)])
        return X

    def _initial_slacks(self, X: np.ndarray) -> np.ndarray:
        # The power at the nodes (the slots do not enter it; any phases do).
        P = np.r_[self.design.problem.mu, self.slot_phases()]
        power = np.asarray(self._power(np.concatenate([X, np.zeros(self.slacks)]), P))
        plus, minus = np.maximum(power, 0.0), np.maximum(-power, 0.0)
        return np.concatenate([plus.ravel(order="F"), minus.ravel(order="F")])

    def design_vector(self, X: np.ndarray) -> np.ndarray:
        """The design's decision vector ``x`` of ``X`` (the solved touchdown output dropped)."""
        head = 1 + self.m * (self.M - 2)
        last = np.asarray(X[head : head + self.m], dtype=float)
        return np.concatenate([np.asarray(X[:head], dtype=float), np.delete(last, self.design.k)])

    def bounds(self, design=None) -> tuple[np.ndarray, np.ndarray]:
        """Box bounds of X: the design's boxes, w- >= the stall bound, slacks >= 0."""
        d = design if design is not None else self.design
        box = d.bounds()
        head = 1 + self.m * (self.M - 2)
        lower = [b[0] for b in box[:head]]
        upper = [b[1] for b in box[:head]]
        lower += [d.output_bounds[i][0] for i in range(self.m)]
        upper += [d.output_bounds[i][1] for i in range(self.m)]
        lower.append(d.problem.min_speed_squared)
        upper.append(math.inf)
        lower += [0.0] * self.slacks
        upper += [math.inf] * self.slacks
        return np.array(lower), np.array(upper)

    def slot_phases(self, phases: tuple[float, ...] = ()) -> np.ndarray:
        """The slots' phases [-]: the first :attr:`n_slots` distinct ``phases`` (in the order
        given: a refinement puts the newest first), the rest spread over the step so that every
        slot is a distinct constraint."""
        given = list(dict.fromkeys(float(v) for v in phases))[: self.n_slots]
        fill = [(j + 0.5) / self.n_slots for j in range(self.n_slots)]
        rest = [f for f in fill if all(abs(f - g) > 1e-6 for g in given)]
        return np.array(given + rest[: self.n_slots - len(given)], dtype=float)

    def constraint_bounds(
        self,
        problem,
        tightening: dict[str, float] | None = None,
        slots: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``lbg, ubg`` of the rows for ``problem`` (a problem of the same structure as the
        design's: its bounds, target speed and friction may differ), with each constraint
        ``tightening[key]`` [its unit; for torques a fraction of the limit] further inside and
        the slots at ``slots`` (default :meth:`slot_phases`)."""
        t = dict(tightening or {})
        t["_slots"] = self.slot_phases() if slots is None else np.asarray(slots, dtype=float)
        lower, upper = [], []
        for row, bounds in zip(self.rows, self._bounds, strict=True):
            lo, hi = bounds(problem, t, row.key)
            size = row.stop - row.start
            lower.append(np.broadcast_to(np.asarray(lo, dtype=float) / row.scale, (size,)))
            upper.append(np.broadcast_to(np.asarray(hi, dtype=float) / row.scale, (size,)))
        return np.concatenate(lower), np.concatenate(upper)

    def row(self, index: int) -> NLPRow:
        """The row block holding constraint row ``index``."""
        for r in self.rows:
            if r.start <= index < r.stop:
                return r
        raise IndexError(index)


def _bernstein_basis(sigma, order: int):
    """``C(M, k) s^k (1 - s)^(M - k)`` at the symbolic phases sigma, (M + 1, len(sigma))."""
    s = ca.transpose(sigma)
    rows = [math.comb(order, k) * s**k * (1 - s) ** (order - k) for k in range(order + 1)]
    return ca.vertcat(*rows)


def _chebyshev_basis(sigma, degree: int):
    """T_0 .. T_degree at x = 2 s - 1 for the symbolic phases sigma, (degree + 1, len(sigma))."""
    x = 2.0 * ca.transpose(sigma) - 1.0
    rows = [ca.MX.ones(1, sigma.shape[0]), x]
    for _ in range(2, degree + 1):
        rows.append(2.0 * x * rows[-1] - rows[-2])
    return ca.vertcat(*rows[: degree + 1])


def _constant(a: np.ndarray) -> ca.DM:
    """A constant matrix with its zeros structural (CasADi then skips them)."""
    return ca.sparsify(ca.DM(np.asarray(a, dtype=float)))
