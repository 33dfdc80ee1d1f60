"""The URDF elements the package reads and writes, with lxml alone.

Reading (:func:`read_robot`) takes what the model needs from an already parsed, cleaned element
tree: the robot's name, each link's ``<inertial>`` and each joint's type, links, ``<origin>``,
``<axis>`` and ``<limit>``, with the URDF specification's defaults (an absent origin is the
identity, an absent axis is x, ``rpy`` is roll-pitch-yaw about fixed axes: R = Rz(yaw) Ry(pitch)
Rx(roll)). Visuals and collisions are not read: Pinocchio reads them for the viewer.

Writing (:func:`link`, :func:`joint`, :func:`serialise`) builds the few elements the package's
own URDFs use (inertials, cylinders, boxes, spheres, materials, limits) in the layout and number
format of yourdfpy's writer, which made the shipped files: they are reproduced byte for byte.

Both were yourdfpy's job, whose dependency ``trimesh[easy]`` brought about 270 MB (embree,
shapely, manifold3d, networkx, httpx, ...) that nothing in the package used; the tests compare
this module against yourdfpy on every URDF they have.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from lxml import etree

from ..exceptions import ModelError

__all__ = [
    "Inertial",
    "Joint",
    "Limit",
    "Link",
    "Robot",
    "URDFSyntaxError",
    "ball",
    "block",
    "inertial",
    "joint",
    "limit",
    "link",
    "read_robot",
    "rod",
    "serialise",
]


class URDFSyntaxError(ModelError):
    """An element or attribute of the URDF is malformed (the caller names the file)."""


class Inertial(NamedTuple):
    """A link's ``<inertial>``: origin (4 x 4), mass [kg] (None: no ``<mass>``), inertia
    (3 x 3 [kg m^2], None: no ``<inertia>``)."""

    origin: np.ndarray | None
    mass: float | None
    inertia: np.ndarray | None


class Limit(NamedTuple):
    """A joint's ``<limit>`` attributes (None where absent)."""

    lower: float | None
    upper: float | None
    effort: float | None
    velocity: float | None


class Link(NamedTuple):
    """A ``<link>``: its name and ``<inertial>`` (None when it has none)."""

    name: str
    inertial: Inertial | None


class Joint(NamedTuple):
    """A ``<joint>``: name, type, parent and child links, origin (4 x 4 or None), axis (3)."""

    name: str
    type: str | None
    parent: str
    child: str
    origin: np.ndarray | None
    axis: np.ndarray
    limit: Limit | None


class Robot(NamedTuple):
    """The ``<robot>``: its name, links and joints in file order."""

    name: str
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]


# ----------------------------------------------------------------------------- reading
def _numbers(text: str, count: int | None, what: str) -> np.ndarray:
    """The numbers of an attribute; ``count`` of them (None: any, the caller checks)."""
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise URDFSyntaxError(f"{what} must be numbers, got {text!r}") from None
    if count is not None and len(values) != count:
        raise URDFSyntaxError(f"{what} must be {count} numbers, got {text!r}")
    return np.array(values)


def _number(element, key: str, default: float | None, what: str) -> float | None:
    text = element.get(key)
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise URDFSyntaxError(f"{what} {key}={text!r} is not a number") from None


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The rotation of a URDF ``rpy``: about the fixed x, then y, then z axes [rad]."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (math.cos, math.sin))
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _origin(element, what: str) -> np.ndarray | None:
    if element is None:
        return None
    T = np.eye(4)
    T[:3, 3] = _numbers(element.get("xyz", "0 0 0"), 3, f"{what} <origin xyz>")
    rpy = _numbers(element.get("rpy", "0 0 0"), 3, f"{what} <origin rpy>")
    if not np.isfinite(rpy).all():  # cos(inf) is a domain error, not a rotation
        raise URDFSyntaxError(f"{what} has <origin rpy={element.get('rpy')!r}>: not finite")
    T[:3, :3] = rpy_matrix(*rpy)
    return T


def _inertial(element, what: str) -> Inertial | None:
    if element is None:
        return None
    mass_element = element.find("mass")
    mass = None if mass_element is None else _number(mass_element, "value", 0.0, f"{what} <mass>")
    inertia = None
    i = element.find("inertia")
    if i is not None:  # the specification's elements; a missing moment is 1, a product 0
        w = f"{what} <inertia>"
        xx, yy, zz = (_number(i, k, 1.0, w) for k in ("ixx", "iyy", "izz"))
        xy, xz, yz = (_number(i, k, 0.0, w) for k in ("ixy", "ixz", "iyz"))
        inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return Inertial(_origin(element.find("origin"), what), mass, inertia)


def _link_of(element, tag: str, joint: str) -> str:
    end = element.find(tag)
    name = None if end is None else end.get("link")
    if name is None:
        raise URDFSyntaxError(f"joint '{joint}' has no <{tag} link=...>")
    return name


def _joint(element) -> Joint:
    name = element.get("name")
    if name is None:
        raise URDFSyntaxError("a <joint> has no name")
    what = f"joint '{name}'"
    axis = element.find("axis")
    lim = element.find("limit")
    return Joint(
        name=name,
        type=element.get("type"),
        parent=_link_of(element, "parent", name),
        child=_link_of(element, "child", name),
        origin=_origin(element.find("origin"), what),
        axis=np.array([1.0, 0.0, 0.0])
        if axis is None
        else _numbers(axis.get("xyz", "1 0 0"), None, f"{what} <axis xyz>"),
        limit=None
        if lim is None
        else Limit(*(_number(lim, k, None, f"{what} <limit>") for k in Limit._fields)),
    )


