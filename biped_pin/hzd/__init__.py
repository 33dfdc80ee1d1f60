"""Hybrid zero dynamics: Bezier virtual constraints, impact-invariant gaits, the exact zero
dynamics with the restricted Poincare map, gait files and gait optimization."""
