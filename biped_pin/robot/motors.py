"""Motor models: geared DC motors on the actuated joints (opt-in).

A robot's drive is given by its description's ``[motors]`` table (values for every actuated
joint, and ``[motors.<joint>]`` tables for joints that differ) and by the URDF's
``<transmission>`` elements (their ``mechanicalReduction`` is a joint's gear ratio when the
description gives none):

.. code-block:: toml

    [motors]
    enabled = false          # declared but off unless asked for (load_robot(..., motors=True))
    gear_ratio = 50.0        # N [-]: joint speed = motor speed / N
    rotor_inertia = 3.32e-4  # kg m^2, about the motor shaft
    torque_constant = 0.1    # K [N m / A] (optional: the electrical cost of transport needs it)
    resistance = 1.0         # R [Ohm] (optional, likewise)

In the dynamics a motor adds its reflected rotor inertia ``N^2 I_rotor`` to its joint's
diagonal of the mass matrix, in the URDF's joint coordinates (Pinocchio's ``armature``): the
rotor spins N times as fast as the joint. Its winding loses ``R i^2 = R (tau / (N K))^2`` [W] for
a joint torque tau [N m], which the electrical cost of transport counts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from ..exceptions import ModelError

__all__ = ["MOTOR_KEYS", "Drive", "Motor", "MotorSpec"]

#: The fields of a motor table, with their units.
MOTOR_KEYS = {
    "gear_ratio": "-",
    "rotor_inertia": "kg m^2",
    "torque_constant": "N m/A",
    "resistance": "Ohm",
}
#: Largest gear ratio and rotor inertia accepted (beyond, a typo: 1e4:1, 1 kg m^2 rotors).
_MAX = {"gear_ratio": 1e4, "rotor_inertia": 1.0, "torque_constant": 1e3, "resistance": 1e4}


@dataclass(frozen=True)
class MotorSpec:
    """What a ``[motors]`` table (or a ``[motors.<joint>]`` table) says; None: not given.

    Attributes:
        gear_ratio: N [-] (> 0).
        rotor_inertia: about the motor shaft [kg m^2] (>= 0).
        torque_constant: K [N m / A] (> 0).
        resistance: winding resistance R [Ohm] (>= 0).
    """

    gear_ratio: float | None = None
    rotor_inertia: float | None = None
    torque_constant: float | None = None
    resistance: float | None = None

    def __post_init__(self) -> None:
        for key in MOTOR_KEYS:
            value = getattr(self, key)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ModelError(
                    f"motors.{key} must be a number [{MOTOR_KEYS[key]}], got {value!r}"
                )
            value = float(value)
            positive = key in ("gear_ratio", "torque_constant")
            if not (math.isfinite(value) and (value > 0 if positive else value >= 0)):
                sign = "> 0" if positive else ">= 0"
                raise ModelError(f"motors.{key} must be a finite number {sign}, got {value!r}")
            if value > _MAX[key]:
                raise ModelError(
                    f"motors.{key} = {value:g} {MOTOR_KEYS[key]} is beyond {_MAX[key]:g}; check "
                    "the unit"
                )
            object.__setattr__(self, key, value)

    def merged(self, other: MotorSpec) -> MotorSpec:
        """``other``'s values where it gives them, else this one's."""
        return MotorSpec(
            **{
                k: getattr(other, k) if getattr(other, k) is not None else getattr(self, k)
                for k in MOTOR_KEYS
            }
        )


@dataclass(frozen=True)
class Drive:
    """The description's ``[motors]`` table.

    Attributes:
        default: values for every actuated joint.
        joints: ``(joint, MotorSpec)`` overrides for single joints.
        enabled: whether a robot loads with its motors unless told otherwise.
    """

    default: MotorSpec = MotorSpec()
    joints: tuple[tuple[str, MotorSpec], ...] = ()
    enabled: bool = True

    @classmethod
    def from_table(cls, table: Mapping, source: str) -> Drive:
        """Read a ``[motors]`` table.

        Raises:
            ModelError: naming the field that is wrong.
        """
        if not isinstance(table, Mapping):
            raise ModelError(f"{source}: [motors] must be a table")
        enabled = table.get("enabled", True)
        if not isinstance(enabled, bool):
            raise ModelError(f"{source}: motors.enabled must be true or false, got {enabled!r}")
        flat, joints = {}, []
        for key, value in table.items():
            if key == "enabled":
                continue
            if key in MOTOR_KEYS:
                flat[key] = value
            elif isinstance(value, Mapping):
                unknown = sorted(set(value) - set(MOTOR_KEYS))
                if unknown:
                    raise ModelError(
                        f"{source}: unknown fields {unknown} in [motors.{key}]; known: "
                        f"{sorted(MOTOR_KEYS)}"
                    )
                joints.append((key, _spec(value, source, f"motors.{key}")))
            else:
                raise ModelError(
                    f"{source}: unknown field motors.{key}; known: enabled, "
                    f"{', '.join(MOTOR_KEYS)} and [motors.<joint>] tables"
                )
        return cls(_spec(flat, source, "motors"), tuple(joints), enabled)

    def resolve(
        self, actuated: tuple[str, ...], gear_ratios: Mapping[str, float], source: str
    ) -> tuple[Motor, ...]:
        """One :class:`Motor` per actuated joint: the joint's table over the defaults, and the
        URDF's ``<transmission>`` reduction for a gear ratio given nowhere else.

        Raises:
            ModelError: for a table naming a joint that has no motor, or a motor without a gear
                ratio or rotor inertia.
        """
        stray = sorted({j for j, _ in self.joints} - set(actuated))
        if stray:
            raise ModelError(
                f"{source}: [motors] has tables for {stray}, which are not actuated joints "
                f"{list(actuated)}"
            )
        overrides = dict(self.joints)
        out = []
        for joint in actuated:
            spec = self.default.merged(overrides.get(joint, MotorSpec()))
            gear = spec.gear_ratio if spec.gear_ratio is not None else gear_ratios.get(joint)
            if gear is None or spec.rotor_inertia is None:
                missing = [
                    k
                    for k, v in (("gear_ratio", gear), ("rotor_inertia", spec.rotor_inertia))
                    if v is None
                ]
                raise ModelError(
                    f"{source}: the motor of joint '{joint}' has no {' or '.join(missing)} (give "
                    "it under [motors], or the gear ratio as the URDF transmission's "
                    "mechanicalReduction)"
                )
            out.append(
                Motor(joint, float(gear), spec.rotor_inertia, spec.torque_constant, spec.resistance)
            )
        return tuple(out)

    def to_toml_lines(self) -> list[str]:
        """The ``[motors]`` table as TOML lines."""
        lines = ["", "[motors]"]
        if not self.enabled:
            lines.append("enabled = false")
        lines += [
            f"{k} = {getattr(self.default, k)!r}"
            for k in MOTOR_KEYS
            if getattr(self.default, k) is not None
        ]
        for joint, spec in self.joints:
            lines += ["", f"[motors.{joint}]"]
            lines += [
                f"{k} = {getattr(spec, k)!r}" for k in MOTOR_KEYS if getattr(spec, k) is not None
            ]
        return lines


def _spec(table: Mapping, source: str, where: str) -> MotorSpec:
    try:
        return MotorSpec(**{k: table[k] for k in MOTOR_KEYS if k in table})
    except ModelError as exc:
        raise ModelError(f"{source}: {where}: {exc}") from exc


@dataclass(frozen=True)
class Motor:
    """One joint's geared motor.

    Attributes:
        joint: the URDF joint it drives.
        gear_ratio: N [-].
        rotor_inertia: about the motor shaft [kg m^2].
        torque_constant: K [N m / A] or None.
        resistance: winding resistance [Ohm] or None.
    """

    joint: str
    gear_ratio: float
    rotor_inertia: float
    torque_constant: float | None = None
    resistance: float | None = None

    @property
    def armature(self) -> float:
        """The reflected rotor inertia ``N^2 I_rotor`` at the joint [kg m^2]."""
        return self.gear_ratio**2 * self.rotor_inertia

    @property
    def copper_loss(self) -> float | None:
        """``R / (N K)^2`` [W / (N m)^2]: the winding's loss per squared joint torque (None
        without a torque constant and resistance)."""
        if self.torque_constant is None or self.resistance is None:
            return None
        return self.resistance / (self.gear_ratio * self.torque_constant) ** 2

    def document(self) -> dict:
        """The motor as a JSON-ready dict."""
        return {
            "joint": self.joint,
            "gear_ratio": self.gear_ratio,
            "rotor_inertia": self.rotor_inertia,
            "torque_constant": self.torque_constant,
            "resistance": self.resistance,
            "armature": self.armature,
        }
