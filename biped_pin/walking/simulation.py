"""Hybrid simulation of a walking biped: :func:`simulate` validates a walk once and hands it to a
backend (:mod:`biped_pin.walking.backends`): continuous phases, touchdown events, impacts.

A walk that falls returns a :class:`WalkResult` whose ``status`` says how; nothing raises for a
failed walk.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from .._validation import as_state
from ..exceptions import ParameterError
from ..hzd.gait import default_scuff_band
from ..robot.model import PlanarBiped
from .backends import DEFAULT_BACKEND, Backend, get_backend
from .controller import Controller
from .results import (
    MAX_FULL_RECORD_STEPS,
    MAX_STEPS,
    SimulationOptions,
    Step,
    WalkResult,
    WalkSeries,
    WalkStatus,
)

__all__ = [
    "SimulationOptions",
    "Step",
    "WalkResult",
    "WalkSeries",
    "WalkStatus",
    "simulate",
    "walk_options",
]


def walk_options(
    biped: PlanarBiped, options: SimulationOptions | None = None, **overrides: object
) -> SimulationOptions:
    """``options`` (or the defaults) with ``overrides`` applied and the robot's own scuff band
    where none is given: what a backend walks with.

    Raises:
        ParameterError: for options that are not :class:`SimulationOptions` or an unknown
            override.
    """
    if options is not None and not isinstance(options, SimulationOptions):
        raise ParameterError(
            f"options must be a SimulationOptions, got {type(options).__name__} (keyword "
            "overrides such as rtol=1e-6 go directly to simulate)"
        )
    opts = options if options is not None else SimulationOptions()
    if overrides:
        try:
            opts = replace(opts, **overrides)
        except TypeError as exc:
            raise ParameterError(f"unknown simulation option: {exc}") from exc
    if opts.scuff_band is None:  # the robot's own: straight legs cross, knees clear
        opts = replace(opts, scuff_band=default_scuff_band(biped))
    return opts


def walk_backend(
    biped: object, controller: object, options: SimulationOptions, backend: str | Backend
) -> Backend:
    """The backend that walks ``biped`` under ``controller`` with ``options``, checked.

    Raises:
        ParameterError: for a robot that is not a PlanarBiped, a controller that is not a
            :class:`~biped_pin.Controller`, an unknown backend, or a pair it does not run.
        GaitError: when the controller's gait is not the robot's.
    """
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    if not isinstance(controller, Controller):
        raise ParameterError(
            "controller must be a Controller (FeedbackLinearization, JointPD, ClfQp, ...), got "
            f"{type(controller).__name__}"
        )
    chosen = get_backend(backend)
    chosen.check(biped, controller, options)
    controller.gait.outputs.check_robot(biped, "simulate")
    return chosen


def simulate(
    biped: PlanarBiped,
    controller: Controller,
    x0: object,
    steps: int = 10,
    options: SimulationOptions | None = None,
    perturbation: Callable[[int, np.ndarray], np.ndarray] | None = None,
    backend: str | Backend = DEFAULT_BACKEND,
    **option_overrides: object,
) -> WalkResult:
    """Walk ``steps`` steps from the post-impact state ``x0``.

    Args:
        biped: the robot that is simulated (it may differ from the one the gait was designed
            for: model mismatch).
        controller: the feedback controller (its gait defines the phase and the guard).
        x0: initial state ``[q, dq]`` right after an impact (rad, rad/s).
        steps: number of steps to take (>= 1).
        options: :class:`SimulationOptions`; keyword overrides (``guard="phase"``, ``rtol=...``)
            are applied on top.
        perturbation: optional ``f(step_index, x_plus) -> x_plus`` applied to each post-impact
            state before the next step (velocity kicks, state perturbations).
        backend: a name in :func:`~biped_pin.walking.backends.backend_names` or a
            :class:`~biped_pin.walking.backends.Backend`: ``"scipy"`` (the default: SciPy's
            DOP853 with the planar tree compiled per robot shape where it applies, equal to the
            reference to round-off), ``"pinocchio"`` (the reference: Pinocchio's algorithms in
            every sample) or ``"numba"`` (the whole walk compiled; equal to the reference to
            about 1e-9; its first use in a fresh environment compiles it for minutes).

    Returns:
        A :class:`WalkResult`; failures are reported in its status, never raised.

    Raises:
        StateError: for a malformed ``x0``.
        ParameterError: for bad options, a bad number of steps, or a backend that does not
            run this controller or terrain.
    """
    if not isinstance(steps, numbers.Integral) or isinstance(steps, bool) or steps < 1:
        raise ParameterError(f"steps must be a positive integer, got {steps!r}")
    steps = int(steps)
    if steps > MAX_STEPS:
        raise ParameterError(f"steps must be at most {MAX_STEPS}, got {steps}")
    if perturbation is not None and not callable(perturbation):
        raise ParameterError(
            "perturbation must be a function f(step_index, x_plus) -> x_plus, got "
            f"{type(perturbation).__name__}"
        )
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    opts = walk_options(biped, options, **option_overrides)
    chosen = walk_backend(biped, controller, opts, backend)
    x = as_state(x0, biped.nq, "x0")
    if opts.record == "full" and steps > MAX_FULL_RECORD_STEPS:
        raise ParameterError(
            f"{steps} steps with record='full' would keep every sample of every step (about "
            f"{steps * 30 / 1e3:.0f} MB); ask for at most {MAX_FULL_RECORD_STEPS} steps or use "
            "record='touchdowns'"
        )
    return chosen.walk(biped, controller, x, steps, opts, perturbation)
