"""IPOPT on the smooth transcription, with exact derivatives from CasADi (the default solver).

The program (:class:`~biped_pin.hzd.transcription.ReducedOrderNLP`) and its IPOPT instance are
built once per robot and problem structure and kept (a few per robot, dropped with the robot),
so a library's many speeds and a refinement's re-solves pay for them once: the bounds, the
target speed and the friction coefficient are inputs of the built program.

IPOPT runs on the exact Hessian of the Lagrangian with the adaptive barrier (measured on the
RABBIT speed grid from the built-in start: 23 of 23 optimal; with the limited-memory
quasi-Newton Hessian 2 to 8 times the iterations and 4 of 7 speeds tried only to the acceptable
level; the monotone barrier twice the iterations, kept as the fallback of a failed start).
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
import weakref
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..._repr import compact_repr
from ...exceptions import GaitError, ParameterError
from ..constraints import closed_form_orbit
from ..problem import GaitDesign
from ..transcription import ReducedOrderNLP
from ..zero_dynamics import ZeroDynamics
from .base import IterationReport, SolverOutcome

__all__ = [
    "DEFAULT_TOLERANCE",
    "IpoptWarmStart",
    "IterationCallback",
    "interrupts_noted",
    "solve",
]

#: IPOPT's convergence tolerance on the scaled problem when the problem gives none [-].
DEFAULT_TOLERANCE = 1e-9
#: Constraint violation IPOPT accepts on the scaled rows [-] (a force row is scaled by the
#: robot's weight: 1e-9 of it is micro-newtons).
CONSTRAINT_TOLERANCE = 1e-9
#: How far IPOPT may relax a bound [-, relative] (its default 1e-8 lets an active stability
#: margin end at 0.80000001).
BOUND_RELAX = 1e-10
#: A row within this of its bound (scaled) is held at its limit [-].
HELD_MARGIN = 1e-7
#: The friction cone is imposed this much inside mu [-]: a gait on the cone's edge slips in a
#: simulation by the integration's round-off (measured: RABBIT at 0.7 m/s, |F_T|/F_N at mu
#: to 1e-9, "slipped" at step 0).
FRICTION_MARGIN = 1e-6
#: IPOPT statuses that count as converged, and the one that counts as optimal.
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
OPTIMAL = "Solve_Succeeded"
#: IPOPT's options for a warm start from a neighbour's solution and multipliers: a small
#: barrier parameter and small pushes off the bounds, so that the start is kept (a warm start
#: that does not converge in WARM_ITERATIONS is solved again cold).
WARM_ITERATIONS = 60
WARM_OPTIONS = {
    "warm_start_init_point": "yes",
    "mu_strategy": "monotone",
    "mu_init": 1e-6,
    "warm_start_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_slack_bound_frac": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
}
#: Built programs kept per robot (the least recently used goes first).
_PER_ROBOT = 8
#: The start's dtheta-^2 [rad^2/s^2] when its gait has no periodic orbit.
_FALLBACK_W_MINUS = 1.0

_cache: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


@dataclass(frozen=True, eq=False)
class IpoptWarmStart:
    """IPOPT's end state: the full variable vector and the multipliers (a neighbour's start).

    Attributes:
        X: the transcription's variables.
        lam_g: the constraints' multipliers.
        lam_x: the bounds' multipliers.
        key: the structure the state belongs to.
        labels: what each constraint row is (key, phase, occurrence), so that the multipliers
            carry over to a program with more phases.
    """

    X: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    key: tuple
    labels: tuple = ()

    def __repr__(self) -> str:
        return compact_repr(self)

    def multipliers_for(self, labels: tuple) -> np.ndarray:
        """The constraint multipliers for a program whose rows are ``labels`` (0 for rows this
        state does not have)."""
        if labels == self.labels:
            return self.lam_g
        known = dict(zip(self.labels, self.lam_g, strict=True))
        return np.array([known.get(label, 0.0) for label in labels])


class IterationCallback(ca.Callback):
    """IPOPT's per-iteration callback (CasADi's ``iteration_callback``): hands the cost and the
    constraint values to :attr:`report`, and stops IPOPT on an interrupt noted during the solve
    (see :func:`interrupts_noted`). The package's internal API for every IPOPT solve.

    Args:
        n_x, n_g, n_p: sizes of the program's variables, constraints and parameters.
    """

    def __init__(self, n_x: int, n_g: int, n_p: int) -> None:
        ca.Callback.__init__(self)
        self.n_x, self.n_g, self.n_p = n_x, n_g, n_p
        self.report: Callable[[float, np.ndarray], None] | None = None
        self.interrupted = False
        self.construct("progress", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        name = ca.nlpsol_out(i)
        size = {"x": self.n_x, "lam_x": self.n_x, "g": self.n_g, "lam_g": self.n_g}.get(name, 0)
        if name in ("f",):
            return ca.Sparsity.dense(1)
        if name == "lam_p":
            return ca.Sparsity.dense(self.n_p)
        return ca.Sparsity.dense(size)

    def eval(self, arg):
        # CasADi catches what a callback raises and lets IPOPT go on, so Ctrl+C (or SIGTERM,
        # which the CLI turns into it) would be swallowed: note it, ask IPOPT to stop (a
        # nonzero return), and let solve() raise it once IPOPT has returned.
        try:
            if self.report is not None and not self.interrupted:
                self.report(float(arg[1]), np.asarray(arg[2]).ravel())
        except KeyboardInterrupt:
            self.interrupted = True
        return [1 if self.interrupted else 0]

    def raise_if_interrupted(self) -> None:
        """Raise the KeyboardInterrupt that arrived during the last solve (and forget it)."""
        if self.interrupted:
            self.interrupted = False
            raise KeyboardInterrupt


#: The signals a running IPOPT notes instead of letting them raise inside CasADi.
_NOTED_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def interrupts_noted(progress: IterationCallback):
    """While IPOPT runs, a Ctrl+C (or a SIGTERM that a Python handler would turn into one)
    only sets ``progress.interrupted``: raised inside CasADi's callback machinery, the
    KeyboardInterrupt would be caught there and IPOPT would go on. The iteration callback then
    stops IPOPT, and :meth:`IterationCallback.raise_if_interrupted` raises it once IPOPT has
    returned. Only a Python handler is replaced (a signal left to the system keeps its default)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def note(signum, frame) -> None:
        progress.interrupted = True

    previous = {}
    for sig in _NOTED_SIGNALS:
        handler = signal.getsignal(sig)
        if callable(handler):  # Python's default SIGINT handler, or the CLI's own
            previous[sig] = handler
            signal.signal(sig, note)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


