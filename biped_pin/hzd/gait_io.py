"""Gait files: self-describing JSON for Bezier gaits.

A gait file carries, beside the coefficients, everything needed to read it without this package:
the format and its version, the convention (phase, outputs, Bezier basis, relabel map), the
Bezier order and coefficient layout, the joint order, the model parameters the gait was designed
for, and the figures of its periodic orbit on that model. :func:`load_gait` validates every field
and names the one that is wrong.
"""

from __future__ import annotations

import json
import math
import os
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import atomic_write_text
from ..exceptions import GaitError
from ..robot.parameters import BipedParameters
from .gait import MIN_BEZIER_ORDER, BezierGait

if TYPE_CHECKING:
    from ..robot.model import PlanarBiped

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "default_gait", "load_gait", "save_gait"]

FORMAT_NAME = "biped-pin gait"
FORMAT_VERSION = 1
DEFAULT_GAIT_NAME = "default_gait.json"
JOINT_ORDER = ["q1", "q2", "q3"]
CONVENTION = {
    "document": "biped-pin CONVENTIONS.md",
    "units": "SI, angles in rad",
    "coordinates": (
        "q1: absolute stance-leg angle (hip at [-r sin q1, r cos q1]); q2: swing leg relative to "
        "the stance leg; q3: torso relative to the stance leg"
    ),
    "phase": "s = (q1 - theta_plus) / (theta_minus - theta_plus); 0 after impact, 1 at touchdown",
    "outputs": "y = [q2 - h2(s), q3 - h3(s)]",
    "bezier": "h_i(s) = sum_k alpha[i][k] * C(M, k) * s^k * (1 - s)^(M - k)",
    "relabel": [[1, 1, 0], [0, -1, 0], [0, -1, 1]],
}
COEFFICIENT_LAYOUT = "alpha[i][k]: row i = 0 for q2, i = 1 for q3; column k = 0..M (Bezier index)"


def _orbit_figures(biped: PlanarBiped, gait: BezierGait) -> dict:
    from .zero_dynamics import ZeroDynamics  # the orbit figures are analysis of this gait

    return ZeroDynamics(biped, gait).periodic_orbit().figures()


def gait_document(gait: BezierGait, biped: PlanarBiped) -> dict:
    """The JSON document of ``gait`` designed for ``biped`` (see the module docstring)."""
    params = getattr(biped, "params", None)
    metadata = {k: v for k, v in gait.metadata.items() if k not in ("model", "orbit")}
    return {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "convention": CONVENTION,
        "joint_order": JOINT_ORDER,
        "bezier_order": gait.order,
        "coefficient_layout": COEFFICIENT_LAYOUT,
        "phase": {"variable": "q1", "theta_plus": gait.theta_plus, "theta_minus": gait.theta_minus},
        "alpha": gait.alpha.tolist(),
        "model": {
            "name": biped.description.name,
            "parameters": None if params is None else dict(params.__dict__),
        },
        "orbit": _orbit_figures(biped, gait),
        "metadata": json.loads(json.dumps(metadata, default=_jsonable)),
    }


