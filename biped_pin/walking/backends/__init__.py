"""Simulation backends: one module per backend behind :func:`~biped_pin.simulate`'s ``backend=``.

- ``"pinocchio"``: the reference. Pinocchio's algorithms in every sample, SciPy's Fortran DOP853
  (:mod:`biped_pin.walking.simulation`).
- ``"numba"``: the whole hybrid closed loop compiled (:mod:`biped_pin.walking.backends.compiled`):
  the planar tree read from the same Pinocchio model at load time and checked against it
  (:mod:`biped_pin.robot.planar_tree`), the controller, a port of the same DOP853 with the same
  step-size control, touchdown location, contact checks, impact and leg swap. Tests check the
  two agree on every robot; it also walks batches of initial states in parallel threads.
"""

BACKENDS = ("pinocchio", "numba")

__all__ = ["BACKENDS"]
