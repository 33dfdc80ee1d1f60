"""Walking: the feedback-linearizing controller, the hybrid simulator, full-order Poincare
analysis, robustness studies and the reproduction of the report's walk."""

#: The sub-package re-exports nothing: its modules hold the API (and biped_pin re-exports it).
__all__: list[str] = []
