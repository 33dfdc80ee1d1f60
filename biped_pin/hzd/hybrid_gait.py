"""Hybrid gaits of several domains (walking: stance; running: stance and flight), designed by
full-order collocation (:mod:`biped_pin.hzd.collocation`) and verified by a dense
re-integration.

:func:`collocate_gait` builds the program of a :class:`~biped_pin.hzd.problem.GaitProblem`
for a gait type, starts it from a built-in start, solves it with IPOPT and checks the optimum:
the closed loop the collocation discretizes (feedback linearization of each domain's virtual
constraints) is integrated from the first point with SciPy's DOP853, it must reproduce the
collocation points, and every path constraint is evaluated on that dense trajectory.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np

from .._log import PROGRESS_LOG
from .._repr import compact_repr
from .._validation import finite
from ..codec import to_json
from ..exceptions import GaitError, ParameterError
from ..robot.flight import flight_impact
from .collocation import OUTPUT_RATE, SCHEMES, Domain, HybridCollocation
from .gait import BezierGait
from .hybrid_check import dense_margins, margin_scales, reintegrate, violated_phases
from .problem import GaitDesign, GaitProblem, read_problem_file
from .solvers.ipopt import IterationCallback, interrupts_noted

__all__ = [
    "GAIT_TYPES",
    "CollocationResult",
    "CollocationSettings",
    "DomainGait",
    "HybridGait",
    "check_running_gait",
    "collocate_gait",
    "collocation_settings_from_toml",
    "shipped_collocation",
    "shipped_collocation_path",
]

#: The gait types :func:`collocate_gait` designs.
GAIT_TYPES = ("walking", "running")
#: The built-in running start spends this share of the step in stance [-].
STANCE_SHARE = 0.75


@dataclass(frozen=True)
class CollocationSettings:
    """The tunables of a collocation.

    Attributes:
        stance_intervals: collocation intervals of a stance domain.
        flight_intervals: of a flight domain.
        scheme: ``"radau"`` (Legendre-Gauss-Radau, the default) or ``"hermite-simpson"``.
        degree: Radau points per interval.
        flight_order: Bezier order of the flight's virtual constraints.
        min_flight_time: the shortest flight of a running gait [s].
        touchdown_clearance: the trailing foot's height when the leading one lands [m].
        output_rate: the virtual constraints' convergence rate [1/s].
        tolerance: IPOPT's convergence tolerance.
        max_iterations: IPOPT's iteration limit.
        dense_samples: samples per domain of the dense check.
        max_landing_speed: the landing foot's largest downward speed at a touchdown from
            flight [m/s] (None: no limit; the problem's ``max_touchdown_speed`` and
            ``max_touchdown_swing_speed`` are the walking swing foot's).
        max_landing_swing_speed: its largest horizontal speed there [m/s] (None: no limit).
        min_liftoff_rise: the centre of mass's least upward speed at lift-off [m/s]: a push-off
            into a rising flight, the apex in the air (None: no limit; the flight may start
            with the centre of mass already falling).
        max_refinements: solves again with the phases where the dense check found a kinematic
            limit violated (like the reduced-order optimizer's refinement, without tightening).
    """

    stance_intervals: int = 16
    flight_intervals: int = 4
    scheme: str = "radau"
    degree: int = 5
    flight_order: int = 4
    min_flight_time: float = 0.05
    touchdown_clearance: float = 0.01
    output_rate: float = OUTPUT_RATE
    tolerance: float = 1e-10
    max_iterations: int = 3000
    dense_samples: int = 2000
    max_refinements: int = 4
    max_landing_speed: float | None = None
    max_landing_swing_speed: float | None = None
    min_liftoff_rise: float | None = None

    @classmethod
    def from_mapping(cls, table: object, source: str = "<mapping>") -> CollocationSettings:
        """Settings from a table of their fields (a TOML file's ``[collocation]``).

        Raises:
            ParameterError: for unknown fields or bad values (naming ``source``).
        """
        if not isinstance(table, dict):
            raise ParameterError(f"{source}: [collocation] must be a table of settings")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(table) - known)
        if unknown:
            raise ParameterError(
                f"{source}: unknown collocation settings {unknown}; they are {sorted(known)}"
            )
        try:
            return cls(**table)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from exc

    def __post_init__(self) -> None:
        if self.scheme not in SCHEMES:
            raise ParameterError(f"scheme must be one of {list(SCHEMES)}, got {self.scheme!r}")
        if (
            not isinstance(self.degree, int)
            or isinstance(self.degree, bool)
            or not 1 <= self.degree <= 9
        ):
            raise ParameterError(f"degree must be an integer in [1, 9], got {self.degree!r}")
        if (
            not isinstance(self.max_refinements, int)
            or isinstance(self.max_refinements, bool)
            or self.max_refinements < 0
        ):
            raise ParameterError(
                f"max_refinements must be an integer >= 0, got {self.max_refinements!r}"
            )
        for name in ("stance_intervals", "flight_intervals", "max_iterations", "dense_samples"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 2:
                raise ParameterError(f"{name} must be an integer >= 2, got {v!r}")
        if not isinstance(self.flight_order, int) or not 3 <= self.flight_order <= 12:
            raise ParameterError(
                f"flight_order must be an integer in [3, 12], got {self.flight_order!r}"
            )
        if self.min_liftoff_rise is not None and not (
            isinstance(self.min_liftoff_rise, (int, float)) and math.isfinite(self.min_liftoff_rise)
        ):
            raise ParameterError(
                f"min_liftoff_rise must be a finite number [m/s] or None, got "
                f"{self.min_liftoff_rise!r}"
            )
        for name in ("max_landing_speed", "max_landing_swing_speed"):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, (int, float)) or not 0 < v < math.inf):
                raise ParameterError(f"{name} must be a number > 0 m/s or None, got {v!r}")
        for name in ("min_flight_time", "touchdown_clearance", "output_rate", "tolerance"):
            v = getattr(self, name)
            bad = isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
            if bad or v < 0 or (name == "tolerance" and v == 0):
                least = "> 0" if name == "tolerance" else ">= 0"
                raise ParameterError(f"{name} must be a finite number {least}, got {v!r}")


@dataclass(frozen=True)
class DomainGait:
    """One domain of a :class:`HybridGait`: its virtual constraints and its collocated motion.

    Attributes:
        name, kind, guard: see :class:`~biped_pin.hzd.collocation.Domain`.
        alpha: Bezier coefficients of the outputs [rad], (m, M + 1).
        duration: the domain's time [s].
        theta_start, theta_end: the phase variable at the domain's ends [rad] (stance; in
            flight the phase is time and these are NaN).
        t: times of the collocation points from the domain's start [s].
        x: states at the points: ``[q, dq]`` in stance, ``[p, q, dp, dq]`` in flight.
        u: inputs at the points [N m].
        grf: ground reaction ``[F_T, F_N]`` at the points [N] (zero in flight).
    """

    name: str
    kind: str
    guard: str
    alpha: np.ndarray
    duration: float
    theta_start: float
    theta_end: float
    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    grf: np.ndarray = field(repr=False)

    def __repr__(self) -> str:
        return compact_repr(self)


@dataclass(frozen=True)
class HybridGait:
    """A periodic gait of a cycle of domains.

    Attributes:
        gait_type: ``"walking"`` or ``"running"``.
        domains: the cycle's domains, first first.
        outputs: the output map (phase variable and output coordinates).
        period: one step's time [s]; step_length [m]; speed [m/s].
        cost: integral of ``|u|^2 dt`` over the step divided by the step length [N^2 m s].
        metadata: what designed it (problem, settings, verification figures); carried to and
            from gait files, used by no computation.
        output_rate: the rate r [1/s] at which the collocated closed loop drives its outputs to
            zero (``ddy + 2 r dy + r^2 y = 0``): a controller's default gains are this loop's.
    """

    gait_type: str
    domains: tuple[DomainGait, ...]
    outputs: object
    period: float
    step_length: float
    speed: float
    cost: float
    metadata: dict = field(default_factory=dict, repr=False, compare=False)
    output_rate: float = OUTPUT_RATE

    def __post_init__(self) -> None:
        rate = finite(self.output_rate, "output_rate", "1/s", GaitError)
        if not rate > 0:
            raise GaitError(f"output_rate must be positive [1/s], got {self.output_rate!r}")
        object.__setattr__(self, "output_rate", rate)

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def initial_state(self) -> np.ndarray:
        """The orbit's post-impact state ``[q, dq]`` (the first domain's first point)."""
        return np.array(self.domains[0].x[:, 0], dtype=float)

    def domain(self, name: str) -> DomainGait:
        """The domain called ``name``."""
        for d in self.domains:
            if d.name == name:
                return d
        raise ParameterError(f"no domain {name!r} in {[d.name for d in self.domains]}")

    @property
    def flight_time(self) -> float:
        """Time in the air per step [s]."""
        return float(sum(d.duration for d in self.domains if d.kind == "flight"))

    def stance_gait(self) -> BezierGait:
        """The stance domain's virtual constraints as a :class:`BezierGait` (for walking: the
        gait the reduced-order tools and the walking controllers take)."""
        d = self.domains[0]
        return BezierGait(d.alpha, d.theta_start, d.theta_end, outputs=self.outputs)


def check_running_gait(gait: object, what: str) -> HybridGait:
    """``gait`` if it is a running :class:`HybridGait` (domains stance, flight), else a
    :class:`~biped_pin.exceptions.GaitError` saying that ``what`` (a function's name) needs one.
    """
    if not isinstance(gait, HybridGait):
        raise GaitError(f"gait must be a HybridGait, got {type(gait).__name__}")
    kinds = tuple(d.kind for d in gait.domains)
    if gait.gait_type != "running" or kinds != ("stance", "flight"):
        raise GaitError(
            f"{what} needs a running gait (domains stance, flight), got a {gait.gait_type} gait "
            f"with domains {list(kinds)}"
        )
    return gait


@dataclass(frozen=True)
class CollocationResult:
    """What :func:`collocate_gait` returns.

    Attributes:
        gait: the optimum (or the last iterate).
        converged: IPOPT reports convergence; status, message: its words.
        iterations: IPOPT iterations; solve_time: seconds of the whole solve (build included).
        build_time: seconds to build the program.
        max_defect: the largest collocation row violation (scaled) at the end.
        reintegration_error: the largest distance of the dense re-integration from the
            collocation points (states, rad and rad/s, m and m/s).
        dense_margins: each path constraint's smallest margin on the dense trajectory, in its
            unit (negative: violated).
        worst: the violated dense constraint with the smallest margin, or "".
        extra_phases: the stance phases [-] where the kinematic limits were imposed besides the
            problem's (the program's slots: the refinements' phases, then spread ones).
        refinements: how many times the program was solved again with them.
        settings: the settings it was solved with.
    """

    gait: HybridGait
    converged: bool
    status: str
    message: str
    iterations: int
    solve_time: float
    build_time: float
    max_defect: float
    reintegration_error: float
    dense_margins: dict = field(repr=False)
    worst: str = ""
    extra_phases: tuple[float, ...] = ()
    refinements: int = 0
    settings: CollocationSettings | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        return compact_repr(self)

    def to_dict(self) -> dict:
        """The figures as JSON-ready values (the gait's coefficients are in its file)."""
        g = self.gait
        return to_json(
            {
                "success": self.success,
                "converged": self.converged,
                "status": self.status,
                "message": self.message,
                "gait_type": g.gait_type,
                "cost": g.cost,
                "period": g.period,
                "step_length": g.step_length,
                "speed": g.speed,
                "flight_time": g.flight_time,
                "durations": {d.name: d.duration for d in g.domains},
                "iterations": self.iterations,
                "refinements": self.refinements,
                "solve_time": self.solve_time,
                "build_time": self.build_time,
                "max_defect": self.max_defect,
                "reintegration_error": self.reintegration_error,
                "dense_margins": self.dense_margins,
                "worst": self.worst,
            }
        )

    @property
    def dense_holds(self) -> bool:
        """Every path constraint holds on the dense trajectory."""
        return not self.worst

    @property
    def success(self) -> bool:
        """Converged, its points re-integrate and its constraints hold densely."""
        return self.converged and self.dense_holds and self.reintegration_error < REINTEGRATION_TOL


#: The dense re-integration must reproduce the points to this [rad, rad/s, m, m/s].
REINTEGRATION_TOL = 1e-6
#: A dense constraint is violated when its margin is below -DENSE_TOL times its scale
#: (:func:`~biped_pin.hzd.hybrid_check.margin_scales`: the weight for forces, the limit for
#: torques, 1 rad, 1 m) [-].
DENSE_TOL = 1e-6
#: The solver a refinement restarts with: "warm" (its own IPOPT instance, started from the
#: multipliers with a small barrier) or "cold" (the first solve's, from the optimum alone).
WARM_MODE = "cold"
#: A progress line every this many IPOPT iterations.
PROGRESS_EVERY = 10
#: IPOPT's constraint violation tolerance [scaled rows].
CONSTRAINT_TOL = 1e-10
#: A refinement starts from the previous optimum and its multipliers with a small barrier.
WARM_OPTIONS = {
    "warm_start_init_point": "yes",
    "mu_init": 1e-6,
    "warm_start_bound_push": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
}


def shipped_collocation(
    robot: str, gait_type: str = "walking"
) -> tuple[GaitProblem, CollocationSettings]:
    """The problem and settings of a shipped robot's collocated gait of ``gait_type``: the
    package's ``data/<robot>_gait_problem.toml`` (walking) or
    ``data/<robot>_running_problem.toml`` (running), its ``[problem]`` and ``[collocation]``.

    Raises:
        ParameterError: for a robot or gait type without a shipped problem.
    """
    file = shipped_collocation_path(robot, gait_type)
    return GaitProblem.from_toml(file), collocation_settings_from_toml(file)


def shipped_collocation_path(robot: str, gait_type: str = "walking") -> Path:
    """The path of :func:`shipped_collocation`'s problem file.

    Raises:
        ParameterError: for a robot or gait type without a shipped problem.
    """
    if gait_type not in GAIT_TYPES:
        raise ParameterError(f"gait_type must be one of {list(GAIT_TYPES)}, got {gait_type!r}")
    if not isinstance(robot, str):
        raise ParameterError(f"no shipped {gait_type} problem for robot {robot!r}")
    kind = "gait" if gait_type == "walking" else "running"
    path = resources.files("biped_pin").joinpath("data", f"{robot}_{kind}_problem.toml")
    if not path.is_file():
        raise ParameterError(f"no shipped {gait_type} problem for robot {robot!r}")
    return Path(str(path))


def collocation_settings_from_toml(path: str | os.PathLike) -> CollocationSettings:
    """The :class:`CollocationSettings` of a problem file's ``[collocation]`` table (the
    defaults when it has none).

    Raises:
        ParameterError: for a missing or unreadable file, bad TOML, unknown settings or bad
            values.
    """
    table = read_problem_file(path)
    return CollocationSettings.from_mapping(table.get("collocation", {}), str(Path(path)))


def _domains(gait_type: str, problem: GaitProblem, settings: CollocationSettings) -> tuple:
    scheme = {"scheme": settings.scheme, "degree": settings.degree}
    if gait_type == "walking":
        return (
            Domain(
                "stance", "stance", settings.stance_intervals, problem.order, "touchdown", **scheme
            ),
        )
    return (
        Domain("stance", "stance", settings.stance_intervals, problem.order, "liftoff", **scheme),
        Domain(
            "flight",
            "flight",
            settings.flight_intervals,
            settings.flight_order,
            "touchdown",
            **scheme,
        ),
    )


def collocate_gait(
    biped,
    problem: GaitProblem,
    gait_type: str = "walking",
    settings: CollocationSettings | None = None,
) -> CollocationResult:
    """Design a periodic gait by full-order collocation.

    Args:
        biped: the robot (:class:`~biped_pin.PlanarBiped`).
        problem: its limits and objective (``"torque_squared"`` only).
        gait_type: one of :data:`GAIT_TYPES`.
        settings: :class:`CollocationSettings` (default values when None).

    Raises:
        ParameterError: for an unknown gait type or objective.
    """
    if gait_type not in GAIT_TYPES:
        raise ParameterError(f"gait_type must be one of {list(GAIT_TYPES)}, got {gait_type!r}")
    if problem.objective != "torque_squared":
        raise ParameterError(
            f"collocation minimizes torque_squared only, not {problem.objective!r}"
        )
    settings = settings if settings is not None else CollocationSettings()
    t0 = time.perf_counter()
    design = GaitDesign(biped, problem, warn=False)
    domains = _domains(gait_type, problem, settings)
    tb = time.perf_counter()
    nlp = HybridCollocation(
        design,
        domains,
        min_flight_time=settings.min_flight_time if gait_type == "running" else 0.0,
        touchdown_clearance=settings.touchdown_clearance,
        output_rate=settings.output_rate,
        max_landing_speed=settings.max_landing_speed,
        max_landing_swing_speed=settings.max_landing_swing_speed,
        min_liftoff_rise=settings.min_liftoff_rise,
    )
    callback = IterationCallback(nlp.X.shape[0], nlp.g.shape[0], nlp.P.shape[0])
    count = [0]

    def report(cost: float, _g: np.ndarray) -> None:
        count[0] += 1
        if count[0] % PROGRESS_EVERY == 0:
            PROGRESS_LOG.info("collocation: iteration %d, cost %.6g", count[0], cost)

    callback.report = report
    solvers = {mode: _solver(nlp, settings, mode, callback) for mode in ("cold",)}
    build = time.perf_counter() - tb
    lbx, ubx = nlp.var.bounds()
    args = {"x0": np.clip(_start(nlp, design, gait_type), lbx, ubx), "lbx": lbx, "ubx": ubx}
    extra: tuple[float, ...] = ()
    iterations = 0
    refinements = 0
    mode = "cold"
    for _ in range(settings.max_refinements + 1):
        slots = nlp.slot_phases(extra)
        lbg, ubg = nlp.constraint_bounds(slots)
        if mode not in solvers:
            tb = time.perf_counter()
            solvers[mode] = _solver(nlp, settings, mode, callback)
            build += time.perf_counter() - tb
        solver = solvers[mode]
        # Ctrl+C (or SIGTERM) while IPOPT runs stops it and raises here, as the reduced-order
        # optimizer's solves do; otherwise CasADi would swallow it.
        try:
            with interrupts_noted(callback):
                out = solver(**args, p=slots, lbg=lbg, ubg=ubg)
        except RuntimeError as exc:  # CasADi's report of an IPOPT or evaluation failure
            raise GaitError(f"the collocation's solver failed: {exc}") from exc
        callback.raise_if_interrupted()
        stats = solver.stats()
        iterations += int(stats.get("iter_count", 0))
        status = str(stats.get("return_status", "unknown"))
        X = np.asarray(out["x"], dtype=float).ravel()
        g = np.asarray(out["g"], dtype=float).ravel()
        gait = _gait(nlp, X, gait_type)
        converged = status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        if not converged:
            break
        more = violated_phases(nlp, gait, settings.dense_samples, DENSE_TOL)
        if not more or len(extra) >= nlp.n_slots or refinements == settings.max_refinements:
            break
        # Again from the optimum, its multipliers and a small barrier: a few iterations.
        extra = tuple(sorted(set(extra) | set(more)))
        refinements += 1
        mode = WARM_MODE
        args.update(
            x0=X, lam_g0=np.asarray(out["lam_g"]).ravel(), lam_x0=np.asarray(out["lam_x"]).ravel()
        )
    dense = reintegrate(nlp, gait, settings.dense_samples) if converged else None
    defect = float(np.max(np.maximum(lbg - g, g - ubg), initial=0.0))
    margins = dense_margins(nlp, gait, dense) if converged else {}
    scales = margin_scales(nlp)
    violated = {k: v for k, v in margins.items() if v < -DENSE_TOL * scales.get(k, 1.0)}
    worst = min(violated, key=violated.get) if violated else ""
    return CollocationResult(
        gait=gait,
        converged=converged,
        status=status,
        message=f"IPOPT: {status.replace('_', ' ').lower()}"
        + (f"; dense check: {worst} violated by {-violated[worst]:.3g}" if worst else ""),
        iterations=iterations,
        solve_time=time.perf_counter() - t0,
        build_time=build,
        max_defect=defect,
        reintegration_error=dense.error if dense is not None else math.nan,
        dense_margins=margins,
        worst=worst,
        extra_phases=tuple(float(v) for v in slots),
        refinements=refinements,
        settings=settings,
    )


def _solver(
    nlp: HybridCollocation, settings: CollocationSettings, mode: str, callback
) -> ca.Function:
    """IPOPT on the program: a cold start, or a warm start from a neighbouring optimum."""
    warm = WARM_OPTIONS if mode == "warm" else {}
    return ca.nlpsol(
        "collocation",
        "ipopt",
        {"x": nlp.X, "p": nlp.P, "f": nlp.cost, "g": nlp.g},
        {
            "print_time": False,
            "show_eval_warnings": False,
            "iteration_callback": callback,
            # One SX graph (every piece is an SX function without linear solves): its
            # derivatives evaluate several times faster than the MX graph's.
            "expand": False,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "tol": settings.tolerance,
                "max_iter": settings.max_iterations,
                "mu_strategy": "adaptive",
                "constr_viol_tol": CONSTRAINT_TOL,
                **warm,
            },
        },
    )


# ------------------------------------------------------------------------------ the start
def _surface_samples(design: GaitDesign, gait: BezierGait, s: np.ndarray, T: float):
    """q, dq, a at phases s of a gait walked at a constant phase rate over T seconds."""
    Hi = design.Hinv
    omap = design.omap
    delta = gait.theta_minus - gait.theta_plus
    rate = delta / T
    h = np.array([gait.h(v) for v in s]).T
    dh = np.array([gait.dh(v) for v in s]).T
    ddh = np.array([gait.ddh(v) for v in s]).T
    theta = gait.theta_plus + delta * s - omap.phase_offset
    q = Hi @ np.vstack([theta, h])
    dq = Hi @ np.vstack([np.full_like(s, rate), dh * rate / delta])
    a = Hi @ np.vstack([np.zeros_like(s), ddh * (rate / delta) ** 2])
    return q, dq, a


def _start(nlp: HybridCollocation, design: GaitDesign, gait_type: str) -> np.ndarray:
    """The built-in start: the reduced-order design's start gait walked at a constant phase
    rate at the target speed (or 0.5 m/s), inputs from inverse dynamics."""
    X = np.zeros(nlp.var.size)
    biped = design.biped
    B = np.asarray(biped.input_matrix, dtype=float)
    gait = design.decode(design.start())
    q_minus = gait.configuration(gait.theta_minus)
    length = float(biped.swing_foot_position(q_minus)[0])
    speed = design.problem.target_speed or 0.5
    T = length / speed
    g0 = biped.gravity
    for d in nlp.domains:
        K = d.points
        s = d.fractions
        if d.kind == "stance":
            Td = T if gait_type == "walking" else STANCE_SHARE * T
            q, dq, a = _surface_samples(design, gait, s, Td)
            u = np.zeros((biped.nu, K))
            for k in range(K):
                st = biped.stance_dynamics(q[:, k], dq[:, k])
                u[:, k] = np.linalg.lstsq(B, st.D @ a[:, k] + st.h, rcond=None)[0]
            nlp.var.put(X, f"{d.name}.T", Td)
            nlp.var.put(X, f"{d.name}.alpha", gait.alpha)
            stance_end = (q[:, -1], dq[:, -1])
        else:
            # A ballistic hop: the foot rises and falls over the flight while the joints move
            # linearly from the stance's end to the posture that lands on the next stance's start.
            Td = (1.0 - STANCE_SHARE) * T
            q_end = biped.relabel(np.r_[gait.configuration(gait.theta_plus), np.zeros(design.n)])
            q_td = q_end[: design.n]
            q = np.outer(stance_end[0], 1 - s) + np.outer(q_td, s)
            dq = np.repeat(((q_td - stance_end[0]) / Td)[:, None], K, axis=1)
            a = np.zeros_like(q)
            vz = g0 * Td / 2
            t = s * Td
            p_ = np.vstack([speed * t, vz * t - g0 * t**2 / 2])
            dp = np.vstack([np.full(K, speed), vz - g0 * t])
            ap = np.vstack([np.zeros(K), np.full(K, -g0)])
            u = np.zeros((biped.nu, K))
            alpha = np.outer(design.H0 @ stance_end[0], np.ones(d.order + 1))
            alpha += np.outer(design.H0 @ (q_td - stance_end[0]), np.linspace(0, 1, d.order + 1))
            nlp.var.put(X, f"{d.name}.T", Td)
            nlp.var.put(X, f"{d.name}.alpha", alpha)
            for key, v in (("p", p_), ("dp", dp), ("ap", ap)):
                nlp.var.put(X, f"{d.name}.{key}", v)
        for key, v in (("q", q), ("dq", dq), ("a", a), ("u", u)):
            nlp.var.put(X, f"{d.name}.{key}", v)
        if d.guard == "touchdown":
            _start_impact(nlp, X, d)
    return X


def _start_impact(nlp: HybridCollocation, X: np.ndarray, d: Domain) -> None:
    """The impact variables of a start: the rigid impact of its last point (Pinocchio)."""
    n = nlp.n
    x = nlp.var.get(X, f"{d.name}.q")[:, -1], nlp.var.get(X, f"{d.name}.dq")[:, -1]
    if d.kind == "stance":
        impact = nlp.biped.impact_map(np.concatenate(x))
    else:
        p = nlp.var.get(X, f"{d.name}.p")[:, -1]
        dp = nlp.var.get(X, f"{d.name}.dp")[:, -1]
        impact = flight_impact(nlp.biped, np.r_[p, x[0]], np.r_[dp, x[1]])
    nlp.var.put(X, f"{d.name}.impulse", impact.impulse)
    nlp.var.put(X, f"{d.name}.dqe_plus", impact.dqe_plus[: n + 2])


# ------------------------------------------------------------------------------ decoding
def _gait(nlp: HybridCollocation, X: np.ndarray, gait_type: str) -> HybridGait:
    cost, period, length, speed = (float(v) for v in nlp.figures(X))
    omap = nlp.omap
    domains = []
    for d in nlp.domains:
        get = lambda key, d=d: nlp.var.get(X, f"{d.name}.{key}")  # noqa: E731
        T = float(get("T")[0, 0])
        q, dq = get("q"), get("dq")
        t = T * d.fractions
        if d.kind == "stance":
            x = np.vstack([q, dq])
            theta = np.asarray(omap.c, dtype=float) @ q + omap.phase_offset
            th0, th1 = float(theta[0]), float(theta[-1])
            grf = np.zeros((2, d.points))
            for k in range(d.points):
                st = nlp.biped.stance_dynamics(q[:, k], dq[:, k])
                grf[:, k] = st.grf_matrix @ get("a")[:, k] + st.grf_bias
        else:
            x = np.vstack([get("p"), q, get("dp"), dq])
            th0 = th1 = math.nan
            grf = np.zeros((2, d.points))
        domains.append(
            DomainGait(
                name=d.name,
                kind=d.kind,
                guard=d.guard,
                alpha=get("alpha"),
                duration=T,
                theta_start=th0,
                theta_end=th1,
                t=t,
                x=x,
                u=get("u"),
                grf=grf,
            )
        )
    return HybridGait(
        gait_type=gait_type,
        domains=tuple(domains),
        outputs=omap,
        period=period,
        step_length=length,
        speed=speed,
        cost=cost,
        output_rate=nlp.rate,
    )
