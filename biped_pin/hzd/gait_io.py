"""Gait files: self-describing JSON for Bezier gaits.

A gait file carries, beside the coefficients, everything needed to read it without this package:
the format and its version, the convention (phase, outputs, Bezier basis, relabel map), the
Bezier order and coefficient layout, the joint order, the model parameters the gait was designed
for, and the figures of its periodic orbit on that model. :func:`load_gait` validates every field
and names the one that is wrong.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from .._io import atomic_write_text, read_text_file
from .._validation import as_path, instance, is_real
from ..codec import dumps, to_json
from ..exceptions import GaitError, ModelError
from ..robot.parameters import BipedParameters
from .gait import MAX_BEZIER_ORDER, MIN_BEZIER_ORDER, BezierGait, OutputMap

if TYPE_CHECKING:
    from ..robot.model import PlanarBiped

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "default_gait",
    "design_robot",
    "load_gait",
    "rabbit_gait",
    "robot_mismatch",
    "save_gait",
    "shipped_gait",
]

FORMAT_NAME = "biped-pin gait"
FORMAT_VERSION = 2
#: Versions this release reads (version 1: the 3-link biped's files of biped-pin 0.1).
READABLE_VERSIONS = (1, 2)
#: Version 3 holds a hybrid gait of several domains (:mod:`biped_pin.hzd.hybrid_io`).
HYBRID_VERSION = 3
DEFAULT_GAIT_NAME = "default_gait.json"
RABBIT_GAIT_NAME = "rabbit_gait.json"
CONVENTION = {
    "document": "biped-pin CONVENTIONS.md",
    "units": "SI, angles in rad",
    "coordinates": "joint_order: the model's coordinates (the robot description's chart, else "
    "the root link's pitch and the URDF joint angles); the first leg is the stance leg",
    "phase": "s = (theta(q) - theta_plus) / (theta_minus - theta_plus), theta(q) = sum over "
    "phase.coefficients of c_i q_i + phase.offset; 0 after impact, 1 at touchdown",
    "outputs": "y = q[outputs] - h(s)",
    "bezier": "h_i(s) = sum_k alpha[i][k] * C(M, k) * s^k * (1 - s)^(M - k)",
}
COEFFICIENT_LAYOUT = "alpha[i][k]: row i for outputs[i]; column k = 0..M (Bezier index)"
#: Version 1 (biped-pin 0.1, the 3-link biped only): what its files fixed.
_V1_JOINT_ORDER = ["q1", "q2", "q3"]
_V1_COEFFICIENT_LAYOUT = (
    "alpha[i][k]: row i = 0 for q2, i = 1 for q3; column k = 0..M (Bezier index)"
)


def _orbit_figures(biped: PlanarBiped, gait: BezierGait) -> dict:
    from .zero_dynamics import ZeroDynamics  # the orbit figures are analysis of this gait

    return ZeroDynamics(biped, gait).periodic_orbit().figures()


def urdf_digest(biped: PlanarBiped) -> str:
    """SHA-256 of the robot's URDF text, as gait files record it."""
    return hashlib.sha256(biped.urdf_xml.encode("utf-8")).hexdigest()


#: The orbit figures a gait file records that its load recomputes on the robot, and how far
#: they may differ [relative] (the file's figures were computed by the same code: round-off).
CHECKED_ORBIT_FIGURES = ("dtheta_minus", "period", "step_length", "speed", "slope")
ORBIT_FIGURE_TOLERANCE = 1e-6


def recorded_orbit_mismatch(gait: BezierGait, biped: PlanarBiped) -> str | None:
    """Why the orbit ``gait``'s file records is not the orbit of ``gait`` on ``biped`` (an
    edited coefficient, edited model parameters, a forged URDF digest: the file then says one
    gait and walks another), naming the figures that differ; None when they agree or the gait
    records no orbit (a gait made in memory)."""
    recorded = gait.metadata.get("orbit")
    if not isinstance(recorded, dict):
        return None
    from .zero_dynamics import ZeroDynamics  # the recomputation is analysis of this gait

    with np.errstate(all="ignore"):
        orbit = ZeroDynamics(biped, gait).periodic_orbit()
    if bool(recorded.get("exists", True)) != orbit.exists:
        return (
            f"the file records {'an' if recorded.get('exists', True) else 'no'} orbit, but on "
            f"this robot the gait has {'one' if orbit.exists else 'none'} ({orbit.message})"
        )
    if not orbit.exists:
        return None
    bad = []
    for key in CHECKED_ORBIT_FIGURES:
        mine, theirs = float(getattr(orbit, key)), recorded.get(key)
        if theirs is None:
            continue
        scale = max(abs(mine), abs(float(theirs)), 1e-12)
        if abs(mine - float(theirs)) > ORBIT_FIGURE_TOLERANCE * scale:
            bad.append(f"{key} {float(theirs):.6g} recorded, {mine:.6g} recomputed")
    if bad:
        return (
            "the gait file's recorded orbit is not this gait's on this robot (edited "
            "coefficients or model?): " + "; ".join(bad)
        )
    return None