class _Program:
    """A built transcription and its IPOPT instances (cold start; warm start, built when
    first needed)."""

    def __init__(self, design: GaitDesign) -> None:
        self.nlp = nlp = ReducedOrderNLP(design)
        n_x, n_g = nlp.X.shape[0], nlp.g.shape[0]
        self.progress = IterationCallback(n_x, n_g, nlp.P.shape[0])
        self.options = {
            "print_level": 0,
            "sb": "yes",
            "constr_viol_tol": CONSTRAINT_TOLERANCE,
            "bound_relax_factor": BOUND_RELAX,
            # Measured on the RABBIT speed grid: half the iterations of the monotone default.
            "mu_strategy": "adaptive",
        }
        self.solvers: dict[tuple, ca.Function] = {}

    def solver(self, mode: str, problem) -> ca.Function:
        """The IPOPT instance for a start (``"cold"``, ``"warm"`` or ``"monotone"``, the cold
        start's fallback) with the problem's iteration limit and tolerance (instances share the
        program and its derivatives)."""
        tol = problem.tolerance if problem.tolerance is not None else DEFAULT_TOLERANCE
        key = (mode, problem.max_iterations, tol)
        if key not in self.solvers:
            nlp = self.nlp
            options = {**self.options, "tol": tol, "max_iter": problem.max_iterations}
            if mode == "warm":
                options.update(WARM_OPTIONS)
                options["max_iter"] = min(problem.max_iterations, WARM_ITERATIONS)
            elif mode == "monotone":
                options["mu_strategy"] = "monotone"
            self.solvers[key] = ca.nlpsol(
                "gait",
                "ipopt",
                {"x": nlp.X, "p": nlp.P, "f": nlp.cost, "g": nlp.g},
                {
                    "print_time": False,
                    "ipopt": options,
                    "iteration_callback": self.progress,
                    # An iterate where the dynamics are undefined is stepped back from.
                    "show_eval_warnings": False,
                },
            )
        return self.solvers[key]


