"""Gait files of hybrid gaits (several domains): format version 3 of the package's gait file.

A version-3 file is a version-2 file's header (format, convention, joint order, outputs, phase
variable, model) with a list of domains instead of one set of coefficients: each with its
contact set, guard, Bezier order and coefficients, duration, phase variable (the phase
variable's ends in stance, time in flight) and its collocated motion (times, states, inputs,
ground forces), and the orbit's figures. :func:`~biped_pin.load_gait` reads versions 1 and 2
(a :class:`~biped_pin.BezierGait`) and names this module's reader for version 3;
:func:`load_any_gait` reads all three.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_write_text, parse_json, read_text_file
from .._validation import as_path
from ..codec import dumps, to_json
from ..exceptions import GaitError
from .collocation import DOMAIN_KINDS, OUTPUT_RATE
from .gait import MAX_BEZIER_ORDER, MIN_BEZIER_ORDER, BezierGait, OutputMap
from .gait_io import CONVENTION, FORMAT_NAME, gait_from_document, robot_record
from .hybrid_gait import GAIT_TYPES, DomainGait, HybridGait

__all__ = [
    "HYBRID_FORMAT_VERSION",
    "hybrid_gait_document",
    "hybrid_gait_from_document",
    "load_any_gait",
    "load_hybrid_gait",
    "save_hybrid_gait",
    "shipped_hybrid_gait",
    "shipped_hybrid_gait_path",
]

HYBRID_FORMAT_VERSION = 3
GUARDS = ("touchdown", "liftoff")
#: The cycle of (kind, guard) each gait type has.
CYCLES = {
    "walking": (("stance", "touchdown"),),
    "running": (("stance", "liftoff"), ("flight", "touchdown")),
}
#: A domain's points must start at 0 and end at its duration to this [s].
TIME_TOLERANCE = 1e-9
HYBRID_CONVENTION = {
    **CONVENTION,
    "phase": "stance domains: s = (theta(q) - theta_start) / (theta_end - theta_start), theta(q) "
    "= sum over phase.coefficients of c_i q_i + phase.offset; flight domains: s = t / duration "
    "(t from lift-off)",
    "domains": "a cycle, first domain first; stance: the first leg's foot pinned, state [q, dq]; "
    "flight: no contact, state [p_x, p_z, q, dp_x, dp_z, dq] with p the first leg's foot [m]; "
    "liftoff: the stance normal force reaches zero, the state continues; touchdown: the second "
    "leg's foot lands, rigid impact and leg swap",
    "points": "t [s] from the domain's start; x (states x points), u (inputs x points) [N m], "
    "grf [F_T, F_N] x points [N]",
}


def hybrid_gait_document(gait: HybridGait, biped) -> dict:
    """The JSON document of ``gait`` designed for ``biped``.

    Raises:
        GaitError: when the gait's coordinates are not the robot's.
    """
    omap = gait.outputs
    omap.check_robot(biped, "save_hybrid_gait")
    domains = []
    for d in gait.domains:
        domains.append(
            {
                "name": d.name,
                "kind": d.kind,
                "guard": d.guard,
                "bezier_order": int(d.alpha.shape[1] - 1),
                "alpha": d.alpha.tolist(),
                "duration": d.duration,
                "phase": (
                    {"variable": "theta", "theta_start": d.theta_start, "theta_end": d.theta_end}
                    if d.kind == "stance"
                    else {"variable": "time"}
                ),
                "points": {
                    "t": d.t.tolist(),
                    "x": d.x.tolist(),
                    "u": d.u.tolist(),
                    "grf": d.grf.tolist(),
                },
            }
        )
    return {
        "format": FORMAT_NAME,
        "format_version": HYBRID_FORMAT_VERSION,
        "convention": HYBRID_CONVENTION,
        "gait_type": gait.gait_type,
        "joint_order": list(omap.coordinates),
        "outputs": list(omap.outputs),
        "phase": {
            "coefficients": {
                n: c for n, c in zip(omap.coordinates, omap.phase, strict=True) if c != 0.0
            },
            "offset": omap.phase_offset,
        },
        "domains": domains,
        "model": robot_record(biped),
        "orbit": {
            "period": gait.period,
            "step_length": gait.step_length,
            "speed": gait.speed,
            "cost": gait.cost,
            "flight_time": gait.flight_time,
        },
        "output_rate": gait.output_rate,
        "metadata": to_json(gait.metadata),
    }


def save_hybrid_gait(path: str | os.PathLike, gait: HybridGait, biped) -> Path:
    """Write ``gait`` (designed for ``biped``) to ``path`` as JSON, atomically.

    Raises:
        GaitError: for a gait that is not a :class:`HybridGait`, a folder that does not exist
            or cannot be written, or metadata that is not JSON serialisable.
    """
    if not isinstance(gait, HybridGait):
        raise GaitError(f"gait must be a HybridGait, got {type(gait).__name__}")
    dest = as_path(path, "path")
    try:
        text = dumps(hybrid_gait_document(gait, biped), indent=2) + "\n"
    except TypeError as exc:
        raise GaitError(f"cannot save gait: {exc}") from exc
    return atomic_write_text(dest, text, GaitError, "gait")


def _field(doc: dict, key: str, kind, where: str) -> Any:
    if not isinstance(doc, dict) or key not in doc:
        raise GaitError(f"{where}: field '{key}' is missing")
    value = doc[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        names = " or ".join(k.__name__ for k in kinds)
        raise GaitError(f"{where}: field '{key}' must be {names}, got {type(value).__name__}")
    return value


def _finite(doc: dict, key: str, where: str) -> float:
    value = float(_field(doc, key, (int, float), where))
    if not math.isfinite(value):
        raise GaitError(f"{where}: field '{key}' must be a finite number, got {value!r}")
    return value


def _matrix(doc: dict, key: str, rows: int | None, where: str) -> np.ndarray:
    value = _field(doc, key, list, where)
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GaitError(f"{where}: field '{key}' must be a matrix of numbers") from exc
    if a.ndim != 2 or (rows is not None and a.shape[0] != rows) or not np.isfinite(a).all():
        expect = f"{rows} rows of " if rows is not None else ""
        raise GaitError(f"{where}: field '{key}' must be {expect}finite numbers, shape {a.shape}")
    return a


def hybrid_gait_from_document(doc: Any, where: str = "gait document") -> HybridGait:
    """Validate a parsed version-3 gait document and build its :class:`HybridGait`.

    Raises:
        GaitError: naming the first field that is missing, of the wrong type or inconsistent.
    """
    if not isinstance(doc, dict):
        raise GaitError(f"{where}: the top level must be a JSON object")
    if doc.get("format") != FORMAT_NAME:
        raise GaitError(f"{where}: field 'format' must be {FORMAT_NAME!r}")
    version = _field(doc, "format_version", int, where)
    if version != HYBRID_FORMAT_VERSION:
        raise GaitError(
            f"{where}: format_version {version} is not a hybrid gait (version "
            f"{HYBRID_FORMAT_VERSION}); load it with load_gait"
        )
    gait_type = _field(doc, "gait_type", str, where)
    if gait_type not in GAIT_TYPES:
        raise GaitError(f"{where}: gait_type must be one of {list(GAIT_TYPES)}, got {gait_type!r}")
    joints = _field(doc, "joint_order", list, where)
    outputs = _field(doc, "outputs", list, where)
    phase = _field(doc, "phase", dict, where)
    coefficients = _field(phase, "coefficients", dict, f"{where}: phase")
    unknown = [k for k in coefficients if k not in joints]
    if unknown:
        raise GaitError(f"{where}: phase coefficients name unknown coordinates {unknown}")
    try:
        omap = OutputMap(
            coordinates=tuple(joints),
            phase=tuple(float(coefficients.get(n, 0.0)) for n in joints),
            phase_offset=_finite(phase, "offset", f"{where}: phase"),
            outputs=tuple(outputs),
        )
    except (TypeError, ValueError) as exc:
        raise GaitError(f"{where}: invalid phase or outputs: {exc}") from exc
    n, m = len(joints), len(outputs)
    items = _field(doc, "domains", list, where)
    if not items:
        raise GaitError(f"{where}: field 'domains' is empty")
    domains = []
    for i, item in enumerate(items):
        at = f"{where}: domains[{i}]"
        kind = _field(item, "kind", str, at)
        if kind not in DOMAIN_KINDS:
            raise GaitError(f"{at}: kind must be one of {list(DOMAIN_KINDS)}, got {kind!r}")
        guard = _field(item, "guard", str, at)
        if guard not in GUARDS:
            raise GaitError(f"{at}: guard must be one of {list(GUARDS)}, got {guard!r}")
        alpha = _matrix(item, "alpha", m, at)
        order = _field(item, "bezier_order", int, at)
        if not MIN_BEZIER_ORDER <= order <= MAX_BEZIER_ORDER:
            raise GaitError(
                f"{at}: bezier_order must be from {MIN_BEZIER_ORDER} to {MAX_BEZIER_ORDER}, got "
                f"{order}"
            )
        if alpha.shape[1] != order + 1:
            raise GaitError(f"{at}: alpha has {alpha.shape[1]} columns for bezier_order {order}")
        duration = _finite(item, "duration", at)
        if duration <= 0:
            raise GaitError(f"{at}: duration must be > 0 s, got {duration}")
        ph = _field(item, "phase", dict, at)
        if kind == "stance":
            t0 = _finite(ph, "theta_start", f"{at}: phase")
            t1 = _finite(ph, "theta_end", f"{at}: phase")
            if t0 == t1:
                raise GaitError(f"{at}: phase theta_start and theta_end must differ (both {t0})")
        else:
            t0 = t1 = math.nan
        pts = _field(item, "points", dict, at)
        dims = 2 * n if kind == "stance" else 2 * n + 4
        t = _matrix({"t": [_field(pts, "t", list, f"{at}: points")]}, "t", 1, f"{at}: points")[0]
        x = _matrix(pts, "x", dims, f"{at}: points")
        u = _matrix(pts, "u", m, f"{at}: points")
        grf = _matrix(pts, "grf", 2, f"{at}: points")
        if not (x.shape[1] == u.shape[1] == grf.shape[1] == t.size > 1):
            raise GaitError(f"{at}: points t, x, u and grf must have the same number of columns")
        ends = abs(t[0]) <= TIME_TOLERANCE and abs(t[-1] - duration) <= TIME_TOLERANCE
        if not (ends and np.all(np.diff(t) > 0)):
            raise GaitError(f"{at}: points t must increase from 0 to the duration {duration} s")
        domains.append(
            DomainGait(
                name=_field(item, "name", str, at),
                kind=kind,
                guard=guard,
                alpha=alpha,
                duration=duration,
                theta_start=t0,
                theta_end=t1,
                t=t,
                x=x,
                u=u,
                grf=grf,
            )
        )
    cycle = tuple((d.kind, d.guard) for d in domains)
    if cycle != CYCLES[gait_type]:
        raise GaitError(
            f"{where}: a {gait_type} gait's domains are {list(CYCLES[gait_type])} (kind, guard), "
            f"got {list(cycle)}"
        )
    model = _field(doc, "model", dict, where)
    if not isinstance(model.get("urdf_sha256"), str) or not isinstance(model.get("name"), str):
        raise GaitError(f"{where}: field 'model' must record the robot's name and urdf_sha256")
    orbit = _field(doc, "orbit", dict, where)
    metadata = doc.get("metadata", {})
    if not isinstance(metadata, dict):
        raise GaitError(f"{where}: field 'metadata' must be an object")
    rate = _output_rate(doc, metadata, where)
    return HybridGait(
        gait_type=gait_type,
        domains=tuple(domains),
        outputs=omap,
        period=_finite(orbit, "period", f"{where}: orbit"),
        step_length=_finite(orbit, "step_length", f"{where}: orbit"),
        speed=_finite(orbit, "speed", f"{where}: orbit"),
        cost=_finite(orbit, "cost", f"{where}: orbit"),
        output_rate=rate,
        metadata={**metadata, "model": model},
    )


def _output_rate(doc: dict, metadata: dict, where: str) -> float:
    """The file's ``output_rate`` [1/s]; a file written before the field records the rate
    only with its collocation settings (``metadata.settings.output_rate``)."""
    settings = metadata.get("settings")
    if "output_rate" in doc:
        source, at = doc, where
    elif isinstance(settings, dict) and "output_rate" in settings:
        source, at = settings, f"{where}: metadata.settings"
    else:
        return OUTPUT_RATE
    rate = _finite(source, "output_rate", at)
    if rate <= 0:
        raise GaitError(f"{at}: field 'output_rate' must be positive [1/s], got {rate!r}")
    return rate


def _document(path: str | os.PathLike) -> tuple[Any, str]:
    p = as_path(path, "path")
    where = f"gait file {p}"
    return parse_json(read_text_file(p, "gait file", GaitError), where, GaitError), where


def load_hybrid_gait(path: str | os.PathLike) -> HybridGait:
    """Read a hybrid gait file written by :func:`save_hybrid_gait`.

    Raises:
        GaitError: for a missing or unreadable file, invalid JSON, or any invalid field.
    """
    doc, where = _document(path)
    return hybrid_gait_from_document(doc, where)


def shipped_hybrid_gait_path(robot: str, gait_type: str = "running") -> Path:
    """The path of a shipped robot's shipped hybrid gait file (``data/<robot>_<type>_gait.json``).

    Raises:
        GaitError: when the package ships no such gait.
    """
    from importlib import resources

    name = f"{robot}_{gait_type}_gait.json"
    path = resources.files("biped_pin").joinpath("data", name)
    if not isinstance(robot, str) or not isinstance(gait_type, str):
        raise GaitError(f"no shipped {gait_type!r} gait for robot {robot!r}")
    return Path(str(path))


def shipped_hybrid_gait(robot: str, gait_type: str = "running") -> HybridGait:
    """A shipped robot's shipped hybrid gait (RABBIT's running gait: ``"rabbit"``).

    Raises:
        GaitError: when the package ships no such gait.
    """
    path = shipped_hybrid_gait_path(robot, gait_type)
    if not path.is_file():
        raise GaitError(f"no shipped {gait_type} gait for robot {robot!r}")
    return load_hybrid_gait(path)


def load_any_gait(path: str | os.PathLike) -> BezierGait | HybridGait:
    """Read any gait file: versions 1 and 2 give a :class:`BezierGait`, version 3 a
    :class:`HybridGait`.

    Raises:
        GaitError: for a missing or unreadable file, invalid JSON, or any invalid field.
    """
    doc, where = _document(path)
    if isinstance(doc, dict) and doc.get("format_version") == HYBRID_FORMAT_VERSION:
        return hybrid_gait_from_document(doc, where)
    return gait_from_document(doc, where)
