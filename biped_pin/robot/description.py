"""What is specific to one planar biped: joint names, actuation, frames and the relabel map.

The dynamics code (:mod:`biped_pin.model`) is generic over planar, fixed-base chains rooted at
the stance foot; everything that ties it to a particular robot lives in a
:class:`PlanarBipedDescription`. A second biped (for example the 5-link RABBIT with knees) is
added by a URDF and one such description, without touching the dynamics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import ModelError

__all__ = ["THREE_LINK_DESCRIPTION", "PlanarBipedDescription"]

# Every joint of a sagittal-plane biped turns about -y, so that a positive angle tips the link's
# +z axis toward -x: this gives the CONVENTIONS.md sign of q1 (hip at [-r sin q1, r cos q1]).
SAGITTAL_AXIS = (0.0, -1.0, 0.0)


@dataclass(frozen=True)
class PlanarBipedDescription:
    """The robot-specific facts the generic planar-biped model needs.

    Attributes:
        name: human-readable robot name.
        joint_names: URDF joint names in the order of the generalized coordinates q.
        actuated_joints: the joints with a motor, in the order of the input vector u.
        stance_foot_frame: frame at the stance foot (the URDF root link).
        swing_foot_frame: frame at the tip of the swing leg (the contact point at touchdown).
        hip_frame: frame at the hip.
        torso_frame: frame at the torso's point mass (or a torso reference point).
        relabel: the leg-swap map R as a tuple of rows: ``q+ = R q-`` (an involution, R R = I).
        joint_axis: the rotation axis every joint must have in the URDF (unit vector).
    """

    name: str
    joint_names: tuple[str, ...]
    actuated_joints: tuple[str, ...]
    stance_foot_frame: str
    swing_foot_frame: str
    hip_frame: str
    torso_frame: str
    relabel: tuple[tuple[float, ...], ...]
    joint_axis: tuple[float, float, float] = SAGITTAL_AXIS

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        if n == 0 or len(set(self.joint_names)) != n:
            raise ModelError(f"joint_names must be non-empty and unique, got {self.joint_names}")
        unknown = [j for j in self.actuated_joints if j not in self.joint_names]
        if unknown or len(set(self.actuated_joints)) != len(self.actuated_joints):
            raise ModelError(
                f"actuated_joints {self.actuated_joints} must be distinct names from "
                f"joint_names {self.joint_names}; unknown: {unknown}"
            )
        R = np.array(self.relabel, dtype=float)
        if R.shape != (n, n):
            raise ModelError(
                f"relabel must be a {n}x{n} matrix for {n} joints, got shape {R.shape}"
            )
        if not np.allclose(R @ R, np.eye(n), atol=1e-12):
            raise ModelError("relabel R must be an involution (R @ R == I): swapping legs twice")
        axis = np.array(self.joint_axis, dtype=float)
        if axis.shape != (3,) or not np.isclose(np.linalg.norm(axis), 1.0):
            raise ModelError(f"joint_axis must be a unit 3-vector, got {self.joint_axis}")

    @property
    def nq(self) -> int:
        """Number of generalized coordinates."""
        return len(self.joint_names)

    @property
    def relabel_matrix(self) -> np.ndarray:
        """The relabel map R as a new (nq, nq) array."""
        return np.array(self.relabel, dtype=float)

    @property
    def input_matrix(self) -> np.ndarray:
        """The input matrix B (nq x nu): column k selects ``actuated_joints[k]``."""
        B = np.zeros((self.nq, len(self.actuated_joints)))
        for k, joint in enumerate(self.actuated_joints):
            B[self.joint_names.index(joint), k] = 1.0
        return B

    @property
    def frames(self) -> tuple[str, ...]:
        """The frames the URDF must define."""
        return (self.stance_foot_frame, self.hip_frame, self.torso_frame, self.swing_foot_frame)


#: The planar 3-link biped of CONVENTIONS.md: q1 stance leg (absolute), q2 swing leg and q3 torso
#: (both relative to the stance leg); torques on q2 and q3.
THREE_LINK_DESCRIPTION = PlanarBipedDescription(
    name="three_link_biped",
    joint_names=("q1", "q2", "q3"),
    actuated_joints=("q2", "q3"),
    stance_foot_frame="stance_foot",
    swing_foot_frame="swing_foot",
    hip_frame="hip",
    torso_frame="torso",
    relabel=((1.0, 1.0, 0.0), (0.0, -1.0, 0.0), (0.0, -1.0, 1.0)),
)
