"""The URDFs and descriptions of the robots the package ships, written from their parameters.

Each shipped robot is a URDF in ``urdf/`` and a TOML description beside it; both are exactly
what the writers here produce for the default parameters (a test regenerates and compares).

* The **3-link biped** of the report (:class:`~biped_pin.BipedParameters`), rooted at the hip as
  a real robot would be: root link ``torso`` (origin at the hip, torso point mass at ``l`` along
  +z), a ``hip`` link (fixed) with the hip mass, and two legs ``right_leg`` and ``left_leg`` on
  ``revolute`` joints ``right_hip`` and ``left_hip`` about -y, each a massless rod along -z with
  a point mass at ``r/2`` and a ``*_foot`` link (fixed) at ``r``. Its description keeps the
  report's q1, q2, q3 (CONVENTIONS.md) as the model's chart.
* **RABBIT** (:class:`RabbitParameters`), the 5-link walker of Chevallereau et al. (2003), in the
  layout of FROST's ``five_link_walker.urdf``: root link ``torso`` (origin at the hip), legs along
  their links' +z axes, joints ``q1_right``, ``q2_right``, ``q1_left``, ``q2_left`` (hip, knee)
  about +y, inertias about each link's centre of mass, no foot frames (the toe is at the shin's
  length along the shin).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from .._io import atomic_write_text
from .._validation import positive
from ..exceptions import ModelError
from . import urdf_xml
from .description import Chart, FootPoint, JointLimit, Leg, PhaseVariable, RobotDescription
from .motors import Drive, MotorSpec
from .parameters import STANDARD_GRAVITY, BipedParameters

__all__ = [
    "COLORS",
    "RabbitParameters",
    "rabbit_description",
    "rabbit_urdf",
    "shipped_robot_files",
    "shipped_urdf_path",
    "three_link_description",
    "three_link_urdf",
    "write_robot",
    "write_three_link_urdf",
]

# Visual geometry only (the dynamics come from the inertials): radii in metres, RGBA colours.
_LEG_RADIUS = 0.025  # m, rod radius of a leg
_TORSO_RADIUS = 0.02  # m, rod radius of the torso
# m (x, y, z): a square block drawn at a leg's point mass, so that in the side view it does not
# read as a joint (joints, like RABBIT's knees, are drawn as balls)
_LEG_MASS_BLOCK = (0.08, 0.05, 0.08)
_HIP_RADIUS = 0.08  # m, sphere drawn at the hip mass
_TORSO_MASS_RADIUS = 0.07  # m, sphere drawn at the torso mass
_FOOT_RADIUS = 0.02  # m, sphere drawn at a foot
_KNEE_RADIUS = 0.035  # m, sphere drawn at a knee (RABBIT)
#: Colours of the first leg (stance at the start of a walk), the other leg, the torso and hip.
COLORS = {
    "stance_leg": (0.122, 0.467, 0.706, 1.0),  # blue
    "swing_leg": (1.0, 0.498, 0.055, 1.0),  # orange
    "torso": (0.173, 0.627, 0.173, 1.0),  # green
    "hip": (0.35, 0.35, 0.35, 1.0),  # grey
}
_MAX_JOINT_SPEED = 30.0  # rad/s, documented velocity limit of the 3-link hips
_HIP_RANGE = (-math.pi, math.pi)  # rad, 3-link hip joints (documentation; not enforced)

#: File names of the shipped robots in ``urdf/`` (and the package's data folder).
SHIPPED_ROBOTS = {
    "three_link": ("three_link_biped.urdf", "three_link_biped.toml"),
    "rabbit": ("rabbit.urdf", "rabbit.toml"),
}


def _rod(name: str, length: float, radius: float, direction: float, material: str):
    """A cylinder of ``length`` along the link's z axis, from 0 to ``direction * length``."""
    return urdf_xml.rod(name, length, radius, direction, material, COLORS[material])


def _block(name: str, z: float, size: tuple[float, float, float], material: str):
    return urdf_xml.block(name, z, size, material, COLORS[material])


def _ball(name: str, z: float, radius: float, material: str):
    return urdf_xml.ball(name, z, radius, material, COLORS[material])