def _labels(nlp: ReducedOrderNLP, slots: np.ndarray) -> tuple:
    """(key, phase, occurrence) of every constraint row, with the slots at their phases."""
    out = []
    for row in nlp.rows:
        seen: dict = {}
        j = 0
        for i in range(row.stop - row.start):
            phase = row.phases[i] if i < len(row.phases) else ("row", i)
            if isinstance(phase, float) and math.isnan(phase):
                phase = float(slots[j % slots.size])
                j += 1
            seen[phase] = seen.get(phase, -1) + 1
            out.append((row.key, phase, seen[phase]))
    return tuple(out)


def _structure(design: GaitDesign) -> tuple:
    """What a built program depends on beyond its inputs (bounds, target speed, mu, slots)."""
    p = design.problem
    return (
        p.order,
        p.nodes,
        p.objective,
        p.ground_slope,
        p.min_speed_squared,
        tuple(design.scuff_band),
        float(design.min_clearance),
        tuple(float(u) for u in design.u_max),
        tuple(design.joint_limits),
        design.k,
        design.direction_sign,
        tuple(np.asarray(design.copper_loss_or_none, dtype=float).tolist())
        if design.copper_loss_or_none is not None
        else None,
    )


def _program(design: GaitDesign) -> _Program:
    """The built program of this structure (built now, or kept from an earlier solve)."""
    programs = _cache.setdefault(design.biped, OrderedDict())
    key = _structure(design)
    if key in programs:
        programs.move_to_end(key)
        return programs[key]
    program = _Program(design)
    programs[key] = program
    while len(programs) > _PER_ROBOT:
        programs.popitem(last=False)
    return program


def is_built(design: GaitDesign) -> bool:
    """True when the program of this structure is built already (no build time to report)."""
    programs = _cache.get(design.biped)
    return programs is not None and _structure(design) in programs


def _initial(design: GaitDesign, nlp: ReducedOrderNLP, x0: np.ndarray) -> np.ndarray:
    """The transcription's variables at the design vector ``x0``: the solved touchdown output
    by Newton's method, w- from the closed-form fixed point (or a guess without an orbit)."""
    p = design.problem
    try:
        last = design.touchdown_outputs(float(x0[0]), x0[1 + design.m * (design.M - 2) :])
        gait = design.decode(x0)
    except GaitError as exc:
        raise ParameterError(
            f"the problem's start does not give a gait on {design.biped.description.name}: {exc}"
            " (check theta_minus_bounds, start_stride or start)"
        ) from exc
    w_minus = _FALLBACK_W_MINUS
    with np.errstate(all="ignore"):
        zd = ZeroDynamics(design.biped, gait, nodes=p.nodes)
        if not zd.singular:
            _, wm, _ = closed_form_orbit(zd)
            if math.isfinite(wm) and wm > p.min_speed_squared:
                w_minus = float(wm)
    return nlp.full_vector(x0, float(last[design.k]), w_minus)


