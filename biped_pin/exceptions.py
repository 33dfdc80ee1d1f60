"""Exception hierarchy of biped-pin.

Every error the package raises on bad input is a :class:`BipedError`, so a caller can catch
the whole family with one ``except``. The subclasses say which part of the input was wrong.
Those about values also derive from :class:`ValueError` so that generic code that expects a
``ValueError`` for bad arguments keeps working.
"""

from __future__ import annotations

__all__ = [
    "BipedError",
    "BipedWarning",
    "DependencyError",
    "GaitError",
    "ModelError",
    "ParameterError",
    "StateError",
    "UnlimitedJointWarning",
]


class BipedError(Exception):
    """Base class of every error raised by biped-pin."""


class ModelError(BipedError):
    """A robot description (URDF file or :class:`~biped_pin.PlanarBipedDescription`) is unusable.

    Raised for a missing or unreadable URDF file, text that is not URDF XML, a missing joint or
    frame, a joint of the wrong type or axis, or masses that the model cannot use.
    """


class ParameterError(BipedError, ValueError):
    """A tunable or physical parameter is out of its documented range."""


class StateError(BipedError, ValueError):
    """A state, configuration, velocity or torque has the wrong shape or a non-finite entry."""


class GaitError(BipedError, ValueError):
    """A gait (Bezier coefficients, gait file) is malformed or inconsistent with the model."""


class DependencyError(BipedError, ImportError):
    """An optional dependency that a feature needs is not installed (the message says which, and
    the ``pip install`` that brings it)."""


class BipedWarning(UserWarning):
    """Base class of every warning biped-pin issues (``warnings.simplefilter("error",
    BipedWarning)`` turns them all into errors)."""


class UnlimitedJointWarning(BipedWarning):
    """A leg joint has no position limits: the gait optimizer cannot keep it physical (a knee
    may bend backward). Give limits in the URDF or the description's ``[limits]``, or mark the
    knee (``knee = "..."`` in its ``[[legs]]`` table)."""
