"""Ground profiles: flat, a slope, a ledge (a step up or down), a sequence of heights.

A terrain is a height ``z = height(x)`` [m] over the world's horizontal coordinate x [m] (the
walk's first stance foot at x = 0, z = 0), with its slope ``dz/dx`` and unit normal. The
simulator's touchdown guard is the swing foot's height above it, the contact checks read the
stance foot's force in its frame (normal and tangential to the ground there), and the impact's
impulse is judged in the frame of the ground it lands on.

All profiles are frozen dataclasses that validate themselves; :class:`Flat` is the default and
reproduces the flat-ground walks to the last bit.
"""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import ParameterError

__all__ = ["MAX_SLOPE", "Flat", "Ledge", "Profile", "Slope", "Terrain"]

#: Steepest slope a profile may have [rad] (beyond it a planar walker is climbing a wall).
MAX_SLOPE = math.radians(30.0)


def _finite(value: object, name: str, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(f"{name} must be a number {unit}, got {value!r}")
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be finite {unit}, got {value!r}")
    return float(value)


class Terrain:
    """A ground profile (use one of its subclasses)."""

    def height(self, x: float) -> float:
        """Ground height [m] at horizontal position x [m]."""
        raise NotImplementedError

    def slope(self, x: float) -> float:
        """``dz/dx`` [-] at x (0 on the flat parts of a ledge or profile)."""
        return 0.0

    @property
    def flat(self) -> bool:
        """True for level ground at z = 0 everywhere."""
        return False

    def frame(self, x: float) -> tuple[np.ndarray, np.ndarray]:
        """Unit tangent (pointing forward) and normal (pointing up) of the ground at x."""
        a = math.atan(self.slope(x))
        return np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])

    def in_frame(self, x: float, force: np.ndarray) -> tuple[float, float]:
        """``(F_T, F_N)``: a world force (or impulse) ``[F_x, F_z]`` split along the ground at
        x; on level ground exactly ``(F_x, F_z)``."""
        if self.slope(x) == 0.0:
            return float(force[0]), float(force[1])
        t, n = self.frame(x)
        return float(t @ force), float(n @ force)

    def edge_between(self, x0: float, x1: float) -> bool:
        """True when the profile jumps (a ledge's riser) between x0 and x1."""
        return False

    def describe(self) -> str:
        """One line for tables and reports."""
        raise NotImplementedError


@dataclass(frozen=True)
class Flat(Terrain):
    """Level ground at z = 0."""

    def height(self, x: float) -> float:
        return 0.0

    @property
    def flat(self) -> bool:
        return True

    def describe(self) -> str:
        return "flat ground"


@dataclass(frozen=True)
class Slope(Terrain):
    """A plane through the start, rising at ``angle`` [rad] (negative: downhill).

    Raises:
        ParameterError: for an angle that is not finite or steeper than :data:`MAX_SLOPE`.
    """

    angle: float

    def __post_init__(self) -> None:
        a = _finite(self.angle, "angle", "[rad]")
        if abs(a) > MAX_SLOPE:
            raise ParameterError(
                f"angle must be within +-{MAX_SLOPE:.4f} rad (30 degrees), got {self.angle!r}"
            )
        object.__setattr__(self, "angle", a)

    def height(self, x: float) -> float:
        return x * math.tan(self.angle)

    def slope(self, x: float) -> float:
        return math.tan(self.angle)

    def describe(self) -> str:
        return f"slope of {math.degrees(self.angle):+.2f} degrees"


@dataclass(frozen=True)
class Ledge(Terrain):
    """Level ground that steps by ``height`` [m] (negative: down) at ``at`` [m] ahead.

    Raises:
        ParameterError: for values that are not finite, or a ledge behind the start.
    """

    at: float
    height_change: float

    def __post_init__(self) -> None:
        at = _finite(self.at, "at", "[m]")
        dz = _finite(self.height_change, "height_change", "[m]")
        if at <= 0.0:
            raise ParameterError(f"at must be > 0 [m] (ahead of the first stance foot), got {at}")
        object.__setattr__(self, "at", at)
        object.__setattr__(self, "height_change", dz)

    def height(self, x: float) -> float:
        return self.height_change if x >= self.at else 0.0

    def pieces(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``(edges, heights)`` [m] as :class:`Profile` holds them: one edge, two levels."""
        return (self.at,), (0.0, self.height_change)

    def edge_between(self, x0: float, x1: float) -> bool:
        lo, hi = min(x0, x1), max(x0, x1)
        return lo < self.at <= hi and self.height_change != 0.0

    def describe(self) -> str:
        kind = "up" if self.height_change > 0 else "down"
        return f"a step {kind} of {abs(self.height_change) * 100:.1f} cm at x = {self.at:.3f} m"


@dataclass(frozen=True)
class Profile(Terrain):
    """Level pieces: ``heights[0]`` [m] before ``edges[0]``, ``heights[i]`` from ``edges[i-1]``
    to ``edges[i]``, the last height beyond the last edge (so ``len(heights) = len(edges) + 1``
    and ``heights[0]`` is 0: the start is on the ground).

    Raises:
        ParameterError: for edges that do not increase, a length mismatch, a start off z = 0.
    """

    edges: tuple[float, ...]
    heights: tuple[float, ...]

    def __post_init__(self) -> None:
        try:
            edges = tuple(_finite(e, "edges", "[m]") for e in self.edges)
            heights = tuple(_finite(h, "heights", "[m]") for h in self.heights)
        except TypeError as exc:
            raise ParameterError(f"edges and heights must be sequences of numbers: {exc}") from exc
        if len(heights) != len(edges) + 1:
            raise ParameterError(
                f"heights must hold one more value than edges ({len(edges) + 1}), got "
                f"{len(heights)}"
            )
        if any(b <= a for a, b in itertools.pairwise(edges)) or (edges and edges[0] <= 0):
            raise ParameterError(f"edges must be > 0 and increasing [m], got {edges}")
        if heights[0] != 0.0:
            raise ParameterError(
                f"heights[0] must be 0 (the start is on the ground), got {heights[0]}"
            )
        object.__setattr__(self, "edges", edges)
        object.__setattr__(self, "heights", heights)

    def height(self, x: float) -> float:
        return self.heights[bisect.bisect_right(self.edges, x)]

    def pieces(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``(edges, heights)`` [m] of the level pieces."""
        return self.edges, self.heights

    def edge_between(self, x0: float, x1: float) -> bool:
        return self.height(x0) != self.height(x1)

    def describe(self) -> str:
        pieces = ", ".join(f"{h * 100:+.1f} cm" for h in self.heights)
        return f"a profile of {len(self.heights)} levels ({pieces})"