# ----------------------------------------------------------------------------- 3-link biped
def three_link_urdf(params: BipedParameters | None = None) -> str:
    """Return the URDF XML of the 3-link biped for ``params`` (defaults: Table I).

    Args:
        params: physical parameters; ``None`` for the defaults.

    Returns:
        The URDF as a string (the shipped file is this string for the defaults).
    """
    p = params if params is not None else BipedParameters()
    if not isinstance(p, BipedParameters):
        raise ModelError(f"params must be a BipedParameters, got {type(p).__name__}")
    r, l = p.leg_length, p.torso_length
    axis = (0.0, -1.0, 0.0)  # a positive angle tips a link's +z axis toward -x

    def leg(side: str, colour: str):
        return urdf_xml.link(
            f"{side}_leg",
            urdf_xml.inertial(p.leg_mass, -r / 2),
            [
                _rod(f"{side}_leg_rod", r, _LEG_RADIUS, -1.0, colour),
                _block(f"{side}_leg_mass", -r / 2, _LEG_MASS_BLOCK, colour),
            ],
        )

    def foot(side: str, colour: str):
        return urdf_xml.link(
            f"{side}_foot", visuals=[_ball(f"{side}_foot_ball", 0.0, _FOOT_RADIUS, colour)]
        )

    def hip_joint(side: str):
        limits = urdf_xml.limit(p.max_torque, _MAX_JOINT_SPEED, *_HIP_RANGE)
        return urdf_xml.joint(f"{side}_hip", "revolute", "torso", f"{side}_leg", 0.0, axis, limits)

    links = [
        urdf_xml.link(
            "torso",
            urdf_xml.inertial(p.torso_mass, l),
            [
                _rod("torso_rod", l, _TORSO_RADIUS, +1.0, "torso"),
                _ball("torso_mass", l, _TORSO_MASS_RADIUS, "torso"),
            ],
        ),
        urdf_xml.link(
            "hip",
            urdf_xml.inertial(p.hip_mass, 0.0),
            [_ball("hip_mass", 0.0, _HIP_RADIUS, "hip")],
        ),
        leg("right", "stance_leg"),
        foot("right", "stance_leg"),
        leg("left", "swing_leg"),
        foot("left", "swing_leg"),
    ]
    joints = [
        urdf_xml.joint("hip_fixed", "fixed", "torso", "hip", 0.0),
        hip_joint("right"),
        urdf_xml.joint("right_foot_fixed", "fixed", "right_leg", "right_foot", -r),
        hip_joint("left"),
        urdf_xml.joint("left_foot_fixed", "fixed", "left_leg", "left_foot", -r),
    ]
    return urdf_xml.serialise("three_link_biped", links, joints)


def three_link_description() -> RobotDescription:
    """The description of the 3-link biped, with the report's q1, q2, q3 as its chart.

    With the generic coordinates ``g = [pitch, right_hip, left_hip]`` (the right leg in stance),
    CONVENTIONS.md's coordinates are ``q1 = pitch + right_hip`` (stance leg, absolute),
    ``q2 = left_hip - right_hip`` (swing leg relative to the stance leg) and
    ``q3 = pi - right_hip`` (torso relative to the stance leg); the inputs are the generalized
    forces on q2 and q3 (the report's ``B = [[0, 0], [1, 0], [0, 1]]``). The feet are the
    URDF's ``right_foot`` and ``left_foot`` links, so the description holds for any parameters.
    """
    return RobotDescription(
        name="three_link_biped",
        legs=(
            Leg("right", ("right_hip",), FootPoint("right_foot")),
            Leg("left", ("left_hip",), FootPoint("left_foot")),
        ),
        actuated=("right_hip", "left_hip"),
        torso="torso",
        phase=PhaseVariable((("q1", 1.0),)),
        chart=Chart(
            names=("q1", "q2", "q3"),
            matrix=((1.0, 1.0, 0.0), (0.0, -1.0, 1.0), (0.0, -1.0, 0.0)),
            offset=(0.0, 0.0, math.pi),
            inputs=("q2", "q3"),
        ),
    )


def write_three_link_urdf(path: str | os.PathLike, params: BipedParameters | None = None) -> Path:
    """Write the 3-link URDF for ``params`` to ``path`` atomically (never half-written).

    Raises:
        ModelError: when the folder does not exist or is not writable.
    """
    return atomic_write_text(path, three_link_urdf(params), ModelError, "URDF")


