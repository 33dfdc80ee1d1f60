"""A rapidly exponentially stabilizing control Lyapunov function QP (CLF-QP) on the outputs.

The outputs ``y = H0 q - h(s)`` of the gait obey ``ddy = L2fh + LgLfh u`` (as in
:class:`~biped_pin.FeedbackLinearization`). In ``eta_e = [y / eps, dy]`` the feedback-linearizing
PD law's closed loop is ``d eta_e/dt = A1 eta_e / eps`` with ``A1 = [[0, I], [-kp I, -kd I]]``;
the Lyapunov equation ``A1^T P1 + P1 A1 = -I`` gives ``V = eta_e^T P1 eta_e``, which that law
decreases at the rate ``c = 1 / (eps lambda_max(P1))``: the rapidly exponentially stabilizing
CLF of Ames, Galloway, Sreenath and Grizzle ("Rapidly exponentially stabilizing control
Lyapunov functions and hybrid zero dynamics", IEEE TAC 2014), its rate growing as 1/eps.

At every state the controller solves, in ``(u, delta)``::

    minimize    |u - u_fl|^2 + p delta^2                  (torque change [N^2 m^2])
    subject to  LfV + LgV (L2fh + LgLfh u) <= -c V + delta  (CLF decrease, relaxed)
                |K u| <= tau_max                          (motor torques, from the URDF)
                F_N(u) >= F_min,  |F_T(u)| <= mu F_N(u)   (stance foot)
                delta >= 0

where ``u_fl`` is the feedback-linearizing torque: with no limit binding the CLF constraint
holds at ``u_fl`` with ``delta = 0`` (its decrease is ``-|eta_e|^2 / eps <= -c V``), so the QP
returns ``u_fl`` itself, and the two controllers walk alike. When a limit binds, the QP gives up as
little of the decrease as it must (the slack) and none of the contact. The ground reaction is
affine in u on the stance dynamics ``D ddq + h = B u``: ``F = W D^-1 (B u - h) + w``.

The solver is quadprog through qpsolvers: a dense active-set method, exact to round-off on
these tiny problems (m + 1 variables, about 2m + 4 inequalities) and without tolerances to tune,
where an ADMM solver (OSQP) stops at 1e-3 to 1e-6 and would blur the comparison with
feedback linearization. Any solver qpsolvers knows can be chosen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import scipy.linalg

from .._repr import compact_repr
from .._validation import as_vector, nonnegative, positive
from ..exceptions import ParameterError
from ..hzd.gait import BezierGait
from ..robot.model import PlanarBiped
from .controller import (
    DEFAULT_EPSILON,
    DEFAULT_KD,
    DEFAULT_KP,
    Controller,
    ControlOutput,
    FeedbackLinearization,
)

__all__ = ["ClfQp", "ClfQpSettings", "QpSolution"]

#: Weight of the CLF slack against the torque change [N^2 m^2 per unit of V-rate squared].
DEFAULT_SLACK_PENALTY = 1e6
#: The solver's answer may miss a constraint by this much before it counts as a failure
#: (quadprog is exact to round-off; the constraints are scaled to O(1) before the check).
CONSTRAINT_TOLERANCE = 1e-7


@dataclass(frozen=True)
class ClfQpSettings:
    """Tunables of :class:`ClfQp`.

    Attributes:
        kp, kd, epsilon: gains of the PD closed loop that defines the CLF (as in
            :class:`~biped_pin.FeedbackLinearization`: kp [-], kd [-], epsilon [s]).
        slack_penalty: weight p of the squared CLF slack (> 0).
        mu: Coulomb friction coefficient of the stance foot (>= 0).
        min_normal_force: smallest normal force the QP allows on the stance foot [N] (>= 0).
        u_max: torque limit [N m] on every motor; ``None`` takes each motor's effort limit
            from the URDF (or the description); ``math.inf`` for none.
        solver: a qpsolvers solver name ("quadprog", "proxqp", "osqp", ...).
        contact_constraints: False drops the friction and normal-force rows.

    Raises:
        ParameterError: for a value out of range.
    """

    kp: float = DEFAULT_KP
    kd: float = DEFAULT_KD
    epsilon: float = DEFAULT_EPSILON
    slack_penalty: float = DEFAULT_SLACK_PENALTY
    mu: float = 0.6
    min_normal_force: float = 0.0
    u_max: float | None = None
    solver: str = "quadprog"
    contact_constraints: bool = True

    def __post_init__(self) -> None:
        positive(self.kp, "kp", "(a gain)")
        positive(self.kd, "kd", "(a gain)")
        positive(self.epsilon, "epsilon", "[s]")
        positive(self.slack_penalty, "slack_penalty", "(a weight)")
        nonnegative(self.mu, "mu", "(a friction coefficient)")
        nonnegative(self.min_normal_force, "min_normal_force", "[N]")
        if self.u_max is not None and not (
            isinstance(self.u_max, (int, float)) and not isinstance(self.u_max, bool)
            and self.u_max > 0
        ):  # fmt: skip
            raise ParameterError(f"u_max must be a torque > 0 [N m] or None, got {self.u_max!r}")
        if not isinstance(self.solver, str) or not self.solver:
            raise ParameterError(f"solver must be a qpsolvers solver name, got {self.solver!r}")
        if not isinstance(self.contact_constraints, bool):
            raise ParameterError(
                f"contact_constraints must be True or False, got {self.contact_constraints!r}"
            )


@dataclass(frozen=True)
class QpSolution:
    """One CLF-QP solve, with the figures a user checks.

    Attributes:
        u: inputs [N m] (the fallback, clipped feedback linearization, when ``failed``).
        u_fl: the feedback-linearizing inputs [N m].
        slack: the CLF slack delta (0 when the decrease holds unrelaxed).
        V: the CLF value; ``V_dot``: its rate under u; ``rate``: the decrease rate c [1/s].
        grf: ground reaction ``[F_T, F_N]`` [N] under u.
        motor_torques: ``K u`` [N m]; ``torque_limit``: the limits they obey [N m].
        failed: True when the solver gave no solution that meets the constraints.
        message: what the solver said, or "".
    """

    u: np.ndarray
    u_fl: np.ndarray
    slack: float
    V: float
    V_dot: float
    rate: float
    grf: np.ndarray
    motor_torques: np.ndarray
    torque_limit: np.ndarray
    failed: bool
    message: str

    def __repr__(self) -> str:
        return compact_repr(self)


class ClfQp(Controller):
    """The RES-CLF-QP of the gait's outputs under torque and contact limits.

    Args:
        biped: the robot (n coordinates, n - 1 motors).
        gait: the virtual constraints.
        settings: the tunables (:class:`ClfQpSettings`; defaults: the FL gains, URDF limits).

    Raises:
        ParameterError: for bad settings, or a solver that qpsolvers does not have here.
        GaitError: when the gait's coordinates or outputs are not the robot's.
    """

    name: ClassVar[str] = "clf-qp"
    can_fail: ClassVar[bool] = True

    def __init__(
        self, biped: PlanarBiped, gait: BezierGait, settings: ClfQpSettings | None = None
    ) -> None:
        super().__init__(biped, gait)
        settings = ClfQpSettings() if settings is None else settings
        if not isinstance(settings, ClfQpSettings):
            raise ParameterError(f"settings must be a ClfQpSettings, got {type(settings).__name__}")
        try:
            import qpsolvers
        except ImportError as exc:  # pragma: no cover - a dependency
            raise ParameterError("the CLF-QP needs qpsolvers: pip install qpsolvers") from exc
        if settings.solver not in qpsolvers.available_solvers:
            raise ParameterError(
                f"QP solver {settings.solver!r} is not installed; available: "
                f"{', '.join(qpsolvers.available_solvers) or 'none'}"
            )
        self._solve_qp = qpsolvers.solve_qp
        self.settings = settings
        self._fl = FeedbackLinearization(biped, gait, settings.kp, settings.kd, settings.epsilon)
        m = biped.nu
        if settings.u_max is None:
            self.torque_limit = biped.effort_limits()
        else:
            self.torque_limit = np.full(m, float(settings.u_max))
        self.u_max = None if settings.u_max is None else float(settings.u_max)
        # The RES-CLF of the PD closed loop: in eta_e = [y / eps, dy] that loop is
        # d eta_e/dt = A1 eta_e / eps with A1 = [[0, I], [-kp I, -kd I]]; A1^T P1 + P1 A1 = -I
        # gives V = eta_e^T P1 eta_e with dV/dt = -|eta_e|^2 / eps <= -V / (eps lambda_max(P1)).
        eye = np.eye(m)
        A1 = np.block([[np.zeros((m, m)), eye], [-settings.kp * eye, -settings.kd * eye]])
        P1 = scipy.linalg.solve_continuous_lyapunov(A1.T, -np.eye(2 * m))
        P1 = 0.5 * (P1 + P1.T)
        scale = np.r_[np.full(m, 1.0 / settings.epsilon), np.ones(m)]
        self._P = P1 * np.outer(scale, scale)  # V = eta^T P eta in eta = [y, dy]
        self.rate = float(1.0 / (settings.epsilon * np.linalg.eigvalsh(P1).max()))  # c [1/s]
        self._K = biped.motor_matrix
        self._B = biped.input_matrix

    def with_gait(self, gait: BezierGait) -> ClfQp:
        """The same settings on another gait."""
        return ClfQp(self.biped, gait, self.settings)

    def recipe(self) -> tuple[type, tuple[tuple[str, object], ...]]:
        """See :meth:`Controller.recipe`."""
        return ClfQp, (("settings", self.settings),)

    def solve(self, x: object) -> QpSolution:
        """The QP at state ``x = [q, dq]`` (rad, rad/s) and its figures."""
        return self._solve(as_vector(x, 2 * self.biped.nq, "x"))

    def _solve(self, x: np.ndarray) -> QpSolution:
        st = self.settings
        n, m = self.biped.nq, self.biped.nu
        y, dy, J, dJdq = self.outputs(x)
        D, h, W, w = self.biped.stance_arrays(x[:n], x[n:])
        D = np.triu(D) + np.triu(D, 1).T  # the upper triangle is the exact one (see _stance)
        Dinv_B = np.linalg.solve(D, self._B)
        Dinv_h = np.linalg.solve(D, h)
        LgLf = J @ Dinv_B
        L2f = dJdq - J @ Dinv_h
        eta = np.concatenate([y, dy])
        P = self._P
        V = float(eta @ P @ eta)
        Peta = P @ eta
        LfV = 2.0 * float(Peta[:m] @ dy) + 2.0 * float(Peta[m:] @ L2f)  # F eta = [dy, 0]
        LgV = 2.0 * Peta[m:] @ LgLf
        kp_eff, kd_eff = self._fl.effective_gains
        v = -kp_eff * y - kd_eff * dy
        u_fl = np.linalg.solve(LgLf, v - L2f)
        # Ground reaction, affine in u: F = Fu u + F0.
        Fu = W @ Dinv_B
        F0 = w - W @ Dinv_h
        # Rows G z <= b in z = (u, delta), each scaled to O(1) (quadprog is scale-sensitive).
        rows, rhs = [], []

        def add(g_u: np.ndarray, g_delta: float, bound: float) -> None:
            scale = max(float(np.abs(g_u).max(initial=0.0)), abs(g_delta), abs(bound), 1.0)
            rows.append(np.r_[g_u, g_delta] / scale)
            rhs.append(bound / scale)

        add(LgV, -1.0, -self.rate * V - LfV)
        K, limit = self._K, self.torque_limit
        for j in range(m):
            if math.isfinite(limit[j]):
                add(K[j], 0.0, limit[j])
                add(-K[j], 0.0, limit[j])
        if st.contact_constraints:
            add(-Fu[1], 0.0, F0[1] - st.min_normal_force)  # F_N >= F_min
            add(Fu[0] - st.mu * Fu[1], 0.0, st.mu * F0[1] - F0[0])  # F_T <= mu F_N
            add(-Fu[0] - st.mu * Fu[1], 0.0, st.mu * F0[1] + F0[0])  # -F_T <= mu F_N
        add(np.zeros(m), -1.0, 0.0)  # delta >= 0
        G, b = np.array(rows), np.array(rhs)
        H = np.diag(np.r_[np.full(m, 2.0), 2.0 * st.slack_penalty])
        f = np.r_[-2.0 * u_fl, 0.0]
        message = ""
        try:
            z = self._solve_qp(H, f, G, b, solver=st.solver)
        except Exception as exc:
            z, message = None, f"{st.solver}: {type(exc).__name__}: {exc}"
        failed = z is None or not np.all(np.isfinite(z))
        if not failed and float((G @ z - b).max()) > CONSTRAINT_TOLERANCE:
            failed, message = True, f"{st.solver} returned a point that violates the constraints"
        if failed:
            message = message or f"{st.solver}: no solution (the limits cannot all be met)"
            u = np.linalg.solve(K, np.clip(K @ u_fl, -limit, limit))  # clipped FL torques
            slack = math.nan
        else:
            u, slack = np.array(z[:m], dtype=float), max(float(z[m]), 0.0)
        V_dot = LfV + float(LgV @ u)
        return QpSolution(
            u=u,
            u_fl=u_fl,
            slack=slack,
            V=V,
            V_dot=V_dot,
            rate=self.rate,
            grf=Fu @ u + F0,
            motor_torques=K @ u,
            torque_limit=limit.copy(),
            failed=failed,
            message=message,
        )

    def control(self, x: object) -> ControlOutput:
        """Evaluate the CLF-QP at state ``x = [q, dq]`` (rad, rad/s)."""
        xv = as_vector(x, 2 * self.biped.nq, "x")
        sol = self._solve(xv)
        y, dy, _, _ = self.outputs(xv)
        saturated = bool(np.any(np.abs(sol.u - sol.u_fl) > 1e-9 * (1 + np.abs(sol.u_fl))))
        return ControlOutput(sol.u, sol.u_fl, y, dy, saturated, sol.failed, sol.message)

    def __repr__(self) -> str:
        s = self.settings
        return (
            f"ClfQp(kp={s.kp:g}, kd={s.kd:g}, epsilon={s.epsilon:g}, solver={s.solver!r}, "
            f"torque_limit={self.torque_limit.tolist()})"
        )
