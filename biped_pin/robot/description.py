"""What is specific to one planar biped, beside its URDF: legs, feet, motors, torso, phase.

A :class:`RobotDescription` is a frozen, validated dataclass; the same facts live in a TOML file
beside the URDF (:meth:`RobotDescription.from_toml`), so a user's robot needs no Python::

    name = "rabbit"
    torso = "torso"
    actuated = ["q1_right", "q2_right", "q1_left", "q2_left"]

    [[legs]]
    name = "right"
    joints = ["q1_right", "q2_right"]        # hip to foot
    foot = { link = "right_shin", offset = [0.0, 0.0, 0.4] }   # m, in the link frame

    [[legs]]
    name = "left"
    joints = ["q1_left", "q2_left"]
    foot = { link = "left_shin", offset = [0.0, 0.0, 0.4] }

    [phase]                                  # used by the HZD layer
    coefficients = { pitch = 1.0, q1_right = 1.0, q2_right = 0.5 }

    [limits.q1_right]                        # overrides the URDF's values it gives
    effort = 150.0                           # N m
    [limits.q1_left]                         # mirrored joints: the same limits
    effort = 150.0

Coordinates. The package adds a planar floating base (x, z, pitch) at the URDF's root link. The
robot's *generic* coordinates are the root link's pitch [rad] followed by the joint angles [rad]
under their URDF names, in the order ``legs[0].joints + legs[1].joints + other_joints``. In the
stance phase the foot of ``legs[0]`` is on the ground: the impact swaps the two legs' joint
values (the left/right mirror), so the first leg's slots always hold the stance leg.

Every table is checked: an unknown key (a typo such as ``ofset``) is an error that names it, and
so is a value out of range. ``mirror_tolerance`` (relative, default 1e-9) sets how closely the
legs must be mirror images.

An optional :class:`Chart` gives the robot's own coordinates as an affine function of the generic
ones (the 3-link biped keeps the report's q1, q2, q3 this way); all of the model's public
quantities are then expressed in the chart.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._io import parse_toml
from ..exceptions import ModelError
from .motors import Drive

__all__ = [
    "CHART_KEYS",
    "DESCRIPTION_KEYS",
    "FOOT_KEYS",
    "LEG_KEYS",
    "LIMIT_KEYS",
    "PHASE_KEYS",
    "Chart",
    "FootPoint",
    "JointLimit",
    "Leg",
    "PhaseVariable",
    "RobotDescription",
]

#: Name of the floating base's pitch coordinate among the generic coordinates.
PITCH = "pitch"
#: Largest distance of a foot point from its link's origin [m]: anything beyond is a typo.
MAX_FOOT_OFFSET = 100.0
#: Default relative tolerance of the mirror-symmetry check of the legs.
DEFAULT_MIRROR_TOLERANCE = 1e-9
#: Largest accepted mirror tolerance: beyond 1 % the legs are not mirror images.
MAX_MIRROR_TOLERANCE = 1e-2
#: A chart (or an input map) is singular when its condition number exceeds this.
MAX_CONDITION_NUMBER = 1e12
_LIMIT_KEYS = ("lower", "upper", "effort", "velocity")

#: The keys of each table of a description file (what the docs' field reference lists).
DESCRIPTION_KEYS = (
    "name",
    "legs",
    "actuated",
    "torso",
    "other_joints",
    "phase",
    "limits",
    "chart",
    "mirror_tolerance",
    "motors",
)
LEG_KEYS = ("name", "joints", "foot", "knee")
FOOT_KEYS = ("link", "offset")
PHASE_KEYS = ("coefficients", "offset")
LIMIT_KEYS = _LIMIT_KEYS
CHART_KEYS = ("names", "matrix", "offset", "inputs")
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _fail(source: str, field_name: str, message: str) -> ModelError:
    exc = ModelError(f"{source}: description field '{field_name}': {message}")
    exc.field, exc.detail = field_name, message  # for re-raising with the file's name
    return exc


def _rebuilt(source: str, old: str, new: str, build):
    """``build()``, with its field errors re-raised for ``source`` and ``old`` (a field prefix,
    e.g. ``"limits"``) renamed ``new`` (``"limits.q1_right"``)."""
    try:
        return build()
    except ModelError as exc:
        field_name = getattr(exc, "field", None)
        if field_name is None:
            raise
        if field_name == old or field_name.startswith((old + ".", old + "[")):
            field_name = new + field_name[len(old) :]
        raise _fail(source, field_name, exc.detail) from None


def _known_keys(table: Mapping, known: tuple[str, ...], source: str, where: str) -> None:
    """Refuse keys of a TOML table that the description does not know (typos)."""
    for key in table:
        if key not in known:
            raise _fail(
                source, f"{where}.{key}", f"unknown key; the keys of '{where}' are {list(known)}"
            )


def condition_number(matrix: object) -> float:
    """The 2-norm condition number of a square matrix (inf when singular or not finite)."""
    a = np.asarray(matrix, dtype=float)
    if a.size == 0:
        return 1.0
    if not np.isfinite(a).all():
        return math.inf
    s = np.linalg.svd(a, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else math.inf


def _name(value: object, source: str, field_name: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise _fail(source, field_name, f"must be a non-empty string, got {value!r}")
    return value


def _names(value: object, source: str, field_name: str, allow_empty: bool = False) -> tuple:
    if isinstance(value, np.ndarray) and value.ndim == 1:
        value = value.tolist()
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        raise _fail(source, field_name, f"must be a list of names, got {value!r}")
    names = tuple(str(_name(v, source, f"{field_name}[{i}]")) for i, v in enumerate(value))
    if not names and not allow_empty:
        raise _fail(source, field_name, "must not be empty")
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise _fail(source, field_name, f"names {duplicates} appear more than once")
    return names


def _real(value: object, source: str, field_name: str) -> float:
    """A finite real number: int, float or a NumPy scalar (np.float32, ...), not a bool."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise _fail(source, field_name, f"must be a number, got {value!r}")
    val = float(value)
    if not math.isfinite(val):
        raise _fail(source, field_name, f"must be finite, got {value!r}")
    return val


