"""Robot model: URDF reading, robot descriptions, the floating-base Pinocchio model with the
stance foot held, the impact map with leg swap, and the shipped robots (the report's 3-link biped
and RABBIT)."""

#: The sub-package re-exports nothing: its modules hold the API (and biped_pin re-exports it).
__all__: list[str] = []