def _strict(value: Any) -> Any:
    """A copy of a JSON-ready value with non-finite floats replaced by None (null)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_strict(v) for v in value]
    return value


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"metadata value {value!r} is not JSON serialisable")


def _design_model(gait: BezierGait) -> PlanarBiped:
    """The model recorded in the gait, else the shipped robot."""
    from ..robot.robots import ThreeLinkBiped

    params = gait.designed_for
    if isinstance(params, BipedParameters):
        return ThreeLinkBiped.from_parameters(params)
    return ThreeLinkBiped()


def save_gait(path: str | os.PathLike, gait: BezierGait, biped: PlanarBiped | None = None) -> Path:
    """Write ``gait`` (designed for ``biped``) to ``path`` as JSON, atomically.

    ``biped=None`` takes the model recorded in ``gait.metadata["model"]``, else the shipped robot.

    Raises:
        GaitError: when the folder does not exist or cannot be written, or the metadata is not
            JSON serialisable.
    """
    dest = Path(path)
    if biped is None:
        biped = _design_model(gait)
    try:
        # Strict JSON: the NaN figures of a gait without an orbit are written as null.
        text = json.dumps(_strict(gait_document(gait, biped)), indent=2, allow_nan=False) + "\n"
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


def gait_from_document(doc: Any, where: str = "gait document") -> BezierGait:
    """Validate a parsed gait document and build its :class:`BezierGait`.

    Raises:
        GaitError: naming the first field that is missing, of the wrong type or inconsistent.
    """
    if not isinstance(doc, dict):
        raise GaitError(f"{where}: the top level must be a JSON object")
    _expect(doc, "format", str, FORMAT_NAME, where)
    version = _require(doc, "format_version", int, where)
    if version != FORMAT_VERSION:
        raise GaitError(
            f"{where}: format_version {version} is not supported (this biped-pin reads version "
            f"{FORMAT_VERSION})"
        )
    convention = _require(doc, "convention", dict, where)
    for key in ("phase", "outputs", "bezier", "relabel"):
        if convention.get(key) != CONVENTION[key]:
            raise GaitError(
                f"{where}: convention field '{key}' is {convention.get(key)!r}; biped-pin's "
                f"convention is {CONVENTION[key]!r}"
            )
    _expect(doc, "joint_order", list, JOINT_ORDER, where)
    _expect(doc, "coefficient_layout", str, COEFFICIENT_LAYOUT, where)
    order = _require(doc, "bezier_order", int, where)
    if order < MIN_BEZIER_ORDER:
        raise GaitError(f"{where}: field 'bezier_order' must be an integer >= {MIN_BEZIER_ORDER}")
    phase = _require(doc, "phase", dict, where)
    if phase.get("variable") != "q1":
        raise GaitError(
            f"{where}: phase field 'variable' must be 'q1', got {phase.get('variable')!r}"
        )
    theta_plus = _number(phase, "theta_plus", f"{where}: phase")
    theta_minus = _number(phase, "theta_minus", f"{where}: phase")
    alpha_raw = _require(doc, "alpha", list, where)
    rows_ok = all(isinstance(row, list) for row in alpha_raw)
    entries = [v for row in alpha_raw for v in row] if rows_ok else []
    if not rows_ok or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in entries
    ):
        raise GaitError(f"{where}: field 'alpha' must be a 2 x (M+1) array of numbers")
    try:
        alpha = np.array(alpha_raw, dtype=float)
    except (TypeError, ValueError) as exc:  # ragged rows
        raise GaitError(f"{where}: field 'alpha' must be a 2 x (M+1) array of numbers") from exc
    if alpha.shape != (2, order + 1):
        raise GaitError(
            f"{where}: field 'alpha' has shape {alpha.shape}; bezier_order {order} needs "
            f"(2, {order + 1})"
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
    orbit = _require(doc, "orbit", dict, where)
    exists = orbit.get("exists", True)
    if not isinstance(exists, bool):
        raise GaitError(f"{where}: orbit field 'exists' must be true or false, got {exists!r}")
    for key in ("dtheta_minus", "period", "step_length", "speed", "slope"):
        value = orbit.get(key)
        if value is None and not exists:
            continue  # no orbit: its figures are null
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise GaitError(f"{where}: orbit field '{key}' must be a number, got {value!r}")
    metadata = doc.get("metadata", {})
    if not isinstance(metadata, dict):
        raise GaitError(f"{where}: field 'metadata' must be an object")
    try:
        return BezierGait(
            alpha,
            theta_plus,
            theta_minus,
            metadata={
                **metadata,
                "model": {"name": model["name"], "parameters": params},
                "orbit": orbit,
            },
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
    p = Path(path)
    if not p.is_file():
        raise GaitError(f"gait file not found: {p}")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise GaitError(f"cannot read gait file {p}: {exc}") from exc
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise GaitError(f"gait file {p} is not valid JSON: {exc}") from exc
    return gait_from_document(doc, f"gait file {p}")


def default_gait_path() -> Path:
    """Path of the gait shipped with the package."""
    return Path(str(resources.files("biped_pin").joinpath("data", DEFAULT_GAIT_NAME)))


def default_gait() -> BezierGait:
    """The energy-optimal gait shipped with the package (see ``scripts/make_default_gait.py``)."""
    return load_gait(default_gait_path())
