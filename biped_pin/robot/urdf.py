"""Reading a planar biped's URDF and checking it against its robot description.

A URDF is accepted as robots ship it: rooted at any link (the torso or a pelvis), ``revolute``
or ``continuous`` joints in any order in the file, all turning about one sagittal axis (+y or
-y), ``fixed`` joints anywhere, no foot frames (the description gives the contact points).
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy

from ..exceptions import ModelError
from .description import RobotDescription

__all__ = ["LinkInertial", "URDFInfo", "URDFJoint", "check_urdf", "parse_urdf", "read_urdf_text"]

#: Joint types that become degrees of freedom.
MOVABLE_TYPES = ("revolute", "continuous")
_AXIS_TOLERANCE = 1e-9  # how far from exactly +-y a joint axis may be (unit vector)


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
class LinkInertial:
    """Mass properties of one URDF link, as written in the file.

    Attributes:
        mass: link mass [kg].
        position: centre of mass in the link frame, ``[x, y, z]`` [m].
        inertia: rotational inertia about the centre of mass (3 x 3, in the inertial frame)
            [kg m^2], as nested tuples.
    """

    mass: float
    position: tuple[float, float, float]
    inertia: tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class URDFJoint:
    """One joint of the URDF.

    Attributes:
        name: joint name.
        type: URDF type (``revolute``, ``continuous``, ``fixed``, ...).
        parent: parent link.
        child: child link.
        origin: 4 x 4 placement of the joint frame in the parent link, as nested tuples [m].
        axis: rotation axis in the joint frame (unit vector).
        lower: lower position limit [rad] (None when the URDF gives none).
        upper: upper position limit [rad] (None when the URDF gives none).
        effort: effort limit [N m] (None when the URDF gives none).
        velocity: velocity limit [rad/s] (None when the URDF gives none).
    """

    name: str
    type: str
    parent: str
    child: str
    origin: tuple[tuple[float, ...], ...]
    axis: tuple[float, float, float]
    lower: float | None
    upper: float | None
    effort: float | None
    velocity: float | None


@dataclass(frozen=True)
class URDFInfo:
    """A parsed URDF: its text and the structure the model needs.

    Attributes:
        xml: the URDF text, as given to Pinocchio.
        source: where it came from (a path or a placeholder such as ``"<string>"``).
        robot_name: the ``<robot name=...>``.
        root: the root link.
        joints: every joint by name.
        inertials: mass properties of every link that has them, by link name.
        links: every link name.
    """

    xml: str
    source: str
    robot_name: str
    root: str
    joints: dict[str, URDFJoint]
    inertials: dict[str, LinkInertial]
    links: tuple[str, ...]

    @property
    def movable_joints(self) -> tuple[str, ...]:
        """Names of the joints that are degrees of freedom."""
        return tuple(n for n, j in self.joints.items() if j.type in MOVABLE_TYPES)

    def chain(self, link: str) -> list[str]:
        """Joint names from the root down to ``link``."""
        by_child = {j.child: j for j in self.joints.values()}
        out = []
        while link in by_child:
            joint = by_child[link]
            out.append(joint.name)
            link = joint.parent
        return out[::-1]


def _tuple2(m: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(v) for v in row) for row in np.asarray(m, dtype=float))


def parse_urdf(xml: str, source: str = "<string>") -> URDFInfo:
    """Parse URDF text into its structure, with a clear error for anything that is not a URDF.

    Raises:
        ModelError: for text that is not URDF XML, a robot without a name or links, or links
            that do not form one tree.
    """
    if not isinstance(xml, str):
        raise ModelError(f"{source}: URDF text must be a string, got {type(xml).__name__}")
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
    links = tuple(link.name for link in robot.links)
    if not links:
        raise ModelError(f"{source}: the URDF has no <link>")
    joints = {}
    for j in robot.joints:
        axis = np.array(j.axis if j.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        norm = float(np.linalg.norm(axis))
        if norm == 0.0:
            raise ModelError(f"{source}: joint '{j.name}' has a zero axis")
        lim = j.limit
        joints[j.name] = URDFJoint(
            name=j.name,
            type=j.type,
            parent=j.parent,
            child=j.child,
            origin=_tuple2(j.origin if j.origin is not None else np.eye(4)),
            axis=tuple(float(v) for v in axis / norm),
            lower=None if lim is None or lim.lower is None else float(lim.lower),
            upper=None if lim is None or lim.upper is None else float(lim.upper),
            effort=None if lim is None or lim.effort is None else float(lim.effort),
            velocity=None if lim is None or lim.velocity is None else float(lim.velocity),
        )
    for j in joints.values():
        for end in (j.parent, j.child):
            if end not in links:
                raise ModelError(f"{source}: joint '{j.name}' refers to a missing link '{end}'")
    children = [j.child for j in joints.values()]
    roots = [name for name in links if name not in children]
    if len(roots) != 1 or len(set(children)) != len(children):
        raise ModelError(
            f"{source}: the links must form one tree with one root link, found roots {roots}"
        )
    inertials = {}
    for link in robot.links:
        inertial = link.inertial
        if inertial is not None and inertial.mass is not None:
            origin = inertial.origin if inertial.origin is not None else np.eye(4)
            inertia = inertial.inertia if inertial.inertia is not None else np.zeros((3, 3))
            inertials[link.name] = LinkInertial(
                mass=float(inertial.mass),
                position=tuple(float(v) for v in origin[:3, 3]),
                inertia=_tuple2(inertia),
            )
    return URDFInfo(
        xml=xml,
        source=source,
        robot_name=robot.name,
        root=roots[0],
        joints=joints,
        inertials=inertials,
        links=links,
    )


def check_urdf(info: URDFInfo, description: RobotDescription) -> float:
    """Check that a parsed URDF fits its description; return the sagittal axis sign.

    Checks: every joint of the description exists and is ``revolute`` or ``continuous``; every
    other joint is ``fixed``; all movable joints turn about the same axis, +y or -y; the feet
    and the torso are links; each foot hangs below its own leg's joints.

    Returns:
        +1.0 when the joints turn about +y, -1.0 for -y.

    Raises:
        ModelError: naming the description field or URDF joint that is wrong.
    """
    src = info.source
    d = description
    fields = [(f"legs[{i}].joints", j) for i, leg in enumerate(d.legs) for j in leg.joints]
    fields += [("other_joints", j) for j in d.other_joints]
    for where, name in fields:
        if name not in info.joints:
            raise ModelError(
                f"{src}: description field '{where}': joint '{name}' is not in the URDF; its "
                f"movable joints are {sorted(info.movable_joints)}"
            )
        joint = info.joints[name]
        if joint.type not in MOVABLE_TYPES:
            raise ModelError(
                f"{src}: description field '{where}': joint '{name}' has type '{joint.type}'; "
                "it must be 'revolute' or 'continuous'"
            )
    extra = [j for j in info.movable_joints if j not in d.joint_names]
    if extra:
        raise ModelError(
            f"{src}: movable joints {extra} are in no leg of the description; add them to "
            "'legs' or 'other_joints', or make them 'fixed'"
        )
    bad = [j.name for j in info.joints.values() if j.type not in (*MOVABLE_TYPES, "fixed")]
    if bad:
        raise ModelError(
            f"{src}: joints {bad} are neither revolute, continuous nor fixed; a planar biped "
            "has only sagittal rotations"
        )
    signs = {}
    for name in d.joint_names:
        axis = np.array(info.joints[name].axis)
        for sign in (1.0, -1.0):
            if np.allclose(axis, (0.0, sign, 0.0), atol=_AXIS_TOLERANCE):
                signs[name] = sign
        if name not in signs:
            raise ModelError(
                f"{src}: joint '{name}' turns about axis {axis.tolist()}; every joint of a "
                "planar biped must turn about +y or -y (the sagittal plane is y = 0)"
            )
    if len(set(signs.values())) != 1:
        raise ModelError(
            f"{src}: joints turn about different axes {signs}; all must turn about +y or all "
            "about -y"
        )
    for field_name, link in [("torso", d.torso)] + [
        (f"legs[{i}].foot.link", leg.foot.link) for i, leg in enumerate(d.legs)
    ]:
        if link not in info.links:
            raise ModelError(
                f"{src}: description field '{field_name}': link '{link}' is not in the URDF; "
                f"its links are {sorted(info.links)}"
            )
    for i, leg in enumerate(d.legs):
        chain = [j for j in info.chain(leg.foot.link) if j in d.joint_names]
        if list(leg.joints) != [j for j in chain if j in leg.joints] or not set(
            leg.joints
        ).issubset(chain):
            raise ModelError(
                f"{src}: description field 'legs[{i}]': the foot link '{leg.foot.link}' hangs "
                f"below joints {chain}, which must contain the leg's joints {list(leg.joints)} "
                "in order from the hip"
            )
    return next(iter(signs.values()))
