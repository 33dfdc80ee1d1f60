"""Full-order Poincare analysis of the closed-loop walk on the touchdown section.

The return map P takes a pre-impact state on the touchdown section to the next one (impact, leg
swap, one closed-loop step). Its fixed point is found by Newton's method with the Jacobian of P
by central differences restricted to the section; the eigenvalues of that Jacobian decide
stability (all ``|lambda| < 1``). The section is parametrized by all coordinates but one, the one
that the guard depends on most; that coordinate is solved for on the guard.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from .._repr import compact_repr
from .._validation import as_vector, instance
from ..codec import to_json
from ..exceptions import ParameterError
from ..hzd.gait import BezierGait
from ..robot.model import PlanarBiped
from .backends import DEFAULT_BACKEND, Backend
from .batch import simulate_batch
from .simulation import SimulationOptions, WalkResult, simulate

if TYPE_CHECKING:
    from ..robot.model import PlanarBiped
    from .controller import FeedbackLinearization

__all__ = ["PhasePortrait", "PoincareResult", "phase_portrait", "poincare_analysis", "return_map"]

#: Tolerances of the walks inside the analysis unless the caller gives options: the central
#: differences divide integration errors by the step, so they need a tight integration.
ANALYSIS_RTOL = 1e-12
ANALYSIS_ATOL = 1e-12
_SECTION_NEWTON = 50  # iterations to put a state on the guard (converges in ~3)


@dataclass(frozen=True)
class PhasePortrait:
    """The phase variable theta against its rate over a walk, for phase-portrait plots.

    Attributes:
        theta: phase variable [rad] per step (a list of arrays); for the 3-link biped q1.
        dtheta: its rate [rad/s] per step.
        x_minus: the touchdown states, shape (k, 2 n).
    """

    theta: list[np.ndarray]
    dtheta: list[np.ndarray]
    x_minus: np.ndarray

    def __repr__(self) -> str:
        return compact_repr(self)


def phase_portrait(walk: WalkResult, gait: BezierGait | None = None) -> PhasePortrait:
    """The (theta, dtheta) curves of every step of ``walk``; ``gait`` gives the phase variable
    (``None``: the first coordinate, the 3-link biped's q1)."""
    instance(walk, WalkResult, "walk")
    if gait is not None:
        instance(gait, BezierGait, "gait")
        mine = tuple(gait.outputs.coordinates)
        if walk.coordinate_names and mine != tuple(walk.coordinate_names):
            raise ParameterError(
                f"the gait's coordinates {mine} are not the walk's {tuple(walk.coordinate_names)}"
            )
    n = walk.steps[0].x.shape[1] // 2 if walk.steps else 0
    c = np.array(gait.outputs.c) if gait is not None else np.eye(max(n, 1))[0]
    c0 = gait.outputs.phase_offset if gait is not None else 0.0
    return PhasePortrait(
        theta=[s.x[:, :n] @ c + c0 for s in walk.steps],
        dtheta=[s.x[:, n:] @ c for s in walk.steps],
        x_minus=walk.x_minus(),
    )


@dataclass(frozen=True)
class PoincareResult:
    """Fixed point and linearization of the full-order return map.

    Attributes:
        converged: True when Newton's method reached ``tol``.
        message: what happened.
        fixed_point: the pre-impact state on the section [rad, rad/s].
        jacobian: the return map's Jacobian in section coordinates, shape (2n - 1, 2n - 1).
        eigenvalues: its eigenvalues, largest modulus first.
        stable: True when the fixed point converged and every ``|lambda| < 1``.
        section_coordinates: indices of the state kept as section coordinates.
        history: norm of ``P(x) - x`` at each Newton iterate [rad, rad/s].
        period: step duration at the fixed point [s].
        map_evaluations: number of one-step simulations.
        wall_time: seconds spent.
        limit_cycle: the step from the fixed point (its walk), for plots.
    """

    converged: bool
    message: str
    fixed_point: np.ndarray
    jacobian: np.ndarray
    eigenvalues: np.ndarray
    stable: bool
    section_coordinates: tuple[int, ...]
    history: list[float]
    period: float
    map_evaluations: int
    wall_time: float
    limit_cycle: WalkResult | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        return compact_repr(
            self,
            "converged",
            "stable",
            "spectral_radius",
            "fixed_point",
            "period",
            "map_evaluations",
            "message",
        )

    @property
    def spectral_radius(self) -> float:
        """``max |lambda|`` [-]."""
        return float(np.abs(self.eigenvalues).max()) if self.eigenvalues.size else math.nan

    def to_dict(self) -> dict:
        """The figures as strict JSON (:func:`~biped_pin.codec.to_json`): ``converged``,
        ``message``, ``fixed_point`` [rad, rad/s], ``eigenvalues`` as ``[real, imag]`` pairs,
        ``spectral_radius``, ``stable`` and the Newton ``history`` [rad, rad/s]; NaN as null."""
        return to_json(
            {
                "converged": self.converged,
                "message": self.message,
                "fixed_point": self.fixed_point,
                "eigenvalues": [[e.real, e.imag] for e in self.eigenvalues],
                "spectral_radius": self.spectral_radius,
                "stable": self.stable,
                "history": self.history,
            }
        )


class _Section:
    """The touchdown section and its coordinates."""

    def __init__(self, biped: PlanarBiped, controller: FeedbackLinearization, opts, x_ref):
        self.biped = biped
        self.gait = controller.gait
        self.guard = opts.guard
        n = 2 * biped.nq
        c = np.array(self.gait.outputs.c)
        self.c, self.c0 = c, self.gait.outputs.phase_offset
        if self.guard == "phase":
            self.j = int(np.argmax(np.abs(c)))  # theta(q) = theta- solved for q_j
        else:
            grad = biped.swing_foot_jacobian(x_ref[: biped.nq])[1]
            self.j = int(np.argmax(np.abs(grad)))
        self.keep = tuple(i for i in range(n) if i != self.j)
        self.x_ref = x_ref.copy()

    def value(self, x: np.ndarray) -> float:
        if self.guard == "phase":
            return float(self.c @ x[: self.biped.nq] + self.c0 - self.gait.theta_minus)
        return float(self.biped.swing_foot_position(x[: self.biped.nq])[1])

    def embed(self, xi: np.ndarray) -> np.ndarray:
        """The state with section coordinates ``xi`` on the guard."""
        x = self.x_ref.copy()
        x[list(self.keep)] = xi
        if self.guard == "phase":  # linear in q: exact in one step
            x[self.j] -= self.value(x) / self.c[self.j]
            return x
        for _ in range(_SECTION_NEWTON):  # 1-D Newton on the swing-foot height
            g = self.value(x)
            if abs(g) < 1e-14:
                break
            slope = self.biped.swing_foot_jacobian(x[: self.biped.nq])[1, self.j]
            x[self.j] -= g / slope
        return x

    def coordinates(self, x: np.ndarray) -> np.ndarray:
        return x[list(self.keep)].copy()


def return_map(
    biped: PlanarBiped,
    controller: FeedbackLinearization,
    x_minus: object,
    options: SimulationOptions | None = None,
    backend: str | Backend = DEFAULT_BACKEND,
    **option_overrides: object,
) -> tuple[np.ndarray | None, WalkResult]:
    """One application of the return map: impact of ``x_minus``, then one step.

    ``backend`` chooses the simulator (:func:`~biped_pin.simulate`).

    Returns:
        ``(next x_minus or None when the step failed, the one-step walk)``.
    """
    x = as_vector(x_minus, 2 * biped.nq, "x_minus")
    x_plus = biped.impact_map(x).x_plus
    walk = simulate(
        biped, controller, x_plus, steps=1, options=options, backend=backend, **option_overrides
    )
    if not walk.completed:
        return None, walk
    return walk.steps[0].x_minus.copy(), walk


def poincare_analysis(
    biped: PlanarBiped,
    controller: FeedbackLinearization,
    x_minus: object | None = None,
    options: SimulationOptions | None = None,
    tol: float = 1e-10,
    max_iterations: int = 10,
    fd_step: float = 1e-5,
    warmup_steps: int = 3,
    backend: str | Backend = DEFAULT_BACKEND,
    **option_overrides: object,
) -> PoincareResult:
    """Fixed point, Jacobian and eigenvalues of the full-order return map.

    Args:
        biped: the simulated robot.
        controller: the controller (its gait gives the phase and guard).
        x_minus: initial guess of the pre-impact fixed point; ``None`` starts from the zero
            dynamics' fixed point of the controller's gait after ``warmup_steps`` steps.
        options: simulator options (guard, tolerances, time limit); the default tightens the
            tolerances to 1e-12 for the central differences and turns the contact checks off:
            the map is the rigid-contact return map, and a gait designed with its friction cone
            active (an optimum often is) would "slip" at every state a central difference
            perturbs. Whether the orbit itself keeps its contacts is a walk's check
            (:func:`~biped_pin.verify_walk`).
        tol: Newton tolerance on ``|P(x) - x|``.
        max_iterations: Newton iteration limit.
        fd_step: central-difference step in section coordinates [rad, rad/s].
        warmup_steps: steps walked from the guess before Newton's method.
        backend: the simulator (:func:`~biped_pin.simulate`'s ``backend``); the central
            differences of each Jacobian are one batch (parallel threads on ``"numba"``).

    Returns:
        A :class:`PoincareResult`; ``converged`` is False (with a message) when a step fails or
        Newton's method does not converge. It does not raise for a walk that fails.
    """
    if not isinstance(biped, PlanarBiped):
        raise ParameterError(f"biped must be a PlanarBiped, got {type(biped).__name__}")
    if not hasattr(controller, "closed_loop") or not hasattr(controller, "gait"):
        raise ParameterError(
            f"controller must be a FeedbackLinearization, got {type(controller).__name__}"
        )
    t_start = time.perf_counter()
    if options is None:
        options = SimulationOptions(rtol=ANALYSIS_RTOL, atol=ANALYSIS_ATOL, contact_checks=False)
    if option_overrides:
        try:
            options = replace(options, **option_overrides)
        except TypeError as exc:
            raise ParameterError(f"unknown simulation option: {exc}") from exc
    for name, value in (("tol", tol), ("fd_step", fd_step)):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
    if not isinstance(max_iterations, int) or max_iterations < 1:
        raise ParameterError(f"max_iterations must be a positive integer, got {max_iterations!r}")
    if not isinstance(warmup_steps, int) or warmup_steps < 0:
        raise ParameterError(f"warmup_steps must be an integer >= 0, got {warmup_steps!r}")
    evaluations = 0
    history: list[float] = []

    def failed(msg: str, x: np.ndarray) -> PoincareResult:
        return PoincareResult(
            converged=False,
            message=msg,
            fixed_point=x,
            jacobian=np.full((2 * biped.nq - 1,) * 2, np.nan),
            eigenvalues=np.zeros(0, dtype=complex),
            stable=False,
            section_coordinates=(),
            history=history,
            period=math.nan,
            map_evaluations=evaluations,
            wall_time=time.perf_counter() - t_start,
        )

    if x_minus is None:
        from ..hzd.zero_dynamics import ZeroDynamics  # the guess only; the analysis is full order

        gait = controller.gait
        orbit = ZeroDynamics(biped, gait).periodic_orbit()
        rate = orbit.dtheta_minus if orbit.exists else math.copysign(1.0, gait.delta_theta)
        x = gait.pre_impact_state(rate)
    else:
        x = as_vector(x_minus, 2 * biped.nq, "x_minus")
    if warmup_steps:
        walk = simulate(
            biped, controller, biped.impact_map(x).x_plus, warmup_steps, options, backend=backend
        )
        evaluations += warmup_steps
        if not walk.completed:
            return failed(f"the warm-up walk failed: {walk.message}", x)
        x = walk.steps[-1].x_minus.copy()
    section = _Section(biped, controller, options, x)
    xi = section.coordinates(section.embed(section.coordinates(x)))
    m = xi.size

    def P(point: np.ndarray) -> np.ndarray | None:
        nonlocal evaluations
        evaluations += 1
        nxt, _ = return_map(biped, controller, section.embed(point), options, backend)
        return None if nxt is None else section.coordinates(nxt)

    def jacobian(point: np.ndarray) -> np.ndarray | None:
        """All 2 m central differences walked as one batch (in parallel threads on the
        compiled backend, one after the other on the SciPy ones)."""
        nonlocal evaluations
        offsets = np.vstack([np.eye(m), -np.eye(m)]) * fd_step
        starts = np.array([biped.impact_map(section.embed(point + e)).x_plus for e in offsets])
        batch = simulate_batch(biped, controller, starts, 1, options, backend=backend)
        evaluations += 2 * m
        if not batch.completed.all():
            return None
        images = np.array([section.coordinates(x) for x in batch.x_minus[:, 0]])
        return ((images[:m] - images[m:]) / (2 * fd_step)).T

    converged = False
    for _ in range(max_iterations):
        image = P(xi)
        if image is None:
            return failed(
                "the return map is undefined at a Newton iterate (the step failed)",
                section.embed(xi),
            )
        residual = image - xi
        history.append(float(np.linalg.norm(residual)))
        if history[-1] <= tol:
            converged = True
            break
        J = jacobian(xi)
        if J is None:
            return failed("a central-difference step failed", section.embed(xi))
        try:
            xi = xi - np.linalg.solve(J - np.eye(m), residual)
        except np.linalg.LinAlgError:
            return failed("DP - I is singular: Newton's method cannot continue", section.embed(xi))
    J = jacobian(xi)
    if J is None:
        return failed("a central-difference step at the fixed point failed", section.embed(xi))
    eig = np.linalg.eigvals(J)
    eig = eig[np.argsort(-np.abs(eig))]
    fixed = section.embed(xi)
    _, cycle = return_map(biped, controller, fixed, options, backend)
    evaluations += 1
    stable = bool(converged and np.all(np.abs(eig) < 1.0))
    radius = float(np.abs(eig).max())
    msg = (
        f"fixed point found in {len(history)} iteration{'s' if len(history) != 1 else ''} "
        f"(|P(x) - x| = {history[-1]:.1e}); "
        f"spectral radius {radius:.4g}: {'stable' if stable else 'not stable'}"
        if converged
        else f"Newton's method did not reach {tol:g} in {max_iterations} iterations "
        f"(last |P(x) - x| = {history[-1]:.1e})"
    )
    return PoincareResult(
        converged=converged,
        message=msg,
        fixed_point=fixed,
        jacobian=J,
        eigenvalues=eig,
        stable=stable,
        section_coordinates=section.keep,
        history=history,
        period=cycle.steps[0].period if cycle.completed else math.nan,
        map_evaluations=evaluations,
        wall_time=time.perf_counter() - t_start,
        limit_cycle=cycle,
    )
