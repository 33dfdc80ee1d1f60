"""Plain joint-space PD control tracking the gait: the baseline users compare against.

At the state's own phase ``s`` (from the phase variable), the gait gives the desired
configuration ``q_d`` and velocity ``dq_d = dq/dtheta dtheta`` (the measured phase rate). Each
motor then pushes its joint toward the gait's angle::

    tau = -kp (phi - phi_d) - kd (dphi - dphi_d),   u = K^-1 tau,

with ``phi`` the actuated joints' angles (the URDF's joints, whatever the model's coordinates)
and ``K`` the map from inputs to motor torques. No model, no feedforward: where feedback
linearization cancels the dynamics, PD only resists the error, so it needs stiff gains and
tracks with a lag.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from .._validation import as_vector, positive
from ..exceptions import ParameterError
from ..hzd.gait import BezierGait
from ..robot.model import PlanarBiped
from .controller import Controller, ControlOutput

__all__ = ["DEFAULT_PD_KD", "DEFAULT_PD_KP", "JointPD"]

#: Default stiffness [N m/rad] and damping [N m s/rad] of every motor's PD loop.
DEFAULT_PD_KP = 400.0
DEFAULT_PD_KD = 40.0


class JointPD(Controller):
    """Independent PD loops on the actuated joints, tracking the gait at the current phase.

    Args:
        biped: the robot.
        gait: the gait whose joint angles are tracked.
        kp: stiffness [N m/rad] (> 0).
        kd: damping [N m s/rad] (> 0).
        u_max: torque limit [N m] on every motor (clips); ``None`` for none.

    Raises:
        ParameterError: for a gain or limit that is not a finite number > 0.
        GaitError: when the gait's coordinates or outputs are not the robot's.
    """

    name: ClassVar[str] = "pd"

    def __init__(
        self,
        biped: PlanarBiped,
        gait: BezierGait,
        kp: float = DEFAULT_PD_KP,
        kd: float = DEFAULT_PD_KD,
        u_max: float | None = None,
    ) -> None:
        super().__init__(biped, gait)
        self.kp = positive(kp, "kp", "[N m/rad]")
        self.kd = positive(kd, "kd", "[N m s/rad]")
        if u_max is not None:
            u_max = positive(u_max, "u_max", "[N m]")
        self.u_max = u_max
        # Actuated joint angles phi = S Q (q - p): the model's coordinates mapped to the
        # URDF's joints (generic coordinates), the motors' rows of them.
        rows = biped.motor_rows
        self._S = biped.chart_matrix[rows]
        self._p = biped.chart_offset
        self._Kinv = np.linalg.inv(biped.motor_matrix)
        omap = gait.outputs
        self._c, self._c0 = np.array(omap.c), omap.phase_offset
        if not np.isfinite(self._Kinv).all():  # pragma: no cover - the model checks K
            raise ParameterError("the inputs do not drive every motor independently")

    def with_gait(self, gait: BezierGait) -> JointPD:
        """The same gains on another gait."""
        return JointPD(self.biped, gait, self.kp, self.kd, self.u_max)

    def recipe(self) -> tuple[type, tuple[tuple[str, object], ...]]:
        """See :meth:`Controller.recipe`."""
        return JointPD, (("kp", self.kp), ("kd", self.kd), ("u_max", self.u_max))

    def control(self, x: object) -> ControlOutput:
        """Evaluate the PD law at state ``x = [q, dq]`` (rad, rad/s)."""
        n = self.biped.nq
        xv = as_vector(x, 2 * n, "x")
        q, dq = xv[:n], xv[n:]
        g = self.gait
        theta = float(self._c @ q) + self._c0
        # The desired state at this phase, moving at the measured phase rate (clamped to the
        # gait's range: the Bezier curves are not meant beyond it).
        s = min(max((theta - g.theta_plus) / g.delta_theta, 0.0), 1.0)
        theta_s = g.theta_plus + s * g.delta_theta
        q_d = g.configuration(theta_s)
        dq_d = g.velocity(theta_s, float(self._c @ dq))
        e = self._S @ (q - q_d)
        de = self._S @ (dq - dq_d)
        tau = -self.kp * e - self.kd * de
        tau_applied = tau if self.u_max is None else np.clip(tau, -self.u_max, self.u_max)
        y, dy, _, _ = self.outputs(xv)
        return ControlOutput(
            self._Kinv @ tau_applied,
            self._Kinv @ tau,
            y,
            dy,
            bool(np.any(tau_applied != tau)),
        )

    def __repr__(self) -> str:
        return f"JointPD(kp={self.kp:g}, kd={self.kd:g}, u_max={self.u_max})"