def robot_mismatch(gait: BezierGait, biped: PlanarBiped) -> str | None:
    """Why ``gait``'s recorded robot is not ``biped`` (another URDF, description or 3-link
    parameters), or None when it is (or the gait records nothing to compare)."""
    from ..robot.description import RobotDescription

    model = gait.metadata.get("model", {})
    if not isinstance(model, dict):
        return None
    name = model.get("name", "?")
    digest = model.get("urdf_sha256")
    mine = urdf_digest(biped)
    if digest is not None and digest != mine:
        return (
            f"the gait was designed for robot '{name}' with another URDF "
            f"(sha256 {digest[:12]}...) than {biped.source} ({mine[:12]}...)"
        )
    described = model.get("description")
    if described is not None and (
        RobotDescription.from_dict(described).dynamics_part() != biped.description.dynamics_part()
    ):
        return (
            f"the gait was designed for robot '{name}' with another description "
            f"(legs, feet, motors or phase) than the one given"
        )
    recorded = model.get("motors")
    mine_motors = [m.document() for m in biped.motors] if biped.motors else None
    if recorded != mine_motors and not (recorded is None and mine_motors is None):
        if recorded is None:
            return f"the gait was designed for robot '{name}' without motors; this one has them"
        if mine_motors is None:
            return (
                f"the gait was designed for robot '{name}' with its motor model (reflected rotor "
                "inertia in the dynamics); load the robot with motors=True (--motors)"
            )
        return f"the gait was designed for robot '{name}' with other motors"
    params = model.get("parameters")
    if digest is None and params is not None and getattr(biped, "params", None) != params:
        return f"the gait was designed for 3-link parameters {params}, not those of {biped.source}"
    return recorded_orbit_mismatch(gait, biped)


def robot_record(biped: PlanarBiped) -> dict:
    """What a gait file records of its robot: name, URDF digest, description, parameters."""
    params = getattr(biped, "params", None)
    return {
        "name": biped.description.name,
        "urdf_sha256": urdf_digest(biped),
        "description": tomllib.loads(biped.description.to_toml()),
        "parameters": None if params is None else dict(params.__dict__),
        "relabel": biped.relabel_matrix.tolist(),
        # The motors in use (None: rigid joints): a gait designed with motors says so.
        "motors": [m.document() for m in biped.motors] if biped.motors else None,
    }


def gait_document(gait: BezierGait, biped: PlanarBiped) -> dict:
    """The JSON document of ``gait`` designed for ``biped`` (see the module docstring).

    Raises:
        GaitError: when the gait's coordinates or outputs are not the robot's.
    """
    gait.outputs.check_robot(biped, "save_gait")
    omap = gait.outputs
    metadata = {k: v for k, v in gait.metadata.items() if k not in ("model", "orbit")}
    return {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "convention": CONVENTION,
        "joint_order": list(omap.coordinates),
        "outputs": list(omap.outputs),
        "bezier_order": gait.order,
        "coefficient_layout": COEFFICIENT_LAYOUT,
        "phase": {
            "variable": "theta",
            "coefficients": {
                n: c for n, c in zip(omap.coordinates, omap.phase, strict=True) if c != 0.0
            },
            "offset": omap.phase_offset,
            "theta_plus": gait.theta_plus,
            "theta_minus": gait.theta_minus,
        },
        "alpha": gait.alpha.tolist(),
        "model": robot_record(biped),
        "orbit": _orbit_figures(biped, gait),
        "metadata": _metadata_json(metadata),
    }


def _metadata_json(metadata: dict) -> dict:
    """The gait's metadata as JSON (:func:`~biped_pin.codec.to_json`), a clear error if not."""
    try:
        return to_json(metadata)
    except TypeError as exc:
        raise TypeError(f"metadata: {exc}") from exc


