"""The robots the package ships: the report's 3-link biped and RABBIT.

Both load through the same path as a user's robot (:func:`~biped_pin.load_robot`): a URDF and
its description. :class:`ThreeLinkBiped` adds the report's :class:`BipedParameters`, read back
from its URDF.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..exceptions import ModelError
from .description import RobotDescription
from .model import PlanarBiped
from .parameters import STANDARD_GRAVITY, BipedParameters
from .urdf import URDFInfo, parse_urdf, read_urdf_text
from .writers import (
    RabbitParameters,
    rabbit_description,
    rabbit_urdf,
    shipped_robot_files,
    three_link_description,
    three_link_urdf,
)

__all__ = ["ROBOTS", "ThreeLinkBiped", "rabbit", "shipped_robot"]

#: Names of the shipped robots (for :func:`shipped_robot` and the CLI's ``--robot``).
ROBOTS = ("three_link", "rabbit")


class ThreeLinkBiped(PlanarBiped):
    """The planar 3-link biped of CONVENTIONS.md (two legs and a torso, point masses).

    ``ThreeLinkBiped()`` loads the URDF shipped with the package; ``ThreeLinkBiped(path)`` or
    :meth:`from_urdf` any URDF of the same structure; :meth:`from_parameters` writes a URDF for
    other masses and lengths. The physical parameters are read back from the URDF into
    :attr:`params`. Its coordinates are the report's q1, q2, q3 (the description's chart).

    Args:
        urdf: path of a URDF file; ``None`` for the shipped one.
        gravity: gravitational acceleration [m/s^2] (a URDF does not carry gravity).
    """

    def __init__(self, urdf: str | os.PathLike | None = None, gravity: float = STANDARD_GRAVITY):
        if urdf is not None and not isinstance(urdf, (str, os.PathLike)):
            raise ModelError(f"urdf must be a file path or None, got {type(urdf).__name__}")
        path = Path(urdf) if urdf is not None else shipped_robot_files("three_link")[0]
        self._init_info(parse_urdf(read_urdf_text(path), str(path)), gravity)

    def _init_info(self, info: URDFInfo, gravity: float) -> None:
        super().__init__(info, three_link_description(), gravity)
        self.params = self._read_parameters(info)

    @classmethod
    def from_urdf(  # type: ignore[override]
        cls, path: str | os.PathLike, gravity: float = STANDARD_GRAVITY
    ) -> ThreeLinkBiped:
        """Load a 3-link biped from any URDF of the shipped structure."""
        return cls(path, gravity)

    @classmethod
    def from_urdf_text(
        cls, text: str, gravity: float = STANDARD_GRAVITY, source: str = "<URDF text>"
    ) -> ThreeLinkBiped:
        """Build the biped from URDF text of the shipped structure (a worker process rebuilds
        a study's robot this way).

        Args:
            text: the URDF XML.
            gravity: gravitational acceleration [m/s^2].
            source: what error messages call the text.

        Raises:
            ModelError: for text that is not a URDF of the 3-link structure.
        """
        if not isinstance(text, str):
            raise ModelError(f"text must be URDF XML text, got {type(text).__name__}")
        self = cls.__new__(cls)
        self._init_info(parse_urdf(text, source), gravity)
        return self

    @classmethod
    def from_parameters(cls, params: BipedParameters) -> ThreeLinkBiped:
        """Build the biped for ``params`` (the URDF is generated in memory)."""
        if not isinstance(params, BipedParameters):
            raise ModelError(f"params must be a BipedParameters, got {type(params).__name__}")
        self = cls.__new__(cls)
        self._init_info(parse_urdf(three_link_urdf(params), "<BipedParameters>"), params.gravity)
        return self

    def _read_parameters(self, info: URDFInfo) -> BipedParameters:
        """Physical parameters read back from the URDF (and checked against the model)."""
        src = info.source
        for link in ("right_leg", "left_leg", "hip", "torso"):
            if link not in info.inertials:
                raise ModelError(f"{src}: link '{link}' has no <inertial> mass")
        m = info.inertials
        r = (
            -float(info.joints["right_foot_fixed"].origin[2][3])
            if ("right_foot_fixed" in info.joints)
            else float("nan")
        )
        if not np.isclose(m["right_leg"].position[2], -r / 2, rtol=1e-12, atol=1e-12):
            raise ModelError(
                f"{src}: the leg's point mass is not at its midpoint; the 3-link model of "
                "CONVENTIONS.md has it there"
            )
        try:
            params = BipedParameters(
                leg_mass=m["right_leg"].mass,
                hip_mass=m["hip"].mass,
                torso_mass=m["torso"].mass,
                leg_length=r,
                torso_length=m["torso"].position[2],
                gravity=self.gravity,
                max_torque=float(self.effort_limits().min()),
            )
        except ValueError as exc:
            raise ModelError(f"{src}: physical parameters out of range: {exc}") from exc
        if not np.isclose(params.total_mass, self.total_mass, rtol=1e-12):
            raise ModelError(
                f"{src}: links other than the legs, hip and torso carry mass "
                f"(total {self.total_mass} kg, the 3-link model has {params.total_mass} kg)"
            )
        return params

    def summary(self) -> str:
        p = self.params
        return super().summary() + (
            f"\n  legs m = {p.leg_mass:g} kg, r = {p.leg_length:g} m; hip Mh = {p.hip_mass:g} kg;"
            f" torso Mt = {p.torso_mass:g} kg, l = {p.torso_length:g} m;"
            f" torque limit {p.max_torque:g} N m"
        )


def rabbit(params: RabbitParameters | None = None, motors: bool | None = None) -> PlanarBiped:
    """RABBIT, the 5-link walker with knees: the shipped URDF, or one written for ``params``.

    Args:
        params: physical parameters (None: the shipped files).
        motors: ``True`` adds RABBIT's published drive (50:1 gears, 3.32e-4 kg m^2 rotors: a
            reflected inertia of 0.83 kg m^2 at every joint) to the dynamics; the default is the
            rigid-body model (the one FROST's file and the published comparisons use).
    """
    if params is None:
        urdf, toml = shipped_robot_files("rabbit")
        return PlanarBiped(
            parse_urdf(read_urdf_text(urdf), str(urdf)),
            RobotDescription.from_toml(toml),
            motors=motors,
        )
    if not isinstance(params, RabbitParameters):
        raise ModelError(f"params must be a RabbitParameters, got {type(params).__name__}")
    return PlanarBiped(
        parse_urdf(rabbit_urdf(params), "<RabbitParameters>"),
        rabbit_description(params),
        params.gravity,
        motors,
    )


def shipped_robot(name: str, motors: bool | None = None) -> PlanarBiped:
    """A shipped robot by name: ``"three_link"`` or ``"rabbit"``; ``motors=True`` with its motor
    model (RABBIT's drive; the 3-link biped declares none).

    Raises:
        ModelError: for an unknown name, or motors for a robot that declares none.
    """
    if name == "three_link":
        if motors:
            raise ModelError(
                "the 3-link biped declares no motors (its description has no [motors])"
            )
        return ThreeLinkBiped()
    if name == "rabbit":
        return rabbit(motors=motors)
    raise ModelError(f"unknown robot {name!r}; the package ships {list(ROBOTS)}")
