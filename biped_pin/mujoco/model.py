"""The MuJoCo model of a planar biped, generated from the same URDF and description.

:func:`mjcf` writes MJCF text from the robot the package loaded (:class:`~biped_pin.PlanarBiped`):
a floating planar base at the URDF's root link (slide along world x, slide along world z, hinge
about +y, the same three coordinates as Pinocchio's root joint), one body per URDF link with the
URDF's joint origins, axes and inertials, every movable joint a hinge with its URDF axis, and a
small sphere at each foot point of the description: the only geometry that touches the ground. The
ground is a plane whose surface lies one foot radius below z = 0, so that a foot point standing on
it is at the package's ground height z = 0.

Physical parameters come from the URDF alone; what MuJoCo adds (the contact's time constant and
damping ratio, the friction coefficient, the time step, the integrator, the foot radius and the
inertia floor) are the tunables of :class:`MujocoOptions`.

Inertia. MuJoCo refuses a moving body whose rotational inertia is zero or violates the triangle
inequality (the URDFs of the 3-link biped and RABBIT are point masses and rods in the plane: only
the moment about the hinge axis is given). Only the moment about the plane's normal enters planar
motion, so each MuJoCo body gets that moment about every axis, raised to ``inertia_floor`` where
the URDF's is below it (the only change to the planar dynamics: at most the floor per body).

:class:`MujocoBiped` compiles the model and checks it against the package's Pinocchio model at
load: mass matrix, bias forces (Coriolis, centrifugal and gravity) and foot positions at sample
states; a disagreement beyond the tolerance is a :class:`~biped_pin.ModelError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np
import pinocchio as pin

from .._validation import is_real, phase_band
from ..exceptions import DependencyError, ModelError, ParameterError
from ..hzd.gait import STRAIGHT_LEG_SCUFF_BAND
from ..robot.model import PlanarBiped
from ..robot.terrain import Flat, Ledge, Profile, Slope, Terrain
from ..walking.results import SimulationOptions

__all__ = [
    "DEFAULT_CONTACT_TIMECONST",
    "DEFAULT_IMPEDANCE",
    "INTEGRATORS",
    "MUJOCO_IMPEDANCE",
    "ModelCheck",
    "MujocoBiped",
    "MujocoOptions",
    "mjcf",
    "require_mujoco",
]

#: Contact time constant of the default options [s]: stiff enough that the shipped gaits settle
#: within 3 % of the rigid prediction's period (docs/guide/mujoco.md: 1.8 % and 2.9 %), and at
#: least twice the default time step.
DEFAULT_CONTACT_TIMECONST = 0.002
#: Critical damping of the contact (MuJoCo's default damping ratio) [-].
DEFAULT_DAMPRATIO = 1.0
#: Physics time step [s].
DEFAULT_TIMESTEP = 1e-4
#: MuJoCo's integrators, by their MJCF names.
INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")
#: Radius of the spheres at the foot points [m].
DEFAULT_FOOT_RADIUS = 0.002
#: Smallest moment of inertia about the plane's normal that a MuJoCo body gets [kg m^2].
DEFAULT_INERTIA_FLOOR = 1e-8
#: MuJoCo clamps a contact time constant below twice the time step (it would be unstable).
_MIN_TIMECONST_STEPS = 2.0
#: Stance slip that ends a walk [m].
DEFAULT_MAX_SLIP = 0.02
#: Time the stance foot may be off the ground before the walk ends [s].
DEFAULT_MAX_LIFT_TIME = 0.01
#: Interval of the recorded samples (figures, replay) [s].
DEFAULT_RECORD_INTERVAL = 1e-3
#: Sample states of the model check [-].
CHECK_SAMPLES = 5
#: Relative tolerance of the model check (beyond the inertia floor's bound) [-].
CHECK_TOLERANCE = 1e-9
#: Length scale of the feet's check [m]: their positions agree to CHECK_TOLERANCE times it.
FOOT_SCALE = 1.0
_CHECK_SEED = 12
_CHECK_ANGLE = 1.0  # half-range of the sample joint angles [rad]
_CHECK_RATE = 2.0  # half-range of the sample velocities [rad/s, m/s]
_RETRACTION_AUTO = "auto"
#: Names the generator gives to MuJoCo's joints and geoms of the base and the ground.
BASE_JOINTS = ("biped_pin/x", "biped_pin/z", "biped_pin/pitch")
FLOOR = "biped_pin/floor"
_FLAT = Flat()  # the default ground
FOOT_GEOMS = ("biped_pin/foot0", "biped_pin/foot1")  # the description's legs[0], legs[1]
#: Contact impedance (MuJoCo's ``solimp``: dmin [-], dmax [-], width [m]). MuJoCo's default is
#: (0.9, 0.95, 0.001): a contact 5-10 % soft beyond its time constant (the constraint force is
#: regularized by (1 - d) / d), which dissipates much more at an impact (docs/guide/mujoco.md).
#: The default here makes the time constant the contact's stiffness: d = 0.99 at any penetration.
DEFAULT_IMPEDANCE = (0.99, 0.99, 0.001)
#: MuJoCo's own default impedance, for comparison.
MUJOCO_IMPEDANCE = (0.9, 0.95, 0.001)
_MAX_IMPEDANCE = 0.9999  # MuJoCo clamps d to (0.0001, 0.9999)


def require_mujoco():
    """The ``mujoco`` module.

    Raises:
        DependencyError: when MuJoCo is not installed.
    """
    try:
        import mujoco
    except ImportError as exc:
        raise DependencyError(
            "the MuJoCo cross-check needs the mujoco package: pip install 'biped-pin[mujoco]' "
            f"(or pip install mujoco); importing it failed: {exc}"
        ) from exc
    return mujoco


def _positive(value: object, name: str, unit: str) -> float:
    if not (is_real(value) and math.isfinite(value) and value > 0):
        raise ParameterError(f"{name} must be a finite number > 0 {unit}, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class MujocoOptions:
    """Tunables of the MuJoCo model and walk (all validated).

    Attributes:
        contact_timeconst: time constant of the foot-ground contact [s] (MuJoCo's ``solref``
            first entry: smaller is stiffer); at least twice ``timestep``.
        contact_dampratio: damping ratio of the contact [-] (``solref`` second entry).
        contact_impedance: ``(dmin, dmax, width)``: MuJoCo's ``solimp`` impedance from zero
            penetration to ``width`` [-, -, m]; d near 1 makes the contact follow its time
            constant, smaller d softens it further (see :data:`DEFAULT_IMPEDANCE`).
        mu: friction coefficient of the feet on the ground [-] (elliptic cone).
        timestep: physics time step [s]; the controller runs at every step.
        integrator: one of :data:`INTEGRATORS`.
        foot_radius: radius of the contact spheres at the foot points [m].
        inertia_floor: smallest moment of inertia about the plane's normal that a body gets
            [kg m^2] (MuJoCo refuses moving bodies without one).
        retraction_band: phases ``(low, high)`` of the step in which the swing foot does not
            collide (foot retraction: a straight leg cannot clear the ground where the legs
            cross); ``None`` for none; ``"auto"`` takes the robot's scuff band for straight legs
            (one joint per leg) and none for legs with knees.
        max_slip: the walk ends (stance foot slipped) when the stance foot slides further than
            this within a step [m].
        max_lift_time: ... (stance foot lifted) when the stance foot is off the ground longer
            than this [s].
        min_hip_height: the robot has fallen when the hip is lower than this fraction of its
            standing hip height [-] (as :class:`~biped_pin.SimulationOptions`).
        max_torso_lean: ... or the torso leans further from upright [rad].
        max_stance_angle: ... or the line from the stance foot to the hip leans further than
            this from vertical [rad].
        max_step_duration: a step with no touchdown within this time has stalled [s].
        max_walk_duration: the walk ends with status time limit at this time [s].
        record_interval: interval of the recorded samples [s] (the figures and the replay; the
            per-step figures use every tick).
    """

    contact_timeconst: float = DEFAULT_CONTACT_TIMECONST
    contact_dampratio: float = DEFAULT_DAMPRATIO
    contact_impedance: tuple[float, float, float] = DEFAULT_IMPEDANCE
    mu: float = SimulationOptions.mu
    timestep: float = DEFAULT_TIMESTEP
    integrator: str = "RK4"
    foot_radius: float = DEFAULT_FOOT_RADIUS
    inertia_floor: float = DEFAULT_INERTIA_FLOOR
    retraction_band: tuple[float, float] | str | None = _RETRACTION_AUTO
    max_slip: float = DEFAULT_MAX_SLIP
    max_lift_time: float = DEFAULT_MAX_LIFT_TIME
    min_hip_height: float = SimulationOptions.min_hip_height
    max_torso_lean: float = SimulationOptions.max_torso_lean
    max_stance_angle: float = SimulationOptions.max_stance_angle
    max_step_duration: float = SimulationOptions.max_step_duration
    max_walk_duration: float = SimulationOptions.max_walk_duration
    record_interval: float = DEFAULT_RECORD_INTERVAL
    terrain: Terrain = _FLAT

    def __post_init__(self) -> None:
        if not isinstance(self.terrain, Terrain):
            raise ParameterError(
                f"terrain must be a Terrain (Flat, Slope, Ledge, Profile), got "
                f"{type(self.terrain).__name__}"
            )
        for name, unit in (
            ("contact_timeconst", "[s]"),
            ("contact_dampratio", "[-]"),
            ("mu", "[-]"),
            ("timestep", "[s]"),
            ("foot_radius", "[m]"),
            ("inertia_floor", "[kg m^2]"),
            ("max_slip", "[m]"),
            ("max_lift_time", "[s]"),
            ("min_hip_height", "[-]"),
            ("max_torso_lean", "[rad]"),
            ("max_stance_angle", "[rad]"),
            ("max_step_duration", "[s]"),
            ("max_walk_duration", "[s]"),
            ("record_interval", "[s]"),
        ):
            object.__setattr__(self, name, _positive(getattr(self, name), name, unit))
        if self.contact_timeconst < _MIN_TIMECONST_STEPS * self.timestep:
            raise ParameterError(
                f"contact_timeconst = {self.contact_timeconst:g} s is shorter than twice the "
                f"time step ({_MIN_TIMECONST_STEPS * self.timestep:g} s): MuJoCo would clamp it "
                "(the contact is unstable below that); take a smaller timestep"
            )
        imp = self.contact_impedance
        if (
            isinstance(imp, (str, bytes))
            or not isinstance(imp, (tuple, list))
            or len(imp) != 3
            or not all(is_real(v) and math.isfinite(v) for v in imp)
            or not (0.0 < imp[0] <= _MAX_IMPEDANCE and 0.0 < imp[1] <= _MAX_IMPEDANCE)
            or not imp[2] > 0.0
        ):
            raise ParameterError(
                "contact_impedance must be (dmin, dmax, width) with 0 < dmin, dmax <= "
                f"{_MAX_IMPEDANCE} and width > 0 [m], got {imp!r}"
            )
        object.__setattr__(self, "contact_impedance", tuple(float(v) for v in imp))
        if self.integrator not in INTEGRATORS:
            raise ParameterError(
                f"integrator must be one of {list(INTEGRATORS)}, got {self.integrator!r}"
            )
        if self.min_hip_height >= 1.0:
            raise ParameterError(
                "min_hip_height is a fraction of the standing hip height and must be < 1, got "
                f"{self.min_hip_height!r}"
            )
        band = self.retraction_band
        if band is not None and band != _RETRACTION_AUTO:
            if isinstance(band, str):
                raise ParameterError(
                    f"retraction_band must be (low, high), None or 'auto', got {band!r}"
                )
            object.__setattr__(self, "retraction_band", phase_band(band, "retraction_band"))

    def band_for(self, biped: PlanarBiped) -> tuple[float, float] | None:
        """The retraction band on ``biped`` (``"auto"`` resolved)."""
        if self.retraction_band != _RETRACTION_AUTO:
            return self.retraction_band  # type: ignore[return-value]
        straight = len(biped.description.legs[0].joints) == 1
        return STRAIGHT_LEG_SCUFF_BAND if straight else None


# --------------------------------------------------------------------------------- MJCF
def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def _quaternion(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix."""
    quat = pin.Quaternion(np.asarray(R, dtype=float))
    quat.normalize()
    return np.array([quat.w, quat.x, quat.y, quat.z])


