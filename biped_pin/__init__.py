"""biped-pin: Hybrid Zero Dynamics walking for planar bipeds, with Pinocchio dynamics.

The data flows one way: URDF -> model -> gait -> controller -> simulation -> analysis -> plots.
"""

from __future__ import annotations

from .description import THREE_LINK_DESCRIPTION, PlanarBipedDescription
from .exceptions import BipedError, GaitError, ModelError, ParameterError, StateError
from .impact import ImpactResult
from .model import PlanarBiped, ThreeLinkBiped
from .parameters import STANDARD_GRAVITY, BipedParameters
from .urdf_io import shipped_urdf_path, three_link_urdf, write_three_link_urdf

__version__ = "0.1.0"

__all__ = [
    "STANDARD_GRAVITY",
    "THREE_LINK_DESCRIPTION",
    "BipedError",
    "BipedParameters",
    "GaitError",
    "ImpactResult",
    "ModelError",
    "ParameterError",
    "PlanarBiped",
    "PlanarBipedDescription",
    "StateError",
    "ThreeLinkBiped",
    "__version__",
    "shipped_urdf_path",
    "three_link_urdf",
    "write_three_link_urdf",
]
