"""The flight phase of a planar biped: both feet off the ground, on Pinocchio's floating model.

The flight dynamics use the extended coordinates ``qe = [p_x, p_z, q]``: p is the world position
[m] of the first leg's foot (the stance-foot frame of :class:`~biped_pin.PlanarBiped`) and q the
model's coordinates [rad]; ``dqe = [dp_x, dp_z, dq]``. With no ground force,

    De(q) ddqe + he(q, dq) = [0; B u],    De = [[m I2, W], [W^T, D]],    he = [w; h],

(CONVENTIONS.md's extended model). Here every quantity comes from Pinocchio on the floating
model (:attr:`~biped_pin.PlanarBiped.model`, planar base x, z, pitch) instead of from D, W and
their velocity terms: the extended state maps to a floating configuration and velocity
(:func:`flight_state`: the stance foot at p moving with dp, the joints at q moving with dq),
the CRBA and the RNEA give the floating model's acceleration under the motor torques, and the
foot's classical acceleration and the joint accelerations give ``ddqe`` back. The planar base's
translation velocities are world-frame (the root joint is x, then z, then the pitch), and the
pitch coordinate's sign (``axis_sign``) is the model's own map
(:meth:`~biped_pin.PlanarBiped.model_rates`).

Touchdown from flight (:func:`flight_impact`) is Pinocchio's ``impulseDynamics`` with the
second leg's foot as the only contact, from the moving floating velocity, then the leg swap of
:meth:`~biped_pin.PlanarBiped.impact_map` (which it is when ``dp = 0``). Lift-off from stance
happens where the stance foot's normal force (:func:`stance_liftoff_force`) crosses zero: there
the pinned and the free dynamics agree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._repr import compact_repr
from .._validation import as_vector
from ..exceptions import ModelError
from .impact import ImpactResult
from .model import PlanarBiped

__all__ = [
    "ComState",
    "FootPoints",
    "angular_momentum",
    "com_state",
    "extended_state",
    "flight_acceleration",
    "flight_acceleration_map",
    "flight_impact",
    "flight_state",
    "foot_points",
    "stance_liftoff_force",
]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_XZ = [0, 2]  # rows x and z of a 3-D vector
_FOOT = 2  # the extended coordinates start with the foot's x and z
_PITCH_AXIS = 1  # the world's y: the sagittal plane's normal, about which the robot pitches
_RESTITUTION = 0.0  # perfectly inelastic impact (CONVENTIONS.md)
_IMPULSE_DAMPING = 0.0  # no regularisation of the impact's KKT system


@dataclass(frozen=True)
class ComState:
    """The whole robot's centre of mass in the world.

    Attributes:
        position: ``[x, z]`` [m].
        velocity: ``[vx, vz]`` [m/s].
    """

    position: np.ndarray
    velocity: np.ndarray

    def __repr__(self) -> str:
        return compact_repr(self)


@dataclass(frozen=True)
class FootPoints:
    """Both feet in the world (for the touchdown and lift-off guards).

    Attributes:
        stance_position: ``[x, z]`` [m] of the first leg's foot (z: height above the ground).
        stance_velocity: its ``[vx, vz]`` [m/s].
        swing_position: ``[x, z]`` [m] of the second leg's foot.
        swing_velocity: its ``[vx, vz]`` [m/s].
    """

    stance_position: np.ndarray
    stance_velocity: np.ndarray
    swing_position: np.ndarray
    swing_velocity: np.ndarray

    def __repr__(self) -> str:
        return compact_repr(self)


def _check_biped(biped: object) -> PlanarBiped:
    if not isinstance(biped, PlanarBiped):
        raise ModelError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    return biped


def _extended(biped: PlanarBiped, qe: object, dqe: object) -> tuple[np.ndarray, np.ndarray]:
    size = _FOOT + biped.nq
    return as_vector(qe, size, "qe"), as_vector(dqe, size, "dqe")


def _floating(biped: PlanarBiped, qe: np.ndarray, dqe: np.ndarray) -> tuple[np.ndarray, ...]:
    """(q_pin, v_pin) of checked extended arrays: the stance-foot-at-rest state of the model,
    moved by p and given the foot's velocity dp (the base's x and z are the first two
    coordinates and velocities of the root joint, both in the world frame)."""
    qf, v, _ = biped.floating_state(qe[_FOOT:], dqe[_FOOT:])
    qf[:_FOOT] += qe[:_FOOT]
    v[:_FOOT] += dqe[:_FOOT]
    return qf, v


def flight_state(biped: PlanarBiped, qe: object, dqe: object) -> tuple[np.ndarray, np.ndarray]:
    """Configuration and velocity of the floating model at an extended state.

    Args:
        biped: the robot.
        qe: ``[p_x, p_z, q]``: the first leg's foot in the world [m], the model's coordinates
            [rad].
        dqe: ``[dp_x, dp_z, dq]`` [m/s, rad/s].

    Returns:
        ``(q_pin, v_pin)`` of :attr:`~biped_pin.PlanarBiped.model` (the foot's y is where the
        URDF puts it).

    Raises:
        StateError: for a qe or dqe of the wrong length or with a non-finite entry.
    """
    biped = _check_biped(biped)
    return _floating(biped, *_extended(biped, qe, dqe))


def extended_state(
    biped: PlanarBiped, q_pin: object, v_pin: object
) -> tuple[np.ndarray, np.ndarray]:
    """The inverse of :func:`flight_state`: the extended state of a floating configuration and
    velocity.

    Args:
        biped: the robot.
        q_pin: configuration of :attr:`~biped_pin.PlanarBiped.model`.
        v_pin: velocity of the model.

    Returns:
        ``(qe, dqe)`` = ``([p_x, p_z, q], [dp_x, dp_z, dq])`` [m, rad; m/s, rad/s] (a continuous
        joint's angle in (-pi, pi], see :meth:`~biped_pin.PlanarBiped.model_configuration`).

    Raises:
        StateError: for arrays of the wrong length or with a non-finite entry.
    """
    biped = _check_biped(biped)
    model, data = biped.model, biped.data
    qf = as_vector(q_pin, model.nq, "q_pin")
    v = as_vector(v_pin, model.nv, "v_pin")
    fid = biped.frame_index("stance_foot")
    pin.forwardKinematics(model, data, qf, v)
    foot = pin.updateFramePlacement(model, data, fid).translation[_XZ]
    foot_velocity = pin.getFrameVelocity(model, data, fid, _LWA).linear[_XZ]
    qe = np.concatenate([foot, biped.model_configuration(qf)])
    dqe = np.concatenate([foot_velocity, biped.model_rates(v)])
    return qe, dqe


def flight_acceleration(biped: PlanarBiped, qe: object, dqe: object, u: object) -> np.ndarray:
    """Acceleration of the free (flight) robot under the inputs u.

    Pinocchio's CRBA and RNEA on the floating model give ``a = M^-1 (tau - nle)`` with tau the
    inputs' generalized force (:meth:`~biped_pin.PlanarBiped.pinocchio_torque`); the foot's
    acceleration is its classical (world-frame) acceleration under ``a``.

    Args:
        biped: the robot.
        qe: ``[p_x, p_z, q]`` [m, rad].
        dqe: ``[dp_x, dp_z, dq]`` [m/s, rad/s].
        u: inputs [N m] (``biped.nu``).

    Returns:
        ``ddqe = [ddp_x, ddp_z, ddq]`` [m/s^2, rad/s^2].

    Raises:
        StateError: for inputs of the wrong length or with a non-finite entry.
    """
    biped = _check_biped(biped)
    qe_, dqe_ = _extended(biped, qe, dqe)
    tau = biped.pinocchio_torque(u)
    model, data = biped.model, biped.data
    qf, v = _floating(biped, qe_, dqe_)
    M = pin.crba(model, data, qf).copy()
    M = np.triu(M) + np.triu(M, 1).T  # CRBA fills only the upper triangle
    nle = pin.rnea(model, data, qf, v, np.zeros(model.nv))
    a = np.linalg.solve(M, tau - nle)
    pin.forwardKinematics(model, data, qf, v, a)
    foot = pin.getFrameClassicalAcceleration(model, data, biped.frame_index("stance_foot"), _LWA)
    return np.concatenate([foot.linear[_XZ], biped.model_rates(a)])


def flight_acceleration_map(
    biped: PlanarBiped, qe: object, dqe: object
) -> tuple[np.ndarray, np.ndarray]:
    """The flight acceleration as an affine function of the inputs: ``ddqe = a0 + A u``.

    The same dynamics as :func:`flight_acceleration`, from one CRBA and one RNEA: a controller
    that solves for u needs ``A``, which would otherwise take ``nu + 1`` evaluations. The
    foot's classical acceleration is affine in the joint accelerations, its linear part the
    foot's world-aligned Jacobian.

    Args:
        biped: the robot.
        qe: ``[p_x, p_z, q]`` [m, rad].
        dqe: ``[dp_x, dp_z, dq]`` [m/s, rad/s].

    Returns:
        ``(a0, A)``: the acceleration without inputs [m/s^2, rad/s^2], shape (2 + n,), and its
        change per unit input [m/s^2 / (N m), rad/s^2 / (N m)], shape (2 + n, nu).

    Raises:
        StateError: for a qe or dqe of the wrong length or with a non-finite entry.
    """
    biped = _check_biped(biped)
    qe_, dqe_ = _extended(biped, qe, dqe)
    model, data = biped.model, biped.data
    qf, v = _floating(biped, qe_, dqe_)
    M = pin.crba(model, data, qf).copy()
    M = np.triu(M) + np.triu(M, 1).T  # CRBA fills only the upper triangle
    nle = pin.rnea(model, data, qf, v, np.zeros(model.nv))
    T = np.column_stack([biped.pinocchio_torque(e) for e in np.eye(biped.nu)])
    sol = np.linalg.solve(M, np.column_stack([-nle, T]))
    a0, Aa = sol[:, 0], sol[:, 1:]
    pin.forwardKinematics(model, data, qf, v, a0)
    frame = biped.frame_index("stance_foot")
    foot0 = pin.getFrameClassicalAcceleration(model, data, frame, _LWA).linear[_XZ]
    J = pin.computeFrameJacobian(model, data, qf, frame, _LWA)[:3][_XZ]
    A = np.vstack([J @ Aa, np.column_stack([biped.model_rates(c) for c in Aa.T])])
    return np.concatenate([foot0, biped.model_rates(a0)]), A


def com_state(biped: PlanarBiped, qe: object, dqe: object) -> ComState:
    """Position [m] and velocity [m/s] of the whole robot's centre of mass in the world.

    Raises:
        StateError: for a qe or dqe of the wrong length or with a non-finite entry.
    """
    biped = _check_biped(biped)
    qf, v = _floating(biped, *_extended(biped, qe, dqe))
    c = pin.centerOfMass(biped.model, biped.data, qf, v)
    return ComState(np.array(c[_XZ], dtype=float), np.array(biped.data.vcom[0][_XZ], dtype=float))


def angular_momentum(biped: PlanarBiped, qe: object, dqe: object) -> float:
    """The y-component (world axis, not ``axis_sign``-adjusted) of the robot's angular momentum
    about its centre of mass [kg m^2/s], from Pinocchio's centroidal momentum; constant in
    flight (gravity has no moment about the centre of mass, the motors' torques are internal).

    Raises:
        StateError: for a qe or dqe of the wrong length or with a non-finite entry.
    """
    biped = _check_biped(biped)
    qf, v = _floating(biped, *_extended(biped, qe, dqe))
    h = pin.computeCentroidalMomentum(biped.model, biped.data, qf, v)
    return float(h.angular[_PITCH_AXIS])


def foot_points(biped: PlanarBiped, qe: object, dqe: object) -> FootPoints:
    """World positions [m] and velocities [m/s] of both feet (touchdown: a foot's height
    reaches zero moving down; lift-off: the stance foot's height leaves zero).

    Raises:
        StateError: for a qe or dqe of the wrong length or with a non-finite entry.
    """
    biped = _check_biped(biped)
    qf, v = _floating(biped, *_extended(biped, qe, dqe))
    model, data = biped.model, biped.data
    pin.forwardKinematics(model, data, qf, v)
    out = []
    for role in ("stance_foot", "swing_foot"):
        fid = biped.frame_index(role)
        position = pin.updateFramePlacement(model, data, fid).translation[_XZ]
        velocity = pin.getFrameVelocity(model, data, fid, _LWA).linear[_XZ]
        out += [np.array(position, dtype=float), np.array(velocity, dtype=float)]
    return FootPoints(*out)


def flight_impact(biped: PlanarBiped, qe: object, dqe: object) -> ImpactResult:
    """Rigid, inelastic touchdown of the second leg's foot while the first foot moves freely,
    then the leg swap (see :meth:`~biped_pin.PlanarBiped.impact_map`).

    Pinocchio's ``impulseDynamics`` on the floating model solves ``M (v+ - v-) = E^T F``,
    ``E v+ = 0`` with E the second leg's foot's contact Jacobian (rows x and z) from the
    floating velocity of ``dqe`` (:func:`flight_state`). With ``dp = 0`` this is
    :meth:`~biped_pin.PlanarBiped.impact_map`.

    Args:
        biped: the robot.
        qe: ``[p_x, p_z, q]`` [m, rad] at touchdown (the second foot on the ground).
        dqe: ``[dp_x, dp_z, dq]`` [m/s, rad/s] just before touchdown.

    Returns:
        The :class:`~biped_pin.ImpactResult`: ``x_minus = [q, dq]`` (the foot's velocity is the
        caller's dqe), ``x_plus`` after the leg swap (the new stance foot at rest), the impulse
        ``[F_T, F_N]`` [N s] on the new stance foot, the new swing foot's velocity [m/s] and the
        extended post-impact velocity ``dqe_plus`` before the swap.

    Raises:
        StateError: for a qe or dqe of the wrong length or with a non-finite entry.
    """
    biped = _check_biped(biped)
    qe_, dqe_ = _extended(biped, qe, dqe)
    qf, v = _floating(biped, qe_, dqe_)
    model, data = biped.model, biped.data
    E = pin.computeFrameJacobian(model, data, qf, biped.frame_index("swing_foot"), _LWA)[_XZ]
    v_plus = pin.impulseDynamics(model, data, qf, v, E, _RESTITUTION, _IMPULSE_DAMPING).copy()
    impulse = np.array(data.impulse_c, dtype=float).copy()
    Js = pin.computeFrameJacobian(model, data, qf, biped.frame_index("stance_foot"), _LWA)[_XZ]
    foot_velocity = Js @ v_plus  # the old stance foot: the new swing foot
    dq_after = biped.model_rates(v_plus)
    q = qe_[_FOOT:]
    return ImpactResult(
        x_minus=np.concatenate([q, dqe_[_FOOT:]]),
        x_plus=biped.relabel(np.concatenate([q, dq_after])),
        impulse=impulse,
        swing_foot_velocity=foot_velocity,
        dqe_plus=np.concatenate([foot_velocity, dq_after]),
    )


def stance_liftoff_force(biped: PlanarBiped, q: object, dq: object, u: object) -> float:
    """Normal force F_N [N] of the ground on the pinned stance foot under the inputs u [N m]
    (:meth:`~biped_pin.PlanarBiped.ground_reaction`): the stance foot lifts off where it
    crosses zero from above.

    Raises:
        StateError: for arguments of the wrong length or with a non-finite entry.
    """
    return float(_check_biped(biped).ground_reaction(q, dq, u)[1])