def _inertia(biped: PlanarBiped, link: str, normal: np.ndarray, floor: float):
    """(mass, com, inertia in the link frame, moment added by the floor) of a link for MuJoCo.

    Planar motion turns a body about the plane's normal only, so its dynamics see one moment of
    inertia: the one about the normal (the other components only make torques off the plane,
    where no joint moves). MuJoCo gets a body with that moment about every axis (isotropic:
    MuJoCo's triangle inequality holds for any URDF), raised to ``floor`` where the URDF's is
    smaller (the only change to the planar dynamics: at most ``floor`` per body).
    """
    inertial = biped.urdf.inertials.get(link)
    if inertial is None:
        return None
    R = np.array(inertial.rotation, dtype=float)
    inertia = R @ np.array(inertial.inertia, dtype=float) @ R.T  # about the com, link frame
    about_normal = float(normal @ inertia @ normal)
    added = max(0.0, floor - about_normal)
    moment = about_normal + added
    return inertial.mass, np.array(inertial.position, dtype=float), moment * np.eye(3), added


#: Half-extent of the level pieces' boxes beyond the profile's first and last edges, and their
#: depth under the lowest level [m] (far beyond any walk of the package's step limits).
_GROUND_REACH = 500.0
_GROUND_DEPTH = 1.0


