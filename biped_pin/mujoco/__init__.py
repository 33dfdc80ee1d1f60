"""Sim-to-sim: walk a gait in MuJoCo with soft, frictional ground contact, from the same URDF.

Needs the optional extra ``pip install 'biped-pin[mujoco]'``; the package imports without it, and
using this layer without MuJoCo raises :class:`~biped_pin.DependencyError`.

- :class:`MujocoBiped`: the robot's MuJoCo model generated from its URDF and description
  (:func:`mjcf`), checked against the package's Pinocchio model at load.
- :class:`MujocoChart`: MuJoCo's state and foot contacts in the package's coordinates, the
  reading both drivers share.
- :func:`mujoco_walk`: the package's controller at every physics tick, touchdown from the
  contacts, the leg swap; a :class:`MujocoWalk` of :class:`MujocoStep` records.
- :func:`mujoco_run`: a running gait's stance and flight laws at every tick, lift-off and
  touchdown from the contacts; a :class:`MujocoRun` of :class:`MujocoRunStep` records.
- :func:`crosscheck`: MuJoCo against the rigid-impact prediction, step by step and over a sweep
  of contact time constants.

The names are imported from their modules on first use (:mod:`biped_pin._lazy`).
"""

from __future__ import annotations

from .._lazy import lazy_exports

__all__, __getattr__ = lazy_exports(
    __name__,
    {
        ".model": (
            "DEFAULT_CONTACT_TIMECONST",
            "DEFAULT_IMPEDANCE",
            "INTEGRATORS",
            "MUJOCO_IMPEDANCE",
            "ModelCheck",
            "MujocoBiped",
            "MujocoOptions",
            "mjcf",
            "require_mujoco",
        ),
        ".chart": ("MujocoChart",),
        ".sweep": (
            "DEFAULT_TIME_CONSTANTS",
            "CrossCheck",
            "SweepPoint",
            "crosscheck",
            "export_crosscheck_html",
            "plot_crosscheck",
        ),
        ".walk": (
            "IMPACT_END_FRACTION",
            "MujocoStep",
            "MujocoWalk",
            "mujoco_walk",
        ),
        ".run": (
            "RUN_CONTACT_DAMPRATIO",
            "MujocoRun",
            "MujocoRunSamples",
            "MujocoRunStep",
            "mujoco_run",
            "running_options",
        ),
    },
)
