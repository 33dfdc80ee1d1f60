"""Views: matplotlib figures and the meshcat replay in the browser."""

from .._lazy import lazy_exports

# The sub-package re-exports nothing: its modules hold the API (and biped_pin re-exports it).
# ``biped_pin.views.<module>`` imports the module on first use, as an eager import had it.
__all__, __getattr__ = lazy_exports(__name__, {})
