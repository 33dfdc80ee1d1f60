"""Full-order direct collocation of a periodic hybrid gait (Legendre-Gauss-Radau by default,
or Hermite-Simpson), as a CasADi program with exact sparse derivatives for IPOPT.

A gait is a cycle of domains (:class:`Domain`): single support (the first leg's foot pinned,
coordinates ``q``) and flight (no contact, extended coordinates ``qe = [p, q]`` with ``p`` the
first leg's foot [m]). Each domain has N intervals and ``d N + 1`` points (Radau of degree d:
each interval's start and its d Radau points; Hermite-Simpson: nodes and midpoints, d = 2),
at every point the state, the accelerations and the inputs, and a free duration. At every
point:

- the dynamics hold: ``D a + h = B u`` in stance (the ground reaction is then ``W a + w``),
  ``De [ap; a] + he = [0; B u]`` in flight (:class:`~biped_pin.robot.symbolic.SymbolicTree`);
- the virtual constraints ``y = H0 q - h(s)`` (Bezier outputs) converge as
  ``ddy + 2 r dy + r^2 y = 0`` (r = :data:`OUTPUT_RATE`), with ``y = dy = 0`` at the domain's
  first point, so ``y = 0`` along the exact solution: the closed loop of feedback
  linearization, which is also what the dense re-integration integrates. In stance the phase is
  ``s = (theta(q) - theta_0) / (theta_1 - theta_0)`` between the domain's ends; in flight it is
  time, ``s = t / T`` (the running papers' choice: the flight's only clock);
- the collocation equations of the scheme (:data:`SCHEMES`) join the points.

Guards end the domains (touchdown: the swing foot on the ground; lift-off: the stance normal
force zero) and resets join them (continuity at lift-off, the rigid impact with the leg swap at
touchdown, :meth:`~biped_pin.robot.symbolic.SymbolicTree.impact_from`); the last reset returns
to the first domain's first point: the gait is periodic.

Every row of the constraint vector is an :class:`~biped_pin.hzd.transcription.NLPRow`, so the
worst violation is reported in words.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..robot.planar_tree import planar_tree
from ..robot.symbolic import SymbolicTree
from .transcription import NLPRow

__all__ = [
    "DOMAIN_KINDS",
    "OUTPUT_RATE",
    "SCHEMES",
    "Domain",
    "HybridCollocation",
    "bezier_terms",
    "radau_matrices",
]

#: The contact sets a domain may have: the first leg's foot pinned, or none.
DOMAIN_KINDS = ("stance", "flight")
#: The virtual constraints converge at this rate, ``ddy + 2 r dy + r^2 y = 0`` [1/s] (FROST's
#: default; on the exact solution y stays zero, so the rate shapes only the discretization).
OUTPUT_RATE = 10.0
#: Typical sizes of the variables [their unit]: durations [s], rates [rad/s], accelerations
#: [rad/s^2], inputs [N m], foot position [m], velocity [m/s], acceleration [m/s^2] and the
#: impulse [N s]; the program's variables are the values over these.
SCALES = {"T": 0.5, "dq": 2.0, "a": 20.0, "u": 20.0, "p": 0.1, "dp": 1.0, "ap": 10.0,
          "impulse": 10.0}  # fmt: skip
#: Stance phases a program imposes its kinematic limits at besides the problem's, set per solve.
SLOTS = 8
#: What "no clearance asked" is inside a scuff band: a bound this far below the ground [m].
NO_CLEARANCE = 1.0
#: Scales of the rows [their unit]: dynamics [N m], defects of q [rad] and dq [rad/s].
DYNAMICS_SCALE = 10.0
DEFECT_SCALE = 1.0


#: The collocation schemes: Hermite-Simpson (separated form: nodes and midpoints, fourth
#: order) and Legendre-Gauss-Radau (Radau IIA of a degree per interval, order 2 degree - 1).
SCHEMES = ("radau", "hermite-simpson")


def radau_matrices(degree: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Radau IIA collocation of ``degree`` on [0, 1]: the points ``tau`` (0 first, then
    the ``degree`` Radau points, 1 last), the derivative matrix ``C`` ((degree, degree + 1):
    ``x'(tau_j) = sum_r C[j-1, r] x(tau_r)`` at the Radau points) and the quadrature weights
    ``w`` (degree) of ``int_0^1 f = sum_j w_j f(tau_j)``."""
    tau = np.r_[0.0, np.asarray(ca.collocation_points(degree, "radau"), dtype=float)]
    C = np.zeros((degree, degree + 1))
    for r in range(degree + 1):
        basis = np.poly1d([1.0])
        for k in range(degree + 1):
            if k != r:
                basis *= np.poly1d([1.0, -tau[k]]) / (tau[r] - tau[k])
        C[:, r] = np.polyder(basis)(tau[1:])
    # The quadrature interpolates at the Radau points alone (exact to degree 2 degree - 2).
    w = np.zeros(degree)
    for r in range(degree):
        basis = np.poly1d([1.0])
        for k in range(degree):
            if k != r:
                basis *= np.poly1d([1.0, -tau[1 + k]]) / (tau[1 + r] - tau[1 + k])
        w[r] = np.polyint(basis)(1.0)
    return tau, C, w