def _ground(o: MujocoOptions, contact: str) -> list[str]:
    """The ground's geoms, their surface one foot radius below the terrain (a foot point on the
    ground is a sphere resting on it): a plane for flat ground or a slope, boxes for levels."""
    t, r = o.terrain, o.foot_radius
    if isinstance(t, Slope):
        # A plane through z = x tan(a): its normal (-sin a, 0, cos a) is +z turned by -a about
        # y; moved down along z by r / cos(a) so that a sphere of radius r centred on it rests.
        return [
            f'    <geom name="{FLOOR}" type="plane" size="0 0 1" euler="0 {-t.angle!r} 0" '
            f'pos="0 0 {-r / math.cos(t.angle)!r}" {contact}/>'
        ]
    if isinstance(t, (Ledge, Profile)):
        edges, levels = t.pieces()
        bottom = min(levels) - r - _GROUND_DEPTH
        bounds = (-_GROUND_REACH, *edges, edges[-1] + _GROUND_REACH)
        geoms = []
        for i, level in enumerate(levels):
            lo, hi, top = bounds[i], bounds[i + 1], level - r
            name = FLOOR if i == 0 else f"{FLOOR}_{i}"
            size = f"{(hi - lo) / 2!r} 1 {(top - bottom) / 2!r}"
            pos = f"{(hi + lo) / 2!r} 0 {(top + bottom) / 2!r}"
            geoms.append(
                f'    <geom name="{name}" type="box" size="{size}" pos="{pos}" {contact}/>'
            )
        return geoms
    return [f'    <geom name="{FLOOR}" type="plane" size="0 0 1" pos="0 0 {-r!r}" {contact}/>']


