"""Planar biped dynamics on Pinocchio: the pinned model and the extended (unpinned) model.

:class:`PlanarBiped` is generic over fixed-base planar chains rooted at the stance foot; the
robot-specific facts come from a :class:`~biped_pin.PlanarBipedDescription`.
:class:`ThreeLinkBiped` is the 3-link robot of CONVENTIONS.md with its
:class:`~biped_pin.BipedParameters`.

Equations of motion (CONVENTIONS.md): ``D(q) ddq + C(q, dq) dq + G(q) = B u`` with D from CRBA,
C the Christoffel-symbol Coriolis matrix and G the gravity vector, all in SI units.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pinocchio as pin

from .._validation import as_vector, positive
from ..exceptions import ModelError
from . import kinematics
from .description import THREE_LINK_DESCRIPTION, PlanarBipedDescription
from .impact import ImpactResult, compute_impact
from .parameters import STANDARD_GRAVITY, BipedParameters
from .urdf import ParsedURDF, parse_urdf, read_urdf_text, shipped_urdf_path, three_link_urdf

__all__ = ["PlanarBiped", "ThreeLinkBiped"]


def _planar_root() -> pin.JointModel:
    """Root joint of the extended model: translation along world x, then along world z."""
    root = pin.JointModelComposite(2)
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelPZ())
    return root


def _build(xml: str, source: str, root: pin.JointModel | None) -> pin.Model:
    try:
        if root is None:
            return pin.buildModelFromXML(xml)
        return pin.buildModelFromXML(xml, root)
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError with C++ messages
        raise ModelError(f"Pinocchio could not build a model from {source}: {exc}") from exc


class PlanarBiped:
    """A planar biped rooted at its stance foot, with dynamics computed by Pinocchio.

    Two Pinocchio models are built from the same URDF: the pinned model (stance foot fixed at the
    origin, nq = number of joints) for the swing phase, and the extended model (a planar x-z
    translation at the stance foot, nq + 2) for the impact.

    Args:
        urdf: a URDF checked by :func:`biped_pin.urdf.parse_urdf`.
        description: what is specific to this robot (joints, frames, relabel map).
        gravity: gravitational acceleration along -z [m/s^2].

    Raises:
        ModelError: when the URDF does not give the described degrees of freedom or frames.
    """

    def __init__(
        self,
        urdf: ParsedURDF,
        description: PlanarBipedDescription,
        gravity: float = STANDARD_GRAVITY,
    ) -> None:
        self.description = description
        self.urdf_xml = urdf.xml
        self.source = urdf.source
        self.gravity = positive(gravity, "gravity", "m/s^2")
        n = description.nq
        self.nq = n
        self.model = _build(urdf.xml, urdf.source, None)
        self.extended_model = _build(urdf.xml, urdf.source, _planar_root())
        for m in (self.model, self.extended_model):
            m.gravity = pin.Motion(np.array([0.0, 0.0, -self.gravity]), np.zeros(3))
        if self.model.nq != n or self.model.nv != n:
            raise ModelError(
                f"{urdf.source}: Pinocchio sees nq = {self.model.nq}, nv = {self.model.nv}; the "
                f"description has {n} joints {list(description.joint_names)}"
            )
        self.data = self.model.createData()
        self.extended_data = self.extended_model.createData()
        # Map the description's coordinate order onto Pinocchio's (tree) order.
        self._idx = np.array([self._joint_index(self.model, j) for j in description.joint_names])
        self._idx_e = np.array(
            [self._joint_index(self.extended_model, j) for j in description.joint_names]
        )
        self._lower = np.tril_indices(n, -1)
        self._identity = bool(np.array_equal(self._idx, np.arange(n)))
        self._frame = {f: self._frame_id(self.model, f) for f in description.frames}
        self._frame_e = {f: self._frame_id(self.extended_model, f) for f in description.frames}
        self._B = description.input_matrix
        self._R = description.relabel_matrix
        self.nu = self._B.shape[1]

    # ----------------------------------------------------------------- construction helpers
    def _joint_index(self, model: pin.Model, name: str) -> int:
        if not model.existJointName(name):
            raise ModelError(f"{self.source}: Pinocchio model has no joint '{name}'")
        joint = model.joints[model.getJointId(name)]
        if joint.nq != 1 or joint.nv != 1:
            raise ModelError(f"{self.source}: joint '{name}' has nq = {joint.nq}; expected 1")
        return joint.idx_q

    def _frame_id(self, model: pin.Model, name: str) -> int:
        if not model.existFrame(name):
            raise ModelError(f"{self.source}: Pinocchio model has no frame '{name}'")
        return model.getFrameId(name)

    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike,
        description: PlanarBipedDescription,
        gravity: float = STANDARD_GRAVITY,
    ) -> PlanarBiped:
        """Load any planar biped from a URDF file and its description.

        Raises:
            ModelError: for a missing or malformed file, or one that does not fit ``description``.
        """
        xml = read_urdf_text(path)
        return cls(parse_urdf(xml, description, str(path)), description, gravity)

    # ------------------------------------------------------------------ coordinates and checks
    def _q(self, q: object, name: str = "q") -> np.ndarray:
        """Validated configuration in Pinocchio's order."""
        vec = as_vector(q, self.nq, name)
        if self._identity:
            return vec
        out = np.empty(self.nq)
        out[self._idx] = vec
        return out

    def _to_conv_vec(self, v: np.ndarray) -> np.ndarray:
        return v.copy() if self._identity else v[self._idx]

    def _to_conv_mat(self, M: np.ndarray) -> np.ndarray:
        return M.copy() if self._identity else M[np.ix_(self._idx, self._idx)]

    @property
    def input_matrix(self) -> np.ndarray:
        """Input matrix B (nq x nu): generalized force ``B u`` of the motor torques u [N m]."""
        return self._B.copy()

    @property
    def relabel_matrix(self) -> np.ndarray:
        """Leg-swap map R (nq x nq): ``q+ = R q-``, ``dq+ = R dq-``."""
        return self._R.copy()

    @property
    def total_mass(self) -> float:
        """Total mass of the robot [kg]."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    # ------------------------------------------------------------------------------ dynamics
    def mass_matrix(self, q: object) -> np.ndarray:
        """Mass matrix D(q) [kg m^2] from Pinocchio's CRBA (symmetric, positive definite)."""
        qp = self._q(q)
        M = pin.crba(self.model, self.data, qp).copy()
        M[self._lower] = M.T[self._lower]  # CRBA guarantees only the upper triangle
        return self._to_conv_mat(M)

    def coriolis_matrix(self, q: object, dq: object) -> np.ndarray:
        """Christoffel-form Coriolis matrix C(q, dq) [kg m^2/s].

        Built from Pinocchio's nonlinear effects: ``n(v) = C(q, v) v`` is a quadratic form whose
        symmetric bilinear form is ``b(v, w) = C(q, v) w`` exactly when C is the Christoffel
        matrix, so column j is ``(n(v + e_j) - n(v - e_j)) / 4`` (polarization, exact for a
        quadratic; gravity cancels in the difference, so nonLinearEffects serves as n). With
        this C, dD/dt - 2C is skew-symmetric.
        """
        qp = self._q(q)
        v = self._q(dq, "dq")
        C = np.empty((self.nq, self.nq))
        e = np.zeros(self.nq)
        for j in range(self.nq):
            e[j] = 1.0
            # Gravity is the same in both terms and cancels in the difference.
            plus = pin.nonLinearEffects(self.model, self.data, qp, v + e)
            minus = pin.nonLinearEffects(self.model, self.data, qp, v - e)
            C[:, j] = (plus - minus) / 4.0
            e[j] = 0.0
        return self._to_conv_mat(C)

    def gravity_vector(self, q: object) -> np.ndarray:
        """Gravity vector G(q) = dV/dq [N m]."""
        qp = self._q(q)
        return self._to_conv_vec(pin.computeGeneralizedGravity(self.model, self.data, qp))

    def nonlinear_effects(self, q: object, dq: object) -> np.ndarray:
        """``C(q, dq) dq + G(q)`` [N m] from one RNEA call."""
        qp = self._q(q)
        v = self._q(dq, "dq")
        return self._to_conv_vec(pin.nonLinearEffects(self.model, self.data, qp, v))

    def forward_dynamics(self, q: object, dq: object, u: object) -> np.ndarray:
        """Joint accelerations ddq [rad/s^2] for torques u [N m] (Pinocchio's ABA).

        Solves ``D ddq + C dq + G = B u`` for ddq.
        """
        qp = self._q(q)
        v = self._q(dq, "dq")
        tau = self._B @ as_vector(u, self.nu, "u")
        if not self._identity:
            tau = self._q(tau, "B u")
        return self._to_conv_vec(pin.aba(self.model, self.data, qp, v, tau))

    def kinetic_energy(self, q: object, dq: object) -> float:
        """Kinetic energy ``dq^T D dq / 2`` [J]."""
        qp = self._q(q)
        v = self._q(dq, "dq")
        return float(pin.computeKineticEnergy(self.model, self.data, qp, v))

    def potential_energy(self, q: object) -> float:
        """Potential energy ``sum m_i g z_i`` [J] (zero at ground height z = 0)."""
        return float(pin.computePotentialEnergy(self.model, self.data, self._q(q)))

    def total_energy(self, x: object) -> float:
        """Kinetic plus potential energy [J] of the state ``x = [q, dq]``."""
        xv = as_vector(x, 2 * self.nq, "x")
        return self.kinetic_energy(xv[: self.nq], xv[self.nq :]) + self.potential_energy(
            xv[: self.nq]
        )

    # ---------------------------------------------------------------------------- kinematics
    def frame_position(self, frame: str, q: object) -> np.ndarray:
        """Position ``[x, z]`` [m] of one of the description's frames."""
        if frame not in self._frame:
            raise ModelError(f"unknown frame '{frame}'; known: {sorted(self._frame)}")
        return kinematics.frame_xz(self.model, self.data, self._frame[frame], self._q(q))

    def frame_jacobian(self, frame: str, q: object) -> np.ndarray:
        """Jacobian (2 x nq) [m/rad] of a frame's ``[x, z]`` position."""
        if frame not in self._frame:
            raise ModelError(f"unknown frame '{frame}'; known: {sorted(self._frame)}")
        J = kinematics.frame_jacobian_xz(self.model, self.data, self._frame[frame], self._q(q))
        return J if self._identity else J[:, self._idx]

    def hip_position(self, q: object) -> np.ndarray:
        """Hip position ``[x, z]`` [m]."""
        return self.frame_position(self.description.hip_frame, q)

    def torso_position(self, q: object) -> np.ndarray:
        """Torso (point mass) position ``[x, z]`` [m]."""
        return self.frame_position(self.description.torso_frame, q)

    def swing_foot_position(self, q: object) -> np.ndarray:
        """Swing-foot position ``[x, z]`` [m]; z is the height above the ground."""
        return self.frame_position(self.description.swing_foot_frame, q)

    def swing_foot_jacobian(self, q: object) -> np.ndarray:
        """Jacobian (2 x nq) [m/rad] of the swing-foot position."""
        return self.frame_jacobian(self.description.swing_foot_frame, q)

    def swing_foot_velocity(self, q: object, dq: object) -> np.ndarray:
        """Swing-foot velocity ``[vx, vz]`` [m/s]."""
        return self.swing_foot_jacobian(q) @ as_vector(dq, self.nq, "dq")

    def com_position(self, q: object) -> np.ndarray:
        """Centre of mass ``[x, z]`` [m] of the whole robot."""
        return kinematics.com_xz(self.model, self.data, self._q(q))

    # -------------------------------------------------------------------------------- impact
    def impact_map(self, x_minus: object) -> ImpactResult:
        """Rigid, inelastic swing-foot impact followed by the leg swap (CONVENTIONS.md).

        Args:
            x_minus: pre-impact state ``[q, dq]`` (rad, rad/s).

        Returns:
            The :class:`~biped_pin.ImpactResult` (post-impact state after relabelling, impulse
            ``[F_T, F_N]`` [N s] on the new stance foot, velocity of the new swing foot).
        """
        x = as_vector(x_minus, 2 * self.nq, "x_minus")
        return compute_impact(self, x)

    def summary(self) -> str:
        """A few lines that describe the model (for printing)."""
        names = ", ".join(self.description.joint_names)
        act = ", ".join(self.description.actuated_joints)
        return (
            f"{self.description.name}: {self.nq} joints ({names}), actuated: {act}\n"
            f"  total mass {self.total_mass:.6g} kg, gravity {self.gravity:.6g} m/s^2\n"
            f"  source: {self.source}"
        )

    def __repr__(self) -> str:
        return f"{type(self).__name__}(source={self.source!r}, nq={self.nq})"


