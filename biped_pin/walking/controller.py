"""The controller interface, and feedback-linearizing PD control of the virtual constraints
(the report's section IV).

A :class:`Controller` turns the state into motor inputs for a gait; the simulator, the Poincare
analysis and the CLI take any of them. :class:`FeedbackLinearization` is one:

Outputs ``y = H0 q - h(s)`` with ``s = (theta(q) - theta+) / (theta- - theta+)``; their second
derivative is ``ddy = L2fh + LgLfh u`` with ``LgLfh = J D^-1 B`` and
``L2fh = -J D^-1 (C dq + G) - h''/delta^2 dtheta^2`` where ``J = dy/dq = H0 - h'/delta c^T``.
The law is

    u = (LgLfh)^-1 (v - L2fh),    v = -kp / eps^2 y - kd / eps dy,

so that, unsaturated, ``ddy + (kd/eps) dy + (kp/eps^2) y = 0``. An optional torque limit clips u
(and the result says so).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._repr import compact_repr
from .._validation import as_vector, positive
from ..exceptions import GaitError, ParameterError
from ..hzd.gait import BezierGait
from ..robot.model import PlanarBiped

__all__ = [
    "DEFAULT_EPSILON",
    "DEFAULT_KD",
    "DEFAULT_KP",
    "REPORT_GAINS",
    "ControlOutput",
    "Controller",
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
        failed: True when the controller could not compute its law here (a quadratic program
            without a solution, say); ``u`` is then its fallback and ``message`` says why.
        message: what went wrong, or "".
    """

    u: np.ndarray
    u_requested: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    saturated: bool
    failed: bool = False
    message: str = ""

    def __repr__(self) -> str:
        return compact_repr(self)