def mjcf(biped: PlanarBiped, options: MujocoOptions | None = None) -> str:
    """MJCF text of ``biped``: floating planar base, the URDF's links, joints and inertials, and
    a contact sphere at each foot point (see the module's docstring).

    Args:
        biped: any robot the package loaded.
        options: the contact, integrator and inertia tunables.

    Returns:
        The MJCF document (``mujoco.MjModel.from_xml_string`` compiles it).
    """
    if not isinstance(biped, PlanarBiped):
        raise ModelError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    o = options if options is not None else MujocoOptions()
    if not isinstance(o, MujocoOptions):
        raise ParameterError(f"options must be MujocoOptions, got {type(o).__name__}")
    return _mjcf(biped, o)[0]


def _mjcf(biped: PlanarBiped, o: MujocoOptions) -> tuple[str, float]:
    """(MJCF text, largest moment added about the plane's normal by the floor [kg m^2])."""
    urdf = biped.urdf
    d = biped.description
    rotations = urdf.link_rotations()
    y = np.array([0.0, 1.0, 0.0])
    feet = {}
    for k, leg in enumerate(d.legs):
        feet.setdefault(leg.foot.link, []).append((FOOT_GEOMS[k], leg.foot.offset))
    children: dict[str, list] = {}
    for joint in urdf.joints.values():
        children.setdefault(joint.parent, []).append(joint)
    solref = f'solref="{o.contact_timeconst!r} {o.contact_dampratio!r}"'
    solimp = f'solimp="{_fmt(o.contact_impedance)}"'
    friction = f'friction="{o.mu!r} 0 0"'
    added_total = 0.0

    def body(link: str, depth: int, head: str) -> list[str]:
        nonlocal added_total
        pad = "  " * depth
        lines = [f"{pad}{head}"]
        normal = rotations[link].T @ y  # the plane's normal in the link frame
        inertia = _inertia(biped, link, normal, o.inertia_floor)
        if inertia is not None:
            mass, com, full, added = inertia
            added_total += added
            lines.append(
                f'{pad}  <inertial pos="{_fmt(com)}" mass="{mass!r}" fullinertia="'
                f'{_fmt([full[0, 0], full[1, 1], full[2, 2], full[0, 1], full[0, 2], full[1, 2]])}"'
                "/>"
            )
        for name, offset in feet.get(link, []):
            lines.append(
                f'{pad}  <geom name="{name}" type="sphere" size="{o.foot_radius!r}" '
                f'pos="{_fmt(offset)}" contype="1" conaffinity="0" condim="3" {friction} '
                f"{solref} {solimp}/>"
            )
            lines.append(f'{pad}  <site name="{name}" pos="{_fmt(offset)}"/>')
        for joint in children.get(link, []):
            origin = np.array(joint.origin, dtype=float)
            attrs = (
                f"name={quoteattr(joint.child)} pos={quoteattr(_fmt(origin[:3, 3]))} "
                f"quat={quoteattr(_fmt(_quaternion(origin[:3, :3])))}"
            )
            inner = body(joint.child, depth + 1, f"<body {attrs}>")
            if joint.type in ("revolute", "continuous"):
                inner.insert(
                    1,
                    f'{pad}    <joint name={quoteattr(joint.name)} type="hinge" '
                    f'axis="{_fmt(joint.axis)}" limited="false"/>',
                )
            elif joint.type != "fixed":
                raise ModelError(
                    f"{biped.source}: joint '{joint.name}' is {joint.type}; the MuJoCo model takes "
                    "revolute, continuous and fixed joints"
                )
            lines += inner
            lines.append(f"{pad}  </body>")
        return lines

    root = body(urdf.root, 2, f"<body name={quoteattr(urdf.root)}>")
    base = [
        f'      <joint name="{BASE_JOINTS[0]}" type="slide" axis="1 0 0" limited="false"/>',
        f'      <joint name="{BASE_JOINTS[1]}" type="slide" axis="0 0 1" limited="false"/>',
        f'      <joint name="{BASE_JOINTS[2]}" type="hinge" axis="0 1 0" limited="false"/>',
    ]
    root[1:1] = base
    text = "\n".join(
        [
            f"<mujoco model={quoteattr(biped.description.name)}>",
            '  <compiler angle="radian" inertiafromgeom="false" autolimits="false"/>',
            f'  <option timestep="{o.timestep!r}" gravity="0 0 {-biped.gravity!r}" '
            f'integrator="{o.integrator}" cone="elliptic"/>',
            "  <worldbody>",
            *_ground(o, f'contype="0" conaffinity="1" condim="3" {friction} {solref} {solimp}'),
            *root,
            "    </body>",
            "  </worldbody>",
            "</mujoco>",
            "",
        ]
    )
    return text, added_total


