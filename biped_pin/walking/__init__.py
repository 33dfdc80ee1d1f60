"""Walking: the feedback-linearizing controller, the hybrid simulator, full-order Poincare
analysis, robustness studies and the reproduction of the report's walk."""

from .._lazy import lazy_exports

# The sub-package re-exports nothing: its modules hold the API (and biped_pin re-exports it).
# ``biped_pin.walking.<module>`` imports the module on first use, as an eager import had it.
__all__, __getattr__ = lazy_exports(__name__, {})