@dataclass(frozen=True)
class Domain:
    """One domain of a hybrid gait.

    Attributes:
        name: what the domain is called (``"stance"``, ``"flight"``).
        kind: its contact set, one of :data:`DOMAIN_KINDS`.
        intervals: collocation intervals.
        order: Bezier order of its virtual constraints (>= 3).
        guard: what ends it: ``"touchdown"`` (the swing foot reaches the ground) or
            ``"liftoff"`` (the stance foot's normal force reaches zero).
        scheme: one of :data:`SCHEMES`.
        degree: the Radau degree (collocation points per interval).
    """

    name: str
    kind: str
    intervals: int
    order: int
    guard: str
    scheme: str = "radau"
    degree: int = 4

    @property
    def per_interval(self) -> int:
        """Points per interval after its first: 2 (Hermite-Simpson), the degree (Radau)."""
        return 2 if self.scheme == "hermite-simpson" else self.degree

    @property
    def points(self) -> int:
        """Points of the domain, its ends included."""
        return self.per_interval * self.intervals + 1

    @property
    def fractions(self) -> np.ndarray:
        """The points' times as fractions of the domain's duration [-]."""
        if self.scheme == "hermite-simpson":
            return np.linspace(0.0, 1.0, self.points)
        tau = radau_matrices(self.degree)[0]
        starts = np.arange(self.intervals)[:, None]
        inner = ((starts + tau[None, 1:]) / self.intervals).ravel()
        return np.r_[0.0, inner]

    def quadrature(self) -> np.ndarray:
        """Weights of ``int_0^1 f dt/T = sum_k w_k f(t_k)`` over the points [-]."""
        K, N = self.points, self.intervals
        w = np.zeros(K)
        if self.scheme == "hermite-simpson":
            w[0 : K - 1 : 2] += 1.0
            w[2:K:2] += 1.0
            w[1:K:2] += 4.0
            return w / (6 * N)
        rw = radau_matrices(self.degree)[2]
        for i in range(N):
            w[1 + i * self.degree : 1 + (i + 1) * self.degree] += rw / N
        return w


def bezier_terms(alpha, s, order: int):
    """``h(s), h'(s), h''(s)`` of Bezier coefficients ``alpha`` (m x (M+1), CasADi or numbers)
    at one phase ``s`` (CasADi or number)."""
    h, dh, ddh = 0.0, 0.0, 0.0
    M = order
    for k in range(M + 1):
        b = math.comb(M, k) * s**k * (1 - s) ** (M - k)
        h = h + alpha[:, k] * b
    for k in range(M):
        b = math.comb(M - 1, k) * s**k * (1 - s) ** (M - 1 - k)
        dh = dh + M * (alpha[:, k + 1] - alpha[:, k]) * b
    for k in range(M - 1):
        b = math.comb(M - 2, k) * s**k * (1 - s) ** (M - 2 - k)
        ddh = ddh + M * (M - 1) * (alpha[:, k + 2] - 2 * alpha[:, k + 1] + alpha[:, k]) * b
    return h, dh, ddh