def _full_mass_matrix(mujoco, m, data, out: np.ndarray) -> None:
    """MuJoCo's dense mass matrix into ``out``: ``mj_fullM(m, d, out)`` from MuJoCo 4,
    ``mj_fullM(m, out, d.qM)`` before."""
    if hasattr(data, "qM"):
        mujoco.mj_fullM(m, out, data.qM)
    else:
        mujoco.mj_fullM(m, data, out)


# ------------------------------------------------------------------------ compiled model
@dataclass(frozen=True)
class ModelCheck:
    """The MuJoCo model against the package's Pinocchio model at sample states.

    Attributes:
        samples: number of sample states [-].
        mass_matrix: largest difference of the floating mass matrices relative to their largest
            entry [-].
        bias: largest difference of the bias forces (Coriolis, centrifugal, gravity) relative to
            their largest entry [-].
        feet: largest difference of the foot points' world positions [m].
        inertia_added: moment about the plane's normal that the inertia floor added, summed over
            the bodies [kg m^2] (it bounds the mass-matrix difference it causes).
        tolerance: the relative tolerance the check applied [-].
    """

    samples: int
    mass_matrix: float
    bias: float
    feet: float
    inertia_added: float
    tolerance: float

    def summary(self) -> str:
        """One line for printing."""
        return (
            f"MuJoCo against Pinocchio at {self.samples} states: mass matrix {self.mass_matrix:.1e}"
            f", bias {self.bias:.1e} (relative), feet {self.feet:.1e} m; inertia floor added "
            f"{self.inertia_added:.1e} kg m^2"
        )


