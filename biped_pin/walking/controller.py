"""Feedback-linearizing PD control of the virtual constraints (the report's section IV).

Outputs ``y = q_b - h(s)`` with ``s = (q1 - q1+) / (q1- - q1+)``; their second derivative is
``ddy = L2fh + LgLfh u`` with ``LgLfh = J D^-1 B`` and ``L2fh = -J D^-1 (C dq + G) - h''/delta^2
dq1^2`` where ``J = dy/dq = [-h'/delta, I]``. The law is

    u = (LgLfh)^-1 (v - L2fh),    v = -kp / eps^2 y - kd / eps dy,

so that, unsaturated, ``ddy + (kd/eps) dy + (kp/eps^2) y = 0``. An optional torque limit clips u
(and the result says so).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._validation import as_vector, positive
from ..hzd.gait import require_two_outputs

if TYPE_CHECKING:
    from ..hzd.gait import BezierGait
    from ..robot.model import PlanarBiped

__all__ = [
    "DEFAULT_EPSILON",
    "DEFAULT_KD",
    "DEFAULT_KP",
    "REPORT_GAINS",
    "ControlOutput",
    "FeedbackLinearization",
]

#: Default gains: with eps = 0.25 the output error obeys ddy + 40 dy + 400 y = 0, a critically
#: damped 20 rad/s loop (settles in ~0.3 s, inside a 0.85 s step; transverse errors shrink by
#: e^-17 per step). Faster loops make the explicit integrator take many more steps.
DEFAULT_KP = 25.0
DEFAULT_KD = 10.0
DEFAULT_EPSILON = 0.25
#: The values of the report's code (kp, kd, eps): ddy + 50 dy + 2800 y = 0 (damping ratio 0.47).
REPORT_GAINS = (700.0, 25.0, 0.5)


@dataclass(frozen=True)
class ControlOutput:
    """One evaluation of the controller.

    Attributes:
        u: applied torques [N m] (after saturation).
        u_requested: torques of the unsaturated law [N m].
        y: output errors [rad].
        dy: output rates [rad/s].
        saturated: True when the torque limit clipped u.
    """

    u: np.ndarray
    u_requested: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    saturated: bool


def _gain(value: float, name: str) -> float:
    return positive(value, name, "(a gain)")


class FeedbackLinearization:
    """The report's feedback-linearizing PD controller for a Bezier gait.

    Args:
        biped: the robot (3 joints, 2 motors).
        gait: the virtual constraints to enforce.
        kp: proportional gain [-] (scaled by 1/eps^2 [1/s^2]).
        kd: derivative gain [-] (scaled by 1/eps [1/s]).
        epsilon: time-scale parameter [s]; smaller is faster.
        u_max: torque limit [N m]; ``None`` for no saturation.

    Raises:
        ParameterError: for non-positive or non-finite gains or limit.
    """

    def __init__(
        self,
        biped: PlanarBiped,
        gait: BezierGait,
        kp: float = DEFAULT_KP,
        kd: float = DEFAULT_KD,
        epsilon: float = DEFAULT_EPSILON,
        u_max: float | None = None,
    ) -> None:
        require_two_outputs(biped, "FeedbackLinearization")
        self.biped = biped
        self.gait = gait
        self.kp = _gain(kp, "kp")
        self.kd = _gain(kd, "kd")
        self.epsilon = _gain(epsilon, "epsilon")
        self.u_max = None if u_max is None else _gain(u_max, "u_max")
        self._kp_eff = self.kp / self.epsilon**2  # 1/s^2
        self._kd_eff = self.kd / self.epsilon  # 1/s
        self._inv_delta = 1.0 / gait.delta_q1

    def with_gait(self, gait: BezierGait) -> FeedbackLinearization:
        """The same gains on another gait."""
        return FeedbackLinearization(self.biped, gait, self.kp, self.kd, self.epsilon, self.u_max)

    # ------------------------------------------------------------------ the law as written
    def control(self, x: object) -> ControlOutput:
        """Evaluate the law at state ``x = [q, dq]`` (rad, rad/s), from its Lie derivatives."""
        xv = as_vector(x, 6, "x")
        q, dq = xv[:3], xv[3:]
        g = self.gait
        s = (q[0] - g.q1_plus) * self._inv_delta
        h, dh, ddh = (np.array(v) for v in g.evaluate(s))
        y = q[1:] - h
        dy = dq[1:] - dh * self._inv_delta * dq[0]
        J = np.column_stack([-dh * self._inv_delta, np.eye(2)])  # dy/dq
        st = self.biped.stance_dynamics(q, dq)
        Minv = np.linalg.inv(st.D)
        B = self.biped.input_matrix
        LgLfh = J @ Minv @ B
        L2fh = -J @ Minv @ st.h - ddh * self._inv_delta**2 * dq[0] ** 2
        v = -self._kp_eff * y - self._kd_eff * dy
        u_req = np.linalg.solve(LgLfh, v - L2fh)
        u = u_req if self.u_max is None else np.clip(u_req, -self.u_max, self.u_max)
        return ControlOutput(u, u_req, y, dy, bool(np.any(u != u_req)))

    def __call__(self, x: object) -> np.ndarray:
        """Torques u [N m] at state ``x``."""
        return self.control(x).u

    # ---------------------------------------------------------------- the simulator's path
    def closed_loop(self, x: np.ndarray) -> tuple[np.ndarray, float, float, bool]:
        """Closed-loop ``dx/dt`` and the torques, without the explicit inverse (internal).

        Unsaturated, ``ddy = v`` exactly, so ``ddq_b = h'/delta ddq1 + h''/delta^2 dq1^2 + v``
        and the unactuated first row of the dynamics gives ddq1; u follows from rows 2-3. This
        equals :meth:`control` followed by the forward dynamics (tests check it) at a third of
        the cost. When the limit clips u, the forward dynamics with the clipped u are used.

        Args:
            x: state (not validated: the simulator passes its own arrays).

        Returns:
            ``(dx/dt, u1, u2, saturated)``.
        """
        g = self.gait
        q1, q2, q3, dq1, dq2, dq3 = x.tolist()  # Python floats: scalar arithmetic is cheaper
        inv_d = self._inv_delta
        s = (q1 - g.q1_plus) * inv_d
        (h2, h3), (dh2, dh3), (ddh2, ddh3) = g.evaluate(s)
        a2, a3 = dh2 * inv_d, dh3 * inv_d  # dq_b/dq1 on the surface
        w = dq1 * dq1
        c2, c3 = ddh2 * inv_d * inv_d * w, ddh3 * inv_d * inv_d * w
        v2 = -self._kp_eff * (q2 - h2) - self._kd_eff * (dq2 - a2 * dq1)
        v3 = -self._kp_eff * (q3 - h3) - self._kd_eff * (dq3 - a3 * dq1)
        D, h, _, _ = self.biped._stance(x[:3], x[3:])
        # Only the upper triangle is read (the projection is symmetric to round-off).
        (m00, m01, m02), (_, m11, m12), (_, _, m22) = D.tolist()
        n0, n1, n2 = h.tolist()
        b2, b3 = c2 + v2, c3 + v3  # ddq_b = a ddq1 + b
        ddq1 = -(m01 * b2 + m02 * b3 + n0) / (m00 + m01 * a2 + m02 * a3)
        ddq2 = a2 * ddq1 + b2
        ddq3 = a3 * ddq1 + b3
        u1 = m01 * ddq1 + m11 * ddq2 + m12 * ddq3 + n1
        u2 = m02 * ddq1 + m12 * ddq2 + m22 * ddq3 + n2
        saturated = False
        if self.u_max is not None and (abs(u1) > self.u_max or abs(u2) > self.u_max):
            u1 = min(max(u1, -self.u_max), self.u_max)
            u2 = min(max(u2, -self.u_max), self.u_max)
            ddq = np.linalg.solve(D, self.biped.input_matrix @ np.array([u1, u2]) - h)
            ddq1, ddq2, ddq3 = ddq.tolist()
            saturated = True
        return np.array([dq1, dq2, dq3, ddq1, ddq2, ddq3]), u1, u2, saturated

    def __repr__(self) -> str:
        return (
            f"FeedbackLinearization(kp={self.kp:g}, kd={self.kd:g}, epsilon={self.epsilon:g}, "
            f"u_max={self.u_max})"
        )
