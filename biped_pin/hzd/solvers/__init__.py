"""The gait optimizer's solvers: one module per solver behind one function, and a registry.

Each solver takes a :class:`~biped_pin.hzd.problem.GaitDesign` and a start and returns a
:class:`SolverOutcome`. ``problem.solver`` names the one to use:

- ``"ipopt"`` (:mod:`.ipopt`): IPOPT's interior point on the smooth transcription of
  :mod:`biped_pin.hzd.transcription`, with exact first and second derivatives from CasADi.
- ``"slsqp"`` (:mod:`.slsqp`): SciPy's SLSQP on finite differences of the numeric evaluation of
  :mod:`biped_pin.hzd.constraints` (the package's solver before 0.3, kept for comparison).

A third solver is one module with a ``solve`` function of the same signature and one entry in
:data:`SOLVERS`.
"""

from __future__ import annotations

from collections.abc import Callable

from . import ipopt, slsqp
from .base import IterationReport, SolverOutcome

__all__ = ["SOLVERS", "IterationReport", "SolverOutcome", "solver_function"]


#: The solvers by name: each one's ``solve`` function.
SOLVERS: dict[str, Callable[..., SolverOutcome]] = {"ipopt": ipopt.solve, "slsqp": slsqp.solve}


def solver_function(name: str) -> Callable[..., SolverOutcome]:
    """The ``solve`` function of the solver ``name`` (a key of :data:`SOLVERS`).

    Raises:
        KeyError: for an unknown name (a :class:`~biped_pin.hzd.problem.GaitProblem` never
            holds one).
    """
    return SOLVERS[name]