class MujocoBiped:
    """A robot's MuJoCo model, compiled and checked against the package's model.

    Attributes:
        biped: the package's robot.
        options: the tunables.
        xml: the MJCF text.
        model: MuJoCo's ``MjModel``.
        check: the :class:`ModelCheck` made at load.

    Args:
        biped: any robot the package loaded.
        options: :class:`MujocoOptions` (default: the defaults).

    Raises:
        DependencyError: when MuJoCo is not installed.
        ModelError: when MuJoCo refuses the generated model or it disagrees with the package's
            (mass matrix, bias or feet beyond the tolerance).
    """

    def __init__(self, biped: PlanarBiped, options: MujocoOptions | None = None) -> None:
        mujoco = require_mujoco()
        self._mj = mujoco
        o = options if options is not None else MujocoOptions()
        if not isinstance(o, MujocoOptions):
            raise ParameterError(f"options must be MujocoOptions, got {type(o).__name__}")
        if not isinstance(biped, PlanarBiped):
            raise ModelError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
        self.biped = biped
        self.options = o
        self.xml, self._inertia_added = _mjcf(biped, o)
        try:
            self.model = mujoco.MjModel.from_xml_string(self.xml)
        except ValueError as exc:
            raise ModelError(f"{biped.source}: MuJoCo refused the generated model: {exc}") from exc
        self._index()
        self.check = self._check()
        bound = self.check.tolerance
        if not (
            self.check.mass_matrix <= bound
            and self.check.bias <= CHECK_TOLERANCE
            and self.check.feet <= CHECK_TOLERANCE * FOOT_SCALE
        ):
            raise ModelError(
                f"{biped.source}: the MuJoCo model disagrees with the package's: "
                f"{self.check.summary()} (tolerance {bound:g})"
            )

    @property
    def mujoco(self):
        """The ``mujoco`` module this model was compiled with (imported on demand)."""
        return self._mj

    def _index(self) -> None:
        """Where each generic coordinate and Pinocchio velocity sits in MuJoCo's state."""
        m, mujoco = self.model, self._mj
        biped = self.biped
        self.nq, self.nv = m.nq, m.nv
        joint = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j): j for j in range(m.njnt)}
        base = [joint[n] for n in BASE_JOINTS]
        self.base_qpos = np.array([m.jnt_qposadr[j] for j in base])
        self.base_dof = np.array([m.jnt_dofadr[j] for j in base])
        names = biped.description.joint_names
        self.joint_qpos = np.array([m.jnt_qposadr[joint[n]] for n in names], dtype=int)
        self.joint_dof = np.array([m.jnt_dofadr[joint[n]] for n in names], dtype=int)
        # Generic coordinate k (pitch, joints) in MuJoCo's qpos/qvel, and its sign there.
        self.generic_qpos = np.r_[self.base_qpos[2], self.joint_qpos]
        self.generic_dof = np.r_[self.base_dof[2], self.joint_dof]
        self.generic_sign = np.ones(biped.nq)
        self.generic_sign[0] = biped.axis_sign  # the pitch: about the hips' axis
        # Pinocchio's velocity index of every MuJoCo dof.
        pm = biped.model
        pin_v = np.empty(m.nv, dtype=int)
        pin_v[self.base_dof] = [0, 1, 2]
        for n, dof in zip(names, self.joint_dof, strict=True):
            pin_v[dof] = pm.joints[pm.getJointId(n)].idx_v
        self.pinocchio_v = pin_v
        geom = mujoco.mjtObj.mjOBJ_GEOM
        self.foot_geoms = tuple(mujoco.mj_name2id(m, geom, n) for n in FOOT_GEOMS)
        self.floor_geom = mujoco.mj_name2id(m, geom, FLOOR)
        self.foot_sites = tuple(
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n) for n in FOOT_GEOMS
        )

    # ------------------------------------------------------------ state conversions
    def qpos_of(self, qf: np.ndarray) -> np.ndarray:
        """MuJoCo's qpos of a Pinocchio configuration of :attr:`biped`'s floating model."""
        pm = self.biped.model
        qpos = np.zeros(self.nq)
        qpos[self.base_qpos] = qf[:3]
        for n, adr in zip(self.biped.description.joint_names, self.joint_qpos, strict=True):
            j = pm.joints[pm.getJointId(n)]
            if j.nq == 2:  # continuous: (cos, sin)
                qpos[adr] = math.atan2(qf[j.idx_q + 1], qf[j.idx_q])
            else:
                qpos[adr] = qf[j.idx_q]
        return qpos

    def qvel_of(self, v: np.ndarray) -> np.ndarray:
        """MuJoCo's qvel of a Pinocchio velocity of the floating model."""
        return np.asarray(v, dtype=float)[self.pinocchio_v]

    def state_of(self, x: object, foot_at: tuple[float, float] = (0.0, 0.0), mirrored=False):
        """(qpos, qvel) of the package's state ``x = [q, dq]`` with the stance foot held still at
        ``foot_at`` on the ground (``mirrored``: the description's second leg in stance)."""
        b = self.biped
        n = b.nq
        xv = np.asarray(x, dtype=float)
        qf, v, _ = b.floating_state(xv[:n], xv[n:])
        qpos, qvel = self.qpos_of(qf), self.qvel_of(v)
        # The angles themselves, not through Pinocchio's (cos, sin) of a continuous joint: the
        # package's coordinates are not taken modulo a turn.
        qpos[self.generic_qpos] = b.to_generic(xv[:n]) * self.generic_sign
        if mirrored:
            perm = b.description.mirror_permutation
            qpos[self.joint_qpos] = qpos[self.joint_qpos][perm[1:] - 1]
            qvel[self.joint_dof] = qvel[self.joint_dof][perm[1:] - 1]
        qpos[self.base_qpos[0]] += foot_at[0]
        qpos[self.base_qpos[1]] += foot_at[1]
        return qpos, qvel

    # ------------------------------------------------------------------- the check
    def _check(self) -> ModelCheck:
        mujoco = self._mj
        m = self.model
        data = mujoco.MjData(m)
        b = self.biped
        pm, pd = b.model, b.model.createData()
        rng = np.random.default_rng(_CHECK_SEED)
        worst_m = worst_b = worst_f = 0.0
        M = np.zeros((m.nv, m.nv))
        for _ in range(CHECK_SAMPLES):
            g = rng.uniform(-_CHECK_ANGLE, _CHECK_ANGLE, b.nq)
            qf, _, _ = b.floating_state(b.from_generic(g), np.zeros(b.nq))
            qf[:2] += rng.uniform(-_CHECK_RATE, _CHECK_RATE, 2)
            v = rng.uniform(-_CHECK_RATE, _CHECK_RATE, pm.nv)
            data.qpos[:] = self.qpos_of(qf)
            data.qvel[:] = self.qvel_of(v)
            mujoco.mj_forward(m, data)
            _full_mass_matrix(mujoco, m, data, M)
            Mp = pin.crba(pm, pd, qf)
            Mp = np.triu(Mp) + np.triu(Mp, 1).T
            Mp = Mp[np.ix_(self.pinocchio_v, self.pinocchio_v)]
            bias = pin.nonLinearEffects(pm, pd, qf, v)[self.pinocchio_v]
            worst_m = max(worst_m, float(np.abs(M - Mp).max() / np.abs(Mp).max()))
            worst_b = max(worst_b, float(np.abs(data.qfrc_bias - bias).max() / np.abs(bias).max()))
            pin.framesForwardKinematics(pm, pd, qf)
            for role, site in zip(("stance_foot", "swing_foot"), self.foot_sites, strict=True):
                pin_foot = pd.oMf[pm.getFrameId(f"biped_pin/{role}")].translation
                worst_f = max(worst_f, float(np.abs(data.site_xpos[site] - pin_foot).max()))
        scale = float(np.abs(Mp).max())
        return ModelCheck(
            samples=CHECK_SAMPLES,
            mass_matrix=worst_m,
            bias=worst_b,
            feet=worst_f,
            inertia_added=self._inertia_added,
            tolerance=CHECK_TOLERANCE + self._inertia_added / scale,
        )

    def __repr__(self) -> str:
        return f"MujocoBiped({self.biped.description.name!r}, {self.options!r})"
