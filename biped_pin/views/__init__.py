"""Views: matplotlib figures and the meshcat replay in the browser."""
