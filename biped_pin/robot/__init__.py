"""Robot model: URDF reading, robot descriptions, the floating-base Pinocchio model with the
stance foot held, the impact map with leg swap, and the shipped robots (the report's 3-link biped
and RABBIT)."""
