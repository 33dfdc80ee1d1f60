"""Robot model: URDF reading, robot descriptions, the floating-base Pinocchio model with the
stance foot held, the impact map with leg swap, and the shipped robots (the report's 3-link biped
and RABBIT)."""

from .._lazy import lazy_exports

# The sub-package re-exports nothing: its modules hold the API (and biped_pin re-exports it).
# ``biped_pin.robot.<module>`` imports the module on first use, as an eager import had it.
__all__, __getattr__ = lazy_exports(__name__, {})