def read_robot(tree) -> Robot:
    """The robot, links and joints of a parsed URDF element tree (its root ``<robot>``).

    Raises:
        URDFSyntaxError: for a root that is not ``<robot name=...>``, a link or joint without a
            name, or an attribute that is not the numbers it must be.
    """
    if tree.tag != "robot" or tree.get("name") is None:
        raise URDFSyntaxError(
            f"the root element is <{tree.tag}>, not <robot name=...>; a URDF is <robot name=...> "
            "with <link> and <joint> children"
        )
    links = []
    for element in tree.findall("link"):
        name = element.get("name")
        if name is None:
            raise URDFSyntaxError("a <link> has no name")
        links.append(Link(name, _inertial(element.find("inertial"), f"link '{name}': <inertial>")))
    joints = tuple(_joint(element) for element in tree.findall("joint"))
    return Robot(tree.get("name"), tuple(links), joints)


# ----------------------------------------------------------------------------- writing
def _text(values: Sequence[float]) -> str:
    return " ".join(str(float(v)) for v in values)


#: The ``rpy`` of every origin the writers make (translations only), as yourdfpy wrote it.
_NO_ROTATION = "0.0 -0.0 0.0"


def _origin_element(parent, z: float) -> None:
    etree.SubElement(parent, "origin", attrib={"xyz": _text((0.0, 0.0, z)), "rpy": _NO_ROTATION})


def _visual(name: str, z: float, shape: tuple[str, dict], material: str, rgba):
    element = etree.Element("visual", attrib={"name": name})
    geometry = etree.SubElement(element, "geometry")
    etree.SubElement(geometry, shape[0], attrib=shape[1])
    _origin_element(element, z)
    m = etree.SubElement(element, "material", attrib={"name": material})
    etree.SubElement(m, "color", attrib={"rgba": _text(rgba)})
    return element


def rod(name: str, length: float, radius: float, direction: float, material: str, rgba):
    """A cylinder of ``length`` [m] along the link's z axis, from 0 to ``direction * length``."""
    shape = ("cylinder", {"radius": str(float(radius)), "length": str(float(length))})
    return _visual(name, direction * length / 2, shape, material, rgba)


def block(name: str, z: float, size: Sequence[float], material: str, rgba):
    """A box of ``size`` [m] centred at height ``z`` [m] of the link."""
    return _visual(name, z, ("box", {"size": _text(size)}), material, rgba)


def ball(name: str, z: float, radius: float, material: str, rgba):
    """A sphere of ``radius`` [m] centred at height ``z`` [m] of the link."""
    return _visual(name, z, ("sphere", {"radius": str(float(radius))}), material, rgba)


def inertial(mass: float, z: float, iyy: float = 0.0):
    """A planar link's ``<inertial>``: mass [kg] at height ``z`` [m], moment ``iyy`` [kg m^2]
    about the sagittal axis (a point mass has none)."""
    element = etree.Element("inertial")
    _origin_element(element, z)
    etree.SubElement(element, "mass", attrib={"value": str(float(mass))})
    moments = {"ixx": 0.0, "ixy": 0.0, "ixz": 0.0, "iyy": iyy, "iyz": 0.0, "izz": 0.0}
    etree.SubElement(element, "inertia", attrib={k: str(float(v)) for k, v in moments.items()})
    return element


def limit(
    effort: float, velocity: float, lower: float | None = None, upper: float | None = None
) -> dict[str, str]:
    """A ``<limit>``'s attributes: effort [N m], velocity [rad/s], range [rad]."""
    attrib = {"effort": str(float(effort)), "velocity": str(float(velocity))}
    if lower is not None:
        attrib["lower"] = str(float(lower))
    if upper is not None:
        attrib["upper"] = str(float(upper))
    return attrib


def link(name: str, body=None, visuals: Sequence = ()):
    """A ``<link>`` with an optional ``<inertial>`` and its visuals, in that order."""
    element = etree.Element("link", attrib={"name": name})
    if body is not None:
        element.append(body)
    for visual in visuals:
        element.append(visual)
    return element


def joint(name, kind, parent, child, z, axis=None, limits: dict | None = None):
    """A ``<joint>`` at height ``z`` [m] of its parent, about ``axis``, with ``limits``."""
    element = etree.Element("joint", attrib={"name": name, "type": kind})
    etree.SubElement(element, "parent", attrib={"link": parent})
    etree.SubElement(element, "child", attrib={"link": child})
    _origin_element(element, z)
    if axis is not None:
        etree.SubElement(element, "axis", attrib={"xyz": _text(axis)})
    if limits is not None:
        etree.SubElement(element, "limit", attrib=limits)
    return element


def serialise(name: str, links: Sequence, joints: Sequence) -> str:
    """The URDF text of a robot: links, then joints, pretty-printed with an XML declaration."""
    robot = etree.Element("robot", attrib={"name": name})
    for element in (*links, *joints):
        robot.append(element)
    tree = etree.ElementTree(robot)
    return etree.tostring(tree, pretty_print=True, xml_declaration=True, encoding="UTF-8").decode()
