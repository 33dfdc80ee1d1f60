"""Small input checks shared by the public functions (internal)."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from .exceptions import ParameterError, StateError

#: The largest joint angle [rad] and joint rate [rad/s] a state of a walking robot may hold:
#: beyond them a state is a typo or an overflow, and the integrator would fail deep inside.
MAX_STATE_ANGLE = 100.0
MAX_STATE_RATE = 1000.0


def as_state(value: object, n: int, name: str) -> np.ndarray:
    """``value`` as a state ``[q, dq]`` of ``n`` coordinates: finite, ``|q| <=``
    :data:`MAX_STATE_ANGLE` and ``|dq| <=`` :data:`MAX_STATE_RATE`.

    Raises:
        StateError: naming the entry out of range.
    """
    x = as_vector(value, 2 * n, name)
    for part, bound, unit, offset in (
        (x[:n], MAX_STATE_ANGLE, "rad", 0),
        (x[n:], MAX_STATE_RATE, "rad/s", n),
    ):
        big = np.flatnonzero(np.abs(part) > bound)
        if big.size:
            i = int(big[0]) + offset
            raise StateError(
                f"{name}[{i}] = {x[i]:.3g} {unit} is out of range: a state holds angles within "
                f"+-{MAX_STATE_ANGLE:g} rad and rates within +-{MAX_STATE_RATE:g} rad/s"
            )
    return x


def as_vector(value: object, size: int, name: str) -> np.ndarray:
    """Return ``value`` as a new finite float vector of length ``size``.

    Raises:
        StateError: when the value is not numeric, has another shape, or holds NaN/inf.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise StateError(
            f"{name} must be a numeric vector of length {size}, got {value!r}"
        ) from exc
    if raw.dtype.kind not in "iuf":  # no strings, booleans, objects or complex numbers
        raise StateError(
            f"{name} must be a vector of {size} real numbers, got {value!r} (dtype {raw.dtype})"
        )
    vec = np.array(raw, dtype=float)  # a copy: callers never mutate the input
    if vec.shape != (size,):
        raise StateError(
            f"{name} must have shape ({size},), got shape {vec.shape}; "
            f"pass a flat sequence of {size} numbers"
        )
    if not np.isfinite(vec).all():
        bad = [i for i in range(size) if not math.isfinite(vec[i])]
        raise StateError(f"{name} has non-finite entries at indices {bad}: {vec.tolist()}")
    return vec


def _number(value: float, name: str, unit: str, strict: bool) -> float:
    """``value`` as a finite float, > 0 when ``strict`` else >= 0."""
    bound = ">" if strict else ">="
    if isinstance(value, (str, bytes, bool)):
        raise ParameterError(f"{name} must be a finite number {bound} 0 {unit}, got {value!r}")
    try:
        val = float(value)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be a number in {unit}, got {value!r}") from exc
    if not math.isfinite(val) or val < 0.0 or (strict and val == 0.0):
        raise ParameterError(f"{name} must be a finite number {bound} 0 {unit}, got {value!r}")
    return val


def positive(value: float, name: str, unit: str) -> float:
    """Check that ``value`` is a finite number > 0 and return it as float."""
    return _number(value, name, unit, strict=True)


def nonnegative(value: float, name: str, unit: str) -> float:
    """Check that ``value`` is a finite number >= 0 and return it as float."""
    return _number(value, name, unit, strict=False)


def instance(value: object, kind: type | tuple[type, ...], name: str) -> None:
    """Raise :class:`ParameterError` unless ``value`` is a ``kind``."""
    if not isinstance(value, kind):
        names = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
        raise ParameterError(f"{name} must be a {names}, got {type(value).__name__}")


def as_path(value: object, name: str) -> Path:
    """``value`` as a path: a string or an ``os.PathLike``, else :class:`ParameterError`."""
    if isinstance(value, bytes) or not isinstance(value, (str, os.PathLike)):
        raise ParameterError(f"{name} must be a file path, got {value!r}")
    return Path(value)


def finite(value: object, name: str, unit: str, error: type = ParameterError) -> float:
    """``value`` as a finite float (not a boolean or a string), else ``error``."""
    said = f"{name} must be a finite number" + (f" in {unit}" if unit else "")
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise error(f"{said}, got {value!r}")
    try:
        val = float(value)
    except (TypeError, ValueError) as exc:
        raise error(f"{said}, got {value!r}") from exc
    if not math.isfinite(val):
        raise error(f"{said}, got {value!r}")
    return val


def real_array(value: object, name: str, error: type = StateError) -> np.ndarray:
    """``value`` as a new float array of real numbers (no strings, booleans, objects)."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise error(f"{name} must be real numbers, got {value!r}") from exc
    if raw.dtype.kind not in "iuf":
        raise error(f"{name} must be real numbers, got {value!r}")
    return np.array(raw, dtype=float)


def finite_array(value: object, name: str, error: type = StateError) -> np.ndarray:
    """``value`` as a new float array of finite real numbers (no strings, booleans, NaN)."""
    out = real_array(value, name, error)
    if not np.isfinite(out).all():
        raise error(f"{name} must be finite, got {value!r}")
    return out


def is_real(value: object) -> bool:
    """A real Python or numpy number, not a boolean (True is an int to Python, not a number of
    kilograms)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def phase_band(band: object, name: str) -> tuple[float, float]:
    """``band`` as a pair ``(low, high)`` of phases with ``0 <= low <= high <= 1``.

    Raises:
        ParameterError: otherwise, naming ``name``.
    """
    if (
        not isinstance(band, (tuple, list))
        or len(band) != 2
        or not all(is_real(v) and math.isfinite(v) for v in band)
        or not 0.0 <= band[0] <= band[1] <= 1.0
    ):
        raise ParameterError(
            f"{name} must be a pair (low, high) of numbers with 0 <= low <= high <= 1, got {band!r}"
        )
    return float(band[0]), float(band[1])