# ---------------------------------------------------------------------------------- RABBIT
@dataclass(frozen=True)
class RabbitParameters:
    """Published parameters of RABBIT (Chevallereau et al., IEEE Control Systems Magazine 2003).

    Inertias are about each link's centre of mass, about the sagittal axis.

    Attributes:
        torso_mass: [kg] (12).
        torso_com: distance of the torso's centre of mass above the hip [m] (0.24).
        torso_inertia: [kg m^2] (1.33).
        torso_length: [m] (0.63; drawn only).
        thigh_mass: [kg] (6.8).
        thigh_com: distance of the thigh's centre of mass from the hip [m] (0.11).
        thigh_inertia: [kg m^2] (0.47).
        thigh_length: hip to knee [m] (0.4).
        shin_mass: [kg] (3.2).
        shin_com: distance of the shin's centre of mass from the knee [m] (0.24).
        shin_inertia: [kg m^2] (0.2).
        shin_length: knee to toe [m] (0.4).
        gravity: [m/s^2] (9.81).
        max_torque: motor torque limit written to the URDF [N m] (150, the package's choice:
            the publication gives none).
        max_speed: joint speed limit written to the URDF [rad/s] (20, likewise).
    """

    torso_mass: float = 12.0
    torso_com: float = 0.24
    torso_inertia: float = 1.33
    torso_length: float = 0.63
    thigh_mass: float = 6.8
    thigh_com: float = 0.11
    thigh_inertia: float = 0.47
    thigh_length: float = 0.4
    shin_mass: float = 3.2
    shin_com: float = 0.24
    shin_inertia: float = 0.2
    shin_length: float = 0.4
    gravity: float = STANDARD_GRAVITY
    max_torque: float = 150.0
    max_speed: float = 20.0

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            unit = (
                "kg m^2"
                if "inertia" in name
                else "kg"
                if "mass" in name
                else "m/s^2"
                if name == "gravity"
                else "N m"
                if name == "max_torque"
                else "rad/s"
                if name == "max_speed"
                else "m"
            )
            object.__setattr__(self, name, positive(getattr(self, name), name, unit))

    @property
    def total_mass(self) -> float:
        """Torso plus two legs [kg]."""
        return self.torso_mass + 2.0 * (self.thigh_mass + self.shin_mass)


def rabbit_urdf(params: RabbitParameters | None = None) -> str:
    """Return the URDF XML of RABBIT for ``params`` (defaults: the published values)."""
    p = params if params is not None else RabbitParameters()
    if not isinstance(p, RabbitParameters):
        raise ModelError(f"params must be a RabbitParameters, got {type(p).__name__}")
    axis = (0.0, 1.0, 0.0)

    def limit() -> dict[str, str]:
        return urdf_xml.limit(p.max_torque, p.max_speed)

    links = [
        urdf_xml.link(
            "torso",
            urdf_xml.inertial(p.torso_mass, p.torso_com, p.torso_inertia),
            [
                _rod("torso_rod", p.torso_length, _TORSO_RADIUS * 2, +1.0, "torso"),
                _ball("hip_ball", 0.0, _HIP_RADIUS * 0.75, "hip"),
            ],
        )
    ]
    joints = []
    for side, colour in (("right", "stance_leg"), ("left", "swing_leg")):
        links.append(
            urdf_xml.link(
                f"{side}_thigh",
                urdf_xml.inertial(p.thigh_mass, p.thigh_com, p.thigh_inertia),
                [
                    _rod(f"{side}_thigh_rod", p.thigh_length, _LEG_RADIUS, +1.0, colour),
                    _ball(f"{side}_knee", p.thigh_length, _KNEE_RADIUS, "hip"),
                ],
            )
        )
        links.append(
            urdf_xml.link(
                f"{side}_shin",
                urdf_xml.inertial(p.shin_mass, p.shin_com, p.shin_inertia),
                [
                    _rod(f"{side}_shin_rod", p.shin_length, _LEG_RADIUS * 0.8, +1.0, colour),
                    _ball(f"{side}_toe", p.shin_length, _FOOT_RADIUS, colour),
                ],
            )
        )
        joints.append(
            urdf_xml.joint(f"q1_{side}", "continuous", "torso", f"{side}_thigh", 0.0, axis, limit())
        )
        joints.append(
            urdf_xml.joint(
                f"q2_{side}",
                "continuous",
                f"{side}_thigh",
                f"{side}_shin",
                p.thigh_length,
                axis,
                limit(),
            )
        )
    return urdf_xml.serialise("rabbit", links, joints)


