"""Writing and reading the URDF of a planar biped.

The shipped ``urdf/three_link_biped.urdf`` is exactly what :func:`three_link_urdf` produces for
the default :class:`~biped_pin.BipedParameters` (a test regenerates it and compares).

Frame layout of the 3-link biped (all joints turn about -y, see CONVENTIONS.md):

* ``stance_foot`` (root link, at the world origin) --q1--> ``stance_leg`` (point mass m at
  ``[0, 0, r/2]``) --fixed--> ``hip`` (point mass Mh at ``[0, 0, r]``);
* ``stance_leg`` --q2 (at the hip)--> ``swing_leg`` (m at ``[0, 0, -r/2]``) --fixed-->
  ``swing_foot`` (``[0, 0, -r]``);
* ``stance_leg`` --q3 (at the hip)--> ``torso_link`` --fixed--> ``torso`` (Mt at ``[0, 0, -l]``;
  q3 = pi points the torso up).
"""

from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import yourdfpy
from lxml import etree

from .._io import atomic_write_text
from ..exceptions import ModelError
from .description import THREE_LINK_DESCRIPTION, PlanarBipedDescription
from .parameters import BipedParameters

__all__ = [
    "LinkMass",
    "ParsedURDF",
    "parse_urdf",
    "read_urdf_text",
    "shipped_urdf_path",
    "three_link_urdf",
    "write_three_link_urdf",
]

#: File name of the shipped 3-link URDF inside the ``urdf/`` folder.
SHIPPED_URDF_NAME = "three_link_biped.urdf"

# Visual geometry only (the dynamics use point masses): radii in metres, RGBA colours.
_LEG_RADIUS = 0.025  # m, rod radius of a leg
_TORSO_RADIUS = 0.02  # m, rod radius of the torso
_LEG_MASS_RADIUS = 0.05  # m, sphere drawn at a leg's point mass
_HIP_RADIUS = 0.08  # m, sphere drawn at the hip mass
_TORSO_MASS_RADIUS = 0.07  # m, sphere drawn at the torso mass
_FOOT_RADIUS = 0.02  # m, sphere drawn at a foot
COLORS = {
    "stance_leg": (0.122, 0.467, 0.706, 1.0),  # blue
    "swing_leg": (1.0, 0.498, 0.055, 1.0),  # orange
    "torso": (0.173, 0.627, 0.173, 1.0),  # green
    "hip": (0.35, 0.35, 0.35, 1.0),  # grey
}
# Joint limits written to the URDF (Pinocchio does not enforce them; they document the range).
_JOINT_RANGE = {
    "q1": (-math.pi / 2, math.pi / 2),
    "q2": (-math.pi, math.pi),
    "q3": (0.0, 2 * math.pi),
}
_MAX_JOINT_SPEED = 30.0  # rad/s, documented velocity limit


def _origin(xyz: tuple[float, float, float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = xyz
    return T


def _material(name: str) -> yourdfpy.Material:
    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.array(COLORS[name])))


def _rod(length: float, radius: float, direction: float, material: str) -> yourdfpy.Visual:
    """A cylinder of ``length`` along the link's z axis, from 0 to ``direction * length``."""
    return yourdfpy.Visual(
        name=f"{material}_rod",
        origin=_origin((0.0, 0.0, direction * length / 2)),
        geometry=yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=length)),
        material=_material(material),
    )


def _ball(name: str, z: float, radius: float, material: str) -> yourdfpy.Visual:
    return yourdfpy.Visual(
        name=name,
        origin=_origin((0.0, 0.0, z)),
        geometry=yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=radius)),
        material=_material(material),
    )


def _point_mass(mass: float, z: float) -> yourdfpy.Inertial:
    # Point mass: zero rotational inertia about its own centre (CONVENTIONS.md).
    return yourdfpy.Inertial(origin=_origin((0.0, 0.0, z)), mass=mass, inertia=np.zeros((3, 3)))


