"""Event-based update of a running gait's flight between steps: it holds the step period.

A running closed loop whose rigid orbit is stable still drifts where the model is not the
world: in MuJoCo's soft contact each impact takes a little more energy than the rigid one, and
the period settles several per cent longer. Between steps, as the RABBIT running papers do,
:class:`PeriodUpdate` moves the flight's touchdown posture: the last Bezier coefficients of the
flight outputs shift by ``beta`` along a direction ``d`` (unit length, rad),

    alpha_flight[:, -1] = alpha*[:, -1] + beta d,

and after each step of measured period ``T_k`` a proportional-integral law on the period error
``e_k = T_k - T*`` sets the next step's shift,

    z_{k+1} = z_k - k_i e_k,        beta_{k+1} = z_{k+1} - k_p e_k,

both within ``+-beta_max``: the integral leaves no steady period error under a persistent
disturbance, the proportional part damps the loop. At ``beta = 0`` the gait is unchanged, so
the orbit is the designed one. The direction and gains come from the rigid step map's
sensitivities (:func:`~biped_pin.walking.run_regulation.design_period_update`, which also proves
the updated loop stable).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._repr import compact_repr
from .._validation import finite, finite_array
from ..exceptions import ParameterError

__all__ = ["MAX_FLIGHT_SHIFT", "PeriodUpdate"]

#: Default bound of the touchdown posture's shift [rad]: a few degrees, far inside the joint
#: limits, enough for the soft contact's drift.
MAX_FLIGHT_SHIFT = 0.1


@dataclass(frozen=True)
class PeriodUpdate:
    """The flight's touchdown posture, shifted between steps to hold the period.

    Attributes:
        base_alpha: the gait's flight Bezier coefficients [rad], shape (m, M + 1).
        direction: the shift's direction on the last coefficients [-], unit length, (m,).
        target_period: the period held [s] (the closed loop's orbit's).
        integral_gain: ``k_i``, the integral's change per second of period error [rad/s].
        proportional_gain: ``k_p``, the shift's part per second of period error [rad/s].
        max_shift: the bound of the shift and of the integral [rad].

    Raises:
        ParameterError: for coefficients that are not a finite matrix, a direction of another
            length or of zero length, a non-positive period or bound, a negative integral
            gain or non-finite gains.
    """

    base_alpha: np.ndarray = field(repr=False)
    direction: np.ndarray
    target_period: float
    integral_gain: float
    proportional_gain: float = 0.0
    max_shift: float = MAX_FLIGHT_SHIFT

    def __post_init__(self) -> None:
        alpha = finite_array(self.base_alpha, "base_alpha", ParameterError)
        if alpha.ndim != 2 or alpha.shape[1] < 2:
            raise ParameterError(
                f"base_alpha must be a matrix with at least 2 columns, got shape {alpha.shape}"
            )
        d = finite_array(self.direction, "direction", ParameterError)
        if d.shape != (alpha.shape[0],):
            raise ParameterError(f"direction must have length {alpha.shape[0]}, got {d.shape}")
        norm = float(np.linalg.norm(d))
        if norm == 0.0:
            raise ParameterError("direction must not be zero")
        period = finite(self.target_period, "target_period", "s")
        ki = finite(self.integral_gain, "integral_gain", "rad/s")
        kp = finite(self.proportional_gain, "proportional_gain", "rad/s")
        bound = finite(self.max_shift, "max_shift", "rad")
        if period <= 0 or ki < 0 or bound <= 0:
            raise ParameterError(
                "target_period and max_shift must be positive and integral_gain non-negative, "
                f"got {period!r} s, {bound!r} rad, {ki!r} rad/s"
            )
        for a in (alpha, d):
            a.flags.writeable = False
        object.__setattr__(self, "base_alpha", alpha)
        object.__setattr__(self, "direction", d / norm)
        object.__setattr__(self, "target_period", period)
        object.__setattr__(self, "integral_gain", ki)
        object.__setattr__(self, "proportional_gain", kp)
        object.__setattr__(self, "max_shift", bound)

    def __repr__(self) -> str:
        return compact_repr(self)

    def to_dict(self) -> dict:
        """The update's parameters as JSON-ready values (``PeriodUpdate(**d)`` rebuilds it)."""
        return {
            "base_alpha": self.base_alpha.tolist(),
            "direction": self.direction.tolist(),
            "target_period": self.target_period,
            "integral_gain": self.integral_gain,
            "proportional_gain": self.proportional_gain,
            "max_shift": self.max_shift,
        }

    def flight_alpha(self, shift: float) -> np.ndarray:
        """The flight coefficients with the touchdown posture shifted by ``shift`` [rad]."""
        alpha = np.array(self.base_alpha)
        alpha[:, -1] += finite(shift, "shift", "rad") * self.direction
        return alpha

    def after_step(self, integral: float, period: float) -> tuple[float, float]:
        """``(integral, shift)`` [rad] for the next step, after a step of ``period`` [s] with
        the integral ``integral`` [rad] (0 before the first step)."""
        error = finite(period, "period", "s") - self.target_period
        bound = self.max_shift
        z = finite(integral, "integral", "rad") - self.integral_gain * error
        z = min(max(z, -bound), bound)  # no wind-up past what the shift may use
        shift = min(max(z - self.proportional_gain * error, -bound), bound)
        return float(z), float(shift)
