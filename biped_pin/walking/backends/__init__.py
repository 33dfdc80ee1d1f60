"""Simulation backends: one module per backend behind ``backend=`` (see :class:`Backend`).

- ``"scipy"`` (the default): SciPy's Fortran DOP853 and the reference's event location, watchers
  and impact (:mod:`~biped_pin.walking.backends.reference`); the right-hand side and the samples
  come from the robot's planar tree compiled per robot shape where that fast path applies (the
  simulated robot is the controller's model, feedback linearization on (theta, outputs), no
  torque limit, flat ground) and from Pinocchio otherwise. Equal to ``"pinocchio"`` to round-off
  (the tests check it).
- ``"pinocchio"``: the reference. The same integrator with Pinocchio's algorithms in every
  sample and no compiled code.
- ``"numba"``: the whole hybrid closed loop compiled
  (:mod:`~biped_pin.walking.backends.compiled`): the planar tree read from the same Pinocchio
  model at load time and checked against it (:mod:`biped_pin.robot.planar_tree`), the
  controller, a port of the same DOP853 with the same step-size control, touchdown location,
  contact checks, impact and leg swap; it also walks batches of starts in parallel threads.

:data:`REGISTRY` maps each name to where its backend object lives, imported on first use (the
compiled backend's module imports numba). :func:`get_backend` resolves a name or takes a
:class:`Backend` object as it is; :func:`register_backend` adds one.
"""

from __future__ import annotations

import importlib

from ...exceptions import ParameterError
from .base import Backend, ControlLaw, Perturbation, require_feedback_linearization

#: The built-in backends' names, the default first.
BACKENDS = ("scipy", "pinocchio", "numba")
#: The backend ``simulate`` uses when none is named.
DEFAULT_BACKEND = "scipy"

#: name -> "module:attribute" of a built-in backend, or a registered Backend object.
REGISTRY: dict[str, str | Backend] = {
    "scipy": "biped_pin.walking.backends.reference:SCIPY",
    "pinocchio": "biped_pin.walking.backends.reference:PINOCCHIO",
    "numba": "biped_pin.walking.backends.compiled:NUMBA",
}

__all__ = [
    "BACKENDS",
    "DEFAULT_BACKEND",
    "REGISTRY",
    "Backend",
    "ControlLaw",
    "Perturbation",
    "backend_names",
    "get_backend",
    "register_backend",
    "require_feedback_linearization",
]


def backend_names() -> tuple[str, ...]:
    """The names ``backend=`` takes: the built-in ones and any registered since."""
    return tuple(REGISTRY)


def get_backend(backend: str | Backend) -> Backend:
    """The backend object of a name in :data:`REGISTRY`, or ``backend`` itself.

    Raises:
        ParameterError: for an unknown name or an object that is not a :class:`Backend`.
    """
    if isinstance(backend, str):
        entry = REGISTRY.get(backend)
        if entry is None:
            raise ParameterError(f"backend must be one of {backend_names()}, got {backend!r}")
        if isinstance(entry, str):
            module, _, attribute = entry.partition(":")
            entry = getattr(importlib.import_module(module), attribute)
        return entry
    if not isinstance(backend, Backend):
        raise ParameterError(
            f"backend must be a name in {backend_names()} or a Backend, got "
            f"{type(backend).__name__}"
        )
    return backend


def register_backend(backend: Backend) -> None:
    """Add ``backend`` under its ``name`` (replacing none of the built-in ones).

    Raises:
        ParameterError: for an object that is not a :class:`Backend` or a name already taken.
    """
    if not isinstance(backend, Backend):
        raise ParameterError(f"a backend must implement Backend, got {type(backend).__name__}")
    name = getattr(backend, "name", None)
    if not isinstance(name, str) or not name:
        raise ParameterError("a backend needs a non-empty str name")
    if name in REGISTRY:
        raise ParameterError(f"a backend named {name!r} is already registered")
    REGISTRY[name] = backend
