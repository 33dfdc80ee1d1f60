"""The package's one JSON codec: Python, NumPy and non-finite values as strict JSON.

Every JSON the package writes goes through :func:`to_json` (the gait and library files, the
results' ``to_dict()``, the command line's ``--json``); :func:`dumps` is ``json.dumps`` of it.
The journal of :func:`~biped_pin.walking.distributed.distribute` is the one exception: it must
give back exactly what it was given (tuples, arrays, NaN), so it tags those instead.

The rules of :func:`to_json`:

* ``dict`` -> object with ``str`` keys; ``list`` and ``tuple`` -> array;
* a NumPy array -> nested arrays (``tolist()``), then the rules below per entry;
* ``float`` and NumPy floats -> a number, or ``null`` when NaN or infinite (strict JSON has
  neither);
* NumPy integers -> ``int``; ``bool`` and ``numpy.bool_`` -> ``true``/``false``;
* ``complex`` (and NumPy complex) -> ``[real, imag]``;
* ``None``, ``str`` and ``int`` as they are;
* anything else: ``TypeError`` (a value the package does not know how to write).
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

__all__ = ["dumps", "to_json"]


def to_json(value: Any) -> Any:
    """A strict-JSON copy of ``value`` (see the module for the rules); the input is not changed.

    Args:
        value: numbers, strings, ``None``, lists, tuples, dicts and NumPy arrays or scalars,
            nested.

    Returns:
        The same data made of ``dict``, ``list``, ``str``, ``int``, ``float`` (finite only),
        ``bool`` and ``None``.

    Raises:
        TypeError: for a value of another type (naming it).
    """
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (complex, np.complexfloating)):
        return [to_json(value.real), to_json(value.imag)]
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_json(value.tolist())
    raise TypeError(f"value {value!r} of type {type(value).__name__} is not JSON serialisable")


def dumps(value: Any, indent: int | None = 2) -> str:
    """``value`` as strict JSON text (:func:`to_json`, then ``json.dumps``; never NaN).

    Args:
        value: what :func:`to_json` takes.
        indent: spaces per nesting level (``None``: one line).

    Raises:
        TypeError: for a value :func:`to_json` cannot write.
    """
    return json.dumps(to_json(value), indent=indent, allow_nan=False)
