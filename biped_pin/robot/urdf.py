"""Reading a planar biped's URDF and checking it against its robot description.

A URDF is accepted as robots ship it: rooted at any link above both legs (the torso or a
pelvis), ``revolute`` or ``continuous`` joints in any order in the file, ``fixed`` joints
anywhere, no foot frames (the description gives the contact points). Every movable joint must
turn about the world's +y or -y axis at the zero configuration (its axis in its own frame, turned
by the origins' rotations from the root link down); the joint frames may be rotated any way, so
one joint may say ``0 1 0`` and another ``0 -1 0``. The two joints of a left/right pair must turn
about the same world axis.

Mass properties are checked too: every ``<inertial>`` has a ``<mass>`` (finite, >= 0) and an
``<inertia>`` (finite, symmetric, with no negative diagonal entry and a non-negative moment about
the sagittal axis). Planar robots often write ``ixx = izz = 0``: only the moment about the
sagittal axis enters the planar dynamics, so the full matrix need not be positive semidefinite.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from lxml import etree

from .._io import read_text_file
from ..exceptions import ModelError
from .description import RobotDescription
from .urdf_xml import URDFSyntaxError, read_robot

__all__ = [
    "MAX_URDF_LINKS",
    "LinkInertial",
    "URDFInfo",
    "URDFJoint",
    "check_urdf",
    "mesh_files",
    "parse_urdf",
    "read_urdf_text",
]

#: Joint types that become degrees of freedom.
MOVABLE_TYPES = ("revolute", "continuous")
_AXIS_TOLERANCE = 1e-9  # how far from exactly +-y a joint's world axis may be (unit vector)
_MAX_LENGTH = 100.0  # m: no origin of a biped's URDF is farther than this from its parent's
_SYMMETRY_TOLERANCE = 1e-9  # relative: an inertia matrix must be symmetric to this
#: Most links (and joints) a planar biped's URDF may hold: checked before any parser builds a
#: model (a chain of thousands of fixed links ended the process inside Pinocchio's parser).
MAX_URDF_LINKS = 100

#: Names Pinocchio or the package give their own joints and frames.
RESERVED_NAMES = ("universe",)
#: Prefix of the package's own joint and frames in the Pinocchio model.
RESERVED_PREFIX = "biped_pin/"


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
    return read_text_file(p, "URDF file", ModelError)


@dataclass(frozen=True)
class LinkInertial:
    """Mass properties of one URDF link, as written in the file.

    Attributes:
        mass: link mass [kg].
        position: centre of mass in the link frame, ``[x, y, z]`` [m].
        inertia: rotational inertia about the centre of mass (3 x 3, in the inertial frame)
            [kg m^2], as nested tuples.
        rotation: orientation of the inertial frame in the link frame (3 x 3), as nested tuples.
    """

    mass: float
    position: tuple[float, float, float]
    inertia: tuple[tuple[float, ...], ...]
    rotation: tuple[tuple[float, ...], ...] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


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
        gear_ratios: the ``mechanicalReduction`` of each joint's ``<transmission>`` [-].
    """

    xml: str
    source: str
    robot_name: str
    root: str
    joints: dict[str, URDFJoint]
    inertials: dict[str, LinkInertial]
    links: tuple[str, ...]
    gear_ratios: dict[str, float] = field(default_factory=dict)

    @property
    def movable_joints(self) -> tuple[str, ...]:
        """Names of the joints that are degrees of freedom."""
        return tuple(n for n, j in self.joints.items() if j.type in MOVABLE_TYPES)

    def link_rotations(self) -> dict[str, np.ndarray]:
        """Orientation (3 x 3) of every link in the root link's frame at zero joint angles: the
        product of the joints' origin rotations from the root down."""
        out = {self.root: np.eye(3)}
        by_parent: dict[str, list[URDFJoint]] = {}
        for j in self.joints.values():
            by_parent.setdefault(j.parent, []).append(j)
        todo = [self.root]
        while todo:
            link = todo.pop()
            for j in by_parent.get(link, []):
                out[j.child] = out[link] @ np.array(j.origin, dtype=float)[:3, :3]
                todo.append(j.child)
        return out

    def world_axis(self, joint: str) -> np.ndarray:
        """A joint's rotation axis in the root link's frame at zero joint angles (unit vector)."""
        j = self.joints[joint]
        frame = self.link_rotations()[j.parent] @ np.array(j.origin, dtype=float)[:3, :3]
        return frame @ np.array(j.axis, dtype=float)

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


