"""Views: matplotlib figures and the meshcat replay in the browser."""

#: The sub-package re-exports nothing: its modules hold the API (and biped_pin re-exports it).
__all__: list[str] = []
