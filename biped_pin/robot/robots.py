"""The robots the package ships: the report's 3-link biped and RABBIT, and the one way every
robot is built.

Every robot is a :class:`~biped_pin.PlanarBiped` built from a URDF and its description, the
shipped ones included: :func:`robot_from_urdf_text` (and :func:`robot_from_urdf_file`) is that
one way, and each robot's parameter dataclass (:class:`BipedParameters` for the 3-link biped,
:class:`~biped_pin.RabbitParameters` for RABBIT) gives its URDF and description through
:func:`robot_files` (:func:`robot_from_parameters` builds it). :class:`ThreeLinkBiped` is the
3-link biped built this way with its :class:`BipedParameters` read back from the URDF
(``.params``): the description of the 3-link biped gives one. Nothing outside this package
needs to know which robot class it holds.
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

__all__ = [
    "ROBOTS",
    "ThreeLinkBiped",
    "rabbit",
    "robot_files",
    "robot_from_parameters",
    "robot_from_urdf_file",
    "robot_from_urdf_text",
    "shipped_robot",
]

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
        return cls._from_info(parse_urdf(text, source), gravity)

    @classmethod
    def _from_info(cls, info: URDFInfo, gravity: float) -> ThreeLinkBiped:
        self = cls.__new__(cls)
        self._init_info(info, gravity)
        return self

    @classmethod
    def from_parameters(cls, params: BipedParameters) -> ThreeLinkBiped:
        """Build the biped for ``params`` (the URDF is generated in memory)."""
        if not isinstance(params, BipedParameters):
            raise ModelError(f"params must be a BipedParameters, got {type(params).__name__}")
        return cls._from_info(
            parse_urdf(three_link_urdf(params), "<BipedParameters>"), params.gravity
        )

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


def robot_from_urdf_text(
    text: str,
    description: RobotDescription,
    gravity: float = STANDARD_GRAVITY,
    motors: bool | None = None,
    source: str = "<URDF text>",
) -> PlanarBiped:
    """A robot from its URDF text and its description: the one way the package builds robots.

    The 3-link biped's description (:func:`~biped_pin.three_link_description`) without motors
    gives a :class:`ThreeLinkBiped` (its ``params`` read back from the URDF); any other gives a
    :class:`~biped_pin.PlanarBiped`.

    Args:
        text: the URDF XML.
        description: the robot's description.
        gravity: gravitational acceleration [m/s^2].
        motors: use the description's motor model (None: its ``[motors]`` table's ``enabled``).
        source: what error messages call the text (a file's path).

    Raises:
        ModelError: for text that is not URDF, or a URDF that does not fit the description.
    """
    if not isinstance(text, str):
        raise ModelError(f"text must be URDF XML text, got {type(text).__name__}")
    info = parse_urdf(text, source)
    if not motors and description == three_link_description():
        return ThreeLinkBiped._from_info(info, gravity)
    return PlanarBiped(info, description, gravity, motors)


def robot_from_urdf_file(
    path: str | os.PathLike,
    description: RobotDescription,
    gravity: float = STANDARD_GRAVITY,
    motors: bool | None = None,
) -> PlanarBiped:
    """:func:`robot_from_urdf_text` of a URDF file (its path is the robot's ``source``).

    Raises:
        ModelError: for a missing or unreadable file, or what :func:`robot_from_urdf_text`
            refuses.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise ModelError(f"urdf must be a file path, got {type(path).__name__}")
    return robot_from_urdf_text(read_urdf_text(path), description, gravity, motors, str(path))


def robot_files(params: object) -> tuple[str, RobotDescription, float]:
    """The URDF text, description and gravity [m/s^2] of a shipped robot's parameters.

    Args:
        params: a :class:`BipedParameters` (the 3-link biped) or a
            :class:`~biped_pin.RabbitParameters` (RABBIT).

    Raises:
        ModelError: for anything else.
    """
    if isinstance(params, BipedParameters):
        return three_link_urdf(params), three_link_description(), params.gravity
    if isinstance(params, RabbitParameters):
        return rabbit_urdf(params), rabbit_description(params), params.gravity
    raise ModelError(
        "robot parameters must be BipedParameters (3-link) or RabbitParameters (RABBIT), got "
        f"{type(params).__name__}"
    )


def robot_from_parameters(params: object) -> PlanarBiped:
    """The shipped robot of ``params`` (see :func:`robot_files`), built the one way.

    Raises:
        ModelError: for parameters of no shipped robot.
    """
    urdf, description, gravity = robot_files(params)
    return robot_from_urdf_text(urdf, description, gravity, source=f"<{type(params).__name__}>")