def design_robot(gait: BezierGait) -> PlanarBiped | None:
    """The robot a gait records (its ``metadata["model"]``), when the package can rebuild it.

    A gait with a shipped robot's parameters gives that robot
    (:func:`~biped_pin.robot.robots.robot_from_parameters`); a gait whose
    record names a shipped robot with the same URDF digest gives that robot. None otherwise
    (a user's robot: load it with :func:`~biped_pin.load_robot`).
    """
    from ..robot.robots import ROBOTS, robot_from_parameters, shipped_robot

    instance(gait, BezierGait, "gait")
    model = gait.metadata.get("model")
    if not isinstance(model, dict):
        return None
    params = model.get("parameters")
    if isinstance(params, BipedParameters):
        return robot_from_parameters(params)
    digest = model.get("urdf_sha256")
    motors = True if model.get("motors") else None
    for name in ROBOTS:
        robot = shipped_robot(name)
        if digest is None and model.get("name") == robot.description.name:
            return robot  # a version 1 file: the shipped 3-link biped
        if digest == urdf_digest(robot):
            return shipped_robot(name, motors=motors) if motors else robot
    return None


def _design_model(gait: BezierGait) -> PlanarBiped:
    """The model recorded in the gait, else the shipped 3-link biped (for gaits of its shape).

    Raises:
        GaitError: for another robot's gait that the package cannot rebuild.
    """
    from ..robot.robots import shipped_robot

    robot = design_robot(gait)
    if robot is not None:
        return robot
    if gait.outputs.coordinates != ("q1", "q2", "q3"):
        raise GaitError(
            "the gait's robot is not one the package ships: pass it, save_gait(path, gait, biped)"
        )
    return shipped_robot("three_link")


def save_gait(path: str | os.PathLike, gait: BezierGait, biped: PlanarBiped | None = None) -> Path:
    """Write ``gait`` (designed for ``biped``) to ``path`` as JSON, atomically.

    ``biped=None`` takes the model recorded in ``gait.metadata["model"]``, else the shipped robot.

    Raises:
        GaitError: when the folder does not exist or cannot be written, or the metadata is not
            JSON serialisable.
    """
    if not isinstance(gait, BezierGait):
        hint = (
            " (save a HybridGait with save_hybrid_gait)"
            if type(gait).__name__ == "HybridGait"
            else ""
        )
        raise GaitError(f"gait must be a BezierGait, got {type(gait).__name__}{hint}")
    dest = as_path(path, "path")
    if biped is None:
        biped = _design_model(gait)
    try:
        # Strict JSON: the NaN figures of a gait without an orbit are written as null.
        text = dumps(gait_document(gait, biped), indent=2) + "\n"
    except TypeError as exc:
        raise GaitError(f"cannot save gait: {exc}") from exc
    return atomic_write_text(dest, text, GaitError, "gait")


