"""Bezier gaits: virtual constraints ``q_b = h(s)`` on the phase ``s`` of the stance leg.

CONVENTIONS.md: ``s = (q1 - q1+) / (q1- - q1+)`` runs from 0 after impact to 1 at touchdown;
the outputs are ``y = [q2 - h2(s), q3 - h3(s)]`` with Bezier polynomials of order M; ``alpha`` has
shape (2, M + 1), row 0 for q2, row 1 for q3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validation import as_vector
from ..exceptions import GaitError, StateError
from .bezier import bezier, bezier_derivative, bezier_second_derivative

if TYPE_CHECKING:
    from ..robot.model import PlanarBiped

__all__ = [
    "MIN_BEZIER_ORDER",
    "REPORT_SEED_VECTOR",
    "BezierGait",
    "InvarianceResidual",
    "impact_invariance_residual",
]


def require_two_outputs(biped: PlanarBiped, what: str) -> None:
    """Refuse, with a clear error, a robot that this release's two-output gaits cannot drive.

    Raises:
        GaitError: unless the robot has 3 coordinates and 2 inputs (the 3-link biped's shape).
    """
    nq, nu = getattr(biped, "nq", None), getattr(biped, "nu", None)
    if (nq, nu) != (3, 2):
        name = getattr(getattr(biped, "description", None), "name", type(biped).__name__)
        raise GaitError(
            f"{what}: Bezier gaits have two outputs in this release (a robot with 3 coordinates "
            f"and 2 motors, like the 3-link biped); '{name}' has {nq} coordinates and {nu} motors"
        )


#: Lowest Bezier order for which an impact-invariant gait has free coefficients.
MIN_BEZIER_ORDER = 3
#: The report's optimum f (equation 73) with the sign of f1 restored (seed README).
REPORT_SEED_VECTOR = (-0.2819, -1.8221, 0.0414, 0.3391, 0.5341, 2.6617, 2.4783, 2.3184)
# Tolerance [m] on the swing-foot height at touchdown for an impact-invariant construction.
_GROUND_TOLERANCE = 1e-9


def _finite(value: Any, name: str) -> float:
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise GaitError(f"{name} must be a number, got {value!r}")
    try:
        val = float(value)
    except (TypeError, ValueError) as exc:
        raise GaitError(f"{name} must be a number, got {value!r}") from exc
    if not math.isfinite(val):
        raise GaitError(f"{name} must be finite, got {value!r}")
    return val


def _numeric_array(value: Any, name: str, expected: str) -> np.ndarray:
    """``value`` as a new float array; only real numbers (no strings, booleans, objects)."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise GaitError(f"{name} must be {expected} of numbers, got {value!r}") from exc
    if raw.dtype.kind not in "iuf":
        raise GaitError(f"{name} must be {expected} of real numbers, got dtype {raw.dtype}")
    return np.array(raw, dtype=float)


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
        alpha: Bezier coefficients [rad], shape (2, M + 1) with M >= 3; row 0 for q2, row 1 for q3.
        q1_plus: stance-leg angle right after impact (s = 0) [rad].
        q1_minus: stance-leg angle at touchdown (s = 1) [rad]; must differ from ``q1_plus``.
        metadata: free-form information carried to and from gait files (design parameters,
            periodic-orbit figures); not used by any computation.

    Raises:
        GaitError: for a wrong shape, non-finite values, or ``q1_plus == q1_minus``.
    """

    alpha: np.ndarray
    q1_plus: float
    q1_minus: float
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        alpha = _numeric_array(self.alpha, "alpha", "a (2, M+1) array")
        if alpha.ndim != 2 or alpha.shape[0] != 2:
            raise GaitError(
                f"alpha must have shape (2, M+1) (row 0: q2, row 1: q3), got shape {alpha.shape}"
            )
        if alpha.shape[1] - 1 < MIN_BEZIER_ORDER:
            raise GaitError(
                f"Bezier order M = {alpha.shape[1] - 1} is too low; use M >= {MIN_BEZIER_ORDER} "
                f"(alpha with at least {MIN_BEZIER_ORDER + 1} columns)"
            )
        if not np.isfinite(alpha).all():
            raise GaitError("alpha has non-finite entries")
        q1p = _finite(self.q1_plus, "q1_plus")
        q1m = _finite(self.q1_minus, "q1_minus")
        if q1p == q1m:
            raise GaitError(
                f"q1_plus and q1_minus must differ (both {q1p}); the phase is undefined"
            )
        if not isinstance(self.metadata, dict):
            raise GaitError(f"metadata must be a dict, got {type(self.metadata).__name__}")
        object.__setattr__(self, "alpha", _frozen(alpha))
        # Power-basis coefficients (highest degree first) of h, h', h'' for the scalar fast path
        # of the controller; Bernstein -> power conversion is well conditioned for small M.
        object.__setattr__(self, "_power", _power_basis(alpha))
        object.__setattr__(self, "q1_plus", q1p)
        object.__setattr__(self, "q1_minus", q1m)
        object.__setattr__(self, "metadata", dict(self.metadata))

    # ------------------------------------------------------------------------ basic figures
    @property
    def order(self) -> int:
        """Bezier order M."""
        return self.alpha.shape[1] - 1

    @property
    def delta_q1(self) -> float:
        """``q1- - q1+`` [rad] (negative when walking toward +x)."""
        return self.q1_minus - self.q1_plus

    def phase(self, q: object) -> np.ndarray | float:
        """Phase ``s(q)`` of a configuration (shape (3,)) or of configurations (shape (N, 3))."""
        qa = np.asarray(q, dtype=float)
        if qa.shape[-1:] != (3,):
            raise StateError(f"q must have shape (3,) or (N, 3), got {qa.shape}")
        s = (qa[..., 0] - self.q1_plus) / self.delta_q1
        return float(s) if s.ndim == 0 else s

    def phase_of_q1(self, q1: object) -> np.ndarray | float:
        """Phase ``s`` of stance-leg angles ``q1`` [rad] (scalar or array)."""
        s = (np.asarray(q1, dtype=float) - self.q1_plus) / self.delta_q1
        return float(s) if s.ndim == 0 else s

    def h(self, s: object) -> np.ndarray:
        """Desired ``[q2, q3]`` [rad] at phase ``s``; shape (2,) or (2, N)."""
        return bezier(self.alpha, s)

    def dh(self, s: object) -> np.ndarray:
        """dh/ds [rad] at phase ``s``."""
        return bezier_derivative(self.alpha, s)

    def ddh(self, s: object) -> np.ndarray:
        """d2h/ds2 [rad] at phase ``s``."""
        return bezier_second_derivative(self.alpha, s)

    def evaluate(self, s: float) -> tuple[tuple[float, float], ...]:
        """``(h, dh/ds, d2h/ds2)`` at one scalar phase ``s`` as pairs of floats (q2, q3).

        The fast path of controllers and simulators; equal to :meth:`h`, :meth:`dh` and
        :meth:`ddh` to round-off.
        """
        p2, d2, dd2 = _horner3(self._power[0], s)
        p3, d3, dd3 = _horner3(self._power[1], s)
        return (p2, p3), (d2, d3), (dd2, dd3)

    # ------------------------------------------------------------------- constraint surface
    def configuration(self, q1: object) -> np.ndarray:
        """Configuration ``[q1, h(s(q1))]`` on the surface; shape (3,) or (N, 3)."""
        q1a = np.asarray(q1, dtype=float)
        hq = self.h(self.phase_of_q1(q1a))
        return np.concatenate([q1a[None, ...], hq], axis=0).T if q1a.ndim else np.r_[q1a, hq]

    def velocity(self, q1: object, dq1: object) -> np.ndarray:
        """Velocity ``dq1 [1, h'(s) / (q1- - q1+)]`` [rad/s] on the surface."""
        q1a, dq1a = np.broadcast_arrays(np.asarray(q1, dtype=float), np.asarray(dq1, dtype=float))
        slope = self.dh(self.phase_of_q1(q1a)) / self.delta_q1
        if q1a.ndim == 0:
            return float(dq1a) * np.r_[1.0, slope]
        return (np.concatenate([np.ones_like(q1a)[None, ...], slope], axis=0) * dq1a).T

    def state(self, q1: float, dq1: float) -> np.ndarray:
        """State ``x = [q, dq]`` on the surface at ``(q1, dq1)``."""
        return np.concatenate([self.configuration(q1), self.velocity(q1, dq1)])

    def outputs(self, x: object) -> tuple[np.ndarray, np.ndarray]:
        """Outputs ``y = q_b - h(s)`` [rad] and ``dy`` [rad/s] of a state ``x = [q, dq]``."""
        xv = as_vector(x, 6, "x")
        s = (xv[0] - self.q1_plus) / self.delta_q1
        y = xv[1:3] - self.h(s)
        dy = xv[4:6] - self.dh(s) * xv[3] / self.delta_q1
        return y, dy

    def pre_impact_state(self, dq1_minus: float) -> np.ndarray:
        """State on the surface at touchdown (s = 1) with stance-leg rate ``dq1_minus`` [rad/s]."""
        return self.state(self.q1_minus, dq1_minus)

    # ------------------------------------------------------------------------- constructors
    @classmethod
    def impact_invariant(
        cls,
        biped: PlanarBiped,
        q1_minus: float,
        interior: object,
        last: object,
        metadata: dict | None = None,
    ) -> BezierGait:
        """Build an exactly impact-invariant gait.

        ``alpha[:, 2:M]`` (``interior``) and ``alpha[:, M]`` (``last``, the touchdown posture
        ``[q2-, q3-]``) are given; ``q1+`` and ``alpha[:, 0]`` follow from the relabel map
        (``q+ = R q-``) and ``alpha[:, 1]`` from the impact map, so that the post-impact state of
        any state on the surface at touchdown lies on the surface again (the impact map is linear
        in the velocity, so one impact of the unit tangent decides it for every dq1-).

        Args:
            biped: the model whose impact map is used.
            q1_minus: stance-leg angle at touchdown [rad] (< 0 walking toward +x).
            interior: coefficients ``alpha[:, 2:M]`` [rad], shape (2, M - 2), M >= 3.
            last: touchdown posture ``alpha[:, M] = [q2-, q3-]`` [rad]; the swing foot must be on
                the ground there (for the 3-link biped ``q2- = -2 q1-``).
            metadata: optional information to carry with the gait.

        Raises:
            GaitError: for bad shapes, a swing foot off the ground at touchdown, or a
                post-impact velocity with dq1+ = 0 (no surface velocity to match).
        """
        require_two_outputs(biped, "BezierGait.impact_invariant")
        q1m = _finite(q1_minus, "q1_minus")
        inner = _numeric_array(interior, "interior", "a (2, M-2) array")
        end = _numeric_array(last, "last", "a pair [q2-, q3-]")
        if inner.ndim != 2 or inner.shape[0] != 2 or inner.shape[1] < 1:
            raise GaitError(
                f"interior must have shape (2, M-2) (row 0: q2, row 1: q3), got {inner.shape}"
            )
        if end.shape != (2,):
            raise GaitError(f"last must be a pair [q2-, q3-], got shape {end.shape}")
        order = inner.shape[1] + 2
        if order < MIN_BEZIER_ORDER or not np.isfinite(inner).all() or not np.isfinite(end).all():
            raise GaitError(
                f"interior must be a finite (2, M-2) array with M >= {MIN_BEZIER_ORDER}, got "
                f"shape {np.shape(interior)}"
            )
        q_minus = np.r_[q1m, end]
        height = float(biped.swing_foot_position(q_minus)[1])
        if abs(height) > _GROUND_TOLERANCE:
            raise GaitError(
                f"at touchdown the swing foot is {height:+.3e} m from the ground; choose last[0] "
                "(q2-) so that it is on the ground (for the 3-link biped "
                f"q2- = -2 q1- = {-2 * q1m:.6g})"
            )
        q_plus = biped.relabel_matrix @ q_minus
        q1p = float(q_plus[0])
        delta = q1m - q1p
        if delta == 0.0:
            raise GaitError("q1+ equals q1-: the step has zero length")
        alpha = np.zeros((2, order + 1))
        alpha[:, 2:order] = inner
        alpha[:, order] = end
        alpha[:, 0] = q_plus[1:]
        # Unit tangent of the surface at touchdown: dq = [1, h'(1)/delta] per rad/s of dq1-.
        tangent = np.r_[1.0, order * (end - inner[:, -1]) / delta]
        dq_plus = biped.impact_map(np.r_[q_minus, tangent]).x_plus[3:]
        if abs(dq_plus[0]) < 1e-12:
            raise GaitError(
                "the impact maps the touchdown velocity to dq1+ = 0; no gait through it"
            )
        # Post-impact tangent must be dq+ = dq1+ [1, h'(0)/delta], h'(0) = M (alpha_1 - alpha_0).
        alpha[:, 1] = alpha[:, 0] + delta / order * dq_plus[1:] / dq_plus[0]
        meta = dict(metadata or {})
        params = getattr(biped, "params", None)
        if params is not None and "model" not in meta:  # remember the design model
            meta["model"] = {"name": biped.description.name, "parameters": params}
        return cls(alpha=alpha, q1_plus=q1p, q1_minus=q1m, metadata=meta)

    @classmethod
    def from_seed_vector(cls, f: object = REPORT_SEED_VECTOR) -> BezierGait:
        """The report's gait from its 8-vector f (section V-A).

        ``alpha2 = [-f5, -f4, f3, f4, f5]``, ``alpha3 = [-f8 + 2 f6, -f7 + 2 f6, f6, f7, f8]``,
        ``q1- = f1`` and ``q1+ = -q1-`` (the report's ``x_min = -q1_minus``); ``f2`` is the
        report's pre-impact ``dq1-``, kept in ``metadata["dq1_minus"]``. This gait is not impact
        invariant; see :func:`impact_invariance_residual`.
        """
        fv = _numeric_array(f, "the seed vector f", "a vector of 8")
        if fv.shape != (8,) or not np.isfinite(fv).all():
            raise GaitError(f"the seed vector f must have 8 finite entries, got {f!r}")
        f1, f2, f3, f4, f5, f6, f7, f8 = fv
        alpha = np.array([[-f5, -f4, f3, f4, f5], [-f8 + 2 * f6, -f7 + 2 * f6, f6, f7, f8]])
        return cls(
            alpha=alpha,
            q1_plus=-f1,
            q1_minus=f1,
            metadata={"source": "report seed vector f (section V-A)", "dq1_minus": float(f2)},
        )

    def with_metadata(self, **items: Any) -> BezierGait:
        """A copy with ``items`` added to the metadata."""
        return BezierGait(self.alpha, self.q1_plus, self.q1_minus, {**self.metadata, **items})

    @property
    def designed_for(self):
        """The :class:`~biped_pin.BipedParameters` recorded for this gait, or None."""
        model = self.metadata.get("model")
        return model.get("parameters") if isinstance(model, dict) else None

    def __repr__(self) -> str:
        return (
            f"BezierGait(order={self.order}, q1_plus={self.q1_plus:.6g}, "
            f"q1_minus={self.q1_minus:.6g}, alpha={self.alpha.round(6).tolist()})"
        )


@dataclass(frozen=True)
class InvarianceResidual:
    """How far a gait is from impact invariance, at its touchdown posture.

    Attributes:
        output_jump: ``y+`` [rad] right after the impact of the touchdown posture, ``(R q-)_b -
            alpha[:, 0]`` (zero for an invariant gait).
        velocity_jump: ``dy+`` [rad/s] after the impact of the unit surface velocity at touchdown
            (dq1- = 1 rad/s; the map is linear, so it scales with dq1-).
        q1_jump: ``(R q-)_1 - q1+`` [rad], the phase mismatch after impact.
        swing_height_start: swing-foot height at s = 0 [m] (0 for a gait that starts in double
            support).
        swing_height_end: swing-foot height at s = 1 [m] (negative: the foot is under the ground).
    """

    output_jump: np.ndarray
    velocity_jump: np.ndarray
    q1_jump: float
    swing_height_start: float
    swing_height_end: float

    @property
    def max_abs(self) -> float:
        """Largest of all residuals (mixed units: rad, rad/s, m)."""
        return float(
            max(
                np.abs(self.output_jump).max(),
                np.abs(self.velocity_jump).max(),
                abs(self.q1_jump),
                abs(self.swing_height_start),
                abs(self.swing_height_end),
            )
        )

    def is_invariant(self, tol: float = 1e-9) -> bool:
        """True when every residual is below ``tol``."""
        return self.max_abs <= tol


def impact_invariance_residual(biped: PlanarBiped, gait: BezierGait) -> InvarianceResidual:
    """Measure how far ``gait`` is from impact invariance on ``biped``."""
    require_two_outputs(biped, "impact_invariance_residual")
    q_minus = gait.configuration(gait.q1_minus)
    tangent = gait.velocity(gait.q1_minus, 1.0)
    x_plus = biped.impact_map(np.r_[q_minus, tangent]).x_plus
    y_plus = x_plus[1:3] - gait.alpha[:, 0]
    dy_plus = x_plus[4:6] - gait.dh(0.0) / gait.delta_q1 * x_plus[3]
    return InvarianceResidual(
        output_jump=y_plus,
        velocity_jump=dy_plus,
        q1_jump=float(x_plus[0] - gait.q1_plus),
        swing_height_start=float(biped.swing_foot_position(gait.configuration(gait.q1_plus))[1]),
        swing_height_end=float(biped.swing_foot_position(q_minus)[1]),
    )
