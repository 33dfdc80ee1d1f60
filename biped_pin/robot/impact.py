"""Rigid, inelastic impact of the swing foot with the ground, and the leg swap.

CONVENTIONS.md: on the extended (unpinned) model with generalized coordinates
``qe = [p_x, p_z, q]`` (stance-foot position, then the joints),

    De (dqe+ - dqe-) = E^T F,    E dqe+ = 0,

where E is the swing foot's contact Jacobian (rows x and z) and ``F = [F_T, F_N]`` the impulse
[N s] on the new stance foot. :meth:`~biped_pin.PlanarBiped.impact_map` solves this with
Pinocchio's ``impulseDynamics`` on the floating model (restitution 0). Then the legs swap:
``q+ = R q- + r``, ``dq+ = R dq(after)``, with R and r the left/right mirror in the model's
coordinates (:attr:`~biped_pin.PlanarBiped.relabel_matrix` and
:attr:`~biped_pin.PlanarBiped.relabel_offset`; r is zero unless the chart has an offset that the
mirror moves, and zero for the shipped robots).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._repr import compact_repr
from ..exceptions import ParameterError

__all__ = ["ImpactResult"]


@dataclass(frozen=True)
class ImpactResult:
    """The outcome of one impact.

    Attributes:
        x_minus: pre-impact state ``[q, dq]`` (rad, rad/s), in the old labelling.
        x_plus: post-impact state after the leg swap (rad, rad/s).
        impulse: ``[F_T, F_N]`` [N s], the impulse of the ground on the new stance foot
            (tangential along +x, normal along +z).
        swing_foot_velocity: ``[vx, vz]`` [m/s] of the new swing foot (the old stance foot) right
            after impact; it lifts off when ``vz >= 0``.
        dqe_plus: extended post-impact velocity ``[dp_x, dp_z, dq]`` before the leg swap.
    """

    x_minus: np.ndarray
    x_plus: np.ndarray
    impulse: np.ndarray
    swing_foot_velocity: np.ndarray
    dqe_plus: np.ndarray

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def tangential_impulse(self) -> float:
        """F_T [N s]."""
        return float(self.impulse[0])

    @property
    def normal_impulse(self) -> float:
        """F_N [N s]; positive for a valid (pushing) contact."""
        return float(self.impulse[1])

    @property
    def friction_ratio(self) -> float:
        """``|F_T| / F_N`` (inf when ``F_N <= 0``)."""
        fn = self.normal_impulse
        return abs(self.tangential_impulse) / fn if fn > 0 else float("inf")

    @property
    def lifts_off(self) -> bool:
        """True when the new swing foot leaves the ground (``vz >= 0``)."""
        return bool(self.swing_foot_velocity[1] >= 0.0)

    def is_valid(self, mu: float = 0.6) -> bool:
        """A physical impact: ``F_N > 0``, ``|F_T| <= mu F_N`` and the new swing foot lifts off.

        Args:
            mu: Coulomb friction coefficient (dimensionless, >= 0).
        """
        if not mu >= 0.0:
            raise ParameterError(f"friction coefficient mu must be >= 0, got {mu!r}")
        return self.normal_impulse > 0.0 and self.friction_ratio <= mu and self.lifts_off
