"""Bezier gaits: virtual constraints ``y = H0 q - h(s)`` on a phase variable ``theta(q)``.

The phase variable is linear in the coordinates, ``theta(q) = c . q + c0`` (the robot's
description gives c and c0: the 3-link biped's is q1, RABBIT's the angle of the stance foot-to-hip
line), and the phase ``s = (theta - theta+) / (theta- - theta+)`` runs from 0 after impact to 1
at touchdown. The outputs are the actuated coordinates (``H0 = B^T``), held on Bezier
polynomials of order M: ``h_i(s) = sum_k alpha[i, k] C(M, k) s^k (1 - s)^(M - k)``; ``alpha``
has shape (n_outputs, M + 1). An :class:`OutputMap` records c, c0 and which coordinates are
outputs; with ``H = [c; H0]`` invertible, a phase and the outputs give the configuration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .._repr import compact_repr
from .._validation import as_vector, finite, finite_array, instance, real_array
from ..exceptions import GaitError, StateError
from .bezier import bezier, bezier_derivative, bezier_second_derivative

if TYPE_CHECKING:
    from ..robot.model import PlanarBiped

__all__ = [
    "MIN_BEZIER_ORDER",
    "REPORT_SEED_VECTOR",
    "BezierGait",
    "InvarianceResidual",
    "OutputMap",
    "default_scuff_band",
    "impact_invariance_residual",
]


@dataclass(frozen=True)
class OutputMap:
    """Which coordinates a gait phases by and which it holds on its Bezier curves.

    Attributes:
        coordinates: names of the model's coordinates (n).
        phase: coefficients c of the phase variable ``theta = c . q + c0``, one per coordinate.
        phase_offset: c0 [rad].
        outputs: names of the output coordinates (the actuated ones), in the order of alpha's
            rows.

    Raises:
        GaitError: for unknown names, a zero phase, or a phase that is not independent of the
            outputs (``H = [c; H0]`` singular).
    """

    coordinates: tuple[str, ...]
    phase: tuple[float, ...]
    phase_offset: float = 0.0
    outputs: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        names = tuple(self.coordinates)
        if not names or not all(isinstance(n, str) for n in names) or len(set(names)) != len(names):
            raise GaitError(f"coordinates must be distinct names, got {self.coordinates!r}")
        c = _numeric_array(self.phase, "phase", "a vector")
        if c.shape != (len(names),) or not np.isfinite(c).all():
            raise GaitError(
                f"phase must hold {len(names)} finite coefficients (one per coordinate), got "
                f"{self.phase!r}"
            )
        outs = tuple(self.outputs)
        unknown = [o for o in outs if o not in names]
        if not outs or unknown or len(set(outs)) != len(outs):
            raise GaitError(
                f"outputs must be distinct coordinates of {list(names)}, got {list(outs)}"
            )
        if len(outs) != len(names) - 1:
            raise GaitError(
                f"a gait with one degree of underactuation has {len(names) - 1} outputs for "
                f"{len(names)} coordinates, got {len(outs)}"
            )
        object.__setattr__(self, "coordinates", names)
        object.__setattr__(self, "phase", tuple(float(v) for v in c))
        object.__setattr__(self, "phase_offset", _finite(self.phase_offset, "phase_offset"))
        object.__setattr__(self, "outputs", outs)
        H = np.vstack([c, self.H0])
        if abs(np.linalg.det(H)) < 1e-12:
            raise GaitError(
                f"the phase variable {dict(zip(names, c.tolist(), strict=True))} is not "
                f"independent of the outputs {list(outs)}: [c; H0] is singular"
            )
        object.__setattr__(self, "_Hinv", _frozen(np.linalg.inv(H)))
        object.__setattr__(self, "_c", _frozen(c))

    @classmethod
    def default(cls, n_outputs: int) -> OutputMap:
        """The convention of CONVENTIONS.md for n_outputs + 1 coordinates ``q1, q2, ...``: the
        phase is q1 and the outputs are the other coordinates."""
        names = tuple(f"q{i + 1}" for i in range(n_outputs + 1))
        return cls(
            names, tuple(1.0 if i == 0 else 0.0 for i in range(n_outputs + 1)), 0.0, names[1:]
        )

    @classmethod
    def of_robot(cls, biped: PlanarBiped) -> OutputMap:
        """The robot's own map: its description's phase variable, its inputs' coordinates.

        Raises:
            GaitError: when the description gives no phase variable.
        """
        d = biped.description
        if d.phase is None:
            raise GaitError(
                f"robot '{d.name}' has no phase variable: add a [phase] table to its description"
            )
        names = tuple(biped.coordinate_names)
        coeffs = dict(d.phase.coefficients)
        return cls(
            names,
            tuple(coeffs.get(n, 0.0) for n in names),
            d.phase.offset,
            tuple(biped.input_names),
        )

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return len(self.coordinates)

    @property
    def c(self) -> np.ndarray:
        """Phase coefficients (read-only array)."""
        return self._c

    @property
    def H0(self) -> np.ndarray:
        """(m x n) selection of the output coordinates."""
        H0 = np.zeros((len(self.outputs), len(self.coordinates)))
        for i, name in enumerate(self.outputs):
            H0[i, self.coordinates.index(name)] = 1.0
        return H0

    @property
    def Hinv(self) -> np.ndarray:
        """Inverse of ``H = [c; H0]``: ``q = Hinv [theta - c0; y]`` (read-only array)."""
        return self._Hinv

    def theta(self, q: np.ndarray) -> np.ndarray | float:
        """Phase variable of configurations q (shape (n,) or (N, n)) [rad]."""
        return np.asarray(q, dtype=float) @ self._c + self.phase_offset

    def check_robot(self, biped: PlanarBiped, what: str) -> None:
        """Refuse a robot whose coordinates or inputs are not this map's.

        Raises:
            GaitError: naming the mismatch.
        """
        names = tuple(getattr(biped, "coordinate_names", ()))
        inputs = tuple(getattr(biped, "input_names", ()))
        if names != self.coordinates or inputs != self.outputs:
            robot = getattr(getattr(biped, "description", None), "name", type(biped).__name__)
            raise GaitError(
                f"{what}: the gait is for coordinates {list(self.coordinates)} with outputs "
                f"{list(self.outputs)}; robot '{robot}' has coordinates {list(names)} and inputs "
                f"{list(inputs)}"
            )

    def document(self) -> dict:
        """JSON-ready description of the map (for gait files)."""
        return {
            "coordinates": list(self.coordinates),
            "phase": dict(zip(self.coordinates, self.phase, strict=True)),
            "phase_offset": self.phase_offset,
            "outputs": list(self.outputs),
        }


#: Scuff band of robots with straight (one-joint) legs: the feet cross near mid-step [-].
STRAIGHT_LEG_SCUFF_BAND = (0.4, 0.6)
#: "No band" for legs with knees, which fold to clear the ground: the swing foot must stay above
#: it all step, and the foot guard is armed past mid-step [-].
KNEED_LEG_SCUFF_BAND = (0.5, 0.5)


def default_scuff_band(biped: PlanarBiped) -> tuple[float, float]:
    """The phases where the swing foot may brush the ground: straight legs cross near
    mid-step (0.4, 0.6); legs with knees clear the ground, so the band is empty (0.5, 0.5)."""
    from ..robot.model import PlanarBiped

    instance(biped, PlanarBiped, "biped")
    straight = len(biped.description.legs[0].joints) == 1
    return STRAIGHT_LEG_SCUFF_BAND if straight else KNEED_LEG_SCUFF_BAND


#: Lowest Bezier order for which an impact-invariant gait has free coefficients.
MIN_BEZIER_ORDER = 3
#: Highest Bezier order (the binomials C(M, k) in floating point lose digits, then overflow).
MAX_BEZIER_ORDER = 30
#: The report's optimum f (equation 73) with the sign of f1 restored (seed README).
REPORT_SEED_VECTOR = (-0.2819, -1.8221, 0.0414, 0.3391, 0.5341, 2.6617, 2.4783, 2.3184)
# Tolerance [m] on the swing-foot height at touchdown for an impact-invariant construction.
_GROUND_TOLERANCE = 1e-9


def _finite(value: Any, name: str) -> float:
    return finite(value, name, "", GaitError)


def _numeric_array(value: Any, name: str, expected: str) -> np.ndarray:
    """``value`` as a new float array; only real numbers (no strings, booleans, objects)."""
    return real_array(value, f"{name} ({expected})", GaitError)


def _power_basis(alpha: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...]]:
    order = alpha.shape[1] - 1
    # Value of each Bernstein polynomial B_k as a power series: sum_j c_kj s^j.
    conv = np.zeros((order + 1, order + 1))
    for k in range(order + 1):
        for j in range(k, order + 1):
            conv[k, j] = math.comb(order, k) * math.comb(order - k, j - k) * (-1) ** (j - k)
    coeffs = alpha @ conv  # (2, M+1), ascending powers
    # Plain Python floats, highest degree first: Horner on floats is the cheapest evaluation.
    return tuple(tuple(float(c) for c in row[::-1]) for row in coeffs)


def _horner3(coeffs: tuple[float, ...], s: float) -> tuple[float, float, float]:
    """P(s), P'(s), P''(s) of a power series (highest degree first) in one Horner pass."""
    p = coeffs[0]
    d = 0.0
    dd = 0.0
    for c in coeffs[1:]:
        dd = dd * s + d
        d = d * s + p
        p = p * s + c
    return p, d, 2.0 * dd


