"""One model path for every planar biped: Pinocchio's floating model with the stance foot held.

The package adds a planar floating base (translation along world x and z, then pitch about the
robot's sagittal axis) at the URDF's root link. In the stance phase the foot of the description's
first leg is held at the origin of the x-z plane; the stance-phase model is the floating model
*projected* onto that constraint. With the generic coordinates g (pitch, then the joints) the
floating velocity is ``v = T(g) dg``, where T maps dg to the joint velocities and sets the base's
velocity so that the stance foot stays still (``T[base] = -J_foot``). Then, exactly (d'Alembert:
the contact force does no work on motions that keep the foot still):

    D(g) = T^T M T,    h(g, dg) = T^T rnea(v, a0),    a0 = dT/dt dg (the base's acceleration
    that keeps the foot still when ddg = 0),

with M from Pinocchio's CRBA and the RNEA. The ground reaction force on the stance foot is the
constraint force: the base-translation rows of ``M (T ddg + a0) + nle``. The impact is
Pinocchio's ``impulseDynamics`` on the floating model at the new stance foot, and the leg swap
mirrors the two legs' joint values: no re-rooted URDF, no second model.

Why the projection rather than Pinocchio's constrained dynamics in every sample: the HZD layer
needs D, h and the input matrix in the stance coordinates (the zero dynamics and the feedback
linearization are written in them), and the projection gives them directly; the constraint is
satisfied exactly by construction instead of through Baumgarte stabilisation. The tests check it
against Pinocchio's constrained forward dynamics on the floating model.

A robot's :class:`~biped_pin.robot.description.Chart` (the 3-link biped keeps the report's q1, q2,
q3) is an affine change of coordinates ``q = P g + p``: D, h, B, Jacobians and the relabel map are
expressed in it exactly.

Loading checks what the projection and the leg swap assume (:class:`PlanarBiped`): the URDF fits
the description with every joint about the world's +y or -y
(:func:`~biped_pin.robot.urdf.check_urdf`), Pinocchio read every inertial of the file, the
stance-phase mass matrix is positive definite, mirrored joints have the same limits, and the legs
are mirror images to the description's ``mirror_tolerance`` (relative; the error names the
left/right pair of links or joints that differs, the property and both values, see
:mod:`~biped_pin.robot.mirror`, and the largest difference in the dynamics).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._quiet import quiet
from .._repr import compact_repr
from .._validation import as_vector, finite, positive
from ..exceptions import ModelError, ParameterError
from .description import MAX_CONDITION_NUMBER, RobotDescription, condition_number
from .impact import ImpactResult
from .mirror import leg_differences, limit_differences
from .motors import Motor
from .parameters import STANDARD_GRAVITY
from .urdf import URDFInfo, check_urdf, parse_urdf, read_urdf_text

__all__ = ["PlanarBiped", "StanceDynamics", "load_robot"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_XZ = [0, 2]  # rows x and z of a 3-D vector
_RESTITUTION = 0.0  # perfectly inelastic impact (CONVENTIONS.md)
_IMPULSE_DAMPING = 0.0  # no regularisation of the impact's KKT system
_SYMMETRY_SAMPLES = 3  # random configurations of the symmetry and mass-matrix checks
_MASS_TOLERANCE = 1e-9  # relative: Pinocchio's total mass against the URDF's inertials
_MIRROR_DIFFERENCES_SHOWN = 3  # a mirror error names at most this many differing properties
_DEFINITENESS = 1e-12  # smallest eigenvalue of D relative to its largest
#: Name of the package's planar floating base joint in the Pinocchio model.
ROOT_JOINT = "biped_pin/root"
#: Names of the model's special points, usable with :meth:`PlanarBiped.frame_position`.
POINTS = ("hip", "stance_foot", "swing_foot", "torso")


@dataclass(frozen=True)
class StanceDynamics:
    """Stance-phase dynamics at one state, in the model's coordinates.

    ``D ddq + h = B u`` and the ground reaction force on the stance foot is
    ``grf_matrix @ ddq + grf_bias`` ``[F_T, F_N]`` [N].

    Attributes:
        D: mass matrix [kg m^2] (nq x nq).
        h: Coriolis, centrifugal and gravity terms ``C dq + G`` [N m].
        grf_matrix: (2 x nq) [N s^2/rad].
        grf_bias: (2,) [N].
    """

    D: np.ndarray
    h: np.ndarray
    grf_matrix: np.ndarray
    grf_bias: np.ndarray

    def __repr__(self) -> str:
        return compact_repr(self)


def _root_joint() -> pin.JointModel:
    """Planar floating base: translation along world x, along world z, then pitch about +y (the
    pitch coordinate's sign is applied in the coordinate map, see ``_vsign``)."""
    root = pin.JointModelComposite(3)
    root.addJoint(pin.JointModelPX())
    root.addJoint(pin.JointModelPZ())
    root.addJoint(pin.JointModelRY())
    return root


def _largest(diff: np.ndarray, scale: float) -> tuple[float, tuple[int, ...]]:
    """(largest entry of ``diff`` relative to ``scale``, its index); inf at a non-finite one."""
    bad = np.argwhere(~np.isfinite(diff))
    if bad.size:
        return np.inf, tuple(int(k) for k in bad[0])
    index = np.unravel_index(int(np.argmax(diff)), diff.shape)
    return float(diff[index]) / scale, tuple(int(k) for k in index)


class PlanarBiped:
    """A planar biped from its URDF and description, with dynamics computed by Pinocchio.

    Coordinates: the description's chart if it has one, else the generic ones (pitch [rad], then
    the joint angles [rad] under their URDF names and signs; ``coordinate_names`` lists them).
    The pitch turns the root link about the same world axis as the hips (``axis_sign``). The
    first leg is the stance leg; its foot is at the origin of the x-z plane (its y is wherever
    the URDF puts it). Inputs u [N m]: the motor torques of the actuated joints (or the chart's
    generalized forces).

    Attributes:
        axis_sign: +1.0 when the hips turn about the world's +y axis, -1.0 for -y.
        joint_axis_signs: the same for every generic coordinate (the pitch has ``axis_sign``);
            joints may differ, e.g. knees about -y and hips about +y.
        model: Pinocchio's floating model (root joint ``biped_pin/root``: x, z, pitch about +y).

    Args:
        urdf: a parsed URDF (:func:`~biped_pin.robot.urdf.parse_urdf`).
        description: what the URDF does not say (legs, feet, motors, torso, phase).
        gravity: gravitational acceleration along -z [m/s^2].
        motors: use the description's motor model (``[motors]``: each motor's reflected rotor
            inertia joins the dynamics); ``None`` follows the table's ``enabled`` (rigid joints
            when the description has no ``[motors]``).

    Attributes (beside those above):
        motors: the motors in use, one per actuated joint (None: rigid joints).

    Raises:
        ModelError: when the URDF does not fit the description, mirrored joints have different
            limits, the legs are not mirror images of each other (to the description's
            ``mirror_tolerance``; the error names the link or joint pair and the property that
            differ), Pinocchio dropped an
            inertial, or the stance-phase mass matrix is not positive definite.
    """

    def __init__(
        self,
        urdf: URDFInfo,
        description: RobotDescription,
        gravity: float = STANDARD_GRAVITY,
        motors: bool | None = None,
    ) -> None:
        if not isinstance(urdf, URDFInfo):
            raise ModelError(f"urdf must be a parsed URDF (URDFInfo), got {type(urdf).__name__}")
        if not isinstance(description, RobotDescription):
            raise ModelError(
                f"description must be a RobotDescription, got {type(description).__name__}"
            )
        self.urdf = urdf
        self.description = description
        self.urdf_xml = urdf.xml
        self.source = urdf.source
        self.gravity = positive(gravity, "gravity", "m/s^2")
        signs = check_urdf(urdf, description)
        self._check_limits()
        self.axis_sign = signs[description.legs[0].joints[0]]
        self.joint_axis_signs = np.array([self.axis_sign, *signs.values()])
        try:
            with quiet() as noise:  # urdfdom prints its warnings to the process's stderr
                self.model = pin.buildModelFromXML(urdf.xml, _root_joint(), ROOT_JOINT)
        except Exception as exc:  # Pinocchio raises ValueError/RuntimeError with C++ messages
            said = f" ({noise[0]})" if noise and noise[0] else ""
            raise ModelError(
                f"Pinocchio could not build a model from {urdf.source}: {exc}{said}"
            ) from exc
        self.model.gravity = pin.Motion(np.array([0.0, 0.0, -self.gravity]), np.zeros(3))
        self.motors = self._motors(motors)
        n = description.nq
        self.nq = n
        self._map_coordinates()
        self._add_frames()
        self.data = self.model.createData()
        self._check_pinocchio(signs)
        self._perm = description.mirror_permutation
        self._setup_chart()
        self._total_mass = float(sum(inertia.mass for inertia in self.model.inertias))
        self._check_symmetry()

    # ----------------------------------------------------------------- construction helpers
    def _motors(self, wanted: bool | None) -> tuple[Motor, ...] | None:
        """The motors in use, with their reflected rotor inertia in Pinocchio's ``armature``
        (CRBA, RNEA and the impulse dynamics then carry it)."""
        if wanted is not None and not isinstance(wanted, bool):
            raise ModelError(f"motors must be True, False or None, got {wanted!r}")
        drive = self.description.motors
        use = drive is not None and drive.enabled if wanted is None else wanted
        if not use:
            return None
        if drive is None:
            raise ModelError(
                f"{self.source}: motors were asked for, but the description of "
                f"'{self.description.name}' has no [motors] table"
            )
        motors = drive.resolve(self.description.actuated, self.urdf.gear_ratios, self.source)
        for motor in motors:
            joint = self.model.joints[self.model.getJointId(motor.joint)]
            self.model.armature[joint.idx_v] = motor.armature
        return motors

    def _map_coordinates(self) -> None:
        """Where each generic coordinate sits in Pinocchio's configuration and velocity."""
        model = self.model
        n = self.nq
        self._vsel = np.empty(n, dtype=int)
        # Per coordinate, the sign between the generic coordinate and Pinocchio's: the pitch is
        # about the hips' world axis while the root joint turns about +y; a joint's generic angle
        # is its URDF angle, whichever way its frame and axis point (Pinocchio's too).
        self._vsign = np.ones(n)
        self._vsel[0], self._vsign[0] = 2, self.axis_sign  # pitch: the root joint's 3rd dof
        rev_q, rev_g, cont_q, cont_g = [], [], [], []
        for k, name in enumerate(self.description.joint_names, start=1):
            joint = model.joints[model.getJointId(name)]
            self._vsel[k] = joint.idx_v
            if joint.nq == 1:
                rev_q.append(joint.idx_q)
                rev_g.append(k)
            elif joint.nq == 2:  # continuous: (cos, sin)
                cont_q.append(joint.idx_q)
                cont_g.append(k)
            else:
                raise ModelError(f"{self.source}: joint '{name}' has nq = {joint.nq}")
        self._lin_q = np.array([2, *rev_q], dtype=int)  # the pitch is the root joint's 3rd q
        self._lin_g = np.array([0, *rev_g], dtype=int)
        self._lin_sign = np.array([self.axis_sign] + [1.0] * len(rev_g))
        self._cont_q, self._cont_g = np.array(cont_q, dtype=int), np.array(cont_g, dtype=int)
        self._q_neutral = pin.neutral(model)
        # T0: dg -> v with the base translation still to be filled in.
        self._T0 = np.zeros((model.nv, n))
        self._T0[self._vsel, np.arange(n)] = self._vsign

    def _check_pinocchio(self, signs: dict[str, float]) -> None:
        """Pinocchio read the URDF as the checks did: the same total mass (urdfdom ignores an
        ``<inertial>`` it cannot parse) and the same world axes at the zero configuration."""
        model, data = self.model, self.data
        urdf_mass = float(sum(i.mass for i in self.urdf.inertials.values()))
        pin_mass = float(sum(i.mass for i in model.inertias))
        if not abs(pin_mass - urdf_mass) <= _MASS_TOLERANCE * max(1.0, urdf_mass):
            raise ModelError(
                f"{self.source}: Pinocchio's model carries {pin_mass:.9g} kg but the URDF's "
                f"<inertial> masses add up to {urdf_mass:.9g} kg: the URDF parser (urdfdom) "
                "dropped an inertial it could not read; check the <mass>, <inertia> and <origin> "
                "of every <inertial>"
            )
        J = pin.computeJointJacobians(model, data, pin.neutral(model))
        for name, sign in signs.items():
            axis = J[3:, model.joints[model.getJointId(name)].idx_v]
            if not np.abs(axis - (0.0, sign, 0.0)).max() <= 1e-9:
                raise ModelError(
                    f"{self.source}: joint '{name}': Pinocchio reads its world axis as "
                    f"{(np.round(axis, 12) + 0.0).tolist()}, the URDF's origins and axis give "
                    f"{[0.0, sign, 0.0]}"
                )

    def _add_frames(self) -> None:
        model = self.model
        d = self.description
        self._fid = {}
        for role, leg in (("stance_foot", d.legs[0]), ("swing_foot", d.legs[1])):
            self._fid[role] = self._point_frame(f"biped_pin/{role}", leg.foot.link, leg.foot.offset)
        inertial = self.urdf.inertials.get(d.torso)
        com = inertial.position if inertial is not None else (0.0, 0.0, 0.0)
        self._fid["torso"] = self._point_frame("biped_pin/torso", d.torso, com)
        self._fid["hip"] = model.getFrameId(self.urdf.root, pin.BODY)
        chain = self.urdf.chain(d.torso)
        self._torso_chain = np.array(
            [1 + d.joint_names.index(j) for j in chain if j in d.joint_names], dtype=int
        )

    def _point_frame(self, name: str, link: str, offset) -> int:
        model = self.model
        body = model.frames[model.getFrameId(link, pin.BODY)]
        placement = body.placement * pin.SE3(np.eye(3), np.array(offset, dtype=float))
        return model.addFrame(
            pin.Frame(name, body.parentJoint, body.parentFrame, placement, pin.FrameType.OP_FRAME)
        )

    def _setup_chart(self) -> None:
        d = self.description
        n = self.nq
        actuated = [d.joint_names.index(j) + 1 for j in d.actuated]
        self.nu = len(actuated)
        S = np.zeros((n, self.nu))  # generic generalized force of the motor torques
        S[actuated, np.arange(self.nu)] = 1.0
        self._motor_rows = np.array(actuated)
        if d.chart is None:
            self._P = np.eye(n)
            self._p = np.zeros(n)
            self._Q = np.eye(n)
            self._identity = True
            self._B = S
            self._K = np.eye(self.nu)
        else:
            self._P = np.array(d.chart.matrix, dtype=float)
            self._p = np.array(d.chart.offset, dtype=float)
            self._Q = np.linalg.inv(self._P)
            self._identity = False
            B = np.zeros((n, self.nu))
            B[[d.chart.names.index(c) for c in d.chart.inputs], np.arange(self.nu)] = 1.0
            # Virtual work: the chart's generalized force tau_c acts as P^T tau_c on g.
            tau_g = self._P.T @ B
            passive = [k for k in range(n) if k not in actuated]
            scale = max(1.0, float(np.abs(tau_g).max()))
            if np.abs(tau_g[passive]).max(initial=0.0) > 1e-12 * scale:
                raise ModelError(
                    f"{self.source}: description field 'chart.inputs': generalized forces on "
                    f"{list(d.chart.inputs)} would need torque on unactuated coordinates "
                    f"{[d.generic_names[k] for k in passive]}"
                )
            self._K = tau_g[actuated]  # motor torques = K u
            if not condition_number(self._K) <= MAX_CONDITION_NUMBER:
                raise ModelError(
                    f"{self.source}: description field 'chart.inputs': the inputs do not drive "
                    "every motor independently (the map from inputs to motor torques is singular)"
                )
            self._B = B
        # dq (model coordinates) -> floating velocity, base translation still to be filled in.
        self._T0Q = self._T0 @ self._Q
        self._zero_v = np.zeros(self.model.nv)
        self._lower = np.tril_indices(self.model.nv, -1)
        M = np.eye(n)[self._perm]
        self._R = self._P @ M @ self._Q
        self._r = self._p - self._R @ self._p

    def _check_symmetry(self) -> None:
        """The stance-phase mass matrix is positive definite, and the leg swap is a symmetry:
        mirrored legs give the same floating dynamics, to the description's mirror tolerance.

        Both are checked at a few random configurations; NaN counts as a failure.
        """
        rng = np.random.default_rng(0)
        d = self.description
        names = ["x", "z", *(None for _ in range(self.model.nv - 2))]
        for k, v in enumerate(self._vsel):
            names[v] = d.generic_names[k]
        Pv = np.zeros((self.model.nv, self.model.nv))  # the mirror on velocities
        Pv[:2, :2] = np.eye(2)
        Pv[self._vsel, self._vsel[self._perm]] = 1.0
        worst = (-1.0, "")
        for _ in range(_SYMMETRY_SAMPLES):
            g = rng.uniform(-1.0, 1.0, self.nq)
            self._check_definite(g)
            Ma = self._floating_mass_matrix(g)
            Mb = self._floating_mass_matrix(g[self._perm])
            diff = np.abs(Pv @ Ma @ Pv.T - Mb)
            rel, (i, j) = _largest(diff, max(1.0, float(np.abs(Ma).max())))
            if not rel <= worst[0]:
                worst = (
                    rel,
                    f"the floating mass matrix's entry ({names[i]}, {names[j]}) differs by "
                    f"{diff[i, j]:.3g} (relative {rel:.3g})",
                )
            a = self._stance_relative(g)
            b = self._stance_relative(g[self._perm])
            gap = np.abs(a[::-1] - b)
            rel, (i, j) = _largest(gap, max(1.0, float(np.abs(a).max())))
            if not rel <= worst[0]:
                worst = (
                    rel,
                    f"the {('stance', 'swing')[i]} foot's {'xz'[j]} relative to the root differs "
                    f"by {gap[i, j]:.3g} m (relative {rel:.3g})",
                )
        tol = d.mirror_tolerance
        if not worst[0] <= tol:
            found = leg_differences(self.urdf, d, tol)
            if found:
                shown = "; ".join(f.describe() for f in found[:_MIRROR_DIFFERENCES_SHOWN])
                more = len(found) - _MIRROR_DIFFERENCES_SHOWN
                where = shown + (f" (and {more} more)" if more > 0 else "")
            else:
                where = "masses, inertias, lengths or foot points differ"
            raise ModelError(
                f"{self.source}: description field 'legs': legs '{d.legs[0].name}' and "
                f"'{d.legs[1].name}' are not mirror images of each other: {where}; the largest "
                f"difference in the dynamics, {worst[1]}, exceeds mirror_tolerance = {tol:g}; the "
                "leg swap at impact needs identical legs"
            )

    def _check_limits(self) -> None:
        """Mirrored joints have the same limits, as the model uses them (the description's
        where it gives them, else the URDF's): the leg swap puts either leg in the first leg's
        slots."""
        found = limit_differences(self.urdf, self.description)
        if found:
            first = found[0]
            raise ModelError(
                f"{self.source}: joints '{first.names[0]}' and '{first.names[1]}' (a left/right "
                f"pair of the description) have different {first.prop}s, {first.values[0]} and "
                f"{first.values[1]}; mirrored joints need the same limits (the leg swap at impact "
                "puts either leg in the first leg's slots): give both the same in the URDF or "
                "in the description's [limits]"
            )

    def _check_definite(self, g: np.ndarray) -> None:
        """The stance-phase mass matrix at generic coordinates g is positive definite."""
        D = self.stance_arrays(self._chart(g), np.zeros(self.nq))[0]
        D = 0.5 * (D + D.T)
        try:
            values, vectors = np.linalg.eigh(D) if np.isfinite(D).all() else (None, None)
        except np.linalg.LinAlgError:
            values = None
        if values is not None and values[0] > _DEFINITENESS * max(float(values[-1]), 0.0):
            return
        if values is None:
            detail = "it has non-finite entries"
        else:
            weights = np.abs(vectors[:, 0])
            moving = [self.coordinate_names[k] for k in np.flatnonzero(weights > 0.1)]
            detail = (
                f"its smallest eigenvalue is {values[0]:.3g} (largest {values[-1]:.3g}), along "
                f"the coordinates {moving}"
            )
        at = dict(zip(self.coordinate_names, np.round(self._chart(g), 6).tolist(), strict=True))
        raise ModelError(
            f"{self.source}: the stance-phase mass matrix is not positive definite at {at}: "
            f"{detail}; a coordinate that moves no mass or inertia (a massless link at the end "
            "of a chain?) has no dynamics"
        )

    def _floating_mass_matrix(self, g: np.ndarray) -> np.ndarray:
        M = pin.crba(self.model, self.data, self._config(g))
        return np.triu(M) + np.triu(M, 1).T

    def _stance_relative(self, g: np.ndarray) -> np.ndarray:
        """Both feet relative to the root, stacked (for the symmetry check)."""
        pin.framesForwardKinematics(self.model, self.data, self._config(g))
        return np.array(
            [self.data.oMf[self._fid[f]].translation[_XZ] for f in ("stance_foot", "swing_foot")]
        )

    # ------------------------------------------------------------------ coordinate maps
    def _config(self, g: np.ndarray, base: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
        """Pinocchio configuration for generic coordinates g and the root at ``base``."""
        qf = self._q_neutral.copy()
        qf[0], qf[1] = base
        qf[self._lin_q] = g[self._lin_g] * self._lin_sign  # pitch and revolute joints
        if self._cont_g.size:
            angles = g[self._cont_g]
            qf[self._cont_q] = np.cos(angles)
            qf[self._cont_q + 1] = np.sin(angles)
        return qf

    def _generic(self, q: np.ndarray) -> np.ndarray:
        return q if self._identity else self._Q @ (q - self._p)

    def _generic_rate(self, dq: np.ndarray) -> np.ndarray:
        return dq if self._identity else self._Q @ dq

    def _chart(self, g: np.ndarray) -> np.ndarray:
        return g if self._identity else self._P @ g + self._p

    def _chart_rate(self, dg: np.ndarray) -> np.ndarray:
        return dg if self._identity else self._P @ dg

    def to_generic(self, q: object) -> np.ndarray:
        """The generic coordinates (pitch, joints) [rad] of a configuration in the model's."""
        return self._generic(as_vector(q, self.nq, "q")).copy()

    def from_generic(self, g: object) -> np.ndarray:
        """The model's coordinates of generic coordinates g (pitch, joints) [rad]."""
        return np.array(self._chart(as_vector(g, self.nq, "g")), dtype=float)

    def _anchored(self, g: np.ndarray, foot: str = "stance_foot", at=(0.0, 0.0)) -> np.ndarray:
        """Configuration with the given foot at the world point ``at``."""
        qf = self._config(g)
        pin.framesForwardKinematics(self.model, self.data, qf)
        rel = self.data.oMf[self._fid[foot]].translation[_XZ]
        qf[0], qf[1] = at[0] - rel[0], at[1] - rel[1]
        return qf

    # ------------------------------------------------------------------ the projection
    def _projection(self, qf: np.ndarray) -> np.ndarray:
        """T(g): dg -> floating velocity with the stance foot still (frames placed)."""
        J = pin.computeFrameJacobian(self.model, self.data, qf, self._fid["stance_foot"], _LWA)
        T = self._T0.copy()
        T[:2] = -(J[_XZ][:, self._vsel] * self._vsign)
        return T

    def stance_arrays(self, q: np.ndarray, dq: np.ndarray) -> tuple:
        """(D, h, grf_matrix, grf_bias) in the model's coordinates, not validated.

        The package's internal API for the simulator's hot path: ``q`` and ``dq`` must be float
        arrays of length ``nq``. The chart is folded into the projection (T_c = T Q), and D is
        exactly symmetric only after :meth:`stance_dynamics_unchecked` (the fast paths read
        its upper triangle).
        """
        model, data = self.model, self.data
        fid = self._fid["stance_foot"]
        qf = self._config(q if self._identity else self._Q @ (q - self._p))
        J = pin.computeFrameJacobian(model, data, qf, fid, _LWA)
        T = self._T0Q.copy()
        T[:2] = -(J[0:3:2] @ self._T0Q)  # the base moves so that the stance foot stays still
        v = T @ dq
        pin.forwardKinematics(model, data, qf, v, self._zero_v)
        drift = pin.getFrameClassicalAcceleration(model, data, fid, _LWA).linear
        a0 = self._zero_v.copy()
        a0[0], a0[1] = -drift[0], -drift[2]  # the base acceleration that keeps the foot still
        M = pin.crba(model, data, qf).copy()
        M[self._lower] = M.T[self._lower]  # CRBA fills only the upper triangle
        f = pin.rnea(model, data, qf, v, a0)
        MT = M @ T
        return T.T @ MT, T.T @ f, MT[:2], f[:2].copy()

    # ------------------------------------------------------------------ coordinates and checks
    def _state(self, q: object, dq: object) -> tuple[np.ndarray, np.ndarray]:
        return (
            self._generic(as_vector(q, self.nq, "q")),
            self._generic_rate(as_vector(dq, self.nq, "dq")),
        )

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Names of the model's coordinates."""
        return self.description.coordinate_names

    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the model's inputs."""
        return self.description.input_names

    @property
    def input_matrix(self) -> np.ndarray:
        """Input matrix B (nq x nu): generalized force ``B u`` of the inputs u [N m]."""
        return self._B.copy()

    @property
    def relabel_matrix(self) -> np.ndarray:
        """Leg-swap map R (nq x nq): ``q+ = R q- + r``, ``dq+ = R dq-``."""
        return self._R.copy()

    @property
    def relabel_offset(self) -> np.ndarray:
        """Constant term r of the leg swap [rad] (zero for the shipped robots)."""
        return self._r.copy()

    def relabel(self, x: object) -> np.ndarray:
        """The state ``[q, dq]`` with the legs swapped (the left/right mirror)."""
        xv = as_vector(x, 2 * self.nq, "x")
        n = self.nq
        return np.concatenate([self._R @ xv[:n] + self._r, self._R @ xv[n:]])

    @property
    def motor_matrix(self) -> np.ndarray:
        """K (motors x nu): the actuated joints' torques ``K u`` [N m] of the inputs u."""
        return self._K.copy()

    @property
    def motor_rows(self) -> np.ndarray:
        """The generic coordinates of the actuated joints (``description.actuated`` order)."""
        return self._motor_rows.copy()

    @property
    def chart_matrix(self) -> np.ndarray:
        """Q (nq x nq): the generic (URDF) coordinates ``g = Q (q - p)`` of ``q``."""
        return self._Q.copy()

    @property
    def chart_offset(self) -> np.ndarray:
        """p [rad]: the model's coordinates at which the generic ones are zero."""
        return self._p.copy()

    @property
    def torso_chain(self) -> np.ndarray:
        """The generic coordinates of the joints between the root and the torso link."""
        return self._torso_chain.copy()

    def frame_index(self, frame: str) -> int:
        """Pinocchio's frame index of a point (``"stance_foot"``, ``"swing_foot"``, ``"hip"``,
        ...) or of a URDF link or joint.

        Raises:
            ModelError: for a name that is none of those.
        """
        return self._frame_id(frame)

    def pinocchio_configuration(self, g: object) -> np.ndarray:
        """Pinocchio's configuration vector (planar base at the origin) of generic coordinates
        ``g`` [rad]."""
        return self._config(as_vector(g, self.nq, "g"))

    def pinocchio_torque(self, u: object) -> np.ndarray:
        """Generalized force of the inputs u [N m] on the floating model (length ``model.nv``)
        [N m]: zero on the planar base, the motor torques on their joints' rows; by virtual
        work ``tau . v = (B u) . dq`` for every floating velocity v with joint rates dq.
        """
        tau = np.zeros(self.model.nv)
        tau[self._vsel] = self._vsign * (self._P.T @ (self._B @ as_vector(u, self.nu, "u")))
        return tau

    def model_rates(self, v: object) -> np.ndarray:
        """The model's rates dq [rad/s] of a velocity v of the floating model (length
        ``model.nv``), or its accelerations [rad/s^2] of an acceleration; the base translation's
        rows (the whole robot moving) do not enter.
        """
        vv = as_vector(v, self.model.nv, "v")
        return np.array(self._chart_rate(vv[self._vsel] * self._vsign), dtype=float)

    def model_configuration(self, q_pin: object) -> np.ndarray:
        """The model's coordinates q [rad] of a configuration of the floating model (length
        ``model.nq``); the base translation does not enter. A continuous joint's angle comes
        back in (-pi, pi] (its ``(cos, sin)`` pair holds no turn count).
        """
        qf = as_vector(q_pin, self.model.nq, "q_pin")
        g = np.zeros(self.nq)
        g[self._lin_g] = qf[self._lin_q] * self._lin_sign
        if self._cont_g.size:
            g[self._cont_g] = np.arctan2(qf[self._cont_q + 1], qf[self._cont_q])
        return np.array(self._chart(g), dtype=float)

    def motor_torques(self, u: object) -> np.ndarray:
        """Torques of the actuated joints [N m] (in ``description.actuated`` order) for inputs u."""
        return self._K @ as_vector(u, self.nu, "u")

    @property
    def total_mass(self) -> float:
        """Total mass of the robot [kg]."""
        return self._total_mass

    def effort_limits(self) -> np.ndarray:
        """Motor torque limits of the actuated joints [N m]: the description's ``effort`` where it
        gives one (it overrides the URDF), else the URDF's.

        Raises:
            ModelError: when neither gives a positive limit for an actuated joint.
        """
        out = []
        for joint in self.description.actuated:
            lim = self.description.limit(joint)
            value = lim.effort if lim is not None and lim.effort is not None else None
            if value is None:
                value = self.urdf.joints[joint].effort
            if value is None or not value > 0:
                raise ModelError(
                    f"{self.source}: joint '{joint}' has no effort limit; give one in the URDF "
                    "or in the description's [limits]"
                )
            out.append(value)
        return np.array(out)

    # ------------------------------------------------------------------------------ dynamics
    def stance_dynamics(self, q: object, dq: object) -> StanceDynamics:
        """D, h and the ground-reaction map at one state, from one Pinocchio pass."""
        return self.stance_dynamics_unchecked(
            as_vector(q, self.nq, "q"), as_vector(dq, self.nq, "dq")
        )

    def swing_foot_after_stance(self) -> np.ndarray:
        """Swing foot ``[x, z]`` [m] relative to the stance foot at the configuration of the
        last :meth:`stance_arrays` call (internal API: reuses its forward kinematics)."""
        model, data = self.model, self.data
        fs, fw = self._fid["stance_foot"], self._fid["swing_foot"]
        stance = pin.updateFramePlacement(model, data, fs).translation
        swing = pin.updateFramePlacement(model, data, fw).translation
        return np.array([swing[0] - stance[0], swing[2] - stance[2]])

    def stance_dynamics_unchecked(self, q: np.ndarray, dq: np.ndarray) -> StanceDynamics:
        """:meth:`stance_dynamics` without input checks (for the package's own arrays)."""
        D, h, W, w = self.stance_arrays(q, dq)
        return StanceDynamics(0.5 * (D + D.T), h, W, w)

    def mass_matrix(self, q: object) -> np.ndarray:
        """Mass matrix D(q) [kg m^2] of the stance phase (symmetric, positive definite)."""
        return self.stance_dynamics_unchecked(as_vector(q, self.nq, "q"), np.zeros(self.nq)).D

    def nonlinear_effects(self, q: object, dq: object) -> np.ndarray:
        """``C(q, dq) dq + G(q)`` [N m] of the stance phase."""
        return self.stance_arrays(as_vector(q, self.nq, "q"), as_vector(dq, self.nq, "dq"))[1]

    def gravity_vector(self, q: object) -> np.ndarray:
        """Gravity vector G(q) = dV/dq [N m]."""
        return self.nonlinear_effects(q, np.zeros(self.nq))

    def coriolis_matrix(self, q: object, dq: object) -> np.ndarray:
        """Christoffel-form Coriolis matrix C(q, dq) [kg m^2/s].

        ``n(v) = C(q, v) v`` is a quadratic form whose symmetric bilinear form is
        ``C(q, v) w`` exactly when C is the Christoffel matrix, so column j is
        ``(n(v + e_j) - n(v - e_j)) / 4`` (polarization, exact for a quadratic; gravity cancels
        in the difference). With this C, dD/dt - 2C is skew-symmetric.
        """
        qv = as_vector(q, self.nq, "q")
        v = as_vector(dq, self.nq, "dq")
        C = np.empty((self.nq, self.nq))
        e = np.zeros(self.nq)
        for j in range(self.nq):
            e[j] = 1.0
            C[:, j] = (self.nonlinear_effects(qv, v + e) - self.nonlinear_effects(qv, v - e)) / 4
            e[j] = 0.0
        return C

    def forward_dynamics(self, q: object, dq: object, u: object) -> np.ndarray:
        """Accelerations ddq [rad/s^2] under inputs u [N m]: ``D ddq + C dq + G = B u``."""
        D, h, _, _ = self.stance_arrays(as_vector(q, self.nq, "q"), as_vector(dq, self.nq, "dq"))
        return np.linalg.solve(D, self._B @ as_vector(u, self.nu, "u") - h)

    def ground_reaction(self, q: object, dq: object, u: object) -> np.ndarray:
        """Force ``[F_T, F_N]`` [N] of the ground on the stance foot under inputs u [N m]."""
        st = self.stance_dynamics(q, dq)
        ddq = np.linalg.solve(st.D, self._B @ as_vector(u, self.nu, "u") - st.h)
        return st.grf_matrix @ ddq + st.grf_bias

    def kinetic_energy(self, q: object, dq: object) -> float:
        """Kinetic energy ``dq^T D dq / 2`` [J]."""
        v = as_vector(dq, self.nq, "dq")
        return float(0.5 * v @ self.mass_matrix(q) @ v)

    def potential_energy(self, q: object) -> float:
        """Potential energy ``sum m_i g z_i`` [J] (zero at ground height z = 0)."""
        qf = self._anchored(self._generic(as_vector(q, self.nq, "q")))
        return float(pin.computePotentialEnergy(self.model, self.data, qf))

    def total_energy(self, x: object) -> float:
        """Kinetic plus potential energy [J] of the state ``x = [q, dq]``."""
        xv = as_vector(x, 2 * self.nq, "x")
        n = self.nq
        return self.kinetic_energy(xv[:n], xv[n:]) + self.potential_energy(xv[:n])

    # ---------------------------------------------------------------------------- kinematics
    def _frame_id(self, frame: str) -> int:
        if not isinstance(frame, str):
            raise ModelError(
                f"frame must be a name (a string), got {type(frame).__name__} {frame!r}; use one "
                f"of {list(POINTS)} or a URDF link or joint name"
            )
        if frame in self._fid:
            return self._fid[frame]
        if self.model.existFrame(frame):
            return self.model.getFrameId(frame)
        raise ModelError(
            f"unknown frame {frame!r}; use one of {list(POINTS)} or a URDF link or joint name"
        )

    def frame_position(self, frame: str, q: object) -> np.ndarray:
        """Position ``[x, z]`` [m] of a point (``hip``, ``stance_foot``, ``swing_foot``,
        ``torso``) or a URDF link or joint frame (by name), with the stance foot at the origin of
        the x-z plane.

        Raises:
            ModelError: for a frame that is not a name of the model.
        """
        fid = self._frame_id(frame)
        g = self._generic(as_vector(q, self.nq, "q"))
        pin.framesForwardKinematics(self.model, self.data, self._config(g))
        oMf = self.data.oMf
        return oMf[fid].translation[_XZ] - oMf[self._fid["stance_foot"]].translation[_XZ]

    def frame_jacobian(self, frame: str, q: object) -> np.ndarray:
        """Jacobian (2 x nq) [m/rad] of a point's ``[x, z]`` position."""
        fid = self._frame_id(frame)
        g = self._generic(as_vector(q, self.nq, "q"))
        pin.computeJointJacobians(self.model, self.data, self._config(g))
        pin.updateFramePlacements(self.model, self.data)
        J = pin.getFrameJacobian(self.model, self.data, fid, _LWA)[_XZ]
        Js = pin.getFrameJacobian(self.model, self.data, self._fid["stance_foot"], _LWA)[_XZ]
        Jg = (J - Js)[:, self._vsel] * self._vsign
        return Jg if self._identity else Jg @ self._Q

    def swing_foot_state(
        self, q: np.ndarray, dq: np.ndarray
    ) -> tuple[float, float, float, float, float]:
        """(foot x, foot z, foot dz/dt, hip z, hip x) [m, m, m/s, m, m] relative to the stance
        foot, in one kinematics pass; not validated (the package's internal API for the
        simulator's guard and watchers: float arrays of length ``nq``)."""
        model, data = self.model, self.data
        qf = self._config(q if self._identity else self._Q @ (q - self._p))
        pin.computeJointJacobians(model, data, qf)
        pin.updateFramePlacements(model, data)
        fs, fw = self._fid["stance_foot"], self._fid["swing_foot"]
        stance, swing = data.oMf[fs].translation, data.oMf[fw].translation
        Jz = (
            pin.getFrameJacobian(model, data, fw, _LWA)[2]
            - pin.getFrameJacobian(model, data, fs, _LWA)[2]
        )
        hip = data.oMf[self._fid["hip"]].translation
        return (
            float(swing[0] - stance[0]),
            float(swing[2] - stance[2]),
            float(Jz @ (self._T0Q @ dq)),
            float(hip[2] - stance[2]),
            float(hip[0] - stance[0]),
        )

    def torso_lean(self, q: object) -> float:
        """Forward lean of the torso link from upright [rad] (positive: leaning toward +x)."""
        return self._torso_lean(as_vector(q, self.nq, "q"))

    def _torso_lean(self, q: np.ndarray) -> float:
        # Absolute angle of the torso link about +y (pitch plus the joints between the root and
        # the torso, each about its own world axis), from its orientation at zero angles; about
        # +y a positive angle tips +z toward +x.
        g = q if self._identity else self._Q @ (q - self._p)
        signs = self.joint_axis_signs
        return float(signs[0] * g[0] + signs[self._torso_chain] @ g[self._torso_chain])

    def hip_position(self, q: object) -> np.ndarray:
        """Hip (root link origin) position ``[x, z]`` [m]."""
        return self.frame_position("hip", q)

    def torso_position(self, q: object) -> np.ndarray:
        """Torso centre-of-mass position ``[x, z]`` [m]."""
        return self.frame_position("torso", q)

    def swing_foot_position(self, q: object) -> np.ndarray:
        """Swing-foot position ``[x, z]`` [m]; z is the height above the ground."""
        return self.frame_position("swing_foot", q)

    def swing_foot_jacobian(self, q: object) -> np.ndarray:
        """Jacobian (2 x nq) [m/rad] of the swing-foot position."""
        return self.frame_jacobian("swing_foot", q)

    def swing_foot_velocity(self, q: object, dq: object) -> np.ndarray:
        """Swing-foot velocity ``[vx, vz]`` [m/s]."""
        return self.swing_foot_jacobian(q) @ as_vector(dq, self.nq, "dq")

    def com_position(self, q: object) -> np.ndarray:
        """Centre of mass ``[x, z]`` [m] of the whole robot."""
        qf = self._anchored(self._generic(as_vector(q, self.nq, "q")))
        return pin.centerOfMass(self.model, self.data, qf)[_XZ].copy()

    def floating_configuration(
        self, q: object, foot_at: tuple[float, float] = (0.0, 0.0), mirrored: bool = False
    ) -> np.ndarray:
        """The Pinocchio configuration of the floating model for display or export.

        Args:
            q: configuration in the model's coordinates [rad].
            foot_at: world position ``[x, z]`` [m] of the stance foot (its y stays where the
                URDF puts it: the root link's origin is at y = 0).
            mirrored: show the legs swapped (the other physical leg in stance): after an odd
                number of steps the model's first-leg slots hold the other physical leg.

        Returns:
            A configuration of :attr:`model` (nq of Pinocchio's model).
        """
        g = self._generic(as_vector(q, self.nq, "q"))
        at = as_vector(foot_at, 2, "foot_at")
        if mirrored:
            return self._anchored(g[self._perm], "swing_foot", at)
        return self._anchored(g, "stance_foot", at)

    def standing_configuration(self, stride: float = 0.0) -> np.ndarray:
        """A posture built from the URDF alone: torso pitch zero, every joint but the hips at
        zero, each hip turned so that its foot hangs straight below the hip; with ``stride`` [rad]
        the swing leg turns forward and the stance leg back by that angle.

        Useful as a sample state, a start for a search, or to look at a new robot.

        Returns:
            q in the model's coordinates [rad].
        """
        # A stride is a hip angle: beyond a right angle the legs point up, not a posture.
        stride = finite(stride, "stride", "rad")
        if abs(stride) > np.pi / 2:
            raise ParameterError(f"stride must be at most pi/2 rad in size, got {stride!r}")
        d = self.description
        g = np.zeros(self.nq)
        model, data = self.model, self.data
        for k, leg in enumerate(d.legs):
            hip = 1 + d.joint_names.index(leg.joints[0])
            pin.framesForwardKinematics(model, data, self._config(g))
            joint = model.joints[model.getJointId(leg.joints[0])]
            origin = data.oMi[joint.id].translation[_XZ]
            foot = data.oMf[self._fid[("stance_foot", "swing_foot")[k]]].translation[_XZ]
            rel = foot - origin
            # A joint angle about +y turns a vector (x, z) by +angle from +z toward +x; the
            # hip turns about its world axis (+y or -y).
            angle_now = np.arctan2(rel[0], rel[1])
            g[hip] = self.joint_axis_signs[hip] * (np.pi - angle_now)
            g[hip] = np.pi - (np.pi - g[hip]) % (2 * np.pi)  # in (-pi, pi]
        if stride:
            # A leg hanging down swings toward -x when turned positively about +y.
            for k, sign in ((0, 1.0), (1, -1.0)):
                hip = 1 + d.joint_names.index(d.legs[k].joints[0])
                g[hip] += sign * self.joint_axis_signs[hip] * stride
        return np.array(self._chart(g), dtype=float)

    def skeleton(
        self, q: object, foot_at: tuple[float, float] = (0.0, 0.0), mirrored: bool = False
    ) -> dict[str, np.ndarray]:
        """Points ``[x, z]`` [m] for drawing the robot as a stick figure, in the world.

        Args:
            q: configuration in the model's coordinates [rad].
            foot_at: world position of the stance foot [m].
            mirrored: swap the legs (see :meth:`floating_configuration`).

        Returns:
            ``{"legs": (first leg, second leg), "torso": ...}``: each leg from its hip joint
            through its other joints to the foot, shape (k, 2); the torso from the hip (the root
            link's origin) to its centre of mass.
        """
        qf = self.floating_configuration(q, foot_at, mirrored)
        model, data = self.model, self.data
        pin.framesForwardKinematics(model, data, qf)
        hip = data.oMf[self._fid["hip"]].translation[_XZ]
        legs = []
        for leg, role in zip(self.description.legs, ("stance_foot", "swing_foot"), strict=True):
            # From the leg's hip joint through its other joints to the foot.
            pts = [data.oMi[model.getJointId(j)].translation[_XZ] for j in leg.joints]
            pts.append(data.oMf[self._fid[role]].translation[_XZ])
            legs.append(np.array(pts))
        torso = np.array([hip, data.oMf[self._fid["torso"]].translation[_XZ]])
        return {"legs": tuple(legs), "torso": torso}

    def floating_state(
        self, q: object, dq: object, ddq: object | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Configuration, velocity and acceleration of the floating model with the stance foot
        held at the origin of the x-z plane (for Pinocchio's own algorithms, a MuJoCo model or
        an export); the foot's y is where the URDF puts it (the root link's origin at y = 0).

        Args:
            q: configuration [rad]; dq: velocity [rad/s]; ddq: acceleration [rad/s^2] (None:
                zero), all in the model's coordinates.

        Returns:
            ``(q_pin, v_pin, a_pin)`` of :attr:`model`; the stance foot's velocity and
            acceleration are zero.
        """
        g, dg = self._state(q, dq)
        ddg = self._generic_rate(
            np.zeros(self.nq) if ddq is None else as_vector(ddq, self.nq, "ddq")
        )
        qf = self._anchored(g)
        T = self._projection(qf)
        v = T @ dg
        pin.forwardKinematics(self.model, self.data, qf, v, np.zeros(self.model.nv))
        drift = pin.getFrameClassicalAcceleration(
            self.model, self.data, self._fid["stance_foot"], _LWA
        )
        a = T @ ddg
        a[:2] -= drift.linear[_XZ]
        return qf, v, a

    # -------------------------------------------------------------------------------- impact
    def impact_map(self, x_minus: object) -> ImpactResult:
        """Rigid, inelastic swing-foot impact followed by the leg swap (CONVENTIONS.md).

        Pinocchio's ``impulseDynamics`` on the floating model solves
        ``M (v+ - v-) = E^T F``, ``E v+ = 0`` with E the swing foot's contact Jacobian (rows x
        and z), from the pre-impact velocity with the stance foot at rest.

        Args:
            x_minus: pre-impact state ``[q, dq]`` (rad, rad/s).

        Returns:
            The :class:`~biped_pin.ImpactResult` (post-impact state after relabelling, impulse
            ``[F_T, F_N]`` [N s] on the new stance foot, velocity of the new swing foot).
        """
        x = as_vector(x_minus, 2 * self.nq, "x_minus")
        n = self.nq
        g, dg = self._generic(x[:n]), self._generic_rate(x[n:])
        model, data = self.model, self.data
        qf = self._anchored(g)
        T = self._projection(qf)
        E = pin.computeFrameJacobian(model, data, qf, self._fid["swing_foot"], _LWA)[_XZ]
        v_plus = pin.impulseDynamics(
            model, data, qf, T @ dg, E, _RESTITUTION, _IMPULSE_DAMPING
        ).copy()
        impulse = np.array(data.impulse_c, dtype=float).copy()
        Js = pin.computeFrameJacobian(model, data, qf, self._fid["stance_foot"], _LWA)[_XZ]
        foot_velocity = Js @ v_plus  # the old stance foot: the new swing foot
        dg_after = v_plus[self._vsel] * self._vsign
        dq_after = self._chart_rate(dg_after)
        # R and r are the mirror in the model's coordinates (exact for an integer chart).
        x_plus = np.concatenate([self._R @ x[:n] + self._r, self._R @ dq_after])
        return ImpactResult(
            x_minus=x.copy(),
            x_plus=np.array(x_plus, dtype=float),
            impulse=impulse,
            swing_foot_velocity=foot_velocity,
            dqe_plus=np.concatenate([foot_velocity, dq_after]),
        )

    def summary(self) -> str:
        """A few lines that describe the model (for printing)."""
        d = self.description
        return (
            f"{d.name}: {self.nq} coordinates ({', '.join(self.coordinate_names)}), "
            f"{self.nu} motors ({', '.join(d.actuated)})\n"
            f"  legs: {d.legs[0].name} {list(d.legs[0].joints)} (stance), "
            f"{d.legs[1].name} {list(d.legs[1].joints)}; torso link '{d.torso}'\n"
            f"  total mass {self.total_mass:.6g} kg, gravity {self.gravity:.6g} m/s^2\n"
            f"  source: {self.source}"
        )

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.description.name!r}, nq={self.nq})"


def load_robot(
    urdf: str | os.PathLike,
    description: str | os.PathLike | RobotDescription,
    gravity: float = STANDARD_GRAVITY,
    motors: bool | None = None,
) -> PlanarBiped:
    """Load a user's planar biped from its URDF and its description.

    Args:
        urdf: path of the URDF file.
        description: path of the TOML description, or a :class:`RobotDescription`.
        gravity: gravitational acceleration along -z [m/s^2].
        motors: use the description's motor model (None: its ``[motors]`` table's
            ``enabled``; see :class:`PlanarBiped`).

    Raises:
        ModelError: for a missing or malformed file, or a URDF that does not fit the description.
    """
    if not isinstance(description, RobotDescription):
        if not isinstance(description, (str, os.PathLike)):
            raise ModelError(
                "description must be a TOML path or a RobotDescription, got "
                f"{type(description).__name__}"
            )
        description = RobotDescription.from_toml(description)
    if not isinstance(urdf, (str, os.PathLike)):
        raise ModelError(f"urdf must be a file path, got {type(urdf).__name__}")
    info = parse_urdf(read_urdf_text(urdf), str(urdf))
    return PlanarBiped(info, description, gravity, motors)
