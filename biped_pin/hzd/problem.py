"""The gait design problem: what a gait must satisfy (:class:`GaitProblem`), and the problem
resolved for one robot (:class:`GaitDesign`): bounds, start, limits, and the decoding of a
decision vector into an exactly impact-invariant gait.

Decision variables: the phase variable at touchdown ``theta-`` and the free Bezier coefficients
(the interior columns ``alpha[:, 2:M]`` and the touchdown outputs ``alpha[:, M]`` but one). The
remaining touchdown output (the one that moves the swing foot most vertically; for the 3-link
biped q2-) follows from the swing foot being on the ground at touchdown (for the 3-link biped
``q2- = -2 q1-`` exactly), and ``alpha[:, 0:2]`` from the impact map
(:meth:`BezierGait.impact_invariant`), so every candidate is exactly impact invariant.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._io import parse_toml, read_text_file
from .._validation import is_real, phase_band
from ..exceptions import GaitError, ParameterError, UnlimitedJointWarning
from ..robot.terrain import MAX_SLOPE
from .gait import MAX_BEZIER_ORDER, BezierGait, OutputMap, default_scuff_band
from .zero_dynamics import DEFAULT_NODES, MAX_NODES

if TYPE_CHECKING:
    from ..robot.model import PlanarBiped

__all__ = [
    "DEFAULT_DENSE_SAMPLES",
    "DEFAULT_STEP_ANGLE_RANGE",
    "OBJECTIVES",
    "SOLVERS",
    "GaitDesign",
    "GaitProblem",
    "UnlimitedJointWarning",
    "read_problem_file",
    "required_clearance",
    "shipped_problem",
]

OBJECTIVES = ("torque_squared", "cost_of_transport", "electrical_cost_of_transport")
#: The solvers :func:`~biped_pin.hzd.optimization.solve_gait` knows (the first is the default).
SOLVERS = ("ipopt", "slsqp")
#: Uniform phase samples [-] of the swing-foot clearance constraint (kinematics only, cheap;
#: the band edges, where the constraint is active, are added to them).
CLEARANCE_SAMPLES = 101
#: Phases [-] where joint design limits are imposed (uniform, both ends included).
LIMIT_PHASES = np.linspace(0.0, 1.0, 101)


#: Default clearance margins [m]: straight point-foot legs scuff near mid-step and get 2 mm at
#: the band's edges; legs with knees fold and get 2 cm at mid-step.
STRAIGHT_LEG_CLEARANCE = 0.002
KNEED_LEG_CLEARANCE = 0.02
#: Magnitude range [rad] of the phase variable at touchdown when the problem gives none (the
#: step angle; its sign follows from the robot's walking direction).
DEFAULT_STEP_ANGLE_RANGE = (0.02, 0.8)
#: Half-width [rad] of the default box of the free coefficients around the standing posture (a
#: half turn: a safeguard, the joint limits bound the motion; control points are not postures).
DEFAULT_OUTPUT_RANGE = math.pi
#: Joint limits narrower than a full turn [rad] are design limits that every node must respect.
_FULL_TURN = 2 * math.pi
_TOUCHDOWN_NEWTON_STEPS = 40  # the ground-contact solve converges in 3-5 from the reference
_TOUCHDOWN_TOLERANCE = 1e-13  # m, swing-foot height at touchdown
_TRIAL_BEND = 0.3  # rad, the bend that tells a knee's natural direction


def _pair(value: object, name: str, unit: str) -> tuple[float, float]:
    if (
        not isinstance(value, (tuple, list))
        or len(value) != 2
        or not all(is_real(v) and math.isfinite(v) for v in value)
        or not value[0] < value[1]
    ):
        raise ParameterError(
            f"{name} must be a pair (low, high) of finite numbers [{unit}] "
            f"with low < high, got {value!r}"
        )
    return float(value[0]), float(value[1])


#: Most solver iterations one optimization may ask for.
MAX_ITERATIONS = 100_000
#: Phase samples [-] of the dense check after a solve (uniform, both ends included).
DEFAULT_DENSE_SAMPLES = 2001
#: Fewest and most dense samples a problem may ask for.
DENSE_SAMPLE_RANGE = (2000, 100_000)
#: Most refinement rounds (dense check, then a re-solve with the violated phases added).
MAX_REFINEMENTS = 20
#: Fewest and most steps of the closed-loop walk that verifies a gait.
VERIFY_STEP_RANGE = (10, 200)
#: Most extra starts tried when the solver fails from the first one.
MAX_MULTISTART = 20


@dataclass(frozen=True)
class GaitProblem:
    """A gait design problem with documented defaults, for any robot.

    Fields left ``None`` are taken from the robot when the problem is solved.

    Attributes:
        order: Bezier order M (>= 3).
        objective: ``"torque_squared"`` (integral of ``|u|^2 dt`` over one step divided by the
            step length [N^2 m s], the report's cost made exact), ``"cost_of_transport"``
            (mechanical cost of transport, integral of ``sum |u_i dy_i| dt / (m g L)`` [-],
            positive and negative work both paid) or ``"electrical_cost_of_transport"``
            (integral of ``sum max(0, tau_j omega_j + R_j (tau_j / (N_j K_j))^2) dt / (m g L)``
            over the motors [-]: winding losses, no regeneration; needs the robot's motor model).
        solver: ``"ipopt"`` (interior point on exact derivatives from CasADi, the default) or
            ``"slsqp"`` (SciPy's SLSQP on finite differences, the package's solver before 0.3).
        theta_minus_bounds: bounds of the phase variable at touchdown [rad]; ``None``:
            :data:`DEFAULT_STEP_ANGLE_RANGE` from its standing value, on the side the robot walks
            forward (a wide safeguard: no shipped gait touches it, and a result lists a box bound
            among its active constraints when one decides the optimum).
        output_bounds: bounds of the free coefficients of each output [rad], one pair per
            output; ``None``: the standing posture +- ``output_range``.
        output_range: half-width of the default coefficient box [rad].
        joint_limits: design limits ``(joint, lower, upper)`` [rad] that replace the robot's for
            the named URDF joints (e.g. ``(("q2_right", 0.05, 2.5), ("q2_left", 0.05, 2.5))``
            keeps RABBIT's knees bent by 0.05 rad).
        start_stride: the built-in start's touchdown stride: the swing leg forward and the stance
            leg back by this angle from the standing posture [rad].
        start_lean: the built-in start's forward torso lean [rad].
        start_knee_bend: the built-in start's swing-knee bend at mid-step, for legs with
            knees [rad].
        max_slope: stability margin, ``|slope| <= max_slope`` for the restricted Poincare map [-].
        min_speed_squared: lower bound on ``dtheta^2`` along the step [rad^2/s^2], keeps the
            robot away from stalling.
        scuff_band: the phase interval where straight point-foot legs cross and the swing foot
            may touch the ground [-]; outside it the swing foot must be above ground. ``None``:
            the robot's (:func:`~biped_pin.hzd.gait.default_scuff_band`: (0.4, 0.6) for
            straight legs, off for legs with knees).
        min_clearance: clearance margin [m]: outside the band the swing foot must be at least
            this high at the band's edges, with the requirement ramping linearly down to zero
            at s = 0 and s = 1 (where the feet are on the ground). ``None``: 2 mm for straight
            legs (with 0 the 3-link optimum touches the ground at the band edge and a robot with
            20 % heavier legs trips), 2 cm at mid-step for legs with knees.
        min_normal_force: lower bound of the stance foot's normal force [N].
        mu: Coulomb friction coefficient for the stance force and the impact impulse [-].
        max_torque: motor torque limit [N m] for every motor; ``None`` takes the URDF's (or the
            description's) effort limits.
        min_touchdown_speed: the swing foot must come down at least this fast at touchdown
            [m/s] (so the foot guard sees a crossing from above).
        max_touchdown_speed: the swing foot comes down at most this fast at touchdown [m/s] (a
            softer impact); ``None``: no limit.
        max_touchdown_swing_speed: the swing foot's horizontal speed at touchdown is at most
            this [m/s] (without it an optimum can land with the foot swinging at metres per
            second); ``None``: no limit.
        target_speed: optional walking speed [m/s]; ``None`` leaves the speed free.
        speed_tolerance: allowed deviation from ``target_speed`` [m/s] (1 mm/s: the speed asked
            for is the speed delivered; the CLI prints it beside the result).
        nodes: Chebyshev nodes of the quadratures and of the constraints.
        max_iterations: the solver's iteration limit (per solve; refinements solve again).
        tolerance: the solver's convergence tolerance; ``None``: the solver's default (IPOPT
            1e-9 on the scaled problem, SLSQP 1e-12 on the scaled objective).
        dense_samples: phase samples of the dense check of every path constraint after a
            solve (>= 2000).
        max_refinements: how many times a solve is repeated with the dense check's violated
            phases added as constraint points before the gait is reported as failing it.
        verify_steps: steps of the closed-loop walk from the orbit that must complete for
            ``success`` (:func:`biped_pin.optimize_gait`).
        multistart: extra starts tried when the solver fails from the first one (perturbed
            built-in starts; a library also tries its neighbours' solutions first).
        start: initial decision vector ``[theta-, interior (row-major), touchdown outputs but
            the solved one]``; ``None`` for the built-in start.
        ground_slope: the ground's slope [rad] (negative: downhill): the swing foot lands on
            the slope line through the stance foot, clears it, and the contact constraints
            (stance force, impact impulse, lift-off, touchdown speed) are read in its frame.
            Walk the result with ``terrain=Slope(ground_slope)``.
    """

    order: int = 4
    objective: str = "torque_squared"
    solver: str = "ipopt"
    theta_minus_bounds: tuple[float, float] | None = None
    output_bounds: tuple[tuple[float, float], ...] | None = None
    output_range: float = DEFAULT_OUTPUT_RANGE
    joint_limits: tuple[tuple[str, float, float], ...] = ()
    start_stride: float = 0.25
    start_lean: float = 0.1
    start_knee_bend: float = 0.6
    max_slope: float = 0.8
    min_speed_squared: float = 0.05
    scuff_band: tuple[float, float] | None = None
    min_clearance: float | None = None
    min_normal_force: float = 50.0
    mu: float = 0.6
    max_torque: float | None = None
    min_touchdown_speed: float = 0.05
    max_touchdown_speed: float | None = None
    max_touchdown_swing_speed: float | None = 0.5
    target_speed: float | None = None
    speed_tolerance: float = 0.001
    nodes: int = DEFAULT_NODES
    max_iterations: int = 500
    tolerance: float | None = None
    dense_samples: int = DEFAULT_DENSE_SAMPLES
    max_refinements: int = 8
    verify_steps: int = 10
    multistart: int = 4
    start: tuple[float, ...] | None = None
    ground_slope: float = 0.0

    def __post_init__(self) -> None:
        if not (is_real(self.ground_slope) and abs(self.ground_slope) <= MAX_SLOPE):
            raise ParameterError(
                f"ground_slope must be an angle within +-{MAX_SLOPE:.4f} rad, got "
                f"{self.ground_slope!r}"
            )
        for name, low, high in (
            ("order", 3, MAX_BEZIER_ORDER),
            ("nodes", 16, MAX_NODES),
            ("max_iterations", 1, MAX_ITERATIONS),
            ("dense_samples", *DENSE_SAMPLE_RANGE),
            ("max_refinements", 0, MAX_REFINEMENTS),
            ("verify_steps", *VERIFY_STEP_RANGE),
            ("multistart", 0, MAX_MULTISTART),
        ):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
                raise ParameterError(
                    f"{name} must be an integer from {low} to {high}, got {value!r}"
                )
        if self.objective not in OBJECTIVES:
            raise ParameterError(f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if self.solver not in SOLVERS:
            raise ParameterError(f"solver must be one of {SOLVERS}, got {self.solver!r}")
        if self.theta_minus_bounds is not None:
            lo, hi = _pair(self.theta_minus_bounds, "theta_minus_bounds", "rad")
            if lo < 0 < hi:
                raise ParameterError(
                    "theta_minus_bounds must not contain 0 (a step needs a step angle)"
                )
            object.__setattr__(self, "theta_minus_bounds", (lo, hi))
        if self.output_bounds is not None:
            if not isinstance(self.output_bounds, (tuple, list)) or not self.output_bounds:
                raise ParameterError("output_bounds must be one (low, high) pair per output")
            object.__setattr__(
                self,
                "output_bounds",
                tuple(
                    _pair(b, f"output_bounds[{i}]", "rad") for i, b in enumerate(self.output_bounds)
                ),
            )
        object.__setattr__(self, "joint_limits", _joint_limits(self.joint_limits))
        if self.scuff_band is not None:
            object.__setattr__(self, "scuff_band", phase_band(self.scuff_band, "scuff_band"))
        positive = (
            "max_slope",
            "min_speed_squared",
            "mu",
            "speed_tolerance",
            "output_range",
        )
        for name in positive:
            value = getattr(self, name)
            if not (is_real(value) and math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
        if self.tolerance is not None and not (
            is_real(self.tolerance) and 1e-16 <= self.tolerance <= 1e-2
        ):
            raise ParameterError(
                f"tolerance must be None or a number from 1e-16 to 1e-2, got {self.tolerance!r}"
            )
        nonnegative = (
            "min_normal_force",
            "min_touchdown_speed",
            "start_stride",
            "start_knee_bend",
        )
        for name in nonnegative:
            value = getattr(self, name)
            if not (is_real(value) and math.isfinite(value) and value >= 0):
                raise ParameterError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.min_clearance is not None and (
            not is_real(self.min_clearance)
            or not (math.isfinite(self.min_clearance) and self.min_clearance >= 0)
        ):
            raise ParameterError(
                f"min_clearance must be a finite number >= 0 m or None, got {self.min_clearance!r}"
            )
        if not (is_real(self.start_lean) and math.isfinite(self.start_lean)):
            raise ParameterError(f"start_lean must be a finite number, got {self.start_lean!r}")
        for name, unit in (
            ("max_torque", "N m"),
            ("target_speed", "m/s"),
            ("max_touchdown_speed", "m/s"),
            ("max_touchdown_swing_speed", "m/s"),
        ):
            value = getattr(self, name)
            if value is not None and (
                not is_real(value) or not (math.isfinite(value) and value > 0)
            ):
                raise ParameterError(f"{name} must be > 0 {unit} or None, got {value!r}")
        if self.max_touchdown_speed is not None and not (
            self.max_touchdown_speed >= self.min_touchdown_speed
        ):
            raise ParameterError(
                f"max_touchdown_speed {self.max_touchdown_speed!r} m/s is below "
                f"min_touchdown_speed {self.min_touchdown_speed!r} m/s"
            )
        if self.start is not None:
            try:
                start = np.asarray(self.start, dtype=float)
            except (TypeError, ValueError) as exc:
                raise ParameterError(f"start must be numbers, got {self.start!r}") from exc
            if start.ndim != 1 or not np.isfinite(start).all():
                raise ParameterError("start must be a flat vector of finite numbers")
            object.__setattr__(self, "start", tuple(float(v) for v in start))

    @classmethod
    def from_mapping(cls, table: object, source: str = "<mapping>") -> GaitProblem:
        """A problem from a table of its fields (a TOML file's ``[problem]``, a JSON object):
        lists become tuples, ``joint_limits`` may be a table ``{joint = [lower, upper]}``.

        Raises:
            ParameterError: for a table that is not one, unknown fields or bad values (naming
                ``source``).
        """
        if not isinstance(table, dict):
            raise ParameterError(f"{source}: a gait problem must be a table of GaitProblem fields")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(table) - known)
        if unknown:
            raise ParameterError(
                f"{source}: unknown GaitProblem fields {unknown}; the fields are {sorted(known)}"
            )
        fields = {k: _tuples(v) if k != "joint_limits" else v for k, v in table.items()}
        try:
            return cls(**fields)
        except ParameterError as exc:
            raise ParameterError(f"{source}: {exc}") from exc
        except TypeError as exc:  # a value of a type the checks above do not expect
            raise ParameterError(f"{source}: bad gait problem: {exc}") from exc

    @staticmethod
    def toml_table(path: str | os.PathLike) -> dict:
        """The table of GaitProblem fields of a TOML file (its ``[problem]``, else the whole
        file), not yet checked: give it, with any fields on top, to :meth:`from_mapping`.

        Args:
            path: the TOML file.

        Returns:
            The table, as the TOML parser gives it.

        Raises:
            ParameterError: for a missing or unreadable file, or bad TOML.
        """
        data = read_problem_file(path)
        return data.get("problem", data)

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> GaitProblem:
        """A problem from a TOML file of its fields, optionally under ``[problem]``.

        Raises:
            ParameterError: for a missing or unreadable file, bad TOML, unknown fields or bad
                values.
        """
        return cls.from_mapping(cls.toml_table(path), str(Path(path)))

    def n_variables(self, n_outputs: int) -> int:
        """Number of decision variables for a robot with ``n_outputs`` outputs:
        theta-, ``n_outputs (M - 2)`` interior coefficients, ``n_outputs - 1`` touchdown ones."""
        return 1 + n_outputs * (self.order - 2) + n_outputs - 1


def read_problem_file(path: str | os.PathLike) -> dict:
    """The whole table of a problem file (``[problem]``, ``[collocation]``, ...), not checked.

    Raises:
        ParameterError: for a missing or unreadable file, or bad TOML.
    """
    file = Path(path)
    text = read_text_file(file, "problem file", ParameterError)
    return parse_toml(text, f"problem file {file}", ParameterError)


def shipped_problem(robot: str) -> GaitProblem:
    """The problem whose optimum is a shipped robot's shipped gait (``"three_link"``,
    ``"rabbit"``), from the package's ``data/<robot>_gait_problem.toml``.

    Raises:
        ParameterError: for a robot without a shipped problem.
    """
    from importlib import resources

    path = resources.files("biped_pin").joinpath("data", f"{robot}_gait_problem.toml")
    if not isinstance(robot, str) or not path.is_file():
        raise ParameterError(f"no shipped gait problem for robot {robot!r}")
    return GaitProblem.from_toml(Path(str(path)))


def _tuples(value: object) -> object:
    """Lists (from TOML or JSON) as tuples, recursively."""
    if isinstance(value, list):
        return tuple(_tuples(v) for v in value)
    return value


def _joint_limits(value: object) -> tuple[tuple[str, float, float], ...]:
    """``joint_limits`` validated: (name, lower, upper) triples with lower < upper [rad]."""
    if isinstance(value, dict):  # a TOML table {joint = [lower, upper]}
        value = tuple((k, *v) if isinstance(v, (list, tuple)) else (k, v) for k, v in value.items())
    if not isinstance(value, (tuple, list)):
        raise ParameterError(
            f"joint_limits must be (joint, lower, upper) triples [rad], got {value!r}"
        )
    out, seen = [], set()
    for item in value:
        if (
            not isinstance(item, (tuple, list))
            or len(item) != 3
            or not isinstance(item[0], str)
            or item[0] in seen
        ):
            raise ParameterError(
                f"joint_limits must be (joint, lower, upper) triples with distinct joints, "
                f"got {item!r}"
            )
        lo, hi = _pair(item[1:], f"joint_limits[{item[0]!r}]", "rad")
        seen.add(item[0])
        out.append((item[0], lo, hi))
    return tuple(out)


class GaitDesign:
    """A :class:`GaitProblem` resolved for one robot: bounds, start, limits and the decoding of
    a decision vector into an impact-invariant gait.

    Args:
        biped: the robot (its description gives the phase variable; the outputs are its
            inputs' coordinates).
        problem: the design problem.

    Raises:
        GaitError: when the robot has no phase variable or its standing stride does not put the
            swing foot ahead on the ground.
        ParameterError: when the problem's bounds or start do not fit the robot.
    """

    def __init__(self, biped: PlanarBiped, problem: GaitProblem, warn: bool = True) -> None:
        self.biped = biped
        self.problem = p = problem
        self._warn = warn
        self.motors = getattr(biped, "motors", None)
        if p.objective == "electrical_cost_of_transport":
            lacking = [m.joint for m in self.motors or () if m.copper_loss is None]
            if self.motors is None or lacking:
                raise ParameterError(
                    "the electrical cost of transport needs the robot's motor model with a "
                    "torque_constant [N m/A] and resistance [Ohm] for every motor"
                    + (f" (missing for {lacking})" if lacking else " (load it with motors=True)")
                )
        self.omap = omap = OutputMap.of_robot(biped)
        self.n, self.m, self.M = omap.n, len(omap.outputs), p.order
        self.Hinv = omap.Hinv
        self.H0 = omap.H0
        self.scuff_band = p.scuff_band or default_scuff_band(biped)
        straight = len(biped.description.legs[0].joints) == 1
        self.min_clearance = (
            p.min_clearance
            if p.min_clearance is not None
            else STRAIGHT_LEG_CLEARANCE
            if straight
            else KNEED_LEG_CLEARANCE
        )
        self.u_max = (
            np.full(biped.nu, float(p.max_torque))
            if p.max_torque is not None
            else biped.effort_limits()
        )
        standing = biped.standing_configuration()
        q_minus = self._lean(biped.standing_configuration(p.start_stride), p.start_lean)
        if p.start_stride > 0 and biped.swing_foot_position(q_minus)[0] <= 0:
            raise GaitError("the robot's standing stride does not put the swing foot ahead")
        self.reference_minus = q_minus
        # The step angle is measured from the phase variable at the standing posture (0 for the
        # shipped robots' descriptions, but a description need not centre it).
        theta_stand = float(omap.theta(standing))
        theta_ref = float(omap.theta(q_minus))
        self.direction_sign = 1.0 if theta_ref > theta_stand else -1.0  # theta- walking forward
        if p.theta_minus_bounds is not None:
            self.theta_bounds = p.theta_minus_bounds
        else:
            lo, hi = DEFAULT_STEP_ANGLE_RANGE
            step = (lo, hi) if self.direction_sign > 0 else (-hi, -lo)
            self.theta_bounds = (theta_stand + step[0], theta_stand + step[1])
        # The touchdown output solved for the ground contact: the one that moves the swing foot
        # most vertically at the reference touchdown posture.
        Jz = biped.swing_foot_jacobian(q_minus)[1] @ self.Hinv[:, 1:]
        self.k = int(np.argmax(np.abs(Jz)))
        self.y_reference = float((self.H0 @ q_minus)[self.k])
        if p.output_bounds is not None:
            if len(p.output_bounds) != self.m:
                raise ParameterError(
                    f"output_bounds has {len(p.output_bounds)} pairs for {self.m} outputs "
                    f"{list(omap.outputs)}"
                )
            self.output_bounds = list(p.output_bounds)
        else:
            centre = self.H0 @ standing
            self.output_bounds = [(c - p.output_range, c + p.output_range) for c in centre]
        self.joint_limits = self._design_joint_limits()
        if p.start is not None and len(p.start) != p.n_variables(self.m):
            raise ParameterError(
                f"start must hold {p.n_variables(self.m)} numbers for order {p.order} and "
                f"{self.m} outputs, got {len(p.start)}"
            )

    def _lean(self, q: np.ndarray, lean: float) -> np.ndarray:
        """``q`` with the torso leaned forward by ``lean`` [rad], the legs' links unmoved."""
        b = self.biped
        g = b.to_generic(q)
        g[0] += b.axis_sign * lean
        for leg in b.description.legs:
            g[1 + b.description.joint_names.index(leg.joints[0])] -= b.axis_sign * lean
        return b.from_generic(g)

    def _design_joint_limits(self) -> list[tuple[int, float, float]]:
        """(generic index, lower, upper) [rad] of every joint with design limits: the problem's
        ``joint_limits``, else the description's, else the URDF's; a marked knee gets the
        straight leg as its limit on the side it would hyperextend.

        Warns with :class:`UnlimitedJointWarning` for leg joints left without limits.
        """
        b = self.biped
        d = b.description
        override = {name: (lo, hi) for name, lo, hi in self.problem.joint_limits}
        unknown = sorted(set(override) - set(d.joint_names))
        if unknown:
            raise ParameterError(
                f"joint_limits names {unknown}, which are not joints of {d.name} "
                f"{list(d.joint_names)}"
            )
        knees = {leg.knee: leg for leg in d.legs if leg.knee is not None}
        leg_joints = [j for leg in d.legs for j in leg.joints]
        out, unlimited = [], []
        for k, joint in enumerate(d.joint_names, start=1):
            if joint in override:
                lo, hi = override[joint]
            else:
                lim = d.limit(joint)
                urdf = b.urdf.joints[joint]
                lo = lim.lower if lim is not None and lim.lower is not None else urdf.lower
                hi = lim.upper if lim is not None and lim.upper is not None else urdf.upper
                if joint in knees and (lo is None or hi is None):
                    # The straight leg (the knee's zero) bounds the side it would bend backward;
                    # the other side stays a full bend away.
                    if self._bend_sign(joint) > 0:
                        lo, hi = (0.0 if lo is None else lo), (math.pi if hi is None else hi)
                    else:
                        lo, hi = (-math.pi if lo is None else lo), (0.0 if hi is None else hi)
            if lo is None or hi is None:
                if joint in leg_joints:
                    unlimited.append(joint)
                continue
            out.append((k, float(lo), float(hi)))
        if unlimited and self._warn:
            warnings.warn(
                UnlimitedJointWarning(
                    f"{d.name}: leg joints {unlimited} have no position limits, so the gait "
                    "optimizer cannot keep them physical (a knee may bend backward); give "
                    "limits in the URDF or the description's [limits], or mark a knee with "
                    'knee = "..." in its [[legs]] table'
                ),
                stacklevel=3,
            )
        return out

    def _bend_sign(self, knee: str) -> float:
        """+1 when a positive angle of ``knee`` bends it naturally (the foot moves back, the knee
        ahead of the shin), -1 otherwise."""
        b = self.biped
        g = b.to_generic(b.standing_configuration())
        i = 1 + b.description.joint_names.index(knee)
        bent = g.copy()
        bent[i] += _TRIAL_BEND
        leg = 0 if knee in b.description.legs[0].joints else 1
        frame = b.swing_foot_position if leg == 1 else None
        if frame is None:  # the stance foot is the origin: look at the hip from it instead
            back = b.hip_position(b.from_generic(bent))[0] - b.hip_position(b.from_generic(g))[0]
            return 1.0 if back > 0 else -1.0  # hip ahead of the foot: the foot went back
        ahead = frame(b.from_generic(bent))[0] - frame(b.from_generic(g))[0]
        return 1.0 if ahead < 0 else -1.0

    # ----------------------------------------------------------- what the transcription reads
    def clearance_phases(self) -> np.ndarray:
        """Phases [-] where the swing foot's clearance is imposed."""
        return _clearance_phases(tuple(self.scuff_band))

    def limit_phases(self) -> np.ndarray:
        """Phases [-] where the joint design limits are imposed."""
        return LIMIT_PHASES

    def required_clearance(self, s: np.ndarray) -> np.ndarray:
        """The clearance asked for at phases ``s`` outside the band [m]."""
        return required_clearance(self, s)

    @property
    def motor_matrix(self) -> np.ndarray:
        """K with motor torques ``tau = K u`` [-]."""
        b = self.biped
        return np.array([b.motor_torques(e) for e in np.eye(b.nu)]).T

    @property
    def motor_names(self) -> tuple[str, ...]:
        """The actuated joints, in the order of the motor torques."""
        return tuple(self.biped.description.actuated)

    @property
    def generic_matrix(self) -> np.ndarray:
        """Q with generic coordinates ``g = Q q - offset`` [-]."""
        b = self.biped
        zero = b.to_generic(np.zeros(b.nq))
        return np.array([b.to_generic(e) - zero for e in np.eye(b.nq)]).T

    @property
    def generic_offset(self) -> np.ndarray:
        """The offset of :attr:`generic_matrix` [rad]."""
        return -self.biped.to_generic(np.zeros(self.biped.nq))

    @property
    def joint_rate_matrix(self) -> np.ndarray:
        """G with the actuated joints' rates ``omega = G dq`` [-] (URDF joint coordinates)."""
        names = self.biped.description.generic_names
        rows = [names.index(j) for j in self.motor_names]
        return self.generic_matrix[rows]

    @property
    def copper_loss(self) -> np.ndarray:
        """``R / (N K)^2`` of each motor [W / (N m)^2] (the motor model's winding loss).

        Raises:
            ParameterError: when the robot has no motor model with torque constants and
                resistances.
        """
        loss = self.copper_loss_or_none
        if loss is None:
            raise ParameterError("the electrical cost of transport needs a motor model")
        return loss

    @property
    def copper_loss_or_none(self) -> np.ndarray | None:
        """:attr:`copper_loss`, or None when the robot has no complete motor model."""
        if self.motors is None or any(m.copper_loss is None for m in self.motors):
            return None
        return np.array([m.copper_loss for m in self.motors], dtype=float)

    def variable_names(self) -> list[str]:
        """Names of the decision vector's entries (for reports of active box bounds)."""
        outs = self.omap.outputs
        names = ["theta- (step angle)"]
        names += [f"{outs[i]} coefficient {j}" for i in range(self.m) for j in range(2, self.M)]
        names += [f"{outs[i]} at touchdown" for i in range(self.m) if i != self.k]
        return names

    # -------------------------------------------------------------------- decision vector
    def start(self) -> np.ndarray:
        """The built-in start: the outputs move linearly from the post-impact posture to the
        touchdown posture (the standing stride with the torso leaned), and a swing knee, if the
        legs have knees, bends at mid-step."""
        p = self.problem
        M = self.M
        q_minus = self.reference_minus
        q_plus = self.biped.relabel(np.r_[q_minus, np.zeros(self.n)])[: self.n]
        y_minus, y_plus = self.H0 @ q_minus, self.H0 @ q_plus
        k = np.arange(2, M) / M
        interior = np.outer(y_plus, 1 - k) + np.outer(y_minus, k)
        bend = self._knee_bend()
        if bend is not None:
            row, sign = bend
            interior[row] += sign * p.start_knee_bend * np.sin(np.pi * k)
        last = np.delete(y_minus, self.k)
        return np.concatenate([[float(self.omap.theta(q_minus))], interior.ravel(), last])

    def _knee_bend(self) -> tuple[int, float] | None:
        """(output row, sign) of the swing knee's bend that lifts the foot with the shin back."""
        d = self.biped.description
        swing = d.legs[1]
        if len(swing.joints) < 2:
            return None
        knee = swing.joints[1]
        names = self.biped.coordinate_names
        if knee not in names or knee not in self.omap.outputs:
            return None
        row = self.omap.outputs.index(knee)
        q = self.biped.standing_configuration()
        i = names.index(knee)
        q_bent = q.copy()
        q_bent[i] += 0.3  # rad, a trial bend
        # The natural bend moves the foot backward (the knee ahead of the shin).
        ahead = self.biped.swing_foot_position(q_bent)[0] - self.biped.swing_foot_position(q)[0]
        return row, (1.0 if ahead < 0 else -1.0)

    def bounds(self) -> list[tuple[float, float]]:
        """Box bounds of the decision vector."""
        interior = [self.output_bounds[i] for i in range(self.m) for _ in range(self.M - 2)]
        last = [self.output_bounds[i] for i in range(self.m) if i != self.k]
        return [self.theta_bounds, *interior, *last]

    def touchdown_outputs(self, theta_minus: float, free: np.ndarray) -> np.ndarray:
        """The touchdown outputs with output k solved so that the swing foot is on the ground.

        Raises:
            GaitError: when no such posture with the swing foot ahead is found.
        """
        b, omap = self.biped, self.omap
        last = np.insert(np.asarray(free, dtype=float), self.k, self.y_reference)
        base = np.r_[theta_minus - omap.phase_offset, 0.0 * last]
        direction = self.Hinv[:, 1 + self.k]
        rise = math.tan(self.problem.ground_slope)  # the ground's dz/dx [-]
        for _ in range(_TOUCHDOWN_NEWTON_STEPS):
            base[1:] = last
            q = self.Hinv @ base
            foot = b.swing_foot_position(q)
            height = float(foot[1]) if rise == 0.0 else float(foot[1] - rise * foot[0])
            if abs(height) <= _TOUCHDOWN_TOLERANCE:
                break
            J = b.swing_foot_jacobian(q)
            slope = float((J[1] if rise == 0.0 else J[1] - rise * J[0]) @ direction)
            if slope == 0.0 or not math.isfinite(slope):
                raise GaitError("no touchdown posture: the swing foot cannot reach the ground")
            last[self.k] -= height / slope
        else:
            raise GaitError("no touchdown posture with the swing foot on the ground was found")
        base[1:] = last
        if b.swing_foot_position(self.Hinv @ base)[0] <= 0.0:
            raise GaitError("the touchdown posture puts the swing foot behind the stance foot")
        return last

    def decode(self, x: np.ndarray) -> BezierGait:
        """The impact-invariant gait of decision vector ``x``."""
        M, m = self.M, self.m
        theta_minus = float(x[0])
        interior = np.asarray(x[1 : 1 + m * (M - 2)]).reshape(m, M - 2)
        last = self.touchdown_outputs(theta_minus, x[1 + m * (M - 2) :])
        # On a slope the foot lands on the slope line (touchdown_outputs), not at z = 0.
        return BezierGait.impact_invariant(
            self.biped,
            theta_minus,
            interior,
            last,
            outputs=self.omap,
            require_ground=self.problem.ground_slope == 0.0,
        )


@functools.lru_cache(maxsize=16)
def _clearance_phases(band: tuple[float, float]) -> np.ndarray:
    """The phases where the clearance is checked (read-only: cached per band)."""
    return _read_only(_phases_outside(band))


def _read_only(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _phases_outside(band: tuple[float, float]) -> np.ndarray:
    s = np.linspace(0.0, 1.0, CLEARANCE_SAMPLES)
    s = np.union1d(s, band)
    outside = (s <= band[0]) | (s >= band[1])
    return s[outside & (s > 0.0) & (s < 1.0)]  # the ends are on the ground by construction


def required_clearance(design: GaitDesign, s: np.ndarray) -> np.ndarray:
    """The clearance the problem asks for at phases ``s`` outside the band [m]."""
    lo, hi = design.scuff_band
    s = np.asarray(s, dtype=float)
    ramp = np.where(s <= lo, s / lo if lo > 0 else 1.0, (1.0 - s) / (1.0 - hi) if hi < 1 else 1.0)
    return design.min_clearance * np.clip(ramp, 0.0, 1.0)
