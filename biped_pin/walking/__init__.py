"""Walking: the feedback-linearizing controller, the hybrid simulator, full-order Poincare
analysis, robustness studies and the reproduction of the report's walk."""
