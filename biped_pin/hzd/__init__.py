"""Hybrid zero dynamics: Bezier virtual constraints, impact-invariant gaits, the exact zero
dynamics with the restricted Poincare map, gait files and gait optimization."""

#: The sub-package re-exports nothing: its modules hold the API (and biped_pin re-exports it).
__all__: list[str] = []
