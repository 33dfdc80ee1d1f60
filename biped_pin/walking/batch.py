"""Many walks at once: the same robot and controller from many starts.

:func:`simulate_batch` is what the robustness studies and the Poincare Jacobian use: each walk
keeps only its touchdowns (pre- and post-impact states, rates, periods, lengths). It validates
once and hands the walks to the backend's
:meth:`~biped_pin.walking.backends.Backend.walk_batch`: the compiled backend walks them in
parallel threads inside one kernel call per thread; the SciPy backends one after the other.
"""

from __future__ import annotations

import numbers
from dataclasses import replace

import numpy as np

from .._validation import MAX_STATE_ANGLE, MAX_STATE_RATE, as_state, finite_array
from ..exceptions import ParameterError
from ..robot.model import PlanarBiped
from .backends import Backend
from .results import MAX_STEPS, BatchResult, SimulationOptions
from .simulation import walk_backend, walk_options

__all__ = ["MAX_BATCH_WALKS", "MAX_BATCH_WALK_STEPS", "BatchResult", "simulate_batch"]

#: Most walks one batch may hold.
MAX_BATCH_WALKS = 1_000_000
#: Most walk-steps (walks x steps) one batch may ask for: its tables grow with the product (at
#: this bound RABBIT's compiled step table is about 350 MB; each factor alone allowed TiB).
MAX_BATCH_WALK_STEPS = 1_000_000


def simulate_batch(
    biped: PlanarBiped,
    controller: object,
    starts: object,
    steps: int = 10,
    options: SimulationOptions | None = None,
    backend: str | Backend = "numba",
    threads: int | None = None,
) -> BatchResult:
    """Walk ``steps`` steps from each post-impact state in ``starts``.

    Args:
        biped: the simulated robot.
        controller: the controller (a :class:`~biped_pin.FeedbackLinearization`).
        starts: post-impact states, shape (N, 2 n) [rad, rad/s].
        steps: steps per walk (1 to :data:`~biped_pin.walking.simulation.MAX_STEPS`).
        options: simulator options (``record`` is ignored: only touchdowns are kept).
        backend: ``"numba"`` (parallel threads) or ``"pinocchio"`` (one walk after the other).
        threads: threads of the compiled backend (``None``: one per core).

    Raises:
        ParameterError: for bad starts, steps, options, backend or threads.
    """
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    n2 = 2 * biped.nq
    X0 = finite_array(starts, f"starts (an (N, {n2}) array of post-impact states)")
    if X0.ndim == 1:
        X0 = X0[None, :]
    if X0.ndim != 2 or X0.shape[1] != n2 or X0.shape[0] < 1:
        raise ParameterError(f"starts must have shape (N, {n2}), got {X0.shape}")
    bad = np.flatnonzero(
        (np.abs(X0[:, : biped.nq]) > MAX_STATE_ANGLE).any(axis=1)
        | (np.abs(X0[:, biped.nq :]) > MAX_STATE_RATE).any(axis=1)
    )
    if bad.size:  # the first one, named as a single start would be
        as_state(X0[bad[0]], biped.nq, f"starts[{int(bad[0])}]")
    if X0.shape[0] > MAX_BATCH_WALKS:
        raise ParameterError(f"a batch holds at most {MAX_BATCH_WALKS} walks, got {X0.shape[0]}")
    if not isinstance(steps, numbers.Integral) or isinstance(steps, bool) or steps < 1:
        raise ParameterError(f"steps must be a positive integer, got {steps!r}")
    if steps > MAX_STEPS:
        raise ParameterError(f"steps must be at most {MAX_STEPS}, got {steps}")
    if X0.shape[0] * int(steps) > MAX_BATCH_WALK_STEPS:
        raise ParameterError(
            f"{X0.shape[0]} walks x {steps} steps = {X0.shape[0] * int(steps)} walk-steps: a batch "
            f"holds at most {MAX_BATCH_WALK_STEPS} (its tables grow with the product); split it"
        )
    if threads is not None and (
        not isinstance(threads, int) or isinstance(threads, bool) or threads < 1
    ):
        raise ParameterError(f"threads must be None or a positive integer, got {threads!r}")
    opts = replace(walk_options(biped, options), record="touchdowns")
    chosen = walk_backend(biped, controller, opts, backend)
    return chosen.walk_batch(biped, controller, X0, int(steps), opts, threads)