#: RABBIT's knee range [rad]: straight (0) to folded; the package's design limit (the
#: publication gives none), keeping the knees from bending backward.
RABBIT_KNEE_RANGE = (0.0, 2.5)
#: RABBIT's hip range [rad], the femur within a quarter turn of hanging straight below the torso
#: (pi); the package's design limit (the publication gives none), so that every leg joint has
#: limits.
RABBIT_HIP_RANGE = (math.pi / 2, 3 * math.pi / 2)


#: RABBIT's drive (Chevallereau et al., "RABBIT: a testbed for advanced control theory", IEEE
#: Control Systems Magazine 23(5), 2003): 50:1 gears [-] and 3.32e-4 kg m^2 rotors.
RABBIT_GEAR_RATIO = 50.0
RABBIT_ROTOR_INERTIA = 3.32e-4


def rabbit_description(params: RabbitParameters | None = None) -> RobotDescription:
    """The description of RABBIT: right leg first, four motors, the phase of the HZD papers.

    The phase variable is the absolute angle of the line from the stance toe to the hip,
    ``pitch + q1_right + q2_right / 2`` (exact for equal thigh and shin, as RABBIT has), less
    pi so that it is zero with the stance leg vertical.
    """
    p = params if params is not None else RabbitParameters()
    toe = (0.0, 0.0, p.shin_length)
    return RobotDescription(
        name="rabbit",
        legs=(
            Leg("right", ("q1_right", "q2_right"), FootPoint("right_shin", toe), knee="q2_right"),
            Leg("left", ("q1_left", "q2_left"), FootPoint("left_shin", toe), knee="q2_left"),
        ),
        actuated=("q1_right", "q2_right", "q1_left", "q2_left"),
        torso="torso",
        phase=PhaseVariable(
            (("pitch", 1.0), ("q1_right", 1.0), ("q2_right", 0.5)), offset=-math.pi
        ),
        # Knees flex one way only (a positive angle folds the shin back, as a human knee does);
        # the URDF's joints are continuous, so the design limit lives here.
        limits=tuple(
            (joint, JointLimit(lower=low, upper=high))
            for joint, (low, high) in (
                ("q1_right", RABBIT_HIP_RANGE),
                ("q2_right", RABBIT_KNEE_RANGE),
                ("q1_left", RABBIT_HIP_RANGE),
                ("q2_left", RABBIT_KNEE_RANGE),
            )
        ),
        # Declared, off by default: rabbit(motors=True) or the CLI's --motors turns it on.
        motors=Drive(
            MotorSpec(gear_ratio=RABBIT_GEAR_RATIO, rotor_inertia=RABBIT_ROTOR_INERTIA),
            enabled=False,
        ),
    )


# ------------------------------------------------------------------------- shipped files
def shipped_robot_files(name: str) -> tuple[Path, Path]:
    """Paths of a shipped robot's URDF and description (``"three_link"`` or ``"rabbit"``).

    Raises:
        ModelError: for an unknown robot name.
    """
    if name not in SHIPPED_ROBOTS:
        raise ModelError(f"unknown robot '{name}'; the package ships {sorted(SHIPPED_ROBOTS)}")
    data = resources.files("biped_pin").joinpath("data")
    urdf, toml = SHIPPED_ROBOTS[name]
    return Path(str(data.joinpath(urdf))), Path(str(data.joinpath(toml)))


def shipped_urdf_path() -> Path:
    """Path of the 3-link URDF shipped with the package (``urdf/three_link_biped.urdf``)."""
    return shipped_robot_files("three_link")[0]


def write_robot(
    folder: str | os.PathLike, stem: str, urdf: str, description: RobotDescription
) -> tuple[Path, Path]:
    """Write ``stem.urdf`` and ``stem.toml`` into ``folder`` atomically.

    Raises:
        ModelError: when the folder does not exist or is not writable.
    """
    if not isinstance(stem, str) or not stem or Path(stem).name != stem or stem in (".", ".."):
        raise ModelError(f"stem must be a plain file name (no folders), got {stem!r}")
    if not isinstance(urdf, str):
        raise ModelError(f"urdf must be the URDF's text, got {type(urdf).__name__}")
    if not isinstance(description, RobotDescription):
        raise ModelError(
            f"description must be a RobotDescription, got {type(description).__name__}"
        )
    folder = Path(folder)
    u = atomic_write_text(folder / f"{stem}.urdf", urdf, ModelError, "URDF")
    t = atomic_write_text(folder / f"{stem}.toml", description.to_toml(), ModelError, "TOML")
    return u, t
