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
        limits=(
            ("q2_right", biped_pin.JointLimit(lower=-0.1, upper=2.5, effort=80.0)),
            ("q2_left", biped_pin.JointLimit(lower=-0.1, upper=2.5, effort=80.0)),
        ),
        mirror_tolerance=1e-6,
    )
    assert RobotDescription.from_dict(tomllib.loads(d.to_toml())) == d


def _evil_description() -> RobotDescription:
    """Names with quotes, backslashes, dots, spaces, control characters and non-ASCII letters,
    other joints, a chart with an offset, limits and a phase on dotted names."""
    foot = biped_pin.FootPoint
    legs = (
        biped_pin.Leg('r "leg"', ("hip.r", 'knee "r"'), foot("shin\\r", (0.0, 0.01, -0.4))),
        biped_pin.Leg("l.leg\n2", ("hip.l", 'knee "l"'), foot("shin\\l", (0.0, -0.01, -0.4))),
    )
    names = ("a.b", 'c "d"', "e\\f", "g h", "i\tj", "k\x01")
    P = np.eye(6)
    P[0, 1] = 1.0
    limit = biped_pin.JointLimit(lower=-1.0, upper=1.0, effort=20.0, velocity=3.0)
    return RobotDescription(
        name='bïped "quoted" \\ name\nline two',
        legs=legs,
        actuated=("hip.r", "hip.l", "waist.j"),
        torso="torso [main]",
        other_joints=("waist.j",),
        phase=biped_pin.PhaseVariable({"a.b": 1.0, 'c "d"': 0.5}, offset=0.25),
        limits=(("hip.r", limit), ("hip.l", limit), ("waist.j", biped_pin.JointLimit(effort=5.0))),
        chart=biped_pin.Chart(names, P, (0.0, 0.1, 0.0, 0.0, 0.0, math.pi), names[1:3] + names[5:]),
        mirror_tolerance=1e-7,
    )


def test_round_trip_with_names_that_need_escaping(tmp_path):
    d = _evil_description()
    text = d.to_toml()
    table = tomllib.loads(text)  # valid TOML: quotes escaped, dotted keys quoted
    assert set(table["limits"]) == {"hip.r", "hip.l", "waist.j"}  # not nested tables
    assert table["name"] == d.name and table["other_joints"] == ["waist.j"]
    assert RobotDescription.from_dict(table) == d
    path = tmp_path / "evil.toml"
    path.write_text(text, encoding="utf-8")
    assert RobotDescription.from_toml(path) == d
    assert text.splitlines()[0].startswith('# Robot description of "b')  # one comment line


def test_round_trip_of_the_shipped_descriptions_and_the_awkward_robot():
    for d in (biped_pin.three_link_description(), biped_pin.rabbit_description()):
        assert RobotDescription.from_dict(tomllib.loads(d.to_toml())) == d
    awkward = RobotDescription.from_toml(DATA / "awkward_biped.toml")
    assert awkward.other_joints == ("waist",)
    assert RobotDescription.from_dict(tomllib.loads(awkward.to_toml())) == awkward


def test_load_robot_from_files(tmp_path):
    urdf, toml = biped_pin.shipped_robot_files("rabbit")
    robot = biped_pin.load_robot(urdf, toml)
    assert robot.description == biped_pin.rabbit_description()
    assert robot.nq == 5 and robot.nu == 4
    # A description object works as well as its file.
    same = biped_pin.load_robot(urdf, biped_pin.rabbit_description())
    q = np.array([0.1, 3.0, 0.2, 3.3, 0.1])
    np.testing.assert_array_equal(robot.mass_matrix(q), same.mass_matrix(q))


def test_limits_from_the_description_override_the_urdf(tmp_path, rabbit_table):
    """The URDF says 150 N m on every motor; the description's effort wins."""
    rabbit_table["limits"] = {"q1_right": {"effort": 80.0}, "q1_left": {"effort": 80.0}}
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    robot = biped_pin.load_robot(urdf, _write(tmp_path, rabbit_table))
    assert robot.urdf.joints["q1_right"].effort == 150.0
    np.testing.assert_array_equal(robot.effort_limits(), [80.0, 150.0, 80.0, 150.0])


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
        node.pop(path[-1], None)
    else:
        node[path[-1]] = value
    return table


