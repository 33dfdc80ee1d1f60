"""Robot descriptions: the TOML files beside the URDFs, validation that names the wrong field,
and a user's robot loaded with ``load_robot``."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import tomllib

import biped_pin
from biped_pin import ModelError, RobotDescription

DATA = Path(__file__).parent / "data"
FROST_STYLE = DATA / "five_link_walker_frost_style.urdf"
REPO = Path(__file__).resolve().parent.parent


@pytest.fixture()
def rabbit_table() -> dict:
    _, toml = biped_pin.shipped_robot_files("rabbit")
    return tomllib.loads(toml.read_text(encoding="utf-8"))


def _write(tmp_path, table: dict | str, name: str = "robot.toml") -> Path:
    path = tmp_path / name
    if isinstance(table, str):
        path.write_text(table, encoding="utf-8")
    else:
        path.write_text(RobotDescription.from_dict(table).to_toml(), encoding="utf-8")
    return path


# ------------------------------------------------------------------------ the shipped files
@pytest.mark.parametrize("name", ["three_link", "rabbit"])
def test_shipped_toml_is_the_dataclass(name):
    urdf, toml = biped_pin.shipped_robot_files(name)
    expected = {
        "three_link": biped_pin.three_link_description(),
        "rabbit": biped_pin.rabbit_description(),
    }[name]
    assert RobotDescription.from_toml(toml) == expected
    assert toml.read_text(encoding="utf-8") == expected.to_toml()
    # The repository's urdf/ folder shows the same files the wheel carries.
    assert (REPO / "urdf" / toml.name).read_bytes() == toml.read_bytes()
    assert (REPO / "urdf" / urdf.name).read_bytes() == urdf.read_bytes()


def test_round_trip_keeps_every_field():
    d = biped_pin.RobotDescription(
        name="custom",
        legs=biped_pin.rabbit_description().legs,
        actuated=("q1_right", "q1_left"),
        torso="torso",
        phase=biped_pin.PhaseVariable((("pitch", 1.0), ("q1_right", 1.0)), offset=-math.pi),
        limits=(("q2_right", biped_pin.JointLimit(lower=-0.1, upper=2.5, effort=80.0)),),
    )
    assert RobotDescription.from_dict(tomllib.loads(d.to_toml())) == d


def test_load_robot_from_files(tmp_path):
    urdf, toml = biped_pin.shipped_robot_files("rabbit")
    robot = biped_pin.load_robot(urdf, toml)
    assert robot.description == biped_pin.rabbit_description()
    assert robot.nq == 5 and robot.nu == 4
    # A description object works as well as its file.
    same = biped_pin.load_robot(urdf, biped_pin.rabbit_description())
    q = np.array([0.1, 3.0, 0.2, 3.3, 0.1])
    np.testing.assert_array_equal(robot.mass_matrix(q), same.mass_matrix(q))


def test_limits_from_the_description_fill_in_the_urdf(tmp_path, rabbit_table):
    rabbit_table["limits"] = {"q1_right": {"effort": 80.0}}
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    robot = biped_pin.load_robot(urdf, _write(tmp_path, rabbit_table))
    np.testing.assert_array_equal(robot.effort_limits(), [80.0, 150.0, 150.0, 150.0])


def test_no_effort_anywhere_is_an_error(tmp_path):
    text = FROST_STYLE.read_text(encoding="utf-8")
    stripped = re.sub(r'<limit effort="150" velocity="20"/>', "", text)
    path = tmp_path / "nolimits.urdf"
    path.write_text(stripped, encoding="utf-8")
    _, toml = biped_pin.shipped_robot_files("rabbit")
    robot = biped_pin.load_robot(path, toml)
    with pytest.raises(ModelError, match="no effort limit"):
        robot.effort_limits()


# ------------------------------------------------------------------------ bad descriptions
def _edit(table: dict, path: tuple, value) -> dict:
    node = table
    for key in path[:-1]:
        node = node[key]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return table


_DELETE = object()

BAD = {
    "missing_leg_joint": (
        (("legs", 1, "joints"), ["q1_left", "q3_left"]),
        "legs[1].joints",
        (("actuated",), ["q1_right", "q2_right", "q1_left"]),
    ),
    "foot_on_missing_link": ((("legs", 0, "foot", "link"), "right_ankle"), "legs[0].foot.link"),
    "actuated_not_a_joint": ((("actuated",), ["q1_right", "elbow"]), "actuated"),
    "torso_missing": ((("torso",), "pelvis"), "torso"),
    "legs_unequal": ((("legs", 1, "joints"), ["q1_left"]), "legs"),
    "one_leg": ((("legs",), None), "legs"),
    "no_name": ((("name",), _DELETE), "name"),
    "number_as_name": ((("name",), 5), "name"),
    "phase_unknown_coordinate": ((("phase", "coefficients"), {"q7": 1.0}), "phase.coefficients"),
    "phase_bool": ((("phase", "coefficients"), {"pitch": True}), "phase.coefficients.pitch"),
    "foot_offset_short": ((("legs", 0, "foot", "offset"), [0.0, 0.4]), "foot.offset"),
    "foot_offset_text": ((("legs", 0, "foot", "offset"), [0.0, 0.0, "x"]), "foot.offset[2]"),
    "limit_unknown_joint": ((("limits",), {"q9": {"effort": 1.0}}), "limits"),
    "limit_negative_effort": ((("limits",), {"q1_right": {"effort": -1.0}}), "limits.effort"),
    "limit_bad_key": ((("limits",), {"q1_right": {"torque": 1.0}}), "limits.q1_right"),
    "unknown_field": ((("colour",), "red"), "unknown description fields"),
    "joint_in_both_legs": ((("legs", 1, "joints"), ["q1_right", "q2_left"]), "legs"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_description_names_the_field(tmp_path, rabbit_table, case):
    (path, value), field, *more = BAD[case]
    if case == "one_leg":
        rabbit_table["legs"] = rabbit_table["legs"][:1]
    else:
        for p, v in [(path, value), *more]:
            _edit(rabbit_table, p, v)
    toml = tmp_path / "bad.toml"
    toml.write_text(_to_toml(rabbit_table), encoding="utf-8")
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    with pytest.raises(ModelError) as info:
        biped_pin.load_robot(urdf, toml)
    assert field in str(info.value)


def _to_toml(table: dict) -> str:
    """A tiny TOML writer for the tests (independent of the package's own to_toml)."""

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        raise TypeError(v)

    lines = [
        f"{k} = {value(v)}"
        for k, v in table.items()
        if not isinstance(v, (dict, list))
        or (isinstance(v, list) and not (v and isinstance(v[0], dict)))
    ]
    for key, v in table.items():
        if isinstance(v, dict):
            lines.append(f"[{key}]")
            lines += [f"{k} = {value(x)}" for k, x in v.items()]
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                lines.append(f"[[{key}]]")
                lines += [f"{k} = {value(x)}" for k, x in item.items()]
    return "\n".join(lines) + "\n"


def test_asymmetric_legs_are_refused(tmp_path):
    """A FROST-style file whose left shin is longer: the description claims mirrored legs."""
    text = FROST_STYLE.read_text(encoding="utf-8")
    # Move the left knee 5 cm further from the hip.
    edited = re.sub(
        r'(<joint name="q2_left" type="continuous">\s*<origin xyz=")0 0 0.4"',
        r'\g<1>0 0 0.45"',
        text,
    )
    assert edited != text
    path = tmp_path / "long_left_leg.urdf"
    path.write_text(edited, encoding="utf-8")
    _, toml = biped_pin.shipped_robot_files("rabbit")
    with pytest.raises(ModelError, match=r"description field 'legs'.*not mirror images"):
        biped_pin.load_robot(path, toml)


def test_foot_on_a_link_of_the_wrong_leg(tmp_path, rabbit_table):
    rabbit_table["legs"][0]["foot"]["link"] = "left_shin"
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    with pytest.raises(ModelError, match=r"legs\[0\].*hangs below joints"):
        biped_pin.load_robot(urdf, _write_raw(tmp_path, rabbit_table))


def _write_raw(tmp_path, table):
    path = tmp_path / "raw.toml"
    path.write_text(_to_toml(table), encoding="utf-8")
    return path


def test_not_toml_and_missing_file(tmp_path):
    path = tmp_path / "x.toml"
    path.write_text("name = [unclosed", encoding="utf-8")
    with pytest.raises(ModelError, match="not valid TOML"):
        RobotDescription.from_toml(path)
    with pytest.raises(ModelError, match="not found"):
        RobotDescription.from_toml(tmp_path / "nope.toml")
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    with pytest.raises(ModelError, match="description must be"):
        biped_pin.load_robot(urdf, 42)


def test_chart_validation():
    legs = biped_pin.three_link_description().legs
    base = dict(name="x", legs=legs, actuated=("right_hip", "left_hip"), torso="torso")
    with pytest.raises(ModelError, match=r"chart\.matrix"):
        biped_pin.Chart(("a", "b", "c"), ((1, 0, 0), (1, 0, 0), (0, 0, 1)), (0, 0, 0), ("b", "c"))
    with pytest.raises(ModelError, match=r"chart\.inputs"):
        biped_pin.Chart(("a", "b", "c"), ((1, 0, 0), (0, 1, 0), (0, 0, 1)), (0, 0, 0), ("d",))
    chart = biped_pin.Chart(("a", "b"), ((1, 0), (0, 1)), (0, 0), ("b",))
    with pytest.raises(ModelError, match="chart"):
        biped_pin.RobotDescription(**base, chart=chart)
    # Inputs that would push on the (unactuated) pitch are refused when the model is built.
    pushes_pitch = biped_pin.Chart(
        ("a", "b", "c"), ((1, 0, 0), (0, 1, 0), (0, 0, 1)), (0, 0, 0), ("a", "b")
    )
    urdf, _ = biped_pin.shipped_robot_files("three_link")
    with pytest.raises(ModelError, match="unactuated coordinates"):
        biped_pin.load_robot(urdf, biped_pin.RobotDescription(**base, chart=pushes_pitch))
