"""Physical parameters of the planar 3-link biped (Table I of the report, CONVENTIONS.md)."""

from __future__ import annotations

from dataclasses import dataclass

from .._validation import positive

__all__ = ["STANDARD_GRAVITY", "BipedParameters"]

#: Standard gravity of CONVENTIONS.md [m/s^2], acting along -z.
STANDARD_GRAVITY = 9.81


@dataclass(frozen=True)
class BipedParameters:
    """Masses, lengths and gravity of the point-mass 3-link biped.

    Each leg is a massless rod of length ``leg_length`` with a point mass ``leg_mass`` at its
    midpoint; the hip carries a point mass ``hip_mass``; the torso is a massless rod from the hip
    with a point mass ``torso_mass`` at distance ``torso_length``. No rotational inertia.

    Attributes:
        leg_mass: mass m of each leg [kg] (report: 5).
        hip_mass: hip mass Mh [kg] (report: 15).
        torso_mass: torso mass Mt [kg] (report: 10).
        leg_length: leg length r [m] (report: 1).
        torso_length: distance l from the hip to the torso mass [m] (report: 0.5).
        gravity: gravitational acceleration g along -z [m/s^2] (9.81).
        max_torque: actuator torque limit of the hip joints q2 and q3 [N m]; written to the URDF
            as the joints' effort limit.

    Raises:
        ParameterError: when any value is not a finite number > 0.
    """

    leg_mass: float = 5.0
    hip_mass: float = 15.0
    torso_mass: float = 10.0
    leg_length: float = 1.0
    torso_length: float = 0.5
    gravity: float = STANDARD_GRAVITY
    max_torque: float = 150.0

    def __post_init__(self) -> None:
        units = {
            "leg_mass": "kg",
            "hip_mass": "kg",
            "torso_mass": "kg",
            "leg_length": "m",
            "torso_length": "m",
            "gravity": "m/s^2",
            "max_torque": "N m",
        }
        for name, unit in units.items():
            # frozen dataclass: normalise to float through object.__setattr__
            object.__setattr__(self, name, positive(getattr(self, name), name, unit))

    @property
    def total_mass(self) -> float:
        """Total mass 2 m + Mh + Mt [kg]."""
        return 2.0 * self.leg_mass + self.hip_mass + self.torso_mass
