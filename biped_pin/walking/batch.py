"""Many walks at once: the same robot and controller from many starts, in one compiled call.

:func:`simulate_batch` is what the robustness studies and the Poincare Jacobian use: each walk
keeps only its touchdowns (pre- and post-impact states, rates, periods, lengths), and with the
compiled backend the walks run in parallel threads inside one kernel call per thread. The
``"pinocchio"`` backend walks them one after the other with :func:`~biped_pin.simulate` (the
reference the tests compare against).
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, replace

import numpy as np

from .._validation import finite_array
from ..exceptions import ParameterError
from ..hzd.gait import default_scuff_band
from ..robot.impact import ImpactResult
from ..robot.model import PlanarBiped
from .backends import BACKENDS
from .results import MAX_STEPS, SimulationOptions, WalkStatus, _ending, _Failure, _impact_ending
from .simulation import simulate

__all__ = ["MAX_BATCH_WALKS", "BatchResult", "simulate_batch"]

#: Most walks one batch may hold (its tables grow with walks x steps).
MAX_BATCH_WALKS = 1_000_000


@dataclass(frozen=True)
class BatchResult:
    """The outcome of :func:`simulate_batch`: one row per start.

    Attributes:
        statuses: how each walk ended.
        messages: the same in words (as :attr:`~biped_pin.WalkResult.message`).
        steps_completed: finished steps (touchdown and a valid impact) per walk.
        x_minus: pre-impact states, shape (N, steps, 2 n) [rad, rad/s]; NaN past a walk's end.
        x_plus: post-impact states after the leg swap, likewise.
        dtheta_minus: phase-variable rate at each touchdown [rad/s], shape (N, steps).
        period: duration of each step [s], shape (N, steps).
        step_length: length of each step [m], shape (N, steps).
        end_time: time at which each walk ended [s], shape (N,).
        backend: the backend that walked them.
    """

    statuses: tuple[WalkStatus, ...]
    messages: tuple[str, ...]
    steps_completed: np.ndarray
    x_minus: np.ndarray
    x_plus: np.ndarray
    dtheta_minus: np.ndarray
    period: np.ndarray
    step_length: np.ndarray
    end_time: np.ndarray
    backend: str

    @property
    def completed(self) -> np.ndarray:
        """True for each walk that took every step, shape (N,)."""
        return np.array([s is WalkStatus.COMPLETED for s in self.statuses], dtype=bool)

    def __len__(self) -> int:
        return len(self.statuses)


def simulate_batch(
    biped: PlanarBiped,
    controller: object,
    starts: object,
    steps: int = 10,
    options: SimulationOptions | None = None,
    backend: str = "numba",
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
    if backend not in BACKENDS:
        raise ParameterError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    n2 = 2 * biped.nq
    X0 = finite_array(starts, f"starts (an (N, {n2}) array of post-impact states)")
    if X0.ndim == 1:
        X0 = X0[None, :]
    if X0.ndim != 2 or X0.shape[1] != n2 or X0.shape[0] < 1:
        raise ParameterError(f"starts must have shape (N, {n2}), got {X0.shape}")
    if X0.shape[0] > MAX_BATCH_WALKS:
        raise ParameterError(f"a batch holds at most {MAX_BATCH_WALKS} walks, got {X0.shape[0]}")
    if not isinstance(steps, numbers.Integral) or isinstance(steps, bool) or steps < 1:
        raise ParameterError(f"steps must be a positive integer, got {steps!r}")
    if steps > MAX_STEPS:
        raise ParameterError(f"steps must be at most {MAX_STEPS}, got {steps}")
    if threads is not None and (
        not isinstance(threads, int) or isinstance(threads, bool) or threads < 1
    ):
        raise ParameterError(f"threads must be None or a positive integer, got {threads!r}")
    if options is not None and not isinstance(options, SimulationOptions):
        raise ParameterError(f"options must be a SimulationOptions, got {type(options).__name__}")
    opts = replace(options or SimulationOptions(), record="touchdowns")
    if opts.scuff_band is None:
        opts = replace(opts, scuff_band=default_scuff_band(biped))
    N = X0.shape[0]
    shape = (N, steps)
    out = {
        "x_minus": np.full((*shape, n2), np.nan),
        "x_plus": np.full((*shape, n2), np.nan),
        "dtheta_minus": np.full(shape, np.nan),
        "period": np.full(shape, np.nan),
        "step_length": np.full(shape, np.nan),
    }
    completed = np.zeros(N, dtype=int)
    end_time = np.full(N, np.nan)
    statuses: list[WalkStatus] = []
    messages: list[str] = []
    if backend == "pinocchio":
        for i, x0 in enumerate(X0):
            walk = simulate(biped, controller, x0, steps, opts)
            for k, s in enumerate(walk.finished_steps):
                out["x_minus"][i, k] = s.x_minus
                out["x_plus"][i, k] = s.x_plus
                out["dtheta_minus"][i, k] = s.dtheta_minus
                out["period"][i, k] = s.period
                out["step_length"][i, k] = s.step_length
            completed[i] = len(walk.finished_steps)
            end_time[i] = walk.failed_time if walk.failed_time is not None else walk.steps[-1].t[-1]
            statuses.append(walk.status)
            messages.append(walk.message)
        return BatchResult(
            tuple(statuses), tuple(messages), completed, **out, end_time=end_time, backend=backend
        )
    simulate(biped, controller, X0[0], 1, opts, backend="numba")  # validates the pair
    from .backends import compiled

    C = compiled

    codes, tables, counts, finals = C.walk_batch(biped, controller, X0, steps, opts, threads)
    n = biped.nq
    o = C.N_STEP_FIGURES
    for i in range(N):
        taken = int(counts[i])
        table = tables[i, :taken]
        done = table[:, C.S_TOUCHDOWN] != 0.0
        if opts.contact_checks:
            done &= table[:, C.S_IMPACT_OK] != 0.0
        k = int(done.sum())
        completed[i] = k
        out["x_minus"][i, :k] = table[:k, o : o + n2]
        out["x_plus"][i, :k] = table[:k, o + n2 : o + 2 * n2]
        out["dtheta_minus"][i, :k] = table[:k, C.S_DTHETA]
        out["period"][i, :k] = table[:k, C.S_PERIOD]
        out["step_length"][i, :k] = table[:k, C.S_LENGTH]
        status, code = int(codes[i, 0]), int(codes[i, 1])
        end_time[i] = finals[i, 1]
        if status == 0:
            statuses.append(WalkStatus.COMPLETED)
            messages.append(f"walked {steps} step{'s' if steps != 1 else ''}")
            continue
        if code == int(_Failure.IMPACT):
            row = table[taken - 1]
            impact = ImpactResult(
                x_minus=row[o : o + n2].copy(),
                x_plus=row[o + n2 : o + 2 * n2].copy(),
                impulse=row[o + 2 * n2 : o + 2 * n2 + 2].copy(),
                swing_foot_velocity=row[o + 2 * n2 + 2 : o + 2 * n2 + 4].copy(),
                dqe_plus=row[o + 2 * n2 + 4 : o + 2 * n2 + 6 + n].copy(),
            )
            ending = _impact_ending(impact, finals[i, 1], opts)
        else:
            ending = _ending(code, finals[i, 0], finals[i, 1], opts)
        failed_step = int(codes[i, 2])
        statuses.append(ending.status)
        messages.append(
            f"{ending.status.value} at step {failed_step}, t = {ending.t:.4f} s: {ending.reason}"
        )
    return BatchResult(
        tuple(statuses), tuple(messages), completed, **out, end_time=end_time, backend=backend
    )
