"""Hybrid zero dynamics: Bezier virtual constraints, impact-invariant gaits, the exact zero
dynamics with the restricted Poincare map, gait files and gait optimization."""

from .._lazy import lazy_exports

# The sub-package re-exports nothing: its modules hold the API (and biped_pin re-exports it).
# ``biped_pin.hzd.<module>`` imports the module on first use, as an eager import had it.
__all__, __getattr__ = lazy_exports(__name__, {})
