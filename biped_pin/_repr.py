"""One-line reprs of the result records (internal).

A result's default dataclass repr prints every sample array (tens of kilobytes for one walk);
:func:`compact_repr` prints one short line instead: numbers, words and short sequences as they
are, arrays as their shape, long sequences as their length, nested records by their class.
"""

from __future__ import annotations

import dataclasses
import enum
import numbers
from collections.abc import Sequence

import numpy as np

__all__ = ["compact_repr"]

#: Significant digits of a number in a repr.
REPR_DIGITS = 6
#: Longest text shown whole [characters]; longer text ends in "...".
MAX_TEXT = 80
#: Longest sequence of plain numbers or words shown whole [items].
MAX_ITEMS = 4


def _text(text: str) -> str:
    return repr(text if len(text) <= MAX_TEXT else text[: MAX_TEXT - 3] + "...")


def _plain(value: object) -> str | None:
    """A number, word, enum or None as a short text, or None for anything else."""
    if value is None or isinstance(value, bool | np.bool_):
        return repr(bool(value) if value is not None else None)
    if isinstance(value, enum.Enum):
        return repr(value.value)
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return format(float(value), f".{REPR_DIGITS}g")
    if isinstance(value, str):
        return _text(value)
    return None


def _short(value: object) -> str:
    """``value`` in a few characters."""
    plain = _plain(value)
    if plain is not None:
        return plain
    if isinstance(value, np.ndarray):
        if value.ndim == 1 and value.size <= MAX_ITEMS and value.dtype.kind in "biuf":
            return _items(list(value), "[{}]") or "<array>"
        return f"<array {'x'.join(map(str, value.shape)) or 'scalar'}>"
    if isinstance(value, Sequence):
        brackets = "[{}]" if isinstance(value, list) else "({})"
        return _items(value, brackets) or f"<{len(value)} items>"
    if isinstance(value, dict):
        return f"<{len(value)} entries>"
    return f"<{type(value).__name__}>"


def _items(values: Sequence, brackets: str) -> str | None:
    """A short sequence of plain items in ``brackets``, or None when it is not one."""
    if len(values) > MAX_ITEMS:
        return None
    items = [_plain(v) for v in values]
    if any(i is None for i in items):
        return None
    text = brackets.format(", ".join(items))
    return text if len(text) <= MAX_TEXT else None


def compact_repr(record: object, *names: str, **values: object) -> str:
    """``Class(name=value, ...)`` on one line for the dataclass ``record``.

    Args:
        record: a dataclass instance.
        names: the fields (or properties) to show, in order; none (and no ``values``): every
            field shown by the default repr.
        values: more figures to show after them, by name (a count, a nested record's status).

    Returns:
        The line: numbers to 6 significant digits, enums by their value, text cut at 80
        characters, arrays as ``<array 51x6>`` (up to 4 numbers as a list), sequences of up to
        4 plain items whole and longer ones as ``<N items>``, other objects as ``<ClassName>``.
    """
    if not names and not values:
        names = tuple(f.name for f in dataclasses.fields(record) if f.repr)
    shown = {**{n: getattr(record, n) for n in names}, **values}
    fields = ", ".join(f"{k}={_short(v)}" for k, v in shown.items())
    return f"{type(record).__name__}({fields})"