def _require(doc: dict, key: str, kind: type | tuple[type, ...], where: str) -> Any:
    """``doc[key]``, checked to exist and to be of ``kind`` (JSON booleans are not numbers)."""
    if key not in doc:
        raise GaitError(f"{where}: field '{key}' is missing")
    value = doc[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        names = " or ".join(k.__name__ for k in kinds)
        raise GaitError(f"{where}: field '{key}' must be {names}, got {type(value).__name__}")
    return value


def _expect(doc: dict, key: str, kind: type, expected: Any, where: str) -> None:
    """``doc[key]`` must exist, be of ``kind`` and equal ``expected``."""
    value = _require(doc, key, kind, where)
    if value != expected:
        raise GaitError(f"{where}: field '{key}' is {value!r}, expected {expected!r}")


def _number(doc: dict, key: str, where: str) -> float:
    value = _require(doc, key, (int, float), where)
    if not math.isfinite(float(value)):
        raise GaitError(f"{where}: field '{key}' must be a finite number, got {value!r}")
    return float(value)


def _names(doc: dict, key: str, where: str) -> list[str]:
    names = _require(doc, key, list, where)
    if (
        not names
        or not all(isinstance(n, str) and n for n in names)
        or len(set(names)) != len(names)
    ):
        raise GaitError(f"{where}: field '{key}' must be a list of distinct names, got {names!r}")
    return names


def gait_from_document(doc: Any, where: str = "gait document") -> BezierGait:
    """Validate a parsed gait document and build its :class:`BezierGait`.

    Reads format version 2 (any robot) and version 1 (the 3-link biped of biped-pin 0.1).

    Raises:
        GaitError: naming the first field that is missing, of the wrong type or inconsistent.
    """
    if not isinstance(doc, dict):
        raise GaitError(f"{where}: the top level must be a JSON object")
    _expect(doc, "format", str, FORMAT_NAME, where)
    version = _require(doc, "format_version", int, where)
    if version == HYBRID_VERSION:
        raise GaitError(
            f"{where}: format_version {version} is a hybrid gait of several domains (running); "
            "read it with biped_pin.load_hybrid_gait (or load_any_gait)"
        )
    if version not in READABLE_VERSIONS:
        raise GaitError(
            f"{where}: format_version {version} is not supported (this biped-pin reads versions "
            f"{list(READABLE_VERSIONS)})"
        )
    convention = _require(doc, "convention", dict, where)
    if version == 2:
        for key in ("phase", "outputs", "bezier"):
            if convention.get(key) != CONVENTION[key]:
                raise GaitError(
                    f"{where}: convention field '{key}' is {convention.get(key)!r}; biped-pin's "
                    f"convention is {CONVENTION[key]!r}"
                )
        coordinates = _names(doc, "joint_order", where)
        outputs = _names(doc, "outputs", where)
        _expect(doc, "coefficient_layout", str, COEFFICIENT_LAYOUT, where)
    else:
        _expect(doc, "joint_order", list, _V1_JOINT_ORDER, where)
        _expect(doc, "coefficient_layout", str, _V1_COEFFICIENT_LAYOUT, where)
        coordinates, outputs = _V1_JOINT_ORDER, _V1_JOINT_ORDER[1:]
    order = _require(doc, "bezier_order", int, where)
    if order < MIN_BEZIER_ORDER:
        raise GaitError(f"{where}: field 'bezier_order' must be an integer >= {MIN_BEZIER_ORDER}")
    if order > MAX_BEZIER_ORDER:
        raise GaitError(
            f"{where}: field 'bezier_order' is {order}; this biped-pin reads orders up to "
            f"{MAX_BEZIER_ORDER}"
        )
    phase = _require(doc, "phase", dict, where)
    variable = "theta" if version == 2 else "q1"
    if phase.get("variable") != variable:
        raise GaitError(
            f"{where}: phase field 'variable' must be {variable!r}, got {phase.get('variable')!r}"
        )
    keys = ("theta_plus", "theta_minus") if version == 2 else ("q1_plus", "q1_minus")
    theta_plus = _number(phase, keys[0], f"{where}: phase")
    theta_minus = _number(phase, keys[1], f"{where}: phase")
    if version == 2:
        coeffs = _require(phase, "coefficients", dict, f"{where}: phase")
        unknown = [k for k in coeffs if k not in coordinates]
        if unknown:
            raise GaitError(f"{where}: phase coefficients name unknown coordinates {unknown}")
        values = [_number(coeffs, k, f"{where}: phase coefficients") for k in coeffs]
        c = [dict(zip(coeffs, values, strict=True)).get(n, 0.0) for n in coordinates]
        offset = _number(phase, "offset", f"{where}: phase")
    else:
        c, offset = [1.0, 0.0, 0.0], 0.0
    try:
        omap = OutputMap(tuple(coordinates), tuple(c), offset, tuple(outputs))
    except GaitError as exc:
        raise GaitError(f"{where}: {exc}") from exc
    m = len(outputs)
    alpha_raw = _require(doc, "alpha", list, where)
    rows_ok = all(isinstance(row, list) for row in alpha_raw)
    entries = [v for row in alpha_raw for v in row] if rows_ok else []
    if not rows_ok or not all(is_real(v) for v in entries):
        raise GaitError(f"{where}: field 'alpha' must be a {m} x (M+1) array of numbers")
    try:
        alpha = np.array(alpha_raw, dtype=float)
    except (TypeError, ValueError) as exc:  # ragged rows
        raise GaitError(f"{where}: field 'alpha' must be a {m} x (M+1) array of numbers") from exc
    if alpha.shape != (m, order + 1):
        raise GaitError(
            f"{where}: field 'alpha' has shape {alpha.shape}; bezier_order {order} and {m} "
            f"outputs need ({m}, {order + 1})"
        )
    if not np.isfinite(alpha).all():
        raise GaitError(f"{where}: field 'alpha' has non-finite entries")
    model = _require(doc, "model", dict, where)
    _require(model, "name", str, f"{where}: model")
    params_raw = model.get("parameters")
    params = None
    if params_raw is not None:
        if not isinstance(params_raw, dict):
            raise GaitError(f"{where}: model field 'parameters' must be an object")
        try:
            params = BipedParameters(**params_raw)
        except (TypeError, ValueError) as exc:
            raise GaitError(f"{where}: model field 'parameters' is invalid: {exc}") from exc
    record = {"name": model["name"], "parameters": params}
    if version == 2:
        digest = _require(model, "urdf_sha256", str, f"{where}: model")
        description = _require(model, "description", dict, f"{where}: model")
        from ..robot.description import RobotDescription

        try:  # a description the file records must be one
            RobotDescription.from_dict(description, f"{where}: model description")
        except ModelError as exc:
            raise GaitError(
                f"{where}: model field 'description' is not a description: {exc}"
            ) from exc
        record.update(urdf_sha256=digest, description=description)
        motors = model.get("motors")  # the motors in use (absent before 0.3: none)
        if motors is not None and (
            not isinstance(motors, list)
            or not all(isinstance(m, dict) and isinstance(m.get("joint"), str) for m in motors)
        ):
            raise GaitError(f"{where}: model field 'motors' must be a list of motor objects")
        record["motors"] = motors
    orbit = _require(doc, "orbit", dict, where)
    exists = orbit.get("exists", True)
    if not isinstance(exists, bool):
        raise GaitError(f"{where}: orbit field 'exists' must be true or false, got {exists!r}")
    rate_key = "dtheta_minus" if version == 2 else "dq1_minus"
    for key in (rate_key, "period", "step_length", "speed", "slope"):
        value = orbit.get(key)
        if value is None and not exists:
            continue  # no orbit: its figures are null
        if not is_real(value):
            raise GaitError(f"{where}: orbit field '{key}' must be a number, got {value!r}")
    metadata = doc.get("metadata", {})
    if not isinstance(metadata, dict):
        raise GaitError(f"{where}: field 'metadata' must be an object")
    try:
        return BezierGait(
            alpha,
            theta_plus,
            theta_minus,
            metadata={**metadata, "model": record, "orbit": orbit},
            outputs=omap,
        )
    except GaitError as exc:
        raise GaitError(f"{where}: {exc}") from exc


def load_gait(path: str | os.PathLike) -> BezierGait:
    """Read a gait file written by :func:`save_gait` (or by hand, following its format).

    The model parameters the gait was designed for are in ``gait.metadata["model"]`` (a
    :class:`BipedParameters` or None) and the stored orbit figures in ``gait.metadata["orbit"]``.

    Raises:
        GaitError: for a missing or unreadable file, invalid JSON, or any invalid field.
    """
    p = as_path(path, "path")
    text = read_text_file(p, "gait file", GaitError)
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise GaitError(f"gait file {p} is not valid JSON: {exc}") from exc
    except RecursionError as exc:  # JSON nested deeper than Python's parser goes
        raise GaitError(f"gait file {p} is nested too deeply to be a gait file") from exc
    return gait_from_document(doc, f"gait file {p}")


def default_gait_path() -> Path:
    """Path of the gait shipped with the package."""
    return Path(str(resources.files("biped_pin").joinpath("data", DEFAULT_GAIT_NAME)))


def default_gait() -> BezierGait:
    """The energy-optimal gait shipped with the package (see ``scripts/make_default_gait.py``)."""
    return load_gait(default_gait_path())


def rabbit_gait_path() -> Path:
    """Path of RABBIT's gait shipped with the package."""
    return Path(str(resources.files("biped_pin").joinpath("data", RABBIT_GAIT_NAME)))


def rabbit_gait() -> BezierGait:
    """RABBIT's energy-optimal gait shipped with the package
    (``scripts/make_default_gait.py --robot rabbit``)."""
    return load_gait(rabbit_gait_path())


def shipped_gait(robot: str) -> BezierGait:
    """The gait shipped for a shipped robot: ``"three_link"`` or ``"rabbit"``.

    Raises:
        GaitError: for a robot the package ships no gait for.
    """
    if robot == "three_link":
        return default_gait()
    if robot == "rabbit":
        return rabbit_gait()
    raise GaitError(f"no gait is shipped for robot {robot!r}; the package ships three_link, rabbit")