class Controller(abc.ABC):
    """What the simulator needs of a controller: inputs u [N m] from the state, for a gait.

    A subclass sets ``biped`` and ``gait`` (by calling ``super().__init__``) and implements
    :meth:`control` and :meth:`with_gait`; :meth:`closed_loop` has a default (the forward
    dynamics under :meth:`control`'s torques) that a subclass may replace by a faster exact
    form. A controller whose evaluation can fail (an optimization) sets ``can_fail``: the
    simulator then ends a walk with the status "controller failed" at the first accepted
    integrator step where :meth:`control` reports ``failed``.

    Args:
        biped: the robot (n coordinates, n - 1 motors).
        gait: the virtual constraints the controller tracks.

    Raises:
        ParameterError: when ``biped`` is not a robot.
        GaitError: when the gait's coordinates or outputs are not the robot's.
    """

    #: Short name (the CLI's ``--controller`` value).
    name: ClassVar[str] = "controller"
    #: True when :meth:`control` can report a failure.
    can_fail: ClassVar[bool] = False
    #: Torque limit [N m] on every input (None: unlimited); subclasses set it.
    u_max: float | None = None

    def __init__(self, biped: PlanarBiped, gait: BezierGait) -> None:
        if not isinstance(biped, PlanarBiped):
            raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
        if not isinstance(gait, BezierGait):
            hint = (
                " (a running gait runs with simulate_running and its RunningController; "
                "gait.stance_gait() is its stance domain as a BezierGait)"
                if type(gait).__name__ == "HybridGait"
                else ""
            )
            raise GaitError(f"gait must be a BezierGait, got {type(gait).__name__}{hint}")
        gait.outputs.check_robot(biped, type(self).__name__)
        self.biped = biped
        self.gait = gait

    @abc.abstractmethod
    def control(self, x: object) -> ControlOutput:
        """Evaluate the law at state ``x = [q, dq]`` (rad, rad/s)."""

    @abc.abstractmethod
    def with_gait(self, gait: BezierGait) -> Controller:
        """The same controller (gains, limits, settings) on another gait."""

    def __call__(self, x: object) -> np.ndarray:
        """Torques u [N m] at state ``x``."""
        return self.control(x).u

    def recipe(self) -> tuple[type, tuple[tuple[str, object], ...]]:
        """``(class, keyword arguments)`` that rebuild this controller on another copy of the
        robot and gait: ``cls(biped, gait, **dict(kwargs))``. The robustness studies send it
        to their worker processes (a robot's Pinocchio model does not travel); the arguments
        must be hashable and picklable.

        Raises:
            ParameterError: for a controller that does not say how (override this method).
        """
        raise ParameterError(
            f"{type(self).__name__} does not say how to rebuild it in a worker: give it a "
            "recipe() method (class, keyword arguments) to use it in the robustness studies"
        )

    def outputs(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(y, dy, J, dJ dq)`` of the gait's outputs at ``x``: errors [rad], rates [rad/s],
        the Jacobian ``dy/dq`` and the velocity product ``dJ/dt dq`` [rad/s^2], so that
        ``ddy = J ddq + dJ dq`` (not validated: internal)."""
        n = self.biped.nq
        q, dq = x[:n], x[n:]
        g = self.gait
        omap = g.outputs
        inv_d = 1.0 / g.delta_theta
        s = (float(omap.c @ q) + omap.phase_offset - g.theta_plus) * inv_d
        h, dh, ddh = (np.array(v) for v in g.evaluate(s))
        rate = float(omap.c @ dq)
        y = omap.H0 @ q - h
        dy = omap.H0 @ dq - dh * inv_d * rate
        J = omap.H0 - np.outer(dh * inv_d, omap.c)
        return y, dy, J, -ddh * inv_d**2 * rate**2

    def closed_loop(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """``(dx/dt, u, saturated)`` of the robot under this controller (x not validated)."""
        out = self.control(x)
        n = self.biped.nq
        D, h, _, _ = self.biped.stance_arrays(x[:n], x[n:])
        ddq = np.linalg.solve(D, self.biped.input_matrix @ out.u - h)
        return np.concatenate([x[n:], ddq]), out.u, out.saturated


def _gain(value: float, name: str) -> float:
    return positive(value, name, "(a gain)")


class FeedbackLinearization(Controller):
    """The report's feedback-linearizing PD controller for a Bezier gait.

    Args:
        biped: the robot (n coordinates, n - 1 motors).
        gait: the virtual constraints to enforce.
        kp: proportional gain [-] (scaled by 1/eps^2 [1/s^2]).
        kd: derivative gain [-] (scaled by 1/eps [1/s]).
        epsilon: time-scale parameter [s]; smaller is faster.
        u_max: torque limit [N m]; ``None`` for no saturation.

    Raises:
        ParameterError: for non-positive or non-finite gains or limit.
        GaitError: when the gait's coordinates or outputs are not the robot's.
    """

    name: ClassVar[str] = "fl"

    def __init__(
        self,
        biped: PlanarBiped,
        gait: BezierGait,
        kp: float = DEFAULT_KP,
        kd: float = DEFAULT_KD,
        epsilon: float = DEFAULT_EPSILON,
        u_max: float | None = None,
    ) -> None:
        super().__init__(biped, gait)
        self.kp = _gain(kp, "kp")
        self.kd = _gain(kd, "kd")
        self.epsilon = _gain(epsilon, "epsilon")
        self.u_max = None if u_max is None else _gain(u_max, "u_max")
        self._kp_eff = self.kp / self.epsilon**2  # 1/s^2
        self._kd_eff = self.kd / self.epsilon  # 1/s
        self._inv_delta = 1.0 / gait.delta_theta
        omap = gait.outputs
        self._c = np.array(omap.c)
        self._c0 = omap.phase_offset
        self._H0 = omap.H0
        self._Hinv = np.array(omap.Hinv)
        # z = [theta, y_a]: with the outputs on the actuated coordinates, the inputs act on z[1:]
        # alone and z's first row of the dynamics is unactuated.
        self._identity = bool(np.array_equal(self._Hinv, np.eye(biped.nq)) and self._c0 == 0.0)
        self._B = biped.input_matrix
        # Scalar fast path for two outputs on coordinates 2 and 3 with the phase on coordinate 1
        # (the 3-link biped's chart): Python floats beat numpy on 3 x 3 arrays. A test checks it
        # against the generic path.
        self._scalar = bool(
            self._identity
            and biped.nq == 3
            and np.array_equal(self._c, [1.0, 0.0, 0.0])
            and np.array_equal(self._H0, [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        )

    def with_gait(self, gait: BezierGait) -> FeedbackLinearization:
        """The same gains on another gait."""
        return FeedbackLinearization(self.biped, gait, self.kp, self.kd, self.epsilon, self.u_max)

    def recipe(self) -> tuple[type, tuple[tuple[str, object], ...]]:
        """See :meth:`Controller.recipe`."""
        kwargs = (("kp", self.kp), ("kd", self.kd), ("epsilon", self.epsilon))
        return FeedbackLinearization, (*kwargs, ("u_max", self.u_max))

    # ------------------------------------------------------------------ the law as written
    def control(self, x: object) -> ControlOutput:
        """Evaluate the law at state ``x = [q, dq]`` (rad, rad/s), from its Lie derivatives."""
        n = self.biped.nq
        xv = as_vector(x, 2 * n, "x")
        q, dq = xv[:n], xv[n:]
        g = self.gait
        s = (self._c @ q + self._c0 - g.theta_plus) * self._inv_delta
        h, dh, ddh = (np.array(v) for v in g.evaluate(s))
        rate = float(self._c @ dq)
        y = self._H0 @ q - h
        dy = self._H0 @ dq - dh * self._inv_delta * rate
        J = self._H0 - np.outer(dh * self._inv_delta, self._c)  # dy/dq
        st = self.biped.stance_dynamics(q, dq)
        Minv = np.linalg.inv(st.D)
        LgLfh = J @ Minv @ self._B
        L2fh = -J @ Minv @ st.h - ddh * self._inv_delta**2 * rate**2
        v = -self._kp_eff * y - self._kd_eff * dy
        u_req = np.linalg.solve(LgLfh, v - L2fh)
        u = u_req if self.u_max is None else np.clip(u_req, -self.u_max, self.u_max)
        return ControlOutput(u, u_req, y, dy, bool(np.any(u != u_req)))

    @property
    def effective_gains(self) -> tuple[float, float]:
        """The output dynamics' gains ``(kp / epsilon^2, kd / epsilon)`` [1/s^2, 1/s]:
        ``ddy = -kp_eff y - kd_eff dy`` (the compiled backends' form of the controller)."""
        return self._kp_eff, self._kd_eff

    @property
    def outputs_are_coordinates(self) -> bool:
        """True when ``z = [theta, y_a]`` are the model's coordinates themselves (identity
        ``[c; H0]``, no phase offset): the closed loop's cheaper form applies."""
        return self._identity

    # ---------------------------------------------------------------- the simulator's path
    def closed_loop(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """Closed-loop ``dx/dt`` and the inputs, without the explicit inverse (internal).

        In ``z = [theta, y_a]``, unsaturated, ``ddy = v`` exactly, so
        ``ddz_a = h'/delta ddtheta + h''/delta^2 dtheta^2 + v`` and the unactuated first row of
        the dynamics gives ddtheta; u follows from the other rows. This equals :meth:`control`
        followed by the forward dynamics (tests check it) at a fraction of the cost. When the
        limit clips u, the forward dynamics with the clipped u are used.

        Args:
            x: state (not validated: the simulator passes its own arrays).

        Returns:
            ``(dx/dt, u, saturated)``.
        """
        if self._scalar:
            return self._closed_loop_3(x)
        return self._closed_loop_generic(x)

    def _closed_loop_generic(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        g = self.gait
        n = self.biped.nq
        q, dq = x[:n], x[n:]
        inv_d = self._inv_delta
        rate = float(self._c @ dq)
        s = (float(self._c @ q) + self._c0 - g.theta_plus) * inv_d
        h, dh, ddh = g.evaluate(s)
        a = np.array(dh) * inv_d  # dz_a/dtheta on the surface
        y = self._H0 @ q - h
        dy = self._H0 @ dq - a * rate
        b = np.array(ddh) * (inv_d * inv_d * rate * rate) - self._kp_eff * y - self._kd_eff * dy
        D, hq, _, _ = self.biped.stance_arrays(q, dq)
        if self._identity:
            Dz, hz = D, hq
        else:
            Dz, hz = self._Hinv.T @ D @ self._Hinv, self._Hinv.T @ hq
        # Only the upper triangle of D is exact to the last bit; read row 0 from it.
        row = Dz[0]
        ddtheta = -(row[1:] @ b + hz[0]) / (row[0] + row[1:] @ a)
        ddz = np.empty(n)
        ddz[0] = ddtheta
        ddz[1:] = a * ddtheta + b
        u = Dz[1:] @ ddz + hz[1:]
        ddq = ddz if self._identity else self._Hinv @ ddz
        saturated = False
        if self.u_max is not None and np.abs(u).max() > self.u_max:
            u = np.clip(u, -self.u_max, self.u_max)
            ddq = np.linalg.solve(D, self._B @ u - hq)
            saturated = True
        return np.concatenate([dq, ddq]), u, saturated

    def _closed_loop_3(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """:meth:`_closed_loop_generic` for the 3-link chart, in Python floats."""
        g = self.gait
        q1, q2, q3, dq1, dq2, dq3 = x.tolist()
        inv_d = self._inv_delta
        s = (q1 - g.theta_plus) * inv_d
        (h2, h3), (dh2, dh3), (ddh2, ddh3) = g.evaluate(s)
        a2, a3 = dh2 * inv_d, dh3 * inv_d  # dq_b/dq1 on the surface
        w = dq1 * dq1
        c2, c3 = ddh2 * inv_d * inv_d * w, ddh3 * inv_d * inv_d * w
        v2 = -self._kp_eff * (q2 - h2) - self._kd_eff * (dq2 - a2 * dq1)
        v3 = -self._kp_eff * (q3 - h3) - self._kd_eff * (dq3 - a3 * dq1)
        D, h, _, _ = self.biped.stance_arrays(x[:3], x[3:])
        # Only the upper triangle is read (the projection is symmetric to round-off).
        (m00, m01, m02), (_, m11, m12), (_, _, m22) = D.tolist()
        n0, n1, n2 = h.tolist()
        b2, b3 = c2 + v2, c3 + v3  # ddq_b = a ddq1 + b
        ddq1 = -(m01 * b2 + m02 * b3 + n0) / (m00 + m01 * a2 + m02 * a3)
        ddq2 = a2 * ddq1 + b2
        ddq3 = a3 * ddq1 + b3
        u = np.array(
            [m01 * ddq1 + m11 * ddq2 + m12 * ddq3 + n1, m02 * ddq1 + m12 * ddq2 + m22 * ddq3 + n2]
        )
        if self.u_max is not None and np.abs(u).max() > self.u_max:
            u = np.clip(u, -self.u_max, self.u_max)
            ddq = np.linalg.solve(D, self._B @ u - h)
            return np.concatenate([x[3:], ddq]), u, True
        return np.array([dq1, dq2, dq3, ddq1, ddq2, ddq3]), u, False

    def __repr__(self) -> str:
        return (
            f"FeedbackLinearization(kp={self.kp:g}, kd={self.kd:g}, epsilon={self.epsilon:g}, "
            f"u_max={self.u_max})"
        )