class ThreeLinkBiped(PlanarBiped):
    """The planar 3-link biped of CONVENTIONS.md (two legs and a torso, point masses).

    ``ThreeLinkBiped()`` loads the URDF shipped with the package; ``ThreeLinkBiped(path)`` or
    :meth:`from_urdf` any URDF of the same structure; :meth:`from_parameters` writes a URDF for
    other masses and lengths. The physical parameters are read back from the URDF into
    :attr:`params`.

    Args:
        urdf: path of a URDF file; ``None`` for the shipped one.
        gravity: gravitational acceleration [m/s^2] (a URDF does not carry gravity).
    """

    def __init__(self, urdf: str | os.PathLike | None = None, gravity: float = STANDARD_GRAVITY):
        path = Path(urdf) if urdf is not None else shipped_urdf_path()
        parsed = parse_urdf(read_urdf_text(path), THREE_LINK_DESCRIPTION, str(path))
        self._init_parsed(parsed, gravity)

    def _init_parsed(self, parsed: ParsedURDF, gravity: float) -> None:
        super().__init__(parsed, THREE_LINK_DESCRIPTION, gravity)
        self.params = self._read_parameters(parsed)

    @classmethod
    def from_urdf(  # type: ignore[override]
        cls, path: str | os.PathLike, gravity: float = STANDARD_GRAVITY
    ) -> ThreeLinkBiped:
        """Load a 3-link biped from any URDF of the shipped structure."""
        return cls(path, gravity)

    @classmethod
    def from_parameters(cls, params: BipedParameters) -> ThreeLinkBiped:
        """Build the biped for ``params`` (the URDF is generated in memory)."""
        if not isinstance(params, BipedParameters):
            raise ModelError(f"params must be a BipedParameters, got {type(params).__name__}")
        xml = three_link_urdf(params)
        self = cls.__new__(cls)
        self._init_parsed(
            parse_urdf(xml, THREE_LINK_DESCRIPTION, "<BipedParameters>"), params.gravity
        )
        return self

    def _read_parameters(self, parsed: ParsedURDF) -> BipedParameters:
        """Physical parameters read back from the URDF and the built model."""
        src = parsed.source
        for link in ("stance_leg", "swing_leg", "hip", "torso"):
            if link not in parsed.masses:
                raise ModelError(f"{src}: link '{link}' has no <inertial> mass")
        m1 = parsed.masses["stance_leg"].mass
        m2 = parsed.masses["swing_leg"].mass
        if not np.isclose(m1, m2, rtol=1e-12, atol=0.0):
            raise ModelError(
                f"{src}: stance_leg mass {m1} kg differs from swing_leg mass {m2} kg; the leg swap "
                "of the impact map needs identical legs"
            )
        q0 = np.zeros(3)
        r = float(self.hip_position(q0)[1])
        l = r - float(self.torso_position(q0)[1])
        foot = self.swing_foot_position(q0)
        if not np.allclose(foot, 0.0, atol=1e-12):
            raise ModelError(
                f"{src}: with q = 0 the swing foot is at {foot.tolist()}, not at the stance foot; "
                "both legs must have the same length"
            )
        effort = float(self.model.effortLimit[self._idx[1]])
        try:
            params = BipedParameters(
                leg_mass=m1,
                hip_mass=parsed.masses["hip"].mass,
                torso_mass=parsed.masses["torso"].mass,
                leg_length=r,
                torso_length=l,
                gravity=self.gravity,
                max_torque=effort,
            )
        except ValueError as exc:
            raise ModelError(f"{src}: physical parameters out of range: {exc}") from exc
        if not np.isclose(params.total_mass, self.total_mass, rtol=1e-12):
            raise ModelError(
                f"{src}: links other than stance_leg, swing_leg, hip and torso carry mass "
                f"(total {self.total_mass} kg, the 3-link model has {params.total_mass} kg)"
            )
        return params

    def summary(self) -> str:
        p = self.params
        return super().summary() + (
            f"\n  legs m = {p.leg_mass:g} kg, r = {p.leg_length:g} m; hip Mh = {p.hip_mass:g} kg;"
            f" torso Mt = {p.torso_mass:g} kg, l = {p.torso_length:g} m;"
            f" torque limit {p.max_torque:g} N m"
        )
