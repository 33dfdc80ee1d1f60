"""MuJoCo against the rigid-impact prediction (placeholder, filled in below)."""