def _frozen(array: np.ndarray) -> np.ndarray:
    out = np.array(array, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class BezierGait:
    """A gait given by Bezier virtual constraints.

    Args:
        alpha: Bezier coefficients [rad], shape (m, M + 1) with M >= 3; row i for output i.
        theta_plus: phase variable right after impact (s = 0) [rad].
        theta_minus: phase variable at touchdown (s = 1) [rad]; must differ from ``theta_plus``.
        metadata: free-form information carried to and from gait files (design parameters,
            periodic-orbit figures); not used by any computation.
        outputs: the :class:`OutputMap` (phase variable and output coordinates); ``None`` for
            the convention of CONVENTIONS.md (phase q1, outputs q2, q3, ...).

    Raises:
        GaitError: for a wrong shape, non-finite values, or ``theta_plus == theta_minus``.
    """

    alpha: np.ndarray
    theta_plus: float
    theta_minus: float
    metadata: dict = field(default_factory=dict)
    outputs: OutputMap | None = None

    def __post_init__(self) -> None:
        alpha = _numeric_array(self.alpha, "alpha", "a (m, M+1) array")
        if alpha.ndim != 2 or alpha.shape[0] < 1:
            raise GaitError(
                f"alpha must have shape (n_outputs, M+1) (row i: output i), got shape {alpha.shape}"
            )
        if alpha.shape[1] - 1 < MIN_BEZIER_ORDER:
            raise GaitError(
                f"Bezier order M = {alpha.shape[1] - 1} is too low; use M >= {MIN_BEZIER_ORDER} "
                f"(alpha with at least {MIN_BEZIER_ORDER + 1} columns)"
            )
        if alpha.shape[1] - 1 > MAX_BEZIER_ORDER:
            raise GaitError(
                f"Bezier order M = {alpha.shape[1] - 1} is too high; use M <= {MAX_BEZIER_ORDER}"
            )
        if not np.isfinite(alpha).all():
            raise GaitError("alpha has non-finite entries")
        outputs = self.outputs if self.outputs is not None else OutputMap.default(alpha.shape[0])
        if not isinstance(outputs, OutputMap):
            raise GaitError(f"outputs must be an OutputMap, got {type(outputs).__name__}")
        if len(outputs.outputs) != alpha.shape[0]:
            raise GaitError(
                f"alpha has {alpha.shape[0]} rows but the output map has "
                f"{len(outputs.outputs)} outputs {list(outputs.outputs)}"
            )
        tp = _finite(self.theta_plus, "theta_plus")
        tm = _finite(self.theta_minus, "theta_minus")
        if tp == tm:
            raise GaitError(
                f"theta_plus and theta_minus must differ (both {tp}); the phase is undefined"
            )
        if not isinstance(self.metadata, dict):
            raise GaitError(f"metadata must be a dict, got {type(self.metadata).__name__}")
        object.__setattr__(self, "alpha", _frozen(alpha))
        object.__setattr__(self, "outputs", outputs)
        # Power-basis coefficients (highest degree first) of h, h', h'' for the scalar fast path
        # of the controller; Bernstein -> power conversion is well conditioned for small M.
        object.__setattr__(self, "_power", _power_basis(alpha))
        object.__setattr__(self, "theta_plus", tp)
        object.__setattr__(self, "theta_minus", tm)
        object.__setattr__(self, "metadata", dict(self.metadata))

    # ------------------------------------------------------------------------ basic figures
    @property
    def power_series(self) -> tuple:
        """The outputs' polynomials in the power basis, highest degree first, one row per
        output [rad] (of the phase s in [0, 1]; the compiled backends' form of the gait)."""
        return self._power

    @property
    def order(self) -> int:
        """Bezier order M."""
        return self.alpha.shape[1] - 1

    @property
    def n_outputs(self) -> int:
        """Number of outputs m (rows of alpha)."""
        return self.alpha.shape[0]

    @property
    def nq(self) -> int:
        """Number of coordinates of the robot the gait is for (m + 1)."""
        return self.outputs.n

    @property
    def delta_theta(self) -> float:
        """``theta- - theta+`` [rad] (its sign is the direction the phase variable moves)."""
        return self.theta_minus - self.theta_plus

    def phase(self, q: object) -> np.ndarray | float:
        """Phase ``s(q)`` of a configuration (shape (n,)) or of configurations (shape (N, n))."""
        qa = finite_array(q, f"q (shape ({self.nq},) or (N, {self.nq}))")
        if qa.shape[-1:] != (self.nq,):
            raise StateError(f"q must have shape ({self.nq},) or (N, {self.nq}), got {qa.shape}")
        s = (self.outputs.theta(qa) - self.theta_plus) / self.delta_theta
        return float(s) if np.ndim(s) == 0 else s

    def phase_of_theta(self, theta: object) -> np.ndarray | float:
        """Phase ``s`` of phase-variable values ``theta`` [rad] (scalar or array)."""
        s = (finite_array(theta, "theta") - self.theta_plus) / self.delta_theta
        return float(s) if s.ndim == 0 else s

    def h(self, s: object) -> np.ndarray:
        """Desired outputs [rad] at phase ``s``; shape (m,) or (m, N)."""
        return bezier(self.alpha, s)

    def dh(self, s: object) -> np.ndarray:
        """dh/ds [rad] at phase ``s``."""
        return bezier_derivative(self.alpha, s)

    def ddh(self, s: object) -> np.ndarray:
        """d2h/ds2 [rad] at phase ``s``."""
        return bezier_second_derivative(self.alpha, s)

    def evaluate(self, s: float) -> tuple[tuple[float, ...], ...]:
        """``(h, dh/ds, d2h/ds2)`` at one scalar phase ``s``, each a tuple of m floats.

        The fast path of controllers and simulators; equal to :meth:`h`, :meth:`dh` and
        :meth:`ddh` to round-off.
        """
        if type(s) is not float or s != s:  # the fast path takes plain finite floats as they are
            s = _finite(s, "s")
        rows = [_horner3(coeffs, s) for coeffs in self._power]
        return tuple(r[0] for r in rows), tuple(r[1] for r in rows), tuple(r[2] for r in rows)

    # ------------------------------------------------------------------- constraint surface
    def configuration(self, theta: object) -> np.ndarray:
        """Configuration on the surface at phase variable ``theta``; shape (n,) or (N, n)."""
        ta = finite_array(theta, "theta")
        hq = self.h(self.phase_of_theta(ta))
        z = np.concatenate([(ta - self.outputs.phase_offset)[None, ...], hq], axis=0)
        q = self.outputs.Hinv @ z.reshape(self.nq, -1)
        return q.T if ta.ndim else q[:, 0]

    def velocity(self, theta: object, dtheta: object) -> np.ndarray:
        """Velocity ``Hinv [1, h'(s) / delta] dtheta`` [rad/s] on the surface."""
        try:
            ta, da = np.broadcast_arrays(
                finite_array(theta, "theta"), finite_array(dtheta, "dtheta")
            )
        except ValueError as exc:
            raise StateError(f"theta and dtheta have shapes that do not match: {exc}") from exc
        slope = self.dh(self.phase_of_theta(ta)) / self.delta_theta
        z = np.concatenate([np.ones_like(ta)[None, ...], slope], axis=0).reshape(self.nq, -1)
        dq = (self.outputs.Hinv @ z) * da.reshape(1, -1)
        return dq.T if ta.ndim else dq[:, 0]

    def state(self, theta: float, dtheta: float) -> np.ndarray:
        """State ``x = [q, dq]`` on the surface at ``(theta, dtheta)``."""
        t, d = _finite(theta, "theta"), _finite(dtheta, "dtheta")
        return np.concatenate([self.configuration(t), self.velocity(t, d)])

    def outputs_of(self, x: object) -> tuple[np.ndarray, np.ndarray]:
        """Outputs ``y = H0 q - h(s)`` [rad] and ``dy`` [rad/s] of a state ``x = [q, dq]``."""
        n = self.nq
        xv = as_vector(x, 2 * n, "x")
        H0 = self.outputs.H0
        s = (self.outputs.theta(xv[:n]) - self.theta_plus) / self.delta_theta
        y = H0 @ xv[:n] - self.h(s)
        dy = H0 @ xv[n:] - self.dh(s) * float(self.outputs.c @ xv[n:]) / self.delta_theta
        return y, dy

    def pre_impact_state(self, dtheta_minus: float) -> np.ndarray:
        """State on the surface at touchdown (s = 1) with phase rate ``dtheta_minus`` [rad/s]."""
        return self.state(self.theta_minus, dtheta_minus)

    # ------------------------------------------------------------------------- constructors
    @classmethod
    def impact_invariant(
        cls,
        biped: PlanarBiped,
        theta_minus: float,
        interior: object,
        last: object,
        metadata: dict | None = None,
        outputs: OutputMap | None = None,
        require_ground: bool = True,
    ) -> BezierGait:
        """Build an exactly impact-invariant gait.

        ``alpha[:, 2:M]`` (``interior``) and ``alpha[:, M]`` (``last``, the outputs at
        touchdown) are given; ``theta+`` and ``alpha[:, 0]`` follow from the leg swap
        (``q+ = R q- + r``) and ``alpha[:, 1]`` from the impact map, so that the post-impact
        state of any state on the surface at touchdown lies on the surface again (the impact map
        is linear in the velocity, so one impact of the unit tangent decides it for every rate).

        Args:
            biped: the model whose impact map is used.
            theta_minus: phase variable at touchdown [rad].
            interior: coefficients ``alpha[:, 2:M]`` [rad], shape (m, M - 2), M >= 3.
            last: outputs at touchdown ``alpha[:, M]`` [rad], shape (m,); the swing foot must
                be on the ground there (for the 3-link biped ``q2- = -2 q1-``).
            metadata: optional information to carry with the gait.
            outputs: the output map; ``None`` takes the robot's (:meth:`OutputMap.of_robot`).
            require_ground: refuse a touchdown posture whose swing foot is off the ground (the
                optimizer turns it off and constrains the height itself).

        Raises:
            GaitError: for bad shapes, a swing foot off the ground at touchdown, or a
                post-impact velocity with zero phase rate (no surface velocity to match).
        """
        omap = outputs if outputs is not None else OutputMap.of_robot(biped)
        omap.check_robot(biped, "BezierGait.impact_invariant")
        m = len(omap.outputs)
        tm = _finite(theta_minus, "theta_minus")
        inner = _numeric_array(interior, "interior", f"a ({m}, M-2) array")
        end = _numeric_array(last, "last", f"a vector of {m}")
        if inner.ndim != 2 or inner.shape[0] != m or inner.shape[1] < 1:
            raise GaitError(
                f"interior must have shape ({m}, M-2) (one row per output {list(omap.outputs)}), "
                f"got {inner.shape}"
            )
        if end.shape != (m,):
            raise GaitError(f"last must hold {m} outputs {list(omap.outputs)}, got {end.shape}")
        order = inner.shape[1] + 2
        if order < MIN_BEZIER_ORDER or not np.isfinite(inner).all() or not np.isfinite(end).all():
            raise GaitError(
                f"interior must be a finite ({m}, M-2) array with M >= {MIN_BEZIER_ORDER}, got "
                f"shape {np.shape(interior)}"
            )
        Hinv = omap.Hinv
        q_minus = Hinv @ np.r_[tm - omap.phase_offset, end]
        height = float(biped.swing_foot_position(q_minus)[1])
        if require_ground and abs(height) > _GROUND_TOLERANCE:
            raise GaitError(
                f"at touchdown the swing foot is {height:+.3e} m from the ground; choose last "
                "(the touchdown outputs) and theta_minus so that it is on the ground (for the "
                f"3-link biped q2- = -2 q1- = {-2 * tm:.6g})"
            )
        n = omap.n
        q_plus = biped.relabel(np.r_[q_minus, np.zeros(n)])[:n]
        tp = float(omap.theta(q_plus))
        delta = tm - tp
        if delta == 0.0:
            raise GaitError("theta+ equals theta-: the step has zero length")
        H0 = omap.H0
        alpha = np.zeros((m, order + 1))
        alpha[:, 2:order] = inner
        alpha[:, order] = end
        alpha[:, 0] = H0 @ q_plus
        # Unit tangent of the surface at touchdown: dq = Hinv [1, h'(1)/delta] per rad/s.
        tangent = Hinv @ np.r_[1.0, order * (end - inner[:, -1]) / delta]
        dq_plus = biped.impact_map(np.r_[q_minus, tangent]).x_plus[n:]
        rate_plus = float(omap.c @ dq_plus)
        if abs(rate_plus) < 1e-12:
            raise GaitError(
                "the impact maps the touchdown velocity to a zero phase rate; no gait through it"
            )
        # Post-impact tangent must be dq+ = rate+ Hinv [1, h'(0)/delta], h'(0) = M (a_1 - a_0).
        alpha[:, 1] = alpha[:, 0] + delta / order * (H0 @ dq_plus) / rate_plus
        meta = dict(metadata or {})
        params = getattr(biped, "params", None)
        if params is not None and "model" not in meta:  # remember the design model
            meta["model"] = {"name": biped.description.name, "parameters": params}
        return cls(alpha=alpha, theta_plus=tp, theta_minus=tm, metadata=meta, outputs=omap)

    @classmethod
    def from_seed_vector(cls, f: object = REPORT_SEED_VECTOR) -> BezierGait:
        """The report's gait from its 8-vector f (section V-A), for the 3-link biped.

        ``alpha2 = [-f5, -f4, f3, f4, f5]``, ``alpha3 = [-f8 + 2 f6, -f7 + 2 f6, f6, f7, f8]``,
        ``q1- = f1`` and ``q1+ = -q1-`` (the report's ``x_min = -q1_minus``); ``f2`` is the
        report's pre-impact ``dq1-``, kept in ``metadata["dtheta_minus"]``. This gait is not impact
        invariant; see :func:`impact_invariance_residual`.
        """
        fv = _numeric_array(f, "the seed vector f", "a vector of 8")
        if fv.shape != (8,) or not np.isfinite(fv).all():
            raise GaitError(f"the seed vector f must have 8 finite entries, got {f!r}")
        f1, f2, f3, f4, f5, f6, f7, f8 = fv
        alpha = np.array([[-f5, -f4, f3, f4, f5], [-f8 + 2 * f6, -f7 + 2 * f6, f6, f7, f8]])
        return cls(
            alpha=alpha,
            theta_plus=-f1,
            theta_minus=f1,
            metadata={"source": "report seed vector f (section V-A)", "dtheta_minus": float(f2)},
        )

    def with_metadata(self, **items: Any) -> BezierGait:
        """A copy with ``items`` added to the metadata."""
        return BezierGait(
            self.alpha, self.theta_plus, self.theta_minus, {**self.metadata, **items}, self.outputs
        )

    @property
    def designed_for(self):
        """The :class:`~biped_pin.BipedParameters` recorded for this gait, or None."""
        model = self.metadata.get("model")
        return model.get("parameters") if isinstance(model, dict) else None

    def __repr__(self) -> str:
        return (
            f"BezierGait(order={self.order}, outputs={list(self.outputs.outputs)}, "
            f"theta_plus={self.theta_plus:.6g}, theta_minus={self.theta_minus:.6g}, "
            f"alpha={self.alpha.round(6).tolist()})"
        )


@dataclass(frozen=True)
class InvarianceResidual:
    """How far a gait is from impact invariance, at its touchdown posture.

    Attributes:
        output_jump: ``y+`` [rad] right after the impact of the touchdown posture,
            ``H0 (R q- + r) - alpha[:, 0]`` (zero for an invariant gait).
        velocity_jump: ``dy+`` [rad/s] after the impact of the unit surface velocity at touchdown
            (1 rad/s of phase rate; the map is linear, so it scales with the rate).
        theta_jump: ``theta(R q- + r) - theta+`` [rad], the phase mismatch after impact.
        swing_height_start: swing-foot height at s = 0 [m] (0 for a gait that starts in double
            support).
        swing_height_end: swing-foot height at s = 1 [m] (negative: the foot is under the ground).
    """

    output_jump: np.ndarray
    velocity_jump: np.ndarray
    theta_jump: float
    swing_height_start: float
    swing_height_end: float

    def __repr__(self) -> str:
        return compact_repr(self)

    @property
    def max_abs(self) -> float:
        """Largest of all residuals (mixed units: rad, rad/s, m)."""
        return float(
            max(
                np.abs(self.output_jump).max(),
                np.abs(self.velocity_jump).max(),
                abs(self.theta_jump),
                abs(self.swing_height_start),
                abs(self.swing_height_end),
            )
        )

    def is_invariant(self, tol: float = 1e-9) -> bool:
        """True when every residual is below ``tol``."""
        return self.max_abs <= tol


def impact_invariance_residual(biped: PlanarBiped, gait: BezierGait) -> InvarianceResidual:
    """Measure how far ``gait`` is from impact invariance on ``biped``."""
    from ..robot.model import PlanarBiped

    instance(biped, PlanarBiped, "biped")
    instance(gait, BezierGait, "gait")
    omap = gait.outputs
    omap.check_robot(biped, "impact_invariance_residual")
    n = omap.n
    q_minus = gait.configuration(gait.theta_minus)
    tangent = gait.velocity(gait.theta_minus, 1.0)
    x_plus = biped.impact_map(np.r_[q_minus, tangent]).x_plus
    H0 = omap.H0
    rate = float(omap.c @ x_plus[n:])
    y_plus = H0 @ x_plus[:n] - gait.alpha[:, 0]
    dy_plus = H0 @ x_plus[n:] - gait.dh(0.0) / gait.delta_theta * rate
    return InvarianceResidual(
        output_jump=y_plus,
        velocity_jump=dy_plus,
        theta_jump=float(omap.theta(x_plus[:n]) - gait.theta_plus),
        swing_height_start=float(biped.swing_foot_position(gait.configuration(gait.theta_plus))[1]),
        swing_height_end=float(biped.swing_foot_position(q_minus)[1]),
    )
