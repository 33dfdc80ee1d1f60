"""Rigid, inelastic impact of the swing foot with the ground, and the leg swap.

CONVENTIONS.md: on the extended (unpinned) model with generalized coordinates
``qe = [p_x, p_z, q]`` (stance-foot position, then the joints),

    De (dqe+ - dqe-) = E^T F,    E dqe+ = 0,

where E is the swing foot's contact Jacobian (rows x and z) and ``F = [F_T, F_N]`` the impulse
[N s] on the new stance foot. Pinocchio's ``impulseDynamics`` solves this with restitution 0.
Then the legs swap: ``q+ = R q-``, ``dq+ = R dq(after impact)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..exceptions import ParameterError
from . import kinematics

if TYPE_CHECKING:
    from .model import PlanarBiped

__all__ = ["ImpactResult", "compute_impact"]

_RESTITUTION = 0.0  # perfectly inelastic contact (CONVENTIONS.md)
_DAMPING = 0.0  # no regularisation of the contact KKT system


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


def compute_impact(biped: PlanarBiped, x_minus: np.ndarray) -> ImpactResult:
    """Impact map of ``biped`` at the (validated) pre-impact state ``x_minus``.

    Internal: use :meth:`PlanarBiped.impact_map`, which validates its input.
    """
    n = biped.nq
    model, data = biped.extended_model, biped.extended_data
    q, dq = x_minus[:n], x_minus[n:]
    # Extended coordinates: stance foot at the origin and at rest before the impact.
    qe = np.zeros(n + 2)
    ve = np.zeros(n + 2)
    qe[biped._idx_e] = q
    ve[biped._idx_e] = dq
    frame = biped._frame_e[biped.description.swing_foot_frame]
    E = kinematics.frame_jacobian_xz(model, data, frame, qe)
    ve_plus = pin.impulseDynamics(model, data, qe, ve, E, _RESTITUTION, _DAMPING).copy()
    impulse = np.array(data.impulse_c, dtype=float).copy()
    # The root joint's velocity is the old stance foot's velocity: it becomes the new swing foot.
    foot_velocity = ve_plus[:2].copy()
    dq_after = ve_plus[biped._idx_e]
    R = biped._R
    x_plus = np.concatenate([R @ q, R @ dq_after])
    dqe_conv = np.concatenate([foot_velocity, dq_after])
    return ImpactResult(
        x_minus=x_minus.copy(),
        x_plus=x_plus,
        impulse=impulse,
        swing_foot_velocity=foot_velocity,
        dqe_plus=dqe_conv,
    )