class _Variables:
    """The decision vector, allocated block by block with bounds, a start and a scale: the
    program's variables are ``value / scale`` (IPOPT scales constraints, not variables; with
    every variable near 1 its steps are balanced)."""

    def __init__(self) -> None:
        self.blocks: list[ca.MX] = []
        self.lower: list[np.ndarray] = []
        self.upper: list[np.ndarray] = []
        self.names: dict[str, tuple[int, int, tuple[int, int], float]] = {}
        self.size = 0

    def add(
        self, name: str, rows: int, cols: int, lower=-math.inf, upper=math.inf, scale=1.0
    ) -> ca.MX:
        z = ca.MX.sym(name, rows * cols)
        self.blocks.append(z)
        for side, value in ((self.lower, lower), (self.upper, upper)):
            box = np.broadcast_to(np.asarray(value, dtype=float), (rows, cols)) / scale
            side.append(box.ravel(order="F"))
        self.names[name] = (self.size, self.size + rows * cols, (rows, cols), float(scale))
        self.size += rows * cols
        return scale * ca.reshape(z, rows, cols)

    @staticmethod
    def _shape(value, rows: int, cols: int) -> np.ndarray:
        a = np.asarray(value, dtype=float)
        return a.reshape(rows, cols) if a.size == rows * cols else np.broadcast_to(a, (rows, cols))

    def vector(self) -> ca.MX:
        return ca.vertcat(*self.blocks)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate(self.lower), np.concatenate(self.upper)

    def get(self, X: np.ndarray, name: str) -> np.ndarray:
        """The block ``name`` of a decision vector (in its unit), shaped (rows, cols)."""
        start, stop, (rows, cols), scale = self.names[name]
        return scale * np.asarray(X[start:stop], dtype=float).reshape(cols, rows).T

    def put(self, X: np.ndarray, name: str, value) -> None:
        start, stop, (rows, cols), scale = self.names[name]
        X[start:stop] = self._shape(value, rows, cols).T.ravel() / scale