def _margins(nlp: ReducedOrderNLP, g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> dict:
    """Each row's smallest margin at ``g`` in its scaled units (negative: violated) [-]."""
    margin = np.minimum(g - lbg, ubg - g)
    return {
        row.key: float(margin[row.start : row.stop].min())
        for row in nlp.rows
        if row.stop > row.start and np.isfinite(margin[row.start : row.stop].min())
    }


def _diagnosis(nlp: ReducedOrderNLP, g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> str:
    """In words, at the solver's last point: the constraints violated most, and those held at
    their limits (for an infeasible problem, the constraints that bind)."""
    violation = np.maximum(lbg - g, g - ubg)
    margin = np.minimum(g - lbg, ubg - g)
    worst: dict[str, float] = {}
    held = []
    for row in nlp.rows:
        part = violation[row.start : row.stop] * row.scale
        if part.size and part.max() > CONSTRAINT_TOLERANCE * row.scale:
            worst[f"{row.name} (off by {part.max():.3g} {row.unit})"] = part.max() / row.scale
        elif part.size and np.abs(margin[row.start : row.stop]).min() <= HELD_MARGIN:
            held.append(row.name)
    text = ", ".join(sorted(worst, key=worst.get, reverse=True)[:3]) or "none violated"
    if held:
        text += "; at their limits: " + ", ".join(held)
    return text


def solve(
    design: GaitDesign,
    x0: np.ndarray,
    *,
    extra_phases: tuple[float, ...] = (),
    tightening: dict[str, float] | None = None,
    warm: IpoptWarmStart | None = None,
    report: Callable[[IterationReport], None] | None = None,
    stage: str = "solve",
    t0: float | None = None,
) -> SolverOutcome:
    """Solve ``design``'s problem with IPOPT from ``x0`` (or from a warm start).

    Args:
        design: the problem resolved for its robot.
        x0: the start (the design's decision vector).
        extra_phases: phases [-] where every path constraint is imposed besides the default
            ones (the refinement's; at most the program's slots, the rest are ignored).
        tightening: how far each constraint's bound moves inward, by its key (the
            refinement's; see :meth:`ReducedOrderNLP.constraint_bounds`).
        warm: a neighbour's end state; used when its structure is this one.
        report: called after every iteration with an :class:`IterationReport`.
        stage: the stage's name in the reports.
        t0: ``time.perf_counter()`` when the optimization started (for ``elapsed``).

    Raises:
        ParameterError: when the start gives no gait.
    """
    t0 = time.perf_counter() if t0 is None else t0
    p = design.problem
    program = _program(design)
    nlp = program.nlp
    key = _structure(design)
    slots = nlp.slot_phases(extra_phases)
    labels = _labels(nlp, slots)
    lbx, ubx = nlp.bounds(design)
    lbg, ubg = nlp.constraint_bounds(p, tightening, slots)
    mu = p.mu - FRICTION_MARGIN - (tightening or {}).get("friction", 0.0)
    args = {"p": np.r_[mu, slots], "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
    use_warm = warm is not None and warm.X.shape == lbx.shape
    if use_warm:
        args.update(
            x0=np.clip(warm.X, lbx, ubx),
            lam_g0=warm.multipliers_for(labels),
            lam_x0=warm.lam_x,
        )
    else:
        args["x0"] = np.clip(_initial(design, nlp, np.asarray(x0, dtype=float)), lbx, ubx)
    solver = program.solver("warm" if use_warm else "cold", p)
    count = [0]

    def on_iteration(cost: float, g: np.ndarray) -> None:
        count[0] += 1
        margin = np.minimum(g - lbg, ubg - g)
        i = int(np.argmin(margin))
        row = nlp.row(i)
        report(
            IterationReport(
                iteration=count[0],
                cost=cost,
                worst_constraint=row.name,
                worst_margin=float(margin[i] * row.scale),
                elapsed=time.perf_counter() - t0,
                stage=stage,
            )
        )

    program.progress.report = on_iteration if report is not None else None
    try:
        with interrupts_noted(program.progress):
            result = solver(**args)
            program.progress.raise_if_interrupted()
            stats = dict(solver.stats())
            status = str(stats.get("return_status", "unknown"))
            # A warm start that does not hold is solved again cold from where it ended; a cold
            # start that fails with the adaptive barrier, again with the monotone one (measured:
            # the 3-link at 0.3 m/s converges only so).
            for mode in ("cold", "monotone") if use_warm else ("monotone",):
                if status in CONVERGED:
                    break
                iterations = int(stats.get("iter_count", 0))
                for k in ("lam_g0", "lam_x0"):
                    args.pop(k, None)
                if mode == "cold":
                    args["x0"] = np.clip(np.asarray(result["x"], dtype=float).ravel(), lbx, ubx)
                solver = program.solver(mode, p)
                result = solver(**args)
                program.progress.raise_if_interrupted()
                stats = dict(solver.stats())
                stats["iter_count"] = int(stats.get("iter_count", 0)) + iterations
                status = str(stats.get("return_status", "unknown"))
    finally:
        program.progress.report = None
        program.progress.interrupted = False
    X = np.asarray(result["x"], dtype=float).ravel()
    g = np.asarray(result["g"], dtype=float).ravel()
    worst = "" if status in CONVERGED else _diagnosis(nlp, g, lbg, ubg)
    return SolverOutcome(
        x=nlp.design_vector(X),
        converged=status in CONVERGED,
        optimal=status == OPTIMAL,
        status=status,
        message=f"IPOPT: {status.replace('_', ' ').lower()}",
        iterations=int(stats.get("iter_count", 0)),
        evaluations=int(stats.get("n_call_nlp_f", 0)),
        worst=worst,
        margins=_margins(nlp, g, lbg, ubg),
        warm=IpoptWarmStart(
            X=X,
            lam_g=np.asarray(result["lam_g"], dtype=float).ravel(),
            lam_x=np.asarray(result["lam_x"], dtype=float).ravel(),
            key=key,
            labels=labels,
        ),
    )