def three_link_urdf(params: BipedParameters | None = None) -> str:
    """Return the URDF XML of the 3-link biped for ``params`` (defaults: Table I).

    Args:
        params: physical parameters; ``None`` for the defaults.

    Returns:
        The URDF as a string (the shipped file is this string for the defaults).
    """
    p = params if params is not None else BipedParameters()
    r, l = p.leg_length, p.torso_length
    axis = np.array(THREE_LINK_DESCRIPTION.joint_axis)

    def revolute(name: str, parent: str, child: str, z: float, effort: float) -> yourdfpy.Joint:
        lower, upper = _JOINT_RANGE[name]
        return yourdfpy.Joint(
            name=name,
            type="revolute",
            parent=parent,
            child=child,
            origin=_origin((0.0, 0.0, z)),
            axis=axis,
            limit=yourdfpy.Limit(
                effort=effort, velocity=_MAX_JOINT_SPEED, lower=lower, upper=upper
            ),
        )

    def fixed(name: str, parent: str, child: str, z: float) -> yourdfpy.Joint:
        return yourdfpy.Joint(
            name=name, type="fixed", parent=parent, child=child, origin=_origin((0.0, 0.0, z))
        )

    links = [
        yourdfpy.Link(
            name="stance_foot", visuals=[_ball("stance_foot_ball", 0.0, _FOOT_RADIUS, "stance_leg")]
        ),
        yourdfpy.Link(
            name="stance_leg",
            inertial=_point_mass(p.leg_mass, r / 2),
            visuals=[
                _rod(r, _LEG_RADIUS, +1.0, "stance_leg"),
                _ball("stance_leg_mass", r / 2, _LEG_MASS_RADIUS, "stance_leg"),
            ],
        ),
        yourdfpy.Link(
            name="hip",
            inertial=_point_mass(p.hip_mass, 0.0),
            visuals=[_ball("hip_mass", 0.0, _HIP_RADIUS, "hip")],
        ),
        yourdfpy.Link(
            name="swing_leg",
            inertial=_point_mass(p.leg_mass, -r / 2),
            visuals=[
                _rod(r, _LEG_RADIUS, -1.0, "swing_leg"),
                _ball("swing_leg_mass", -r / 2, _LEG_MASS_RADIUS, "swing_leg"),
            ],
        ),
        yourdfpy.Link(
            name="swing_foot", visuals=[_ball("swing_foot_ball", 0.0, _FOOT_RADIUS, "swing_leg")]
        ),
        yourdfpy.Link(name="torso_link", visuals=[_rod(l, _TORSO_RADIUS, -1.0, "torso")]),
        yourdfpy.Link(
            name="torso",
            inertial=_point_mass(p.torso_mass, 0.0),
            visuals=[_ball("torso_mass", 0.0, _TORSO_MASS_RADIUS, "torso")],
        ),
    ]
    joints = [
        revolute("q1", "stance_foot", "stance_leg", 0.0, 0.0),  # unactuated: effort 0
        fixed("hip_fixed", "stance_leg", "hip", r),
        revolute("q2", "stance_leg", "swing_leg", r, p.max_torque),
        fixed("swing_foot_fixed", "swing_leg", "swing_foot", -r),
        revolute("q3", "stance_leg", "torso_link", r, p.max_torque),
        fixed("torso_fixed", "torso_link", "torso", -l),
    ]
    robot = yourdfpy.Robot(name=THREE_LINK_DESCRIPTION.name, links=links, joints=joints)
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
    # yourdfpy builds the element tree; lxml serialises it (pretty, deterministic).
    tree = urdf.write_xml()
    return etree.tostring(tree, pretty_print=True, xml_declaration=True, encoding="UTF-8").decode()


def write_three_link_urdf(path: str | os.PathLike, params: BipedParameters | None = None) -> Path:
    """Write the 3-link URDF for ``params`` to ``path`` atomically (never half-written).

    Args:
        path: destination file; its folder must exist.
        params: physical parameters; ``None`` for the defaults.

    Returns:
        The path written.

    Raises:
        ModelError: when the folder does not exist or is not writable.
    """
    return atomic_write_text(path, three_link_urdf(params), ModelError, "URDF")


def shipped_urdf_path() -> Path:
    """Path of the URDF shipped with the package (``urdf/three_link_biped.urdf``)."""
    return Path(str(resources.files("biped_pin").joinpath("data", SHIPPED_URDF_NAME)))


