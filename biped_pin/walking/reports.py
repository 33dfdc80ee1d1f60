"""Strict-JSON records of the walk and design results (internal API of the command line).

:class:`~biped_pin.WalkResult` and :class:`~biped_pin.GaitOptimizationResult` live in modules of
their own that do not write JSON; their records are here, built with the package's one codec
(:func:`~biped_pin.codec.to_json`), so that ``biped-pin walk --json`` and ``optimize --json``
print what these functions give, and an API user can write the same records.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from ..codec import to_json

if TYPE_CHECKING:
    from ..hzd.optimization import GaitOptimizationResult
    from ..robot.model import PlanarBiped
    from .results import WalkResult

__all__ = ["optimization_to_dict", "robot_to_dict", "walk_to_dict"]


def robot_to_dict(biped: PlanarBiped, q: object, dq: object, x_minus: object) -> dict:
    """A robot and its dynamics at a sample state as strict JSON (``biped-pin info --json``).

    Args:
        biped: the robot.
        q: a configuration [rad].
        dq: a velocity [rad/s], recorded as given.
        x_minus: a pre-impact state [rad, rad/s] (both feet on the ground).

    Returns:
        ``model`` (``name``, ``source``, ``coordinates``, ``inputs``, ``actuated_joints``,
        ``total_mass`` [kg], ``params``), ``q``, ``dq``, ``mass_matrix`` [kg m^2],
        ``gravity_vector`` [N m] and ``impact`` (``x_minus``, ``x_plus``, ``impulse`` [N s],
        ``swing_foot_velocity`` [m/s], ``valid``).
    """
    q, dq, x_minus = (np.asarray(v, dtype=float) for v in (q, dq, x_minus))
    impact = biped.impact_map(x_minus)
    params = getattr(biped, "params", None)
    return to_json(
        {
            "model": {
                "name": biped.description.name,
                "source": biped.source,
                "coordinates": list(biped.coordinate_names),
                "inputs": list(biped.input_names),
                "actuated_joints": list(biped.description.actuated),
                "total_mass": biped.total_mass,
                "params": None if params is None else dataclasses.asdict(params),
            },
            "q": q,
            "dq": dq,
            "mass_matrix": biped.mass_matrix(q),
            "gravity_vector": biped.gravity_vector(q),
            "impact": {
                "x_minus": x_minus,
                "x_plus": impact.x_plus,
                "impulse": impact.impulse,
                "swing_foot_velocity": impact.swing_foot_velocity,
                "valid": impact.is_valid(),
            },
        }
    )


def walk_to_dict(walk: WalkResult) -> dict:
    """A walk as strict JSON (NaN as null).

    Args:
        walk: the walk.

    Returns:
        ``status`` and ``message``; per step ``index``, ``dtheta_minus`` [rad/s], ``period``
        [s], ``step_length`` [m], ``peak_torque`` [N m], ``max_friction_ratio`` and ``impulse``
        [N s]; ``distance`` [m], ``average_speed`` [m/s] and ``cost_of_transport`` [-].
    """
    return to_json(
        {
            "status": walk.status.value,
            "message": walk.message,
            "steps": [
                {
                    "index": s.index,
                    "dtheta_minus": s.dtheta_minus,
                    "period": s.period,
                    "step_length": s.step_length,
                    "peak_torque": s.peak_torque,
                    "max_friction_ratio": s.max_friction_ratio,
                    "impulse": s.impulse,
                }
                for s in walk.steps
            ],
            "distance": walk.distance,
            "average_speed": walk.average_speed,
            "cost_of_transport": walk.cost_of_transport,
        }
    )


def optimization_to_dict(result: GaitOptimizationResult) -> dict:
    """A gait design's outcome as strict JSON (NaN as null).

    Args:
        result: what :func:`~biped_pin.optimize_gait` returned.

    Returns:
        ``success``, ``failed`` (the checks that failed), ``message``, ``solver`` and its
        ``solver_status``, ``converged``, ``dense_check`` (``samples``, ``holds``), ``walk``
        (``completed``, ``steps``, ``message``; null when none ran), ``active``,
        ``refinements``, ``starts``, ``timings`` [s], ``cost``, ``iterations``, ``evaluations``,
        ``wall_time`` [s], ``constraints`` (per constraint ``name``, ``value``, ``bound``,
        ``kind``, ``unit``, ``margin``) and ``orbit`` (the orbit's figures).
    """
    walk = result.walk
    return to_json(
        {
            "success": result.success,
            "failed": list(result.failed),
            "message": result.message,
            "solver": result.problem.solver,
            "solver_status": result.solver_status,
            "converged": result.converged,
            "dense_check": {
                "samples": result.dense.samples if result.dense else 0,
                "holds": result.dense_holds,
            },
            "walk": None
            if walk is None
            else {"completed": walk.completed, "steps": walk.finished, "message": walk.message},
            "active": list(result.active),
            "refinements": result.refinements,
            "starts": result.starts,
            "timings": result.timings,
            "cost": result.cost,
            "iterations": result.iterations,
            "evaluations": result.evaluations,
            "wall_time": result.wall_time,
            "constraints": [
                {
                    "name": c.name,
                    "value": c.value,
                    "bound": c.bound,
                    "kind": c.kind,
                    "unit": c.unit,
                    "margin": c.margin,
                }
                for c in result.constraints
            ],
            "orbit": result.orbit.figures(),
        }
    )
