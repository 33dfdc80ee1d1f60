"""What differs between the two legs of a URDF, link by link, for the mirror check's error.

The leg swap at impact needs the two legs to be mirror images of each other. The model checks
that on what matters, the floating dynamics (:class:`~biped_pin.robot.model.PlanarBiped`);
when that check fails, :func:`leg_differences` says *where*: which left/right pair of links or
joints differs, in which property, with both values and their units. Only the planar properties
are compared (those the sagittal dynamics see), in the two links' own frames when those differ
at most by a turn about the sagittal axis (a turn is reported once, at the joint origin that
makes it), else in the root link's frame at the zero configuration. Legs placed differently but
equivalently (a hip at y = +0.1 m and one at y = -0.1 m, another ``ixx``) are not reported:

- a link's mass [kg], centre of mass (x and z) [m] and moment of inertia about the sagittal
  axis [kg m^2] (the ``iyy`` of an unrotated ``<inertial>``);
- a joint's origin (x and z) [m] and the turn of its origin about the sagittal axis [rad] (the
  legs' zero postures);
- the foot points (x and z) [m].

:func:`limit_differences` compares the joint limits the model uses (the description's where it
gives them, else the URDF's): the leg swap puts either leg in the first leg's slots, so mirrored
joints need the same limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .description import RobotDescription
from .urdf import LinkInertial, URDFInfo

__all__ = ["LegDifference", "leg_differences", "limit_differences"]

#: Coordinates of the sagittal plane in the root link's frame (x forward, z up; y is the axis).
_PLANE = [0, 2]
#: The URDF's joint limits, each with its unit.
_LIMIT_UNITS = {"lower": "rad", "upper": "rad", "effort": "N m", "velocity": "rad/s"}
#: A link without an ``<inertial>``.
_MASSLESS = LinkInertial(0.0, (0.0, 0.0, 0.0), ((0.0,) * 3,) * 3)


@dataclass(frozen=True)
class LegDifference:
    """One property in which the two legs differ.

    Attributes:
        kind: ``"link"``, ``"joint"``, ``"foot"`` (the foot point of a leg) or ``"structure"``
            (the legs' shapes cannot be paired; ``prop`` says how, the rest is empty).
        names: the left/right pair (the first leg's, then the second leg's), e.g.
            ``("right_shin", "left_shin")``.
        prop: the property, in words (``"mass"``, ``"centre of mass"``, ...).
        values: the property of each, as text with its unit.
        relative: the size of the difference, relative to the larger value (or to 1 when
            that is smaller, as the model's check); inf for a limit or a shape that differs.
    """

    kind: str
    names: tuple[str, str]
    prop: str
    values: tuple[str, str]
    relative: float

    def describe(self) -> str:
        """One clause: ``link 'right_shin' has mass 3.5 kg, its mirror 'left_shin' 3.2 kg``."""
        if self.kind == "structure":
            return self.prop
        a, b = self.names
        return (
            f"{self.kind} '{a}' has {self.prop} {self.values[0]}, its mirror '{b}' {self.values[1]}"
        )


#: Significant digits tried in turn, until the two values of a pair read differently.
_DIGITS = (6, 9, 12, 17)


def _number(value: float, digits: int = _DIGITS[0]) -> str:
    return f"{float(value) + 0.0:.{digits}g}"  # + 0.0: no "-0"


def _text(value: object, digits: int) -> str:
    """A number, or a vector as ``(x, y, z)``."""
    array = np.asarray(value, float)
    if array.ndim == 0:
        return _number(array, digits)
    return "(" + ", ".join(_number(v, digits) for v in array) + ")"


def _texts(values: tuple[object, object], unit: str) -> tuple[str, str]:
    """Both values with their unit, with the fewest digits (from 6) that tell them apart."""
    for digits in _DIGITS:
        a, b = (_text(v, digits) for v in values)
        if a != b:
            break
    return f"{a} {unit}", f"{b} {unit}"


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    """``max |a - b|`` relative to the larger entry (at least 1, as the model's check)."""
    a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
    scale = max(1.0, float(np.abs(a).max(initial=0.0)), float(np.abs(b).max(initial=0.0)))
    gap = float(np.abs(a - b).max(initial=0.0))
    return gap / scale if math.isfinite(gap) else math.inf


def _pitch(rotation: np.ndarray) -> float | None:
    """The angle [rad] of a rotation about the sagittal (y) axis, None when it is not one."""
    if not abs(rotation[1, 1] - 1.0) <= 1e-9:
        return None
    return math.atan2(rotation[0, 2], rotation[2, 2])


class _Pairing:
    """The left/right pairs of the two legs' joints, from the hips down (each joint's child
    link is paired with the mirror joint's)."""

    def __init__(self, info: URDFInfo, description: RobotDescription) -> None:
        self.info = info
        self.d = description
        self.joints: list[tuple[str, str]] = []  # hip down: a joint before the joints below
        self.structure: list[str] = []  # shapes that cannot be paired, in words
        self._children: dict[str, list[str]] = {}
        for j in info.joints.values():  # in the file's order
            self._children.setdefault(j.parent, []).append(j.name)
        self._pair_hips()

    @property
    def links(self) -> list[tuple[str, str]]:
        """The paired links (the child links of the paired joints)."""
        j = self.info.joints
        return [(j[a].child, j[b].child) for a, b in self.joints]

    def _pair_hips(self) -> None:
        info, legs = self.info, self.d.legs
        first = [legs[0].joints[0], legs[1].joints[0]]
        chains = [info.chain(info.joints[j].child) for j in first]
        common = 0  # the joints both legs hang from (a pelvis below the torso)
        while common < min(map(len, chains)) and chains[0][common] == chains[1][common]:
            common += 1
        own = [c[common:] for c in chains]
        if len(own[0]) != len(own[1]):
            self.structure.append(
                f"leg '{legs[0].name}' hangs from the root by joints {own[0]}, leg "
                f"'{legs[1].name}' by {own[1]}"
            )
            return
        self.joints.extend(zip(*own, strict=True))
        self._pair_below(info.joints[first[0]].child, info.joints[first[1]].child)

    def _pair_below(self, la: str, lb: str) -> None:
        """Pair the joints hanging from the paired links ``la`` and ``lb`` (mirrored joints by
        the description, fixed ones in the file's order), and so on down."""
        kids = [self._children.get(la, []), self._children.get(lb, [])]
        fixed = [[j for j in k if j not in self.d.joint_names] for k in kids]
        moving = [[j for j in k if j in self.d.joint_names] for k in kids]
        mirrored = sorted(self.d.mirrored_joint(j) for j in moving[0])
        if len(fixed[0]) != len(fixed[1]) or mirrored != sorted(moving[1]):
            self.structure.append(
                f"link '{la}' carries joints {kids[0]}, its mirror '{lb}' carries {kids[1]}"
            )
            return
        pairs = [(a, self.d.mirrored_joint(a)) for a in moving[0]]
        pairs += list(zip(*fixed, strict=True))
        for a, b in pairs:
            self.joints.append((a, b))
            self._pair_below(self.info.joints[a].child, self.info.joints[b].child)


class _Frames:
    """Where a pair's properties are compared: in the two links' own frames when those differ
    at most by a turn about the sagittal axis (a turn of a joint origin higher up, which is
    reported there, once), else both in the root link's frame at the zero configuration (a
    frame flipped about another axis, which the dynamics do not see)."""

    def __init__(self, info: URDFInfo) -> None:
        self.rotations = info.link_rotations()

    def pair(self, a: str, b: str) -> tuple[np.ndarray, np.ndarray]:
        ra, rb = self.rotations[a], self.rotations[b]
        if _pitch(ra.T @ rb) is not None:
            return np.eye(3), np.eye(3)
        return ra, rb


def leg_differences(
    info: URDFInfo, description: RobotDescription, tolerance: float
) -> list[LegDifference]:
    """Every planar property in which the two legs differ by more than ``tolerance`` (relative),
    from the hip down: a joint, then its child link, then the joints below.

    Args:
        info: the parsed URDF (checked against the description by
            :func:`~biped_pin.robot.urdf.check_urdf`).
        description: the robot's description (its legs, feet and mirror).
        tolerance: relative tolerance, as the description's ``mirror_tolerance``.

    Returns:
        The differences found; a shape that cannot be paired (a leg with a fixed link more than
        the other) is one entry of kind ``"structure"``.
    """
    pairing = _Pairing(info, description)
    frames = _Frames(info)
    found: list[LegDifference] = [
        LegDifference("structure", ("", ""), text, ("", ""), math.inf) for text in pairing.structure
    ]

    def compare(
        kind: str,
        names: tuple[str, str],
        prop: str,
        values: tuple[object, object],
        shown: tuple[object, object],
        unit: str,
    ) -> None:
        """Record the pair when ``values`` (compared) differ; ``shown``: as the files say."""
        relative = _relative(*values)
        if not relative <= tolerance:
            found.append(LegDifference(kind, names, prop, _texts(shown, unit), relative))

    def inertial(link: str) -> LinkInertial:
        return info.inertials.get(link, _MASSLESS)

    def moment(link: str, frame: np.ndarray) -> float:
        i = inertial(link)
        axis = (frame @ np.asarray(i.rotation, float)).T[:, 1]
        return float(axis @ np.asarray(i.inertia, float) @ axis)

    def link_properties(a: str, b: str) -> None:
        fa, fb = frames.pair(a, b)
        names = (a, b)
        ia, ib = inertial(a), inertial(b)
        masses = (ia.mass, ib.mass)
        compare("link", names, "mass", masses, masses, "kg")
        compare(
            "link",
            names,
            "centre of mass (<inertial> origin xyz)",
            ((fa @ ia.position)[_PLANE], (fb @ ib.position)[_PLANE]),
            (ia.position, ib.position),
            "m",
        )
        moments = (moment(a, fa), moment(b, fb))
        compare(
            "link",
            names,
            "moment of inertia about the sagittal axis (iyy)",
            moments,
            moments,
            "kg m^2",
        )

    def joint_properties(a: str, b: str) -> None:
        ja, jb = info.joints[a], info.joints[b]
        fa, fb = frames.pair(ja.parent, jb.parent)
        names = (a, b)
        oa, ob = np.asarray(ja.origin, float), np.asarray(jb.origin, float)
        compare(
            "joint",
            names,
            "origin xyz",
            ((fa @ oa[:3, 3])[_PLANE], (fb @ ob[:3, 3])[_PLANE]),
            (oa[:3, 3], ob[:3, 3]),
            "m",
        )
        turns = (_pitch(fa @ oa[:3, :3]), _pitch(fb @ ob[:3, :3]))
        if None not in turns:  # both turn about the sagittal axis alone
            compare(
                "joint",
                names,
                "origin pitch (rpy about the sagittal axis)",
                turns,
                turns,
                "rad",
            )

    for a, b in pairing.joints:
        joint_properties(a, b)
        link_properties(info.joints[a].child, info.joints[b].child)
    feet = {leg.foot.link: leg.foot for leg in description.legs}
    pair = tuple(leg.foot.link for leg in description.legs)
    if pair in pairing.links:
        fa, fb = frames.pair(*pair)
        compare(
            "foot",
            pair,
            "point (offset in the link)",
            ((fa @ feet[pair[0]].offset)[_PLANE], (fb @ feet[pair[1]].offset)[_PLANE]),
            (feet[pair[0]].offset, feet[pair[1]].offset),
            "m",
        )
    elif not pairing.structure:
        text = f"the feet are on links {list(pair)}, which are not a left/right pair"
        found.append(LegDifference("structure", ("", ""), text, ("", ""), math.inf))
    return found


def limit_differences(info: URDFInfo, description: RobotDescription) -> list[LegDifference]:
    """The joint limits in which mirrored joints differ: each limit as the model uses it (the
    description's where it gives one, else the URDF's; None when neither does)."""
    found = []
    for a, b in zip(*(leg.joints for leg in description.legs), strict=True):
        for key, unit in _LIMIT_UNITS.items():
            va, vb = (_limit(info, description, j, key) for j in (a, b))
            if va != vb:
                if va is None or vb is None:
                    values = tuple(
                        "none" if v is None else f"{_number(v)} {unit}" for v in (va, vb)
                    )
                else:
                    values = _texts((va, vb), unit)
                found.append(LegDifference("joint", (a, b), f"{key} limit", values, math.inf))
    return found


def _limit(info: URDFInfo, description: RobotDescription, joint: str, key: str) -> float | None:
    given = description.limit(joint)
    value = None if given is None else getattr(given, key)
    return getattr(info.joints[joint], key) if value is None else value