def read_urdf_text(path: str | os.PathLike) -> str:
    """Read a URDF file, with a :class:`ModelError` that names the problem.

    Raises:
        ModelError: when the file is missing, a folder, unreadable or not UTF-8 text.
    """
    p = Path(path)
    if not p.exists():
        raise ModelError(f"URDF file not found: {p}")
    if not p.is_file():
        raise ModelError(f"URDF path is not a file: {p}")
    try:
        return p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError(f"cannot read URDF file {p}: {exc}") from exc


@dataclass(frozen=True)
class LinkMass:
    """Mass of one URDF link and where it sits in the link frame.

    Attributes:
        mass: link mass [kg].
        position: centre of mass in the link frame, ``[x, y, z]`` [m].
    """

    mass: float
    position: tuple[float, float, float]


@dataclass(frozen=True)
class ParsedURDF:
    """A URDF checked against a :class:`PlanarBipedDescription`.

    Attributes:
        xml: the URDF text, as given to Pinocchio.
        source: where it came from (a path or ``"<string>"``).
        masses: mass and centre of mass of every link with an inertial.
    """

    xml: str
    source: str
    masses: dict[str, LinkMass]


def parse_urdf(
    xml: str, description: PlanarBipedDescription, source: str = "<string>"
) -> ParsedURDF:
    """Check that a URDF text fits ``description`` before Pinocchio sees it.

    Checks: well-formed URDF XML; every joint of the description exists, is ``revolute`` and
    turns about ``description.joint_axis``; every other joint is ``fixed`` (the model is a planar
    chain with exactly the described degrees of freedom); every frame of the description is a link;
    the root link is the stance foot.

    Raises:
        ModelError: naming the first problem found and how to fix it.
    """
    try:
        urdf = yourdfpy.URDF.load(
            io.BytesIO(xml.encode("utf-8")), build_scene_graph=False, load_meshes=False
        )
    except Exception as exc:  # lxml and yourdfpy raise many types; all mean "not a URDF"
        detail = f"{type(exc).__name__}: {exc}"
        raise ModelError(
            f"{source} is not a valid URDF XML document ({detail}); the root element must be "
            "<robot name=...> with <link> and <joint> children"
        ) from exc
    robot = urdf.robot
    if robot is None or not isinstance(getattr(robot, "name", None), str):
        raise ModelError(f"{source}: the root element must be <robot name=...>; this is not a URDF")
    joints = {j.name: j for j in robot.joints}
    links = {link.name: link for link in robot.links}
    for name in description.joint_names:
        if name not in joints:
            raise ModelError(
                f"{source}: joint '{name}' is missing; the {description.name} model needs joints "
                f"{list(description.joint_names)}"
            )
        joint = joints[name]
        if joint.type != "revolute":
            raise ModelError(
                f"{source}: joint '{name}' has type '{joint.type}'; it must be 'revolute' "
                "(a 'continuous' joint would give Pinocchio nq = 2 per joint)"
            )
        axis = np.array(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        axis_norm = np.linalg.norm(axis)
        if axis_norm == 0 or not np.allclose(axis / axis_norm, description.joint_axis, atol=1e-9):
            raise ModelError(
                f"{source}: joint '{name}' turns about axis {axis.tolist()}; it must turn about "
                f"{list(description.joint_axis)} (the sagittal-plane convention of CONVENTIONS.md)"
            )
    extra = [
        j.name for j in robot.joints if j.name not in description.joint_names and j.type != "fixed"
    ]
    if extra:
        raise ModelError(
            f"{source}: joints {extra} are not in the description {list(description.joint_names)}; "
            "make them 'fixed' or add them to the description"
        )
    for frame in description.frames:
        if frame not in links:
            raise ModelError(
                f"{source}: link (frame) '{frame}' is missing; the model needs links "
                f"{list(description.frames)}"
            )
    children = {j.child for j in robot.joints}
    roots = [name for name in links if name not in children]
    if roots != [description.stance_foot_frame]:
        raise ModelError(
            f"{source}: the URDF must be rooted at link '{description.stance_foot_frame}', "
            f"found root(s) {roots}"
        )
    masses = {}
    for name, link in links.items():
        if link.inertial is not None and link.inertial.mass is not None:
            origin = link.inertial.origin if link.inertial.origin is not None else np.eye(4)
            masses[name] = LinkMass(
                mass=float(link.inertial.mass), position=tuple(float(v) for v in origin[:3, 3])
            )
    return ParsedURDF(xml=xml, source=source, masses=masses)
