"""Strict-JSON records that are no result's ``to_dict()`` (internal API of the command line).

The robot at a sample state (``biped-pin info --json``) and a live viewer's address with its
walk (``biped-pin view --json``), built with the package's one codec
(:func:`~biped_pin.codec.to_json`), so that an API user can write the same records.
:func:`walk_to_dict` and :func:`optimization_to_dict` remain for their callers: they are
:meth:`~biped_pin.WalkResult.to_dict` and :meth:`~biped_pin.GaitOptimizationResult.to_dict`.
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

__all__ = ["optimization_to_dict", "robot_to_dict", "view_to_dict", "walk_to_dict"]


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
    """A walk as strict JSON (NaN as null): :meth:`WalkResult.to_dict`, kept for callers of
    this function."""
    return walk.to_dict()


def view_to_dict(walk: WalkResult, url: str) -> dict:
    """A walk played in a live viewer as strict JSON (``biped-pin view --json``).

    Args:
        walk: the walk shown.
        url: the viewer's address (:func:`~biped_pin.views.visualization.view_walk`'s
            ``viewer.url()``).

    Returns:
        ``url``, and the walk's ``status`` and ``message``.
    """
    return to_json({"url": str(url), "status": walk.status.value, "message": walk.message})


def optimization_to_dict(result: GaitOptimizationResult) -> dict:
    """A gait design's outcome as strict JSON (NaN as null):
    :meth:`GaitOptimizationResult.to_dict`, kept for callers of this function."""
    return result.to_dict()
