"""Planar kinematics on a Pinocchio model: frame positions, Jacobians and the centre of mass.

All positions are planar ``[x, z]`` in metres (the robot moves in the plane y = 0); Jacobians
are the matching rows of Pinocchio's frame Jacobian in the LOCAL_WORLD_ALIGNED frame.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["PLANAR_ROWS", "com_xz", "frame_jacobian_xz", "frame_velocity_xz", "frame_xz"]

#: Rows x and z of a 3-D vector or of the linear part of a 6-D spatial quantity.
PLANAR_ROWS = (0, 2)


def frame_xz(model: pin.Model, data: pin.Data, frame_id: int, q: np.ndarray) -> np.ndarray:
    """Position ``[x, z]`` [m] of a frame at configuration ``q`` (Pinocchio order)."""
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[frame_id].translation[list(PLANAR_ROWS)].copy()


def frame_jacobian_xz(model: pin.Model, data: pin.Data, frame_id: int, q: np.ndarray) -> np.ndarray:
    """Jacobian (2 x nv) of a frame's ``[x, z]`` position [m/rad] at ``q``."""
    J = pin.computeFrameJacobian(model, data, q, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return J[list(PLANAR_ROWS), :].copy()


def frame_velocity_xz(
    model: pin.Model, data: pin.Data, frame_id: int, q: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """Velocity ``[vx, vz]`` [m/s] of a frame's origin at state ``(q, v)``."""
    return frame_jacobian_xz(model, data, frame_id, q) @ v


def com_xz(model: pin.Model, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Centre of mass ``[x, z]`` [m] of the whole robot at ``q``."""
    return pin.centerOfMass(model, data, q)[list(PLANAR_ROWS)].copy()
