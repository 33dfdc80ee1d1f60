"""What a simulation backend is: the :class:`Backend` protocol every backend module implements.

A backend walks a robot under a controller (:meth:`Backend.walk`), walks many starts at once
(:meth:`Backend.walk_batch`), and gives its control law to another simulator (MuJoCo calls
:meth:`Backend.control_law`). :meth:`Backend.check` says, before any work, whether it runs a
pair of robot and controller with these options: the rules of what a backend runs live in its
``check`` alone. :func:`biped_pin.simulate` and :func:`biped_pin.simulate_batch` validate their
arguments once and hand them over; a third backend is one module with one such object and one
entry in :data:`biped_pin.walking.backends.REGISTRY`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from ...exceptions import ParameterError

if TYPE_CHECKING:
    from ...robot.model import PlanarBiped
    from ..controller import Controller
    from ..results import BatchResult, SimulationOptions, WalkResult

__all__ = ["Backend", "ControlLaw", "Perturbation", "require_feedback_linearization"]

#: ``x -> (u, failure)``: the inputs [N m] at the state ``[q, dq]`` and, when the controller
#: could not compute its law there, why ("" otherwise).
ControlLaw = Callable[[np.ndarray], tuple[np.ndarray, str]]
#: ``f(step_index, x_plus) -> x_plus``: a change of each post-impact state (kicks).
Perturbation = Callable[[int, np.ndarray], np.ndarray]


@runtime_checkable
class Backend(Protocol):
    """A simulation backend (see the module's description).

    Attributes:
        name: the name ``backend=`` takes.
        description: one line on what it is.
        parallel: its ``walk_batch`` walks in parallel threads (studies hand it whole batches
            instead of one walk per worker process).
    """

    name: str
    description: str
    parallel: bool

    def check(self, biped: PlanarBiped, controller: Controller, options: SimulationOptions) -> None:
        """Raise :class:`~biped_pin.exceptions.ParameterError` naming what this backend does not
        run (a controller type, a terrain, ...); return None when it runs them."""

    def walk(
        self,
        biped: PlanarBiped,
        controller: Controller,
        x0: np.ndarray,
        steps: int,
        options: SimulationOptions,
        perturbation: Perturbation | None,
    ) -> WalkResult:
        """Walk ``steps`` steps from the post-impact state ``x0`` (arguments validated)."""

    def walk_batch(
        self,
        biped: PlanarBiped,
        controller: Controller,
        starts: np.ndarray,
        steps: int,
        options: SimulationOptions,
        threads: int | None,
    ) -> BatchResult:
        """Walk ``steps`` steps from each row of ``starts``, keeping the touchdowns."""

    def control_law(
        self, biped: PlanarBiped, controller: Controller, options: SimulationOptions
    ) -> ControlLaw:
        """The controller's law as this backend computes it, for another simulator."""


def require_feedback_linearization(backend: str, controller: object) -> None:
    """The rule of backends whose compiled loop holds feedback linearization only.

    Raises:
        ParameterError: when ``controller`` is another controller.
    """
    from ..controller import FeedbackLinearization

    if type(controller) is not FeedbackLinearization:
        raise ParameterError(
            f"the {backend} backend runs FeedbackLinearization only, not "
            f"{type(controller).__name__} (use backend='pinocchio')"
        )