_DELETE = object()

_CHART = {
    "names": ["a", "b", "c", "d", "e"],
    "matrix": np.eye(5).tolist(),
    "inputs": ["b", "c", "d", "e"],
}

#: case -> (edits, the start of the error after the file name, more text in the message).
BAD = {
    "missing_leg_joint": (
        {
            ("legs", 1, "joints"): ["q1_left", "q3_left"],
            ("legs", 1, "knee"): "q3_left",
            ("actuated",): ["q1_right", "q2_right", "q1_left", "q3_left"],
            ("limits",): _DELETE,
        },
        "description field 'legs[1].joints': joint 'q3_left' is not in the URDF",
    ),
    "foot_on_missing_link": (
        {("legs", 0, "foot", "link"): "right_ankle"},
        "description field 'legs[0].foot.link': link 'right_ankle' is not in the URDF",
    ),
    "actuated_not_a_joint": (
        {("actuated",): ["q1_right", "elbow"]},
        "description field 'actuated': ['elbow'] are not joints",
    ),
    "torso_missing": ({("torso",): "pelvis"}, "description field 'torso': link 'pelvis'"),
    "legs_unequal": ({("legs", 1, "joints"): ["q1_left"]}, "description field 'legs': leg"),
    "one_leg": ({}, "description field 'legs': must be two [[legs]] tables"),
    "no_name": ({("name",): _DELETE}, "description field 'name': is missing"),
    "number_as_name": ({("name",): 5}, "description field 'name': must be a non-empty string"),
    "leg_name_number": ({("legs", 1, "name"): 3}, "description field 'legs[1].name': must be"),
    "leg_joint_number": (
        {("legs", 1, "joints"): ["q1_left", 2]},
        "description field 'legs[1].joints[1]': must be a non-empty string, got 2",
    ),
    "phase_unknown_coordinate": (
        {("phase", "coefficients"): {"q7": 1.0}},
        "description field 'phase.coefficients': ['q7'] are not coordinates",
    ),
    "phase_bool": (
        {("phase", "coefficients"): {"pitch": True}},
        "description field 'phase.coefficients.pitch': must be a number, got True",
    ),
    "foot_offset_short": (
        {("legs", 0, "foot", "offset"): [0.0, 0.4]},
        "description field 'legs[0].foot.offset': must have 3 numbers, got 2",
    ),
    "foot_offset_text": (
        {("legs", 0, "foot", "offset"): [0.0, 0.0, "x"]},
        "description field 'legs[0].foot.offset[2]': must be a number",
    ),
    "foot_offset_far": (
        {("legs", 1, "foot", "offset"): [1e200, 0.0, 0.4]},
        "description field 'legs[1].foot.offset': [1e+200, 0.0, 0.4] is 1e+200 m from",
        "within 100 m",
    ),
    "limit_unknown_joint": (
        {("limits",): {"q9": {"effort": 1.0}}},
        "description field 'limits': 'q9' is not a joint of the description",
    ),
    "limit_negative_effort": (
        {("limits",): {"q1_right": {"effort": -1.0}}},
        "description field 'limits.q1_right.effort': must be > 0, got -1.0",
    ),
    "limit_not_a_number": (
        {("limits",): {"q1_left": {"effort": "big"}}},
        "description field 'limits.q1_left.effort': must be a number, got 'big'",
    ),
    "limit_lower_above_upper": (
        {("limits",): {"q1_left": {"lower": 1.0, "upper": 0.0}}},
        "description field 'limits.q1_left': lower 1.0 > upper 0.0",
    ),
    "limit_bad_key": (
        {("limits",): {"q1_right": {"torque": 1.0}}},
        "description field 'limits.q1_right.torque': unknown key",
    ),
    "limits_not_mirrored": (
        {("limits",): {"q1_right": {"effort": 80.0}}},
        "description field 'limits.q1_right': 'q1_right' has JointLimit(",
        "its mirror 'q1_left' has None",
    ),
    "limits_of_mirror_differ": (
        {("limits",): {"q1_right": {"effort": 80.0}, "q1_left": {"effort": 90.0}}},
        "description field 'limits.q1_right'",
        "its mirror 'q1_left' has JointLimit(lower=None, upper=None, effort=90.0",
    ),
    "actuation_not_mirrored": (
        {("actuated",): ["q1_right", "q2_right", "q1_left"]},
        "description field 'actuated': the motors must be the same on both legs "
        "('q2_right' without 'q2_left')",
    ),
    "unknown_field": ({("colour",): "red"}, "unknown description fields ['colour']"),
    "unknown_leg_key": (
        {("legs", 1, "mirror"): False},
        "description field 'legs[1].mirror': unknown key; the keys of 'legs[1]' are",
    ),
    "foot_offset_typo": (
        {("legs", 0, "foot", "offset"): _DELETE, ("legs", 0, "foot", "ofset"): [0.0, 0.0, 0.4]},
        "description field 'legs[0].foot.ofset': unknown key; the keys of 'legs[0].foot' are "
        "['link', 'offset']",
    ),
    "phase_typo": (
        {("phase", "offest"): -3.14},
        "description field 'phase.offest': unknown key",
    ),
    "chart_typo": (
        {("chart",): {**_CHART, "ofset": [0.0] * 5}, ("phase",): _DELETE},
        "description field 'chart.ofset': unknown key",
    ),
    "chart_singular": (
        {
            ("chart",): {
                **_CHART,
                "matrix": [[1, 1, 0, 0, 0], [1, 1, 0, 0, 0], *_CHART["matrix"][2:]],
            }
        },
        "description field 'chart.matrix': is singular or nearly so",
    ),
    "joint_in_both_legs": (
        {("legs", 1, "joints"): ["q1_right", "q2_left"]},
        "description field 'legs': joints ['q1_right'] are listed more than once",
    ),
    "mirror_tolerance_zero": (
        {("mirror_tolerance",): 0.0},
        "description field 'mirror_tolerance': must be > 0 and <= 0.01",
    ),
    "mirror_tolerance_large": (
        {("mirror_tolerance",): 0.5},
        "description field 'mirror_tolerance': must be > 0 and <= 0.01 (relative), got 0.5",
    ),
    "mirror_tolerance_text": (
        {("mirror_tolerance",): "tight"},
        "description field 'mirror_tolerance': must be a number",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_description_names_the_field(tmp_path, rabbit_table, case):
    edits, start, *more = BAD[case]
    if case == "one_leg":
        rabbit_table["legs"] = rabbit_table["legs"][:1]
    for p, v in edits.items():
        _edit(rabbit_table, p, v)
    toml = tmp_path / "bad.toml"
    toml.write_text(_to_toml(rabbit_table), encoding="utf-8")
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    with pytest.raises(ModelError) as info:
        biped_pin.load_robot(urdf, toml)
    message = str(info.value)
    # The message names the file (the description's, or the URDF's for a URDF mismatch) and
    # then the field.
    assert message.startswith((f"{toml}: {start}", f"{urdf}: {start}")), message
    for text in more:
        assert text in message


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
    with pytest.raises(
        ModelError,
        match=r"description field 'legs'.*not mirror images.*joint 'q2_right' has origin xyz "
        r"\(0, 0, 0.4\) m, its mirror 'q2_left' \(0, 0, 0.45\) m",
    ):
        biped_pin.load_robot(path, toml)


#: One property of one leg link or joint of RABBIT's URDF, altered: (pattern, replacement,
#: what the error must say: the left/right pair, the property, both values with units).
RABBIT_LEG_EDITS = {
    "shin_mass": (
        r'(<link name="right_shin">.*?<mass value=")3.2"',
        r'\g<1>3.5"',
        ["link 'right_shin'", "mass 3.5 kg", "its mirror 'left_shin' 3.2 kg"],
    ),
    "thigh_com": (
        r'(<link name="left_thigh">.*?<origin xyz=")0.0 0.0 0.11"',
        r'\g<1>0.0 0.0 0.13"',
        [
            "link 'right_thigh'",
            "centre of mass",
            "(0, 0, 0.11) m",
            "its mirror 'left_thigh' (0, 0, 0.13) m",
        ],
    ),
    "shin_inertia": (
        r'(<link name="left_shin">.*?iyy=")0.2"',
        r'\g<1>0.25"',
        [
            "link 'right_shin'",
            "moment of inertia about the sagittal axis (iyy) 0.2 kg m^2",
            "its mirror 'left_shin' 0.25 kg m^2",
        ],
    ),
    "knee_origin": (
        r'(<joint name="q2_left".*?<origin xyz=")0.0 0.0 0.4"',
        r'\g<1>0.0 0.0 0.45"',
        ["joint 'q2_right'", "origin xyz (0, 0, 0.4) m", "its mirror 'q2_left' (0, 0, 0.45) m"],
    ),
    "hip_origin_pitch": (
        r'(<joint name="q1_left".*?rpy=")0.0 -0.0 0.0"',
        r'\g<1>0.0 0.1 0.0"',
        ["joint 'q1_right'", "origin pitch", "0 rad", "its mirror 'q1_left' 0.1 rad"],
    ),
}


def _edited_rabbit(tmp_path, pattern: str, replacement: str) -> Path:
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    text = urdf.read_text(encoding="utf-8")
    edited = re.sub(pattern, replacement, text, count=1, flags=re.S)
    assert edited != text, pattern
    path = tmp_path / "my_rabbit.urdf"
    path.write_text(edited, encoding="utf-8")
    return path


@pytest.mark.parametrize("edit", list(RABBIT_LEG_EDITS))
def test_a_mirror_error_names_the_pair_and_the_property(tmp_path, edit):
    """One leg link or joint altered: the error names that left/right pair, the property, and
    both values with their units (not only the mass-matrix entry it shows up in)."""
    pattern, replacement, needles = RABBIT_LEG_EDITS[edit]
    path = _edited_rabbit(tmp_path, pattern, replacement)
    _, toml = biped_pin.shipped_robot_files("rabbit")
    with pytest.raises(ModelError, match=r"description field 'legs'.*not mirror images") as exc:
        biped_pin.load_robot(path, toml)
    message = str(exc.value)
    for needle in needles:
        assert needle in message, message
    differences = message.split("; the largest difference in the dynamics")[0]
    assert differences.count("its mirror") == 1, message  # the property altered, nothing else


def test_a_foot_point_that_differs_is_named(tmp_path, rabbit_table):
    rabbit_table["legs"][1]["foot"]["offset"] = [0.0, 0.0, 0.42]
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    with pytest.raises(ModelError, match="not mirror images") as exc:
        biped_pin.load_robot(urdf, _write(tmp_path, rabbit_table))
    message = str(exc.value)
    assert "foot 'right_shin' has point" in message
    assert "(0, 0, 0.4) m, its mirror 'left_shin' (0, 0, 0.42) m" in message


def test_a_link_on_one_leg_only_is_named(tmp_path):
    """A shape that cannot be paired (a toe mass on the left shin alone) is named too."""
    toe = (
        '<link name="left_toe"><inertial><mass value="0.1"/>'
        '<inertia ixx="0" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0"/></inertial></link>'
        '<joint name="left_toe_weld" type="fixed"><parent link="left_shin"/>'
        '<child link="left_toe"/><origin xyz="0 0 0.4"/></joint></robot>'
    )
    path = _edited_rabbit(tmp_path, r"</robot>", toe)
    _, toml = biped_pin.shipped_robot_files("rabbit")
    with pytest.raises(ModelError, match="not mirror images") as exc:
        biped_pin.load_robot(path, toml)
    assert (
        "link 'right_shin' carries joints [], its mirror 'left_shin' carries ['left_toe_weld']"
        in str(exc.value)
    )


def test_legs_placed_apart_along_the_axis_are_mirror_images(tmp_path):
    """What the sagittal dynamics do not see is not a difference: the hips 0.1 m either side of
    the plane, the left shin's ixx other."""
    urdf, toml = biped_pin.shipped_robot_files("rabbit")
    text = urdf.read_text(encoding="utf-8")
    for side, y in (("right", "-0.1"), ("left", "0.1")):
        pattern = rf'(<joint name="q1_{side}".*?<origin xyz=")0.0 0.0 0.0"'
        text, n = re.subn(pattern, rf'\g<1>0.0 {y} 0.0"', text, count=1, flags=re.S)
        assert n == 1
    pattern = r'(<link name="left_shin">.*?ixx=")0.0"'
    text, n = re.subn(pattern, r'\g<1>0.3"', text, count=1, flags=re.S)
    assert n == 1
    path = tmp_path / "apart.urdf"
    path.write_text(text, encoding="utf-8")
    biped = biped_pin.load_robot(path, toml)
    q = biped.standing_configuration()
    np.testing.assert_allclose(
        biped.mass_matrix(q), biped_pin.shipped_robot("rabbit").mass_matrix(q), atol=1e-12
    )


@pytest.mark.parametrize(
    ("pattern", "replacement", "needles"),
    [
        (
            r'(<joint name="q2_left".*?<limit effort=")150.0"',
            r'\g<1>120.0"',
            ["'q2_right' and 'q2_left'", "effort limits, 150 N m and 120 N m"],
        ),
        (
            r'(<joint name="q1_right".*?velocity=")20.0"',
            r'\g<1>25.0"',
            ["'q1_right' and 'q1_left'", "velocity limits, 25 rad/s and 20 rad/s"],
        ),
    ],
    ids=["effort", "velocity"],
)
def test_mirrored_joints_with_other_urdf_limits_are_refused(
    tmp_path, pattern, replacement, needles
):
    path = _edited_rabbit(tmp_path, pattern, replacement)
    _, toml = biped_pin.shipped_robot_files("rabbit")
    with pytest.raises(ModelError, match="mirrored joints need the same limits") as exc:
        biped_pin.load_robot(path, toml)
    for needle in needles:
        assert needle in str(exc.value)


def test_the_description_limits_override_the_urdfs_on_both_sides(tmp_path, rabbit_table):
    """The limits the model uses are compared: the description's effort on both knees wins."""
    path = _edited_rabbit(
        tmp_path, r'(<joint name="q2_left".*?<limit effort=")150.0"', r'\g<1>120.0"'
    )
    for knee in ("q2_right", "q2_left"):
        rabbit_table["limits"][knee]["effort"] = 100.0
    biped = biped_pin.load_robot(path, _write(tmp_path, rabbit_table))
    assert biped.effort_limits().tolist() == [150.0, 100.0, 150.0, 100.0]


def test_foot_on_a_link_of_the_wrong_leg(tmp_path, rabbit_table):
    rabbit_table["legs"][0]["foot"]["link"] = "left_shin"
    urdf, _ = biped_pin.shipped_robot_files("rabbit")
    with pytest.raises(
        ModelError, match=r"description field 'legs\[0\]': the foot link 'left_shin' hangs below"
    ):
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
    with pytest.raises(ModelError, match=r"description field 'chart\.matrix': is singular"):
        biped_pin.Chart(("a", "b", "c"), ((1, 0, 0), (1, 0, 0), (0, 0, 1)), (0, 0, 0), ("b", "c"))
    with pytest.raises(ModelError, match=r"description field 'chart\.inputs': \['d'\] are not"):
        biped_pin.Chart(("a", "b", "c"), ((1, 0, 0), (0, 1, 0), (0, 0, 1)), (0, 0, 0), ("d",))
    chart = biped_pin.Chart(("a", "b"), ((1, 0), (0, 1)), (0, 0), ("b",))
    with pytest.raises(ModelError, match="description field 'chart': has 2 coordinates"):
        biped_pin.RobotDescription(**base, chart=chart)
    # Inputs that would push on the (unactuated) pitch are refused when the model is built.
    pushes_pitch = biped_pin.Chart(
        ("a", "b", "c"), ((1, 0, 0), (0, 1, 0), (0, 0, 1)), (0, 0, 0), ("a", "b")
    )
    urdf, _ = biped_pin.shipped_robot_files("three_link")
    with pytest.raises(ModelError, match="unactuated coordinates"):
        biped_pin.load_robot(urdf, biped_pin.RobotDescription(**base, chart=pushes_pitch))


def test_chart_singularity_is_scale_free():
    """A well-conditioned chart in small units is invertible (det 1e-15); a nearly singular
    one of any scale is not."""
    names, inputs = ("a", "b", "c"), ("b", "c")
    biped_pin.Chart(names, 1e-5 * np.eye(3), (0, 0, 0), inputs)
    biped_pin.Chart(names, 1e5 * np.eye(3), (0, 0, 0), inputs)
    for matrix in (np.diag([1e200, 1.0, 1.0]), [[1, 1, 0], [1, 1 + 1e-14, 0], [0, 0, 1]]):
        with pytest.raises(ModelError, match="condition number"):
            biped_pin.Chart(names, matrix, (0, 0, 0), inputs)


def test_numpy_numbers_and_arrays_are_accepted():
    foot = biped_pin.FootPoint("shin", np.array([0.0, 0.0, 0.4], dtype=np.float32))
    assert foot.offset == (0.0, 0.0, float(np.float32(0.4)))
    assert all(type(v) is float for v in foot.offset)
    assert biped_pin.FootPoint("shin", [np.float32(0.1), np.int64(0), 0.4]).offset[1] == 0.0
    chart = biped_pin.Chart(np.array(["a", "b"]), np.eye(2), np.zeros(2), ("b",))
    assert chart.matrix == ((1.0, 0.0), (0.0, 1.0)) and chart.names == ("a", "b")
    assert biped_pin.JointLimit(effort=np.float32(80.0)).effort == 80.0
    phase = biped_pin.PhaseVariable({"pitch": np.float64(1.0)}, offset=np.float32(0.5))
    assert phase.offset == 0.5
    with pytest.raises(ModelError, match=r"description field 'foot\.offset\[0\]'"):
        biped_pin.FootPoint("shin", [np.bool_(True), 0.0, 0.0])
    with pytest.raises(ModelError, match=r"description field 'foot\.offset': \[1000\.0, 0\.0"):
        biped_pin.FootPoint("shin", np.array([1e3, 0.0, 0.0]))


def test_errors_of_the_parts_name_their_field():
    with pytest.raises(ModelError, match=r"^JointLimit: description field 'limits\.effort'"):
        biped_pin.JointLimit(effort=-1.0)
    with pytest.raises(ModelError, match=r"^JointLimit: description field 'limits\.lower'"):
        biped_pin.JointLimit(lower="low")
    with pytest.raises(
        ModelError, match=r"^PhaseVariable: description field 'phase\.coefficients\.q1'"
    ):
        biped_pin.PhaseVariable({"q1": math.nan})
    with pytest.raises(ModelError, match=r"^PhaseVariable: description field 'phase\.offset'"):
        biped_pin.PhaseVariable({"q1": 1.0}, offset="x")
    with pytest.raises(ModelError, match=r"^Chart: description field 'chart\.offset\[1\]'"):
        biped_pin.Chart(("a", "b"), np.eye(2), (0.0, math.inf), ("b",))
    with pytest.raises(ModelError, match=r"^Leg 'right': description field 'legs\.joints'"):
        biped_pin.Leg("right", (), biped_pin.FootPoint("shin"))


def test_mirrored_joints():
    d = biped_pin.RobotDescription.from_toml(DATA / "awkward_biped.toml")
    assert d.mirrored_joint("right_knee") == "left_knee"
    assert d.mirrored_joint("left_hip") == "right_hip"
    assert d.mirrored_joint("waist") == "waist"
    assert d.mirror_tolerance == 1e-9