def _reals(value: object, size: int | None, source: str, field_name: str) -> tuple[float, ...]:
    """A list (tuple, 1-D NumPy array) of finite numbers, of length ``size`` unless None."""
    if isinstance(value, np.ndarray) and value.ndim == 1:
        value = list(value)
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        raise _fail(source, field_name, f"must be a list of numbers, got {value!r}")
    if size is not None and len(value) != size:
        raise _fail(source, field_name, f"must have {size} numbers, got {len(value)}")
    return tuple(_real(v, source, f"{field_name}[{i}]") for i, v in enumerate(value))


def _toml_string(text: str) -> str:
    """A TOML basic string: quotes, backslashes and control characters escaped."""
    short = {
        '"': '\\"',
        "\\": "\\\\",
        "\b": "\\b",
        "\t": "\\t",
        "\n": "\\n",
        "\f": "\\f",
        "\r": "\\r",
    }
    out = []
    for ch in text:
        if ch in short:
            out.append(short[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_key(key: str) -> str:
    """A TOML key: bare when it can be, else quoted (dots would make nested tables)."""
    return key if _BARE_KEY.fullmatch(key) else _toml_string(key)


@dataclass(frozen=True)
class FootPoint:
    """The contact point of a foot: a point fixed in a URDF link.

    Attributes:
        link: name of the URDF link that carries the foot (often the shin).
        offset: position of the contact point in that link's frame, ``[x, y, z]`` [m] (a list,
            tuple or NumPy array; at most :data:`MAX_FOOT_OFFSET` from the link's origin).
    """

    link: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        _name(self.link, "FootPoint", "foot.link")
        offset = _reals(self.offset, 3, "FootPoint", "foot.offset")
        distance = math.hypot(*offset)
        if not distance <= MAX_FOOT_OFFSET:
            raise _fail(
                "FootPoint",
                "foot.offset",
                f"{list(offset)} is {distance:.3g} m from the link's origin; a foot point must "
                f"be within {MAX_FOOT_OFFSET:g} m of it (metres, in the link frame)",
            )
        object.__setattr__(self, "offset", offset)


@dataclass(frozen=True)
class Leg:
    """One leg: its joints from the hip to the foot, and its foot's contact point.

    Attributes:
        name: the leg's name ("right", "left").
        joints: URDF joint names from the hip to the foot; the i-th joint of one leg is the
            mirror of the i-th joint of the other.
        foot: the contact point.
        knee: the leg's knee, one of ``joints`` after the hip (None: no knee marked). Its URDF
            zero is the straight leg; the gait optimizer keeps a marked knee from bending
            backward past it when no limit is given on that side.
    """

    name: str
    joints: tuple[str, ...]
    foot: FootPoint
    knee: str | None = None

    def __post_init__(self) -> None:
        _name(self.name, "Leg", "legs.name")
        src = f"Leg {self.name!r}"
        object.__setattr__(self, "joints", _names(self.joints, src, "legs.joints"))
        if not isinstance(self.foot, FootPoint):
            raise _fail(src, "legs.foot", f"must be a FootPoint, got {self.foot!r}")
        if self.knee is not None:
            _name(self.knee, src, "legs.knee")


@dataclass(frozen=True)
class JointLimit:
    """Limits of one joint; they override the URDF's, and None keeps the URDF's value.

    Attributes:
        lower: lowest angle [rad].
        upper: highest angle [rad].
        effort: largest motor torque [N m] (:meth:`PlanarBiped.effort_limits`).
        velocity: largest joint speed [rad/s].

    ``lower`` and ``upper`` are design limits: the gait optimizer keeps a gait inside them when
    they are narrower than a full turn. ``velocity`` is kept for the user and not used.
    """

    lower: float | None = None
    upper: float | None = None
    effort: float | None = None
    velocity: float | None = None

    def __post_init__(self) -> None:
        src = "JointLimit"
        for key in _LIMIT_KEYS:
            value = getattr(self, key)
            if value is not None:
                object.__setattr__(self, key, _real(value, src, f"limits.{key}"))
        if self.lower is not None and self.upper is not None and self.lower > self.upper:
            raise _fail(src, "limits", f"lower {self.lower} > upper {self.upper}")
        for key in ("effort", "velocity"):
            value = getattr(self, key)
            if value is not None and value <= 0:
                raise _fail(src, f"limits.{key}", f"must be > 0, got {value}")


@dataclass(frozen=True)
class PhaseVariable:
    """A phase variable linear in the coordinates: ``theta(q) = sum_k c_k q_k + offset`` [rad].

    Attributes:
        coefficients: ``(coordinate name, coefficient)`` pairs (or a mapping name -> coefficient).
        offset: constant term [rad].
    """

    coefficients: tuple[tuple[str, float], ...]
    offset: float = 0.0

    def __post_init__(self) -> None:
        src = "PhaseVariable"
        pairs = self.coefficients
        if isinstance(pairs, Mapping):
            pairs = tuple(pairs.items())
        if not isinstance(pairs, (list, tuple)) or not pairs:
            raise _fail(src, "phase.coefficients", "must name at least one coordinate")
        clean = []
        for item in pairs:
            if not isinstance(item, (list, tuple)) or len(item) != 2:
                raise _fail(src, "phase.coefficients", f"bad entry {item!r}")
            name = _name(item[0], src, "phase.coefficients")
            clean.append((name, _real(item[1], src, f"phase.coefficients.{name}")))
        names = [n for n, _ in clean]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise _fail(src, "phase.coefficients", f"names {duplicates} appear more than once")
        if all(c == 0.0 for _, c in clean):
            raise _fail(src, "phase.coefficients", "are all zero")
        object.__setattr__(self, "coefficients", tuple(clean))
        object.__setattr__(self, "offset", _real(self.offset, src, "phase.offset"))


@dataclass(frozen=True)
class Chart:
    """The robot's own coordinates: ``q = matrix @ g + offset`` with g the generic coordinates.

    Attributes:
        names: names of the chart's coordinates.
        matrix: rows of the (square, invertible) matrix, one per chart coordinate, columns in
            the order of the generic coordinates (pitch, then the joints); nested lists or a 2-D
            NumPy array. Its condition number must be at most :data:`MAX_CONDITION_NUMBER`.
        offset: constant term [rad].
        inputs: the chart coordinates the motor inputs act on: input k is the generalized force
            on ``inputs[k]`` [N m]; they must span exactly the actuated joints.
    """

    names: tuple[str, ...]
    matrix: tuple[tuple[float, ...], ...]
    offset: tuple[float, ...]
    inputs: tuple[str, ...]

    def __post_init__(self) -> None:
        src = "Chart"
        names = _names(self.names, src, "chart.names")
        n = len(names)
        matrix = self.matrix
        if isinstance(matrix, np.ndarray) and matrix.ndim == 2:
            matrix = list(matrix)
        if isinstance(matrix, (str, bytes)) or not isinstance(matrix, (list, tuple)):
            raise _fail(src, "chart.matrix", f"must be a list of {n} rows")
        if len(matrix) != n:
            raise _fail(
                src, "chart.matrix", f"must have {n} rows (one per name), got {len(matrix)}"
            )
        rows = tuple(_reals(r, n, src, f"chart.matrix[{i}]") for i, r in enumerate(matrix))
        cond = condition_number(rows)
        if not cond <= MAX_CONDITION_NUMBER:
            raise _fail(
                src,
                "chart.matrix",
                f"is singular or nearly so (condition number {cond:.3g} > "
                f"{MAX_CONDITION_NUMBER:g}): the chart must be invertible",
            )
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "matrix", rows)
        object.__setattr__(self, "offset", _reals(self.offset, n, src, "chart.offset"))
        inputs = _names(self.inputs, src, "chart.inputs")
        unknown = [i for i in inputs if i not in names]
        if unknown:
            raise _fail(src, "chart.inputs", f"{unknown} are not chart coordinates {list(names)}")
        object.__setattr__(self, "inputs", inputs)


@dataclass(frozen=True)
class RobotDescription:
    """The robot-specific facts the generic planar-biped model needs beside the URDF.

    Attributes:
        name: the robot's name.
        legs: the two legs; in the model's coordinates the first one is the stance leg.
        actuated: the joints with a motor, in the order of the motor torques.
        torso: the URDF link of the torso (its centre of mass is the torso point).
        other_joints: movable URDF joints in neither leg (a waist, say), in coordinate order.
        phase: the phase variable of the HZD layer (None: none given).
        limits: ``(joint name, JointLimit)`` pairs; a value given here overrides the URDF's
            (None keeps it). Mirrored joints must have equal limits.
        chart: the robot's own coordinates (None: the generic ones).
        motors: the drive of the actuated joints (the ``[motors]`` table; None: rigid joints
            only), see :mod:`biped_pin.robot.motors`.
        mirror_tolerance: relative tolerance of the check that the legs are mirror images (same
            masses, inertias, lengths and feet), in ``(0, MAX_MIRROR_TOLERANCE]``; raise it for a
            CAD export whose legs differ by round-off. The model still treats the legs as
            identical (the leg swap copies the first leg's dynamics to the other).

    The actuated joints and the limits must be closed under the left/right mirror (the i-th
    joint of one leg and the i-th of the other): the leg swap puts either physical leg in the
    first leg's slots.

    Raises:
        ModelError: naming the description field that is wrong.
    """

    name: str
    legs: tuple[Leg, Leg]
    actuated: tuple[str, ...]
    torso: str
    other_joints: tuple[str, ...] = ()
    phase: PhaseVariable | None = None
    limits: tuple[tuple[str, JointLimit], ...] = ()
    chart: Chart | None = None
    mirror_tolerance: float = DEFAULT_MIRROR_TOLERANCE
    motors: Drive | None = None
    source: str = field(default="<RobotDescription>", compare=False)

    def __post_init__(self) -> None:
        src = self.source
        _name(self.name, src, "name")
        _name(self.torso, src, "torso")
        if not isinstance(self.legs, (list, tuple)) or len(self.legs) != 2:
            raise _fail(src, "legs", f"must hold exactly two legs, got {self.legs!r}")
        if not all(isinstance(leg, Leg) for leg in self.legs):
            raise _fail(src, "legs", "entries must be Leg objects")
        object.__setattr__(self, "legs", tuple(self.legs))
        a, b = self.legs
        if a.name == b.name:
            raise _fail(src, "legs", f"both legs are named '{a.name}'")
        if len(a.joints) != len(b.joints):
            raise _fail(
                src,
                "legs",
                f"leg '{a.name}' has {len(a.joints)} joints {list(a.joints)} but leg '{b.name}' "
                f"has {len(b.joints)} {list(b.joints)}; the leg swap pairs them one to one",
            )
        for i, leg in enumerate((a, b)):
            if leg.knee is not None and leg.knee not in leg.joints[1:]:
                raise _fail(
                    src,
                    f"legs[{i}].knee",
                    f"must be one of the leg's joints after the hip {list(leg.joints[1:])}, got "
                    f"{leg.knee!r}",
                )
        knee_at = [leg.joints.index(leg.knee) if leg.knee is not None else None for leg in (a, b)]
        if knee_at[0] != knee_at[1]:
            raise _fail(
                src,
                "legs.knee",
                f"the legs mark different knees ({a.knee!r} and {b.knee!r}); mark the mirrored "
                "joints of both legs, or neither",
            )
        other = _names(self.other_joints, src, "other_joints", allow_empty=True)
        object.__setattr__(self, "other_joints", other)
        joints = (*a.joints, *b.joints, *other)
        dup = sorted({j for j in joints if joints.count(j) > 1})
        if dup:
            raise _fail(src, "legs", f"joints {dup} are listed more than once")
        actuated = _names(self.actuated, src, "actuated")
        unknown = [j for j in actuated if j not in joints]
        if unknown:
            raise _fail(
                src, "actuated", f"{unknown} are not joints of the legs or other_joints {joints}"
            )
        unmirrored = [j for j in actuated if self.mirrored_joint(j) not in actuated]
        if unmirrored:
            pairs = ", ".join(f"'{j}' without '{self.mirrored_joint(j)}'" for j in unmirrored)
            raise _fail(
                src,
                "actuated",
                f"the motors must be the same on both legs ({pairs}): the leg swap puts either "
                "leg in the first leg's slots",
            )
        object.__setattr__(self, "actuated", actuated)
        limits = self.limits
        if isinstance(limits, Mapping):
            limits = tuple(limits.items())
        if not isinstance(limits, (list, tuple)):
            raise _fail(src, "limits", f"must be (joint, JointLimit) pairs, got {limits!r}")
        for item in limits:
            if (
                not isinstance(item, (list, tuple))
                or len(item) != 2
                or not isinstance(item[1], JointLimit)
            ):
                raise _fail(src, "limits", f"entries must be (joint, JointLimit), got {item!r}")
            if item[0] not in joints:
                raise _fail(src, "limits", f"'{item[0]}' is not a joint of the description")
        limits = tuple(tuple(i) for i in limits)
        given = [name for name, _ in limits]
        dup = sorted({j for j in given if given.count(j) > 1})
        if dup:
            raise _fail(src, "limits", f"joints {dup} have more than one entry")
        object.__setattr__(self, "limits", limits)
        for name, lim in limits:
            mirror = self.mirrored_joint(name)
            if self.limit(mirror) != lim:
                raise _fail(
                    src,
                    f"limits.{name}",
                    f"'{name}' has {lim} but its mirror '{mirror}' has {self.limit(mirror)}; "
                    "mirrored joints need the same limits (the leg swap puts either leg in the "
                    "first leg's slots)",
                )
        if self.chart is not None:
            if not isinstance(self.chart, Chart):
                raise _fail(src, "chart", f"must be a Chart, got {self.chart!r}")
            if len(self.chart.names) != 1 + len(joints):
                raise _fail(
                    src,
                    "chart",
                    f"has {len(self.chart.names)} coordinates; the robot has {1 + len(joints)} "
                    f"(pitch and {len(joints)} joints)",
                )
            if len(self.chart.inputs) != len(actuated):
                raise _fail(
                    src,
                    "chart.inputs",
                    f"names {len(self.chart.inputs)} inputs for {len(actuated)} motors",
                )
        tol = _real(self.mirror_tolerance, src, "mirror_tolerance")
        if not 0.0 < tol <= MAX_MIRROR_TOLERANCE:
            raise _fail(
                src,
                "mirror_tolerance",
                f"must be > 0 and <= {MAX_MIRROR_TOLERANCE:g} (relative), got {tol!r}",
            )
        object.__setattr__(self, "mirror_tolerance", tol)
        if self.phase is not None:
            if not isinstance(self.phase, PhaseVariable):
                raise _fail(src, "phase", f"must be a PhaseVariable, got {self.phase!r}")
            names = self.coordinate_names
            unknown = [n for n, _ in self.phase.coefficients if n not in names]
            if unknown:
                raise _fail(
                    src, "phase.coefficients", f"{unknown} are not coordinates {list(names)}"
                )
        if self.motors is not None:
            if not isinstance(self.motors, Drive):
                raise _fail(src, "motors", f"must be a Drive, got {self.motors!r}")
            tables = dict(self.motors.joints)
            stray = sorted(set(tables) - set(actuated))
            if stray:
                raise _fail(src, "motors", f"tables {stray} name joints without a motor")
            for joint in actuated:
                mirror = self.mirrored_joint(joint)
                if tables.get(joint) != tables.get(mirror):
                    raise _fail(
                        src,
                        "motors",
                        f"the motors of '{joint}' and '{mirror}' differ; the leg swap needs the "
                        "same drive on both legs",
                    )

    # ------------------------------------------------------------------------------ derived
    def dynamics_part(self) -> RobotDescription:
        """This description without what only gait design reads (the joints' limits, the knee
        marks, the declared motor table): two descriptions whose dynamics parts are equal
        describe the same rigid-body model."""
        legs = tuple(dataclasses.replace(leg, knee=None) for leg in self.legs)
        return dataclasses.replace(self, legs=legs, limits=(), motors=None)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints in coordinate order: both legs, then the other joints."""
        return (*self.legs[0].joints, *self.legs[1].joints, *self.other_joints)

    @property
    def generic_names(self) -> tuple[str, ...]:
        """Names of the generic coordinates: pitch, then the joints."""
        return (PITCH, *self.joint_names)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """Names of the model's coordinates (the chart's, else the generic ones)."""
        return self.chart.names if self.chart is not None else self.generic_names

    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the model's inputs (the chart's inputs, else the actuated joints)."""
        return self.chart.inputs if self.chart is not None else self.actuated

    @property
    def nq(self) -> int:
        """Number of coordinates of the stance-phase (pinned) model."""
        return 1 + len(self.joint_names)

    @property
    def mirror_permutation(self) -> np.ndarray:
        """Index array p with ``g_swapped = g[p]`` on the generic coordinates."""
        n_leg = len(self.legs[0].joints)
        perm = np.arange(self.nq)
        perm[1 : 1 + n_leg] = np.arange(1 + n_leg, 1 + 2 * n_leg)
        perm[1 + n_leg : 1 + 2 * n_leg] = np.arange(1, 1 + n_leg)
        return perm

    def mirrored_joint(self, joint: str) -> str:
        """The joint that the leg swap trades with ``joint`` (the same place in the other leg;
        a joint of no leg is its own mirror)."""
        a, b = self.legs[0].joints, self.legs[1].joints
        if joint in a:
            return b[a.index(joint)]
        if joint in b:
            return a[b.index(joint)]
        return joint

    def limit(self, joint: str) -> JointLimit | None:
        """The description's limits of ``joint`` (None when it gives none)."""
        for name, lim in self.limits:
            if name == joint:
                return lim
        return None

    # ------------------------------------------------------------------------------ TOML
    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<dict>") -> RobotDescription:
        """Build a description from the TOML file's table.

        Raises:
            ModelError: naming the field that is missing, unknown or wrong.
        """
        if not isinstance(data, Mapping):
            raise ModelError(f"{source}: a robot description must be a table, got {data!r}")
        known = set(DESCRIPTION_KEYS)
        extra = sorted(set(data) - known)
        if extra:
            raise ModelError(
                f"{source}: unknown description fields {extra}; known: {sorted(known)}"
            )
        for key in ("name", "legs", "actuated", "torso"):
            if key not in data:
                raise _fail(source, key, "is missing")
        legs_raw = data["legs"]
        if not isinstance(legs_raw, list) or len(legs_raw) != 2:
            raise _fail(source, "legs", f"must be two [[legs]] tables, got {legs_raw!r}")
        legs = []
        for i, leg in enumerate(legs_raw):
            where = f"legs[{i}]"
            if not isinstance(leg, Mapping):
                raise _fail(source, where, "must be a table")
            _known_keys(leg, LEG_KEYS, source, where)
            for key in ("name", "joints", "foot"):
                if key not in leg:
                    raise _fail(source, f"{where}.{key}", "is missing")
            foot = leg["foot"]
            if not isinstance(foot, Mapping) or "link" not in foot:
                raise _fail(source, f"{where}.foot", "must be a table with 'link' (and 'offset')")
            _known_keys(foot, FOOT_KEYS, source, f"{where}.foot")
            point = _rebuilt(
                source,
                "foot",
                f"{where}.foot",
                lambda foot=foot: FootPoint(foot["link"], foot.get("offset", (0.0, 0.0, 0.0))),
            )
            legs.append(
                _rebuilt(
                    source,
                    "legs",
                    where,
                    lambda leg=leg, point=point: Leg(
                        leg["name"], leg["joints"], point, leg.get("knee")
                    ),
                )
            )
        phase = None
        if "phase" in data:
            raw = data["phase"]
            if not isinstance(raw, Mapping) or "coefficients" not in raw:
                raise _fail(source, "phase", "must be a table with 'coefficients'")
            _known_keys(raw, PHASE_KEYS, source, "phase")
            coeffs = raw["coefficients"]
            if not isinstance(coeffs, Mapping):
                raise _fail(source, "phase.coefficients", "must be a table name = coefficient")
            phase = _rebuilt(
                source,
                "phase",
                "phase",
                lambda: PhaseVariable(tuple(coeffs.items()), raw.get("offset", 0.0)),
            )
        limits = []
        raw_limits = data.get("limits", {})
        if not isinstance(raw_limits, Mapping):
            raise _fail(source, "limits", "must be a table of joint tables")
        for joint, lim in raw_limits.items():
            where = f"limits.{joint}"
            if not isinstance(lim, Mapping):
                raise _fail(source, where, "must be a table")
            _known_keys(lim, _LIMIT_KEYS, source, where)
            limits.append(
                (joint, _rebuilt(source, "limits", where, lambda lim=lim: JointLimit(**lim)))
            )
        chart = None
        if "chart" in data:
            raw = data["chart"]
            if not isinstance(raw, Mapping):
                raise _fail(source, "chart", "must be a table")
            _known_keys(raw, CHART_KEYS, source, "chart")
            for key in ("names", "matrix", "inputs"):
                if key not in raw:
                    raise _fail(source, f"chart.{key}", "is missing")
            names = raw["names"]
            chart = _rebuilt(
                source,
                "chart",
                "chart",
                lambda: Chart(
                    names=names,
                    matrix=raw["matrix"],
                    offset=raw.get("offset", [0.0] * len(names) if isinstance(names, list) else ()),
                    inputs=raw["inputs"],
                ),
            )
        return cls(
            name=data["name"],
            legs=tuple(legs),
            actuated=data["actuated"],
            torso=data["torso"],
            other_joints=data.get("other_joints", ()),
            phase=phase,
            limits=tuple(limits),
            chart=chart,
            mirror_tolerance=data.get("mirror_tolerance", DEFAULT_MIRROR_TOLERANCE),
            motors=Drive.from_table(data["motors"], source) if "motors" in data else None,
            source=source,
        )

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> RobotDescription:
        """Read a description from a TOML file.

        Raises:
            ModelError: for a missing or unreadable file, bad TOML, or a wrong field.
        """
        p = Path(path)
        if not p.is_file():
            raise ModelError(f"robot description file not found: {p}")
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ModelError(f"cannot read robot description {p}: {exc}") from exc
        return cls.from_dict(parse_toml(text, str(p), ModelError), str(p))

    def to_toml(self) -> str:
        """The description as TOML text (:meth:`from_toml` reads it back to an equal object).

        Names are written as TOML strings with their quotes, backslashes and control characters
        escaped; keys (phase coefficients, ``[limits.<joint>]``) are quoted unless bare.
        """

        def num(v: float) -> str:
            return repr(float(v))

        def arr(values) -> str:
            return "[" + ", ".join(num(v) for v in values) + "]"

        def strs(values) -> str:
            return "[" + ", ".join(_toml_string(v) for v in values) + "]"

        shown = self.name if self.name.isprintable() else _toml_string(self.name)
        lines = [
            f"# Robot description of {shown} for biped-pin (beside its URDF).",
            f"name = {_toml_string(self.name)}",
            f"torso = {_toml_string(self.torso)}",
            f"actuated = {strs(self.actuated)}",
        ]
        if self.other_joints:
            lines.append(f"other_joints = {strs(self.other_joints)}")
        if self.mirror_tolerance != DEFAULT_MIRROR_TOLERANCE:
            lines.append(f"mirror_tolerance = {num(self.mirror_tolerance)}")
        for leg in self.legs:
            foot = f"{{ link = {_toml_string(leg.foot.link)}, offset = {arr(leg.foot.offset)} }}"
            lines += [
                "",
                "[[legs]]",
                f"name = {_toml_string(leg.name)}",
                f"joints = {strs(leg.joints)}",
                f"foot = {foot}",
            ]
            if leg.knee is not None:
                lines.append(f"knee = {_toml_string(leg.knee)}")
        if self.phase is not None:
            coeffs = ", ".join(f"{_toml_key(n)} = {num(c)}" for n, c in self.phase.coefficients)
            lines += ["", "[phase]", f"coefficients = {{ {coeffs} }}"]
            if self.phase.offset != 0.0:
                lines.append(f"offset = {num(self.phase.offset)}")
        if self.chart is not None:
            c = self.chart
            rows = ", ".join(arr(r) for r in c.matrix)
            lines += [
                "",
                "[chart]",
                f"names = {strs(c.names)}",
                f"matrix = [{rows}]",
                f"offset = {arr(c.offset)}",
                f"inputs = {strs(c.inputs)}",
            ]
        for joint, lim in self.limits:
            lines += ["", f"[limits.{_toml_key(joint)}]"]
            for key in _LIMIT_KEYS:
                if getattr(lim, key) is not None:
                    lines.append(f"{key} = {num(getattr(lim, key))}")
        if self.motors is not None:
            lines += self.motors.to_toml_lines()
        return "\n".join(lines) + "\n"