def _placement(origin: object, source: str, where: str) -> np.ndarray:
    """A URDF origin (4 x 4, identity when absent), finite and within _MAX_LENGTH."""
    T = np.eye(4) if origin is None else np.asarray(origin, dtype=float)
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise ModelError(f"{source}: {where} has an <origin> that is not finite numbers")
    distance = math.hypot(*T[:3, 3])
    if distance > _MAX_LENGTH:
        raise ModelError(
            f"{source}: {where} has an <origin> {distance:.3g} m away; a biped's parts are "
            f"within {_MAX_LENGTH:g} m of each other (metres, not millimetres?)"
        )
    return T


def _axis(axis: object, source: str, joint: str) -> tuple[float, float, float]:
    """The unit axis of a joint (URDF default: x), three finite numbers not all zero."""
    try:
        a = np.array((1.0, 0.0, 0.0) if axis is None else axis, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{source}: joint '{joint}' has an <axis> that is not numbers") from exc
    if a.shape != (3,) or not np.isfinite(a).all():
        raise ModelError(
            f"{source}: joint '{joint}' has <axis xyz=\"{' '.join(str(v) for v in a.ravel())}\">; "
            "it must be three finite numbers"
        )
    norm = float(np.linalg.norm(a))
    if norm == 0.0:
        raise ModelError(f"{source}: joint '{joint}' has a zero axis")
    return tuple(float(v) for v in a / norm)


def _limit(limit: object, key: str, source: str, joint: str) -> float | None:
    value = None if limit is None else getattr(limit, key, None)
    if value is None:
        return None
    try:
        val = float(value)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{source}: joint '{joint}' has a <limit> {key} {value!r}") from exc
    if math.isnan(val):
        raise ModelError(f"{source}: joint '{joint}' has a <limit> {key} that is not a number")
    return val


def _inertial(inertial: object, source: str, link: str) -> LinkInertial:
    """A link's mass properties, checked (see the module's docstring)."""
    where = f"link '{link}': <inertial>"
    if inertial.mass is None:
        raise ModelError(f"{source}: {where} has no <mass value=...>")
    if inertial.inertia is None:
        raise ModelError(f"{source}: {where} has no <inertia ixx=... izz=...>")
    try:
        mass = float(inertial.mass)
        inertia = np.asarray(inertial.inertia, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{source}: {where} has a mass or inertia that is not numbers") from exc
    if not (math.isfinite(mass) and mass >= 0.0):
        raise ModelError(f"{source}: {where} has mass {mass!r}; it must be finite and >= 0 kg")
    if inertia.shape != (3, 3) or not np.isfinite(inertia).all():
        raise ModelError(f"{source}: {where} has an inertia that is not finite numbers")
    scale = float(np.abs(inertia).max())
    if not np.abs(inertia - inertia.T).max() <= _SYMMETRY_TOLERANCE * scale:
        raise ModelError(f"{source}: {where} has an inertia matrix that is not symmetric")
    if not (np.diag(inertia) >= 0.0).all():
        raise ModelError(
            f"{source}: {where} has a negative moment of inertia (ixx, iyy, izz = "
            f"{np.diag(inertia).tolist()}); they must be >= 0 kg m^2"
        )
    origin = _placement(inertial.origin, source, where)
    return LinkInertial(
        mass=mass,
        position=tuple(float(v) for v in origin[:3, 3]),
        inertia=_tuple2(inertia),
        rotation=_tuple2(origin[:3, :3]),
    )


def parse_urdf(xml: str, source: str = "<string>") -> URDFInfo:
    """Parse URDF text into its structure, with a clear error for anything that is not a URDF.

    Raises:
        ModelError: for text that is not URDF XML, a robot without a name or links, links that
            do not form one tree, reserved or repeated names, an axis that is not three numbers,
            origins that are not finite or farther than 100 m, or bad mass properties (see the
            module's docstring).
    """
    if not isinstance(xml, str):
        raise ModelError(f"{source}: URDF text must be a string, got {type(xml).__name__}")
    # lxml, with no size limits (a valid URDF may carry megabytes of comments) and no entity
    # expansion or network access; the elements are then read from the cleaned tree.
    parser = etree.XMLParser(
        huge_tree=True, remove_comments=True, resolve_entities=False, no_network=True
    )
    try:
        tree = etree.fromstring(xml.encode("utf-8"), parser)
    except etree.XMLSyntaxError as exc:
        raise ModelError(
            f"{source} is not a valid URDF XML document (XMLSyntaxError: {exc}); the root "
            "element must be <robot name=...> with <link> and <joint> children"
        ) from exc
    for kind in ("link", "joint"):
        count = sum(1 for child in tree if child.tag == kind)
        if count > MAX_URDF_LINKS:
            raise ModelError(
                f"{source}: {count} <{kind}> elements; a planar biped's URDF holds at most "
                f"{MAX_URDF_LINKS} (merge fixed links into their parents)"
            )
    try:
        robot = read_robot(tree)
    except URDFSyntaxError as exc:
        raise ModelError(f"{source} is not a valid URDF XML document: {exc}") from exc
    links = tuple(link.name for link in robot.links)
    if not links:
        raise ModelError(f"{source}: the URDF has no <link>")
    for kind, names in (("link", links), ("joint", [j.name for j in robot.joints])):
        for name in names:
            if name in RESERVED_NAMES or str(name).startswith(RESERVED_PREFIX):
                raise ModelError(
                    f"{source}: {kind} name '{name}' is reserved (Pinocchio's 'universe' and "
                    f"the package's '{RESERVED_PREFIX}...' frames); rename the {kind}"
                )
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ModelError(f"{source}: {kind} names {dup} appear more than once")
    joints = {}
    for j in robot.joints:
        joints[j.name] = URDFJoint(
            name=j.name,
            type=j.type,
            parent=j.parent,
            child=j.child,
            origin=_tuple2(_placement(j.origin, source, f"joint '{j.name}'")),
            axis=_axis(j.axis, source, j.name),
            lower=_limit(j.limit, "lower", source, j.name),
            upper=_limit(j.limit, "upper", source, j.name),
            effort=_limit(j.limit, "effort", source, j.name),
            velocity=_limit(j.limit, "velocity", source, j.name),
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
    reached, todo = {roots[0]}, [roots[0]]
    while todo:
        link = todo.pop()
        for j in joints.values():
            if j.parent == link and j.child not in reached:
                reached.add(j.child)
                todo.append(j.child)
    if len(reached) != len(links):
        raise ModelError(
            f"{source}: the links must form one tree with one root link; links "
            f"{sorted(set(links) - reached)} are not below the root '{roots[0]}' (a loop?)"
        )
    inertials = {}
    for link in robot.links:
        if link.inertial is not None:
            inertials[link.name] = _inertial(link.inertial, source, link.name)
    return URDFInfo(
        xml=xml,
        source=source,
        robot_name=robot.name,
        root=roots[0],
        joints=joints,
        inertials=inertials,
        links=links,
        gear_ratios=_gear_ratios(tree, joints, source),
    )


def _gear_ratios(tree, joints: dict, source: str) -> dict[str, float]:
    """The ``mechanicalReduction`` of every ``<transmission>`` by joint (ROS's format: in the
    ``<actuator>``, or directly in the transmission as older files have it)."""
    out: dict[str, float] = {}
    for t in tree.iter("transmission"):
        text = t.findtext("actuator/mechanicalReduction") or t.findtext("mechanicalReduction")
        if text is None:
            continue
        try:
            value = float(text)
        except ValueError:
            raise ModelError(
                f"{source}: transmission '{t.get('name')}': mechanicalReduction {text!r} is not "
                "a number"
            ) from None
        if not (math.isfinite(value) and value > 0):
            raise ModelError(
                f"{source}: transmission '{t.get('name')}': mechanicalReduction must be > 0, got "
                f"{value:g}"
            )
        for j in t.iter("joint"):
            name = j.get("name")
            if name in joints:
                out[name] = value
    return out


def _axis_name(sign: float) -> str:
    return "+y" if sign > 0 else "-y"


def check_urdf(info: URDFInfo, description: RobotDescription) -> dict[str, float]:
    """Check that a parsed URDF fits its description; return each joint's world axis sign.

    Checks: every joint of the description exists and is ``revolute`` or ``continuous``; every
    other joint is ``fixed``; every movable joint turns about the world's +y or -y axis at the
    zero configuration (its axis turned by the joint origins' rotations from the root link), and
    the two joints of each left/right pair about the same one; the feet and the torso are links,
    the torso link has an ``<inertial>`` (its centre of mass is the torso point); each foot hangs
    below its own leg's joints (so the root link is above both legs); every link's moment of
    inertia about the sagittal axis is >= 0.

    Returns:
        ``{joint name: +1.0 or -1.0}``, the sign of each description joint's world axis along y,
        in the description's joint order.

    Raises:
        ModelError: naming the description field or URDF joint that is wrong.
    """
    src = info.source
    d = description
    # A wrong description field is the description file's error; the URDF is what it refers to.
    named = str(getattr(d, "source", "") or "")
    dsrc = named if named and not named.startswith("<") else src  # "<RobotDescription>": Python
    fields = [(f"legs[{i}].joints", j) for i, leg in enumerate(d.legs) for j in leg.joints]
    fields += [("other_joints", j) for j in d.other_joints]
    for where, name in fields:
        if name not in info.joints:
            raise ModelError(
                f"{dsrc}: description field '{where}': joint '{name}' is not in the URDF "
                f"{src}; its movable joints are {sorted(info.movable_joints)}"
            )
        joint = info.joints[name]
        if joint.type not in MOVABLE_TYPES:
            raise ModelError(
                f"{dsrc}: description field '{where}': joint '{name}' has type '{joint.type}' "
                f"in the URDF {src}; it must be 'revolute' or 'continuous'"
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
    rotations = info.link_rotations()
    signs = {}
    for name in d.joint_names:
        joint = info.joints[name]
        world = rotations[joint.parent] @ np.array(joint.origin)[:3, :3] @ np.array(joint.axis)
        sign = 1.0 if world[1] > 0 else -1.0
        off = float(np.abs(world - (0.0, sign, 0.0)).max())
        if not off <= _AXIS_TOLERANCE:
            hint = "; write the rpy angles to full precision" if off < 1e-3 else ""
            shown = (np.round(world, 12) + 0.0).tolist()  # + 0.0: no "-0.0"
            raise ModelError(
                f"{src}: joint '{name}' turns about axis {shown} in the "
                f"world frame (axis {list(joint.axis)} in its own frame, turned by the joint "
                "origins' rpy from the root link); every joint of a planar biped must turn about "
                f"the world's +y or -y (the sagittal plane is y = 0; off by {off:.2g}{hint})"
            )
        signs[name] = sign
    for a, b in zip(*(leg.joints for leg in d.legs), strict=True):
        if signs[a] != signs[b]:
            raise ModelError(
                f"{src}: joints '{a}' and '{b}' (a left/right pair of the description) turn "
                f"about different axes in the world frame ({_axis_name(signs[a])} and "
                f"{_axis_name(signs[b])}); the leg swap needs mirrored joints to turn the same way"
            )
    for field_name, link in [("torso", d.torso)] + [
        (f"legs[{i}].foot.link", leg.foot.link) for i, leg in enumerate(d.legs)
    ]:
        if link not in info.links:
            raise ModelError(
                f"{dsrc}: description field '{field_name}': link '{link}' is not in the URDF "
                f"{src}; its links are {sorted(info.links)}"
            )
    if d.torso not in info.inertials:
        raise ModelError(
            f"{dsrc}: description field 'torso': link '{d.torso}' has no <inertial> in {src}; "
            "the torso "
            "point is the torso link's centre of mass, so name the link that carries the "
            "torso's mass"
        )
    for i, leg in enumerate(d.legs):
        chain = [j for j in info.chain(leg.foot.link) if j in d.joint_names]
        if list(leg.joints) != [j for j in chain if j in leg.joints] or not set(
            leg.joints
        ).issubset(chain):
            raise ModelError(
                f"{src}: description field 'legs[{i}]': the foot link '{leg.foot.link}' hangs "
                f"below joints {chain}, which must contain the leg's joints {list(leg.joints)} "
                "in order from the hip (the root link must be above both legs)"
            )
    for link, inertial in info.inertials.items():
        # The planar dynamics use one moment of inertia: about the sagittal axis (world y).
        axis = (rotations[link] @ np.array(inertial.rotation)).T[:, 1]
        inertia = np.array(inertial.inertia)
        moment = float(axis @ inertia @ axis)
        if not moment >= -_SYMMETRY_TOLERANCE * float(np.abs(inertia).max()):
            raise ModelError(
                f"{src}: link '{link}': <inertial> has a negative moment of inertia about the "
                f"sagittal axis ({moment:.6g} kg m^2)"
            )
    return signs


def mesh_files(xml: str, folder: str | os.PathLike | None, source: str = "<string>") -> list[Path]:
    """The mesh files a URDF's geometry names, each resolved inside ``folder`` (the URDF's).

    A mesh given by a relative path is taken relative to ``folder``; an absolute path or a
    ``file://`` URL must lie inside it too. Anything else is refused: a page that replays a
    stranger's URDF embeds every mesh it names, and a path outside the URDF's folder would
    carry a file from elsewhere on the machine into the page.

    Raises:
        ModelError: for a mesh outside ``folder``, a ``package://`` or other URL, or a mesh
            of a URDF given as text (no folder).
    """
    parser = etree.XMLParser(huge_tree=True, resolve_entities=False, no_network=True)
    try:
        tree = etree.fromstring(xml.encode("utf-8"), parser)
    except etree.XMLSyntaxError as exc:
        raise ModelError(f"{source} is not a valid URDF XML document: {exc}") from exc
    names = [m.get("filename", "") for m in tree.iter("mesh")]
    if not names:
        return []
    if folder is None:
        raise ModelError(
            f"{source}: the URDF names meshes ({names[0]!r}) but has no folder to find them in"
        )
    root = Path(folder).resolve()
    out = []
    for name in names:
        text = name[len("file://") :] if name.startswith("file://") else name
        if "://" in text:
            raise ModelError(
                f"{source}: mesh {name!r}: only paths inside the URDF's folder {root} are read "
                "(give the mesh relative to the URDF)"
            )
        path = (root / text).resolve()  # an absolute text stays absolute
        if root != path and root not in path.parents:
            raise ModelError(
                f"{source}: mesh {name!r} lies outside the URDF's folder {root}; meshes are "
                "read from inside it only (a replay page embeds every mesh it names)"
            )
        out.append(path)
    return out