class HybridCollocation:
    """The collocation program of a cycle of domains for a resolved gait design.

    Args:
        design: the :class:`~biped_pin.hzd.problem.GaitDesign` whose limits (friction, normal
            force, torques, joints, clearance, touchdown speeds, target speed) apply.
        domains: the cycle, first domain first; a walking gait is ``(stance,)`` ending at
            touchdown, a running gait ``(stance, flight)`` (lift-off, then touchdown).
        min_flight_time: the shortest flight [s] (flight domains only).
        touchdown_clearance: the trailing foot's height when the leading one lands [m] (flight
            domains only: the landing must be a single-foot impact).
        output_rate: :data:`OUTPUT_RATE` [1/s].
        max_landing_speed: the landing foot's largest downward speed at a touchdown from
            flight [m/s] (None: no limit; a walking touchdown takes the problem's).
        max_landing_swing_speed: its largest horizontal speed there [m/s] (None: no limit).
        min_liftoff_rise: the centre of mass's least upward speed at lift-off [m/s] (a push-off
            into a rising flight; None: no limit, the flight may start falling).
        slots: how many stance phases, parameters of the program (:attr:`P`), where the
            kinematic limits (clearance, joints) are imposed besides the problem's phases (a
            refinement's: where a dense check found them violated).

    Attributes:
        X, g, cost: the program's variables, constraints and objective (CasADi MX).
        rows: the :class:`NLPRow` blocks of ``g``.
        figures: a function of X with the period [s], step length [m], speed [m/s], cost.
    """

    def __init__(
        self,
        design,
        domains: tuple[Domain, ...],
        min_flight_time: float = 0.0,
        touchdown_clearance: float = 0.0,
        output_rate: float = OUTPUT_RATE,
        slots: int = SLOTS,
        max_landing_speed: float | None = None,
        max_landing_swing_speed: float | None = None,
        min_liftoff_rise: float | None = None,
    ) -> None:
        self.design = design
        self.domains = domains
        self.biped = biped = design.biped
        self.tree = tree = SymbolicTree(planar_tree(biped))
        p = design.problem
        self.omap = omap = design.omap
        self.n, self.m, self.nu = n, m, nu = design.n, design.m, biped.nu
        self.rate = output_rate
        self.var = var = _Variables()
        self.n_slots = slots
        #: A running stance's swing foot stays this high from touchdown to lift-off [m].
        self.clearance_floor = touchdown_clearance
        self.P = ca.MX.sym("P", slots)
        self.rows: list[NLPRow] = []
        self._lbg: list[np.ndarray] = []
        self._ubg: list[np.ndarray] = []
        self._g: list[ca.MX] = []
        inf = math.inf
        force_scale = biped.total_mass * biped.gravity
        u_max = np.asarray(design.u_max, dtype=float)
        motor = ca.DM(design.motor_matrix)
        states = []  # per domain: dict of its point matrices
        for d in domains:
            K = d.points
            T = var.add(f"{d.name}.T", 1, 1, 1e-3, 5.0, SCALES["T"])
            alpha = var.add(f"{d.name}.alpha", m, d.order + 1)
            q = var.add(f"{d.name}.q", n, K)
            dq = var.add(f"{d.name}.dq", n, K, scale=SCALES["dq"])
            a = var.add(f"{d.name}.a", n, K, scale=SCALES["a"])
            u = var.add(f"{d.name}.u", nu, K, scale=SCALES["u"])
            st = {"T": T, "alpha": alpha, "q": q, "dq": dq, "a": a, "u": u}
            if d.kind == "flight":
                st["p"] = var.add(f"{d.name}.p", 2, K, scale=SCALES["p"])
                st["dp"] = var.add(f"{d.name}.dp", 2, K, scale=SCALES["dp"])
                st["ap"] = var.add(f"{d.name}.ap", 2, K, scale=SCALES["ap"])
            states.append(st)
        self.states = states
        h_cost = 0.0
        period = 0.0
        for d, st in zip(domains, states, strict=True):
            K, N = d.points, d.intervals
            T = st["T"]
            period = period + T
            step = T / N
            if d.kind == "stance":
                theta0 = _theta(omap, st["q"][:, 0])
                theta1 = _theta(omap, st["q"][:, K - 1])
                fn = self._stance_point(d.order)
                out = fn.map(K)(
                    st["q"],
                    st["dq"],
                    st["a"],
                    st["u"],
                    ca.repmat(ca.vec(st["alpha"]), 1, K),
                    ca.repmat(ca.vertcat(theta0, theta1), 1, K),
                )
                dyn, vc, y, dy, grf, foot, theta, dtheta, s, com_rate = out
                x = ca.vertcat(st["q"], st["dq"])
                f = ca.vertcat(st["dq"], st["a"])
                st.update(grf=grf, foot=foot, s=s, theta=theta, com_rate=com_rate)
                self._add(
                    f"{d.name}.dynamics", f"{d.name} dynamics", dyn, 0.0, 0.0, DYNAMICS_SCALE, "N m"
                )
                fn_n, ft = grf[1, :], grf[0, :]
                self._add(
                    f"{d.name}.friction",
                    f"{d.name} stance friction",
                    ca.vertcat(p.mu * fn_n - ft, p.mu * fn_n + ft),
                    0.0,
                    inf,
                    force_scale,
                    "N",
                )
                min_fn = p.min_normal_force if d.guard == "touchdown" else 0.0
                self._add(
                    f"{d.name}.normal_force",
                    f"{d.name} min stance normal force",
                    fn_n,
                    min_fn,
                    inf,
                    force_scale,
                    "N",
                )
                # The phase advances (no stall): dtheta^2 above the problem's bound.
                self._add(
                    f"{d.name}.stall",
                    f"{d.name} min dtheta (no stall)",
                    design.direction_sign * dtheta,
                    math.sqrt(p.min_speed_squared),
                    inf,
                    1.0,
                    "rad/s",
                )
                # Kinematic limits on the domain's virtual-constraint surface at the problem's
                # phases (the reduced-order program's: the clearance peaks at a phase, which
                # the points, spaced in time, need not hit) and at the points.
                self._surface_limits(d, st, theta0, theta1, touchdown_clearance)
            else:
                fn = self._flight_point(d.order)
                s_fixed = ca.DM(d.fractions[None, :])
                out = fn.map(K)(
                    st["q"],
                    st["dq"],
                    st["a"],
                    st["u"],
                    st["ap"],
                    ca.repmat(ca.vec(st["alpha"]), 1, K),
                    s_fixed,
                    ca.repmat(T, 1, K),
                )
                dyn, vc, y, dy, foot = out
                x = ca.vertcat(st["p"], st["q"], st["dp"], st["dq"])
                f = ca.vertcat(st["dp"], st["dq"], st["ap"], st["a"])
                st.update(foot=foot)
                self._add(
                    f"{d.name}.dynamics", f"{d.name} dynamics", dyn, 0.0, 0.0, DYNAMICS_SCALE, "N m"
                )
                # Both feet above the ground in the air (the world heights).
                lead = st["p"][1, :] + foot[1, :]
                self._add(
                    f"{d.name}.lead_height",
                    f"{d.name} leading foot height",
                    lead[:, 1 : K - 1],
                    0.0,
                    inf,
                    0.01,
                    "m",
                )
                self._add(
                    f"{d.name}.trail_height",
                    f"{d.name} trailing foot height",
                    st["p"][1, 1:K],
                    0.0,
                    inf,
                    0.01,
                    "m",
                )
                self._add(
                    f"{d.name}.trail_touchdown",
                    f"{d.name} trailing foot at touchdown",
                    st["p"][1, K - 1],
                    touchdown_clearance,
                    inf,
                    0.01,
                    "m",
                )
                self._add(
                    f"{d.name}.duration", f"{d.name} duration", T, min_flight_time, inf, 0.1, "s"
                )
            self._add(
                f"{d.name}.outputs", f"{d.name} virtual constraints", vc, 0.0, 0.0, 1.0, "rad/s^2"
            )
            self._add(
                f"{d.name}.outputs_start",
                f"{d.name} outputs at its start",
                ca.vertcat(y[:, 0], dy[:, 0]),
                0.0,
                0.0,
                1.0,
                "rad",
            )
            self._defects(d, x, f, step)
            # Limits at every point.
            tau = motor @ st["u"]
            for j, name in enumerate(design.motor_names):
                self._add(
                    f"torque:{name}",
                    f"motor {name} torque ({d.name})",
                    tau[j, :],
                    -u_max[j],
                    u_max[j],
                    float(u_max[j]),
                    "N m",
                )
            if d.kind == "flight":  # (stance: on its surface, above)
                generic = design.generic_matrix
                offset = design.generic_offset
                gnames = biped.description.generic_names
                for kk, lo, hi in design.joint_limits:
                    self._add(
                        f"joint:{gnames[kk]}",
                        f"{gnames[kk]} within [{lo:g}, {hi:g}] rad",
                        ca.DM(generic[kk][None, :]) @ st["q"] - offset[kk],
                        lo,
                        hi,
                        1.0,
                        "rad",
                    )
            h_cost = h_cost + T * (ca.sum1(st["u"] ** 2) @ ca.DM(d.quadrature()))
        # Guards and resets.
        for i, (d, st) in enumerate(zip(domains, states, strict=True)):
            nxt_d, nxt = domains[(i + 1) % len(domains)], states[(i + 1) % len(domains)]
            K = d.points
            qN, dqN = st["q"][:, K - 1], st["dq"][:, K - 1]
            if d.guard == "liftoff":
                if d.kind != "stance" or nxt_d.kind != "flight":
                    raise ValueError("a lift-off leads from stance to flight")
                self._add(
                    f"{d.name}.liftoff",
                    f"{d.name} normal force at lift-off",
                    st["grf"][1, K - 1],
                    0.0,
                    0.0,
                    force_scale,
                    "N",
                )
                if min_liftoff_rise is not None:
                    self._add(
                        f"{d.name}.liftoff_rise",
                        f"{d.name} centre of mass's upward speed at lift-off",
                        st["com_rate"][1, K - 1],
                        min_liftoff_rise,
                        inf,
                        1.0,
                        "m/s",
                    )
                self._add(
                    f"{d.name}.continuity",
                    f"{d.name} -> {nxt_d.name} continuity",
                    ca.vertcat(
                        nxt["q"][:, 0] - qN, nxt["dq"][:, 0] - dqN, nxt["p"][:, 0], nxt["dp"][:, 0]
                    ),
                    0.0,
                    0.0,
                    1.0,
                    "-",
                )
                continue
            # Touchdown of the swing foot, the impact and the leg swap.
            if d.kind == "stance":
                pN = ca.DM.zeros(2, 1)
                dpN = ca.DM.zeros(2, 1)
            else:
                pN, dpN = st["p"][:, K - 1], st["dp"][:, K - 1]
            # The impact as implicit equations in its own variables (no symbolic solve):
            # De (dqe+ - dqe-) = Ee^T F, Ee dqe+ = 0, with Ee the landing foot's Jacobian.
            impulse = var.add(f"{d.name}.impulse", 2, 1, scale=SCALES["impulse"])
            dqe_plus = var.add(f"{d.name}.dqe_plus", n + 2, 1, scale=SCALES["dq"])
            foot, foot_v, impact_rows, dq_plus = self._touchdown_function()(
                qN, ca.vertcat(dpN, dqN), dqe_plus, impulse
            )
            new_swing = dqe_plus[0:2]
            self._add(
                f"{d.name}.impact", f"{d.name} impact momentum", impact_rows[: n + 2], 0.0, 0.0,
                1.0, "N s",
            )  # fmt: skip
            self._add(
                f"{d.name}.impact_contact", f"{d.name} landing foot at rest after the impact",
                impact_rows[n + 2 :], 0.0, 0.0, 1.0, "m/s",
            )  # fmt: skip
            self._add(
                f"{d.name}.touchdown", "touchdown height", pN[1] + foot[1], 0.0, 0.0, 0.1, "m"
            )
            # The walking swing foot's limits are the problem's; a landing from flight has its
            # own (the collocation's settings).
            walking = d.kind == "stance"
            fastest = p.max_touchdown_speed if walking else max_landing_speed
            hi = inf if fastest is None else fastest
            self._add(
                "touchdown_speed",
                "swing foot touchdown speed (downward)",
                -foot_v[1],
                p.min_touchdown_speed,
                hi,
                1.0,
                "m/s",
            )
            v = p.max_touchdown_swing_speed if walking else max_landing_swing_speed
            if v is not None:
                self._add(
                    "touchdown_swing",
                    "swing foot horizontal speed at touchdown",
                    foot_v[0],
                    -v,
                    v,
                    1.0,
                    "m/s",
                )
            self._add("impact_normal", "impact normal impulse", impulse[1], 0.0, inf, 10.0, "N s")
            self._add(
                "impact_friction",
                "impact friction",
                ca.vertcat(p.mu * impulse[1] - impulse[0], p.mu * impulse[1] + impulse[0]),
                0.0,
                inf,
                10.0,
                "N s",
            )
            self._add(
                "liftoff",
                "new swing foot lift-off velocity",
                new_swing[1],
                0.0,
                inf,
                1.0,
                "m/s",
            )
            self._add(
                f"{d.name}.periodic",
                f"{d.name} -> {nxt_d.name} impact and leg swap",
                ca.vertcat(nxt["q"][:, 0] - tree.relabel_position(qN), nxt["dq"][:, 0] - dq_plus),
                0.0,
                0.0,
                1.0,
                "-",
            )
            step_length = pN[0] + foot[0]
        self._add("step_length", "step length", step_length, 0.0, inf, 0.1, "m")
        speed = step_length / period
        if p.target_speed is not None:
            tol = p.speed_tolerance
            self._add(
                "speed", "speed", speed, p.target_speed - tol, p.target_speed + tol, 1.0, "m/s"
            )
        self.X = var.vector()
        self.g = ca.vertcat(*self._g)
        self.cost = h_cost / step_length
        self.figures = ca.Function(
            "figures",
            [self.X],
            [self.cost, period, step_length, speed],
            ["X"],
            ["cost", "period", "step_length", "speed"],
        )

    def _defects(self, d: Domain, x, f, step) -> None:
        """The collocation equations of a domain: states ``x`` and their rates ``f`` at its
        points, ``step`` the interval's time [s]."""
        K = d.points
        if d.scheme == "hermite-simpson":
            nodes = list(range(0, K, 2))
            mids = list(range(1, K, 2))
            x0, x1, xm = x[:, nodes[:-1]], x[:, nodes[1:]], x[:, mids]
            f0, f1, fm = f[:, nodes[:-1]], f[:, nodes[1:]], f[:, mids]
            self._add(
                f"{d.name}.midpoint",
                f"{d.name} Hermite midpoints",
                xm - (x0 + x1) / 2 - step / 8 * (f0 - f1),
                0.0,
                0.0,
                DEFECT_SCALE,
                "-",
            )
            self._add(
                f"{d.name}.simpson",
                f"{d.name} Simpson defects",
                x1 - x0 - step / 6 * (f0 + 4 * fm + f1),
                0.0,
                0.0,
                DEFECT_SCALE,
                "-",
            )
            return
        _, C, _ = radau_matrices(d.degree)
        Cm = ca.DM(C.T)  # (degree + 1, degree)
        rows = []
        for i in range(d.intervals):
            cols = list(range(i * d.degree, (i + 1) * d.degree + 1))
            rows.append(x[:, cols] @ Cm - step * f[:, cols[1:]])
        self._add(
            f"{d.name}.radau",
            f"{d.name} Radau collocation",
            ca.horzcat(*rows),
            0.0,
            0.0,
            DEFECT_SCALE,
            "-",
        )

    # ------------------------------------------------------------------------------ rows
    def _add(self, key, name, expr, lo, hi, scale, unit) -> None:
        expr = ca.vec(expr)
        start = sum(e.shape[0] for e in self._g)
        self._g.append(expr / scale)
        self.rows.append(NLPRow(key, name, start, start + expr.shape[0], scale, unit))
        size = expr.shape[0]
        self._lbg.append(np.broadcast_to(np.asarray(lo, dtype=float) / scale, (size,)).copy())
        self._ubg.append(np.broadcast_to(np.asarray(hi, dtype=float) / scale, (size,)).copy())

    def constraint_bounds(self, slots: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``lbg, ubg`` of :attr:`g` (scaled rows) with the slots at ``slots`` (default
        :meth:`slot_phases`): the clearance asked for there depends on the phase."""
        slots = self.slot_phases() if slots is None else np.asarray(slots, dtype=float)
        lbg = np.concatenate(self._lbg)
        for row in self.rows:
            if row.key == "clearance_slots":
                lbg[row.stop - self.n_slots : row.stop] = self._need(slots) / row.scale
        return lbg, np.concatenate(self._ubg)

    def row(self, index: int) -> NLPRow:
        """The row block holding constraint row ``index``."""
        for r in self.rows:
            if r.start <= index < r.stop:
                return r
        raise IndexError(index)

    # ----------------------------------------------------------------------- point functions
    def _surface_limits(self, d: Domain, st: dict, theta0, theta1, floor: float) -> None:
        """Clearance and joint limits on a stance domain's surface
        ``q(s) = H^-1 [theta(s) - c0; h(s)]`` at the problem's phases and at the program's
        slots (the parameters :attr:`P`: where a refinement found them violated)."""
        design = self.design
        point = self._surface_function(d.order)
        args = (ca.vec(st["alpha"]), theta0, theta1)
        fixed_clear = np.asarray(design.clearance_phases(), dtype=float)
        fixed_lim = np.asarray(design.limit_phases(), dtype=float)
        slots = ca.transpose(self.P)

        def surface(phases):
            return point.map(phases.shape[1])(*args, phases)

        _, heights = surface(ca.horzcat(ca.DM(fixed_clear[None, :]), slots))
        self._floor = floor if d.guard == "liftoff" else None
        self._add(
            "clearance_slots",
            f"{d.name} swing-foot clearance on the surface",
            heights,
            np.r_[self._need(fixed_clear), np.zeros(self.n_slots)],
            math.inf,
            0.01,
            "m",
        )
        q_lim, _ = surface(ca.horzcat(ca.DM(fixed_lim[None, :]), slots))
        generic = design.generic_matrix
        offset = design.generic_offset
        gnames = self.biped.description.generic_names
        for kk, lo, hi in design.joint_limits:
            self._add(
                f"joint:{gnames[kk]}",
                f"{gnames[kk]} within [{lo:g}, {hi:g}] rad (surface)",
                ca.DM(generic[kk][None, :]) @ q_lim - offset[kk],
                lo,
                hi,
                1.0,
                "rad",
            )

    def _need(self, s: np.ndarray) -> np.ndarray:
        """The clearance asked for at stance phases ``s`` [m]: the problem's ramp outside the
        scuff band (nothing inside it) for walking, the floor for running."""
        if self._floor is not None:
            return np.full(s.shape, self._floor)
        lo, hi = self.design.scuff_band
        need = np.asarray(self.design.required_clearance(s), dtype=float)
        return np.where((s > lo) & (s < hi), -NO_CLEARANCE, need)

    def slot_phases(self, phases: tuple[float, ...] = ()) -> np.ndarray:
        """The slots' phases [-]: the first :attr:`n_slots` distinct ``phases``, the rest
        spread over the step (each slot a distinct constraint)."""
        given = list(dict.fromkeys(float(v) for v in phases))[: self.n_slots]
        fill = [(j + 0.5) / self.n_slots for j in range(self.n_slots)]
        rest = [f for f in fill if all(abs(f - g) > 1e-6 for g in given)]
        return np.array(given + rest[: self.n_slots - len(given)], dtype=float)

    def _surface_function(self, order: int) -> ca.Function:
        """``(alpha, theta_0, theta_1, s) -> (q, swing-foot height)`` on a stance surface."""
        omap, m = self.omap, self.m
        alpha = ca.SX.sym("alpha", m * (order + 1))
        th0, th1, s = ca.SX.sym("theta0"), ca.SX.sym("theta1"), ca.SX.sym("s")
        h, _, _ = bezier_terms(ca.reshape(alpha, m, order + 1), s, order)
        Hi = ca.DM(np.asarray(omap.Hinv, dtype=float))
        q = Hi @ ca.vertcat(th0 + (th1 - th0) * s - omap.phase_offset, h)
        return ca.Function("surface", [alpha, th0, th1, s], [q, self.tree.swing_foot(q)[1]])

    def _touchdown_function(self) -> ca.Function:
        """``(q, dqe-, dqe+, F) -> (swing foot [m], its velocity [m/s], the impact's equations
        [N s, m/s], dq+ after the leg swap [rad/s])`` of a touchdown, as an SX function."""
        n, tree = self.n, self.tree
        q, dqe = ca.SX.sym("q", n), ca.SX.sym("dqe", n + 2)
        plus, F = ca.SX.sym("dqe_plus", n + 2), ca.SX.sym("F", 2)
        J = tree.swing_foot_jacobian(q)
        De = tree.floating(q, dqe[2:]).De
        Ee = ca.horzcat(ca.DM.eye(2), J)
        rows = ca.vertcat(De @ (plus - dqe) - Ee.T @ F, Ee @ plus)
        R = ca.DM(np.asarray(tree.tree.relabel, dtype=float))
        return ca.Function(
            "touchdown",
            [q, dqe, plus, F],
            [tree.swing_foot(q), dqe[0:2] + J @ dqe[2:], rows, R @ plus[2:]],
        )

    def _stance_point(self, order: int) -> ca.Function:
        """One stance point's terms as a CasADi function (built once, mapped over points)."""
        n, m, nu = self.n, self.m, self.nu
        tree, omap = self.tree, self.omap
        q, dq, a = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("a", n)
        u = ca.SX.sym("u", nu)
        alpha = ca.reshape(ca.SX.sym("alpha", m * (order + 1)), m, order + 1)
        ends = ca.SX.sym("ends", 2)
        st = tree.stance(q, dq)
        B = ca.DM(np.asarray(self.biped.input_matrix, dtype=float))
        dyn = st.D @ a + st.h - B @ u
        grf = st.W @ a + st.w
        c = ca.DM(np.asarray(omap.c, dtype=float))
        theta = ca.dot(c, q) + omap.phase_offset
        delta = ends[1] - ends[0]
        s = (theta - ends[0]) / delta
        ds, dds = ca.dot(c, dq) / delta, ca.dot(c, a) / delta
        hs, dh, ddh = bezier_terms(alpha, s, order)
        H0 = ca.DM(np.asarray(omap.H0, dtype=float))
        y = H0 @ q - hs
        dy = H0 @ dq - dh * ds
        ddy = H0 @ a - ddh * ds**2 - dh * dds
        r = self.rate
        vc = ddy + 2 * r * dy + r**2 * y
        foot = tree.swing_foot(q)
        return ca.Function(
            "stance_point",
            [q, dq, a, u, ca.vec(alpha), ends],
            [dyn, vc, y, dy, grf, foot, theta, ca.dot(c, dq), s, st.W @ dq / self.biped.total_mass],
        )

    def _flight_point(self, order: int) -> ca.Function:
        """One flight point's terms (time-phased outputs) as a CasADi function."""
        n, m, nu = self.n, self.m, self.nu
        tree, omap = self.tree, self.omap
        q, dq, a = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("a", n)
        u, ap = ca.SX.sym("u", nu), ca.SX.sym("ap", 2)
        alpha = ca.reshape(ca.SX.sym("alpha", m * (order + 1)), m, order + 1)
        s, T = ca.SX.sym("s"), ca.SX.sym("T")
        fl = tree.floating(q, dq)
        B = ca.DM(np.asarray(self.biped.input_matrix, dtype=float))
        dyn = fl.De @ ca.vertcat(ap, a) + fl.he - ca.vertcat(0.0, 0.0, B @ u)
        hs, dh, ddh = bezier_terms(alpha, s, order)
        H0 = ca.DM(np.asarray(omap.H0, dtype=float))
        y = H0 @ q - hs
        dy = H0 @ dq - dh / T
        ddy = H0 @ a - ddh / T**2
        r = self.rate
        vc = ddy + 2 * r * dy + r**2 * y
        foot = tree.swing_foot(q)
        return ca.Function(
            "flight_point", [q, dq, a, u, ap, ca.vec(alpha), s, T], [dyn, vc, y, dy, foot]
        )


def _theta(omap, q):
    """The phase variable ``c . q + c0`` [rad] of a (symbolic) configuration."""
    return ca.dot(ca.DM(np.asarray(omap.c, dtype=float)), q) + omap.phase_offset
