"""A user's awkward robot against an independent reference, and the URDF checks in the world frame.

The awkward robot (``tests/data/awkward_biped.urdf`` and ``.toml``, written by
:func:`awkward_urdf`) is rooted at a pelvis, has a waist joint in ``other_joints``, joints about
-y, revolute hips and continuous knees, hips at y = +-0.1 with origin rotations, knees with an x
offset and a pitch, inertials with rotations and products of inertia, links and joints in a
shuffled order, and a foot point off the shin's axis. Its variants rotate joint frames by pi (the
axes point the other way in their own frames but not in the world), tilt a hip out of the
sagittal plane, or pair two hips that turn opposite ways.

The reference (:mod:`planar_reference`) is a planar Lagrangian built from the URDF text alone,
without Pinocchio or biped_pin.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import planar_reference
import pytest

import biped_pin
from biped_pin import ModelError
from biped_pin.robot.model import _largest
from biped_pin.robot.urdf import check_urdf, parse_urdf

DATA = Path(__file__).parent / "data"
AWKWARD_URDF = DATA / "awkward_biped.urdf"
AWKWARD_TOML = DATA / "awkward_biped.toml"
PI = "3.141592653589793"


def _leg(side: str, y: float, v: dict) -> str:
    return f"""
  <joint name="{side}_knee" type="continuous">
    <parent link="{side}_thigh"/><child link="{side}_shin"/>
    <origin xyz="0.02 0 -0.4" rpy="{v["knee_rpy"]}"/><axis xyz="{v["knee_axis"]}"/>
    <limit effort="100" velocity="10"/>
  </joint>
  <link name="{side}_shin">
    <inertial><origin xyz="0.01 0.005 -0.2" rpy="0.1 0.4 -0.2"/><mass value="2.5"/>
      <inertia ixx="0.03" ixy="0.001" ixz="0.002" iyy="0.04" iyz="0.003" izz="0.01"/></inertial>
  </link>
  <link name="{side}_thigh">
    <inertial><origin xyz="-0.01 0 -0.15" rpy="0 0.1 0"/><mass value="4"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="{side}_hip" type="revolute">
    <parent link="pelvis"/><child link="{side}_thigh"/>
    <origin xyz="0.03 {y} -0.08" rpy="{v["hip_rpy"]}"/><axis xyz="{v[side + "_hip_axis"]}"/>
    <limit effort="100" velocity="10" lower="-3" upper="3"/>
  </joint>"""


def awkward_urdf(**variant: str) -> str:
    """The awkward robot's URDF; keyword arguments change origins' rpy and axes (strings)."""
    v = {
        "hip_rpy": "0 0.2 0",
        "knee_rpy": "0 -0.3 0",
        "right_hip_axis": "0 -1 0",
        "left_hip_axis": "0 -1 0",
        "knee_axis": "0 -1 0",
        "waist_axis": "0 -1 0",
    }
    if "hip_axis" in variant:
        axis = variant.pop("hip_axis")
        v["right_hip_axis"] = v["left_hip_axis"] = axis
    assert set(variant) <= set(v), variant
    v.update(variant)
    return f"""<?xml version="1.0"?>
<robot name="awkward">{_leg("left", 0.1, v)}
  <link name="torso">
    <inertial><origin xyz="0.02 0 0.3" rpy="0 0 0"/><mass value="10"/>
      <inertia ixx="0.5" ixy="0" ixz="0" iyy="0.6" iyz="0" izz="0.2"/></inertial>
  </link>
  <joint name="waist" type="revolute">
    <parent link="pelvis"/><child link="torso"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="{v["waist_axis"]}"/>
    <limit effort="50" velocity="10" lower="-1" upper="1"/>
  </joint>{_leg("right", -0.1, v)}
  <link name="pelvis">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
  </link>
</robot>
"""


#: Variants that must load, and the world axis signs of (right_hip, right_knee, waist).
VARIANTS = {
    "awkward": ({}, (-1, -1, -1)),
    # Hip frames rolled by pi with +y axes: -y in the world; the waist turns about +y.
    "flipped_hips": (
        {
            "hip_rpy": f"{PI} 0.2 0",
            "hip_axis": "0 1 0",
            "knee_axis": "0 1 0",
            "waist_axis": "0 1 0",
        },
        (-1, -1, +1),
    ),
    # Knee frames yawed by pi with +y axes, the rest -y: mixed in the joint frames, all -y in
    # the world.
    "rolled_knees": ({"knee_rpy": f"0 -0.3 {PI}", "knee_axis": "0 1 0"}, (-1, -1, -1)),
    # Knees about +y, hips and waist about -y (in their frames and in the world).
    "knees_plus_y": ({"knee_axis": "0 1 0"}, (-1, +1, -1)),
}


def _load(tmp_path, text: str, description=AWKWARD_TOML, name: str = "robot.urdf"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return biped_pin.load_robot(path, description)


@pytest.fixture(scope="module", params=sorted(VARIANTS))
def variant(request, tmp_path_factory):
    edits, signs = VARIANTS[request.param]
    robot = _load(tmp_path_factory.mktemp(request.param), awkward_urdf(**edits))
    return request.param, robot, signs


def _reference(robot) -> planar_reference.PlanarReference:
    d = robot.description
    feet = [(leg.foot.link, leg.foot.offset) for leg in d.legs]
    return planar_reference.PlanarReference(robot.urdf_xml, d.joint_names, feet, robot.gravity)


def _samples(robot, n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = robot.standing_configuration(0.2) + rng.uniform(-0.3, 0.3, robot.nq)
        yield q, rng.uniform(-2.0, 2.0, robot.nq)


def test_data_files_are_the_generator_output():
    assert AWKWARD_URDF.read_text(encoding="utf-8") == awkward_urdf()
    d = biped_pin.RobotDescription.from_toml(AWKWARD_TOML)
    assert d.other_joints == ("waist",) and d.legs[0].foot.offset == (0.05, 0.0, -0.38)


def test_dynamics_match_the_independent_reference(variant):
    _, robot, _ = variant
    ref = _reference(robot)
    assert ref.pitch_sign == robot.axis_sign
    assert robot.total_mass == pytest.approx(ref.total_mass(), rel=1e-14)
    for q, dq in _samples(robot, 4, seed=1):
        g, dg = robot.to_generic(q), dq  # no chart: the generic coordinates
        np.testing.assert_allclose(robot.mass_matrix(q), ref.D(g), rtol=0, atol=1e-11)
        np.testing.assert_allclose(robot.gravity_vector(q), ref.G(g), rtol=0, atol=1e-10)
        np.testing.assert_allclose(robot.nonlinear_effects(q, dq), ref.h(g, dg), atol=1e-7)
        np.testing.assert_allclose(robot.swing_foot_position(q), ref.swing_foot(g), atol=1e-13)
        np.testing.assert_allclose(robot.com_position(q), ref.com(g), atol=1e-13)
        result = robot.impact_map(np.r_[q, dq])
        dqe, impulse = ref.impact(g, dg)
        np.testing.assert_allclose(result.impulse, impulse, rtol=0, atol=1e-9)
        np.testing.assert_allclose(result.dqe_plus, dqe, rtol=0, atol=1e-10)
        np.testing.assert_allclose(
            result.x_plus, robot.relabel(np.r_[q, dqe[2:]]), rtol=0, atol=1e-10
        )


def test_chart_on_the_awkward_robot_matches_the_reference(tmp_path):
    """An affine chart with an offset: D, h and the impact are the reference's, transformed."""
    P = np.array(
        [
            [1, 1, 0, 0, 0, 0],
            [0, 0, 1, 0, 0, 0],
            [0, -1, 0, 1, 0, 0],
            [0, 0, 0, 0, 1, 0],
            [0, 0, 0, 0, 0, 1],
            [0, -1, 0, 0, 0, 0],
        ],
        dtype=float,
    )
    offset = np.array([0.0, 0.1, 0.0, -0.2, 0.0, math.pi])
    chart = biped_pin.Chart(("a", "b", "c", "d", "e", "f"), P, offset, ("b", "c", "d", "e", "f"))
    description = dataclasses.replace(
        biped_pin.RobotDescription.from_toml(AWKWARD_TOML), chart=chart
    )
    robot = biped_pin.load_robot(AWKWARD_URDF, description)
    ref = _reference(robot)
    Q = np.linalg.inv(P)
    for q, dq in _samples(robot, 3, seed=2):
        g, dg = Q @ (q - offset), Q @ dq
        np.testing.assert_allclose(robot.to_generic(q), g, atol=1e-14)
        np.testing.assert_allclose(robot.mass_matrix(q), Q.T @ ref.D(g) @ Q, atol=1e-11)
        np.testing.assert_allclose(robot.nonlinear_effects(q, dq), Q.T @ ref.h(g, dg), atol=1e-7)
        result = robot.impact_map(np.r_[q, dq])
        dqe, impulse = ref.impact(g, dg)
        np.testing.assert_allclose(result.impulse, impulse, atol=1e-9)
        np.testing.assert_allclose(result.dqe_plus, np.r_[dqe[:2], P @ dqe[2:]], atol=1e-10)


def test_axis_signs_are_read_in_the_world_frame(variant):
    _, robot, (hip, knee, waist) = variant
    assert robot.axis_sign == hip
    d = robot.description
    expected = {"right_hip": hip, "left_hip": hip, "right_knee": knee, "left_knee": knee}
    expected["waist"] = waist
    assert dict(zip(d.joint_names, robot.joint_axis_signs[1:], strict=True)) == expected
    assert robot.joint_axis_signs[0] == robot.axis_sign
    # Pinocchio's world axes at the zero configuration agree.
    model, data = robot.model, robot.data
    J = pin.computeJointJacobians(model, data, pin.neutral(model))
    for joint, sign in expected.items():
        np.testing.assert_allclose(
            J[3:, model.joints[model.getJointId(joint)].idx_v], [0, sign, 0], atol=1e-12
        )


def test_standing_configuration_puts_the_swing_foot_ahead(variant):
    name, robot, _ = variant
    for stride in (0.0, 0.25):
        q = robot.standing_configuration(stride)
        swing = robot.swing_foot_position(q)
        hip = robot.hip_position(q)
        assert hip[1] > 0.3, name  # the root above the feet
        if stride:
            assert swing[0] > 0.1, (name, swing)  # the swing foot ahead, toward +x
            assert hip[0] > 0.0, name  # the hip ahead of the stance foot
        else:
            np.testing.assert_allclose(swing, 0.0, atol=1e-12)
        assert robot.torso_lean(q) == pytest.approx(0.0, abs=1e-12)


def test_torso_lean_is_the_torso_links_world_angle(variant):
    """Per-joint signs: the lean sums pitch and waist, each about its own world axis."""
    _, robot, _ = variant
    model, data = robot.model, robot.data
    torso = model.getFrameId(robot.description.torso, pin.BODY)
    q0 = robot.standing_configuration(0.0)
    pin.framesForwardKinematics(model, data, robot.floating_configuration(q0))
    R0 = data.oMf[torso].rotation.copy()
    for q, _ in _samples(robot, 4, seed=3):
        pin.framesForwardKinematics(model, data, robot.floating_configuration(q))
        R = data.oMf[torso].rotation @ R0.T  # RotY(lean)
        assert robot.torso_lean(q) == pytest.approx(math.atan2(R[0, 2], R[2, 2]), abs=1e-12)


@pytest.mark.parametrize(
    ("edits", "message"),
    [
        # The hip's frame rolled by 90 degrees: its axis, y in its frame, is the world's z.
        ({"hip_rpy": "1.5707963267948966 0 0"}, "joint 'right_hip' turns about axis [0.0, 0.0"),
        # A planar hip (axis z in a frame rolled by 90 degrees) turns the knee's frame: the
        # knee's axis, -y in its frame, is the world's -z.
        (
            {"hip_rpy": "1.5707963267948966 0 0", "hip_axis": "0 0 1"},
            "joint 'right_knee' turns about axis [0.0, 0.0, -1.0] in the world frame",
        ),
        # A tilt of 1 mrad out of the plane.
        ({"hip_rpy": "0.001 0.2 0"}, "joint 'right_hip' turns about axis"),
        # A yawed waist: its y axis in the world is no longer y.
        ({"waist_axis": "1 0 0"}, "joint 'waist' turns about axis [1.0, 0.0, 0.0]"),
        # The two hips about opposite world axes: the mirror is not a symmetry.
        ({"right_hip_axis": "0 1 0"}, "joints 'right_hip' and 'left_hip'"),
    ],
)
def test_non_planar_or_unpaired_axes_are_refused(tmp_path, edits, message):
    with pytest.raises(ModelError, match=r"robot\.urdf") as info:
        _load(tmp_path, awkward_urdf(**edits))
    assert message in str(info.value)


def test_check_urdf_returns_the_world_signs():
    info = parse_urdf(awkward_urdf(**VARIANTS["knees_plus_y"][0]), "<awkward>")
    description = biped_pin.RobotDescription.from_toml(AWKWARD_TOML)
    signs = check_urdf(info, description)
    assert list(signs) == list(description.joint_names)
    assert signs == {
        "right_hip": -1.0,
        "right_knee": 1.0,
        "left_hip": -1.0,
        "left_knee": 1.0,
        "waist": -1.0,
    }
    np.testing.assert_allclose(info.world_axis("right_knee"), [0, 1, 0], atol=1e-15)


# ----------------------------------------------------------------------- mass properties
def _edited_mass(text: str, link: str, old: str, new: str) -> str:
    start = text.index(f'<link name="{link}">')
    end = text.index("</link>", start)
    assert old in text[start:end]
    return text[:start] + text[start:end].replace(old, new) + text[end:]


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('<mass value="2.5"/>', '<mass value="-2.5"/>', "has mass -2.5; it must be finite"),
        ('<mass value="2.5"/>', '<mass value="nan"/>', "has mass nan"),
        ('<mass value="2.5"/>', '<mass value="inf"/>', "has mass inf"),
        ('iyy="0.04"', 'iyy="-0.04"', "negative moment of inertia"),
        ('ixx="0.03"', 'ixx="nan"', "inertia that is not finite"),
        ('<mass value="2.5"/>', "", "has no <mass"),
    ],
)
def test_bad_mass_properties_are_refused(tmp_path, old, new, message):
    with pytest.raises(ModelError, match="link 'left_shin'") as info:
        _load(tmp_path, _edited_mass(awkward_urdf(), "left_shin", old, new))
    assert message in str(info.value)


def test_inertial_without_inertia_is_refused(tmp_path):
    """urdfdom drops such an inertial (Pinocchio would see 2.5 kg less); the check says so."""
    text = awkward_urdf()
    start = text.index('<link name="left_shin">')
    end = text.index("</inertial>", start)
    inertia = text.index("<inertia ", start)
    text = text[:inertia] + text[end:]
    with pytest.raises(ModelError, match=r"link 'left_shin': <inertial> has no <inertia"):
        _load(tmp_path, text)


def test_sagittal_moment_must_not_be_negative(tmp_path):
    """ixx = izz = 0 is fine (a planar robot's file); a negative moment about y is not."""
    text = _edited_mass(awkward_urdf(), "torso", 'ixx="0.5"', 'ixx="0.0"')
    text = _edited_mass(text, "torso", 'izz="0.2"', 'izz="0.0"')
    _load(tmp_path, text)
    # No negative diagonal entry, but in an inertial frame yawed by 45 degrees the moment about
    # the world's y is ixx/2 + ixy + iyy/2 = 0.25 - 1 < 0.
    tilted = _edited_mass(awkward_urdf(), "torso", 'rpy="0 0 0"', 'rpy="0 0 0.7853981633974483"')
    tilted = _edited_mass(tilted, "torso", 'iyy="0.6"', 'iyy="0.0"')
    tilted = _edited_mass(tilted, "torso", 'ixy="0"', 'ixy="-1.0"')
    with pytest.raises(ModelError, match="link 'torso': <inertial> has a negative moment of"):
        _load(tmp_path, tilted, name="tilted.urdf")


def test_dropped_inertial_is_detected():
    """Pinocchio's total mass against the URDF's: an inertial the C++ parser did not read."""
    info = parse_urdf(awkward_urdf(), "<awkward>")
    description = biped_pin.RobotDescription.from_toml(AWKWARD_TOML)
    extra = dict(info.inertials)
    extra["pelvis"] = dataclasses.replace(extra["pelvis"], mass=3.0)
    with pytest.raises(ModelError, match=r"carries 25 kg but the URDF's <inertial> masses add up"):
        biped_pin.PlanarBiped(dataclasses.replace(info, inertials=extra), description)


def test_massless_legs_are_a_model_error(tmp_path):
    """A leg that moves no mass has a singular mass matrix: ModelError, not a LinAlgError later."""
    text = awkward_urdf()
    for link in ("left_shin", "left_thigh", "right_shin", "right_thigh"):
        start = text.index(f'<link name="{link}">')
        end = text.index("</link>", start)
        block = re.sub(r'(value|i[xyz]{2})="[^"]*"', r'\1="0"', text[start:end])
        text = text[:start] + block + text[end:]
    with pytest.raises(ModelError, match="not positive definite") as info:
        _load(tmp_path, text)
    assert "smallest eigenvalue" in str(info.value)


def test_nan_in_the_floating_model_is_refused(tmp_path):
    """A NaN that reaches Pinocchio (not through the URDF checks) fails the model's checks."""
    info = parse_urdf(awkward_urdf(), "<awkward>")
    description = biped_pin.RobotDescription.from_toml(AWKWARD_TOML)
    xml = info.xml.replace('<origin xyz="0.02 0 -0.4"', '<origin xyz="0.02 0 nan"', 1)
    with pytest.raises(ModelError, match="<awkward>"):
        biped_pin.PlanarBiped(dataclasses.replace(info, xml=xml), description)
    assert _largest(np.array([[0.0, np.nan], [1.0, 0.0]]), 1.0) == (np.inf, (0, 1))
    assert _largest(np.array([[0.0, 2.0], [1.0, 0.0]]), 4.0) == (0.5, (0, 1))


# ----------------------------------------------------------------------- the mirror check
def _cad_export(delta: float) -> str:
    """The awkward robot with the left shin's mass off by a relative ``delta`` (round-off)."""
    return _edited_mass(
        awkward_urdf(), "left_shin", 'value="2.5"', f'value="{2.5 * (1 + delta)!r}"'
    )


def test_mirror_tolerance_admits_round_off(tmp_path):
    with pytest.raises(ModelError) as info:
        _load(tmp_path, _cad_export(1e-7))
    message = str(info.value)
    assert "description field 'legs'" in message and "not mirror images" in message
    assert "link 'right_shin' has mass 2.5 kg, its mirror 'left_shin' 2.50000025 kg" in message
    assert "the largest difference in the dynamics, the floating mass matrix's entry (" in message
    assert "exceeds mirror_tolerance = 1e-09" in message
    description = dataclasses.replace(
        biped_pin.RobotDescription.from_toml(AWKWARD_TOML), mirror_tolerance=1e-6
    )
    robot = _load(tmp_path, _cad_export(1e-7), description, name="cad.urdf")
    assert robot.description.mirror_tolerance == 1e-6
    with pytest.raises(ModelError, match="exceeds mirror_tolerance = 1e-06"):
        _load(tmp_path, _cad_export(1e-3), description, name="off.urdf")


def test_mirror_check_reports_a_foot_difference(tmp_path):
    text = AWKWARD_TOML.read_text(encoding="utf-8").replace(
        "offset = [0.05, 0.0, -0.38] }\n\n[[legs]]", "offset = [0.05, 0.0, -0.381] }\n\n[[legs]]"
    )
    toml = tmp_path / "feet.toml"
    toml.write_text(text, encoding="utf-8")
    with pytest.raises(
        ModelError, match=r"foot's [xz] relative to the root differs by [0-9.e-]+ m"
    ):
        biped_pin.load_robot(AWKWARD_URDF, toml)


# ----------------------------------------------------------------------- names and frames
def test_a_joint_named_root_joint_is_fine(tmp_path):
    """The package's floating base is 'biped_pin/root', so a URDF may use 'root_joint'."""
    text = awkward_urdf().replace('"waist"', '"root_joint"')
    toml = tmp_path / "rj.toml"
    toml.write_text(
        AWKWARD_TOML.read_text(encoding="utf-8").replace('"waist"', '"root_joint"'),
        encoding="utf-8",
    )
    robot = _load(tmp_path, text, toml)
    reference = biped_pin.load_robot(AWKWARD_URDF, AWKWARD_TOML)
    assert list(robot.model.names)[:2] == ["universe", "biped_pin/root"]
    q = reference.standing_configuration(0.2)
    np.testing.assert_allclose(robot.mass_matrix(q), reference.mass_matrix(q), atol=1e-14)
    assert robot.torso_lean(q + 0.1) == pytest.approx(reference.torso_lean(q + 0.1), abs=1e-15)


@pytest.mark.parametrize("name", ["universe", "biped_pin/x"])
def test_reserved_names_are_refused(tmp_path, name):
    with pytest.raises(ModelError, match=f"joint name '{name}' is reserved"):
        _load(tmp_path, awkward_urdf().replace('"waist"', f'"{name}"'))
    with pytest.raises(ModelError, match=f"link name '{name}' is reserved"):
        _load(tmp_path, awkward_urdf().replace('"pelvis"', f'"{name}"'), name="l.urdf")


def test_frame_position_wants_a_name():
    robot = biped_pin.load_robot(AWKWARD_URDF, AWKWARD_TOML)
    q = robot.standing_configuration()
    with pytest.raises(ModelError, match="frame must be a name"):
        robot.frame_position(["torso"], q)
    with pytest.raises(ModelError, match="unknown frame 'nose'"):
        robot.frame_position("nose", q)


def test_torso_without_inertial_is_refused(tmp_path):
    text = awkward_urdf()
    start = text.index('<link name="torso">')
    end = text.index("</link>", start)
    text = text[:start] + '<link name="torso">\n  ' + text[end:]
    with pytest.raises(ModelError, match=r"description field 'torso': link 'torso' has no"):
        _load(tmp_path, text)


@pytest.mark.parametrize(
    ("axis", "message"),
    [
        ("0 -1", 'has <axis xyz="0.0 -1.0">; it must be three finite numbers'),
        ("0 nan 0", "it must be three finite numbers"),
        ("0 0 0", "has a zero axis"),
    ],
)
def test_malformed_axis_is_a_model_error(tmp_path, axis, message):
    with pytest.raises(ModelError, match="joint 'waist'") as info:
        _load(tmp_path, awkward_urdf(waist_axis=axis))
    assert message in str(info.value)


def test_far_or_non_finite_origins_are_refused(tmp_path):
    far = awkward_urdf().replace('xyz="0 0 0.1"', 'xyz="0 0 1e200"')
    with pytest.raises(ModelError, match=r"joint 'waist' has an <origin> 1e\+200 m away"):
        _load(tmp_path, far)
    nan = awkward_urdf().replace('xyz="0 0 0.1"', 'xyz="0 nan 0.1"')
    with pytest.raises(ModelError, match="joint 'waist' has an <origin> that is not finite"):
        _load(tmp_path, nan, name="nan.urdf")


def test_a_wrong_description_field_names_the_description_file_and_the_urdf(tmp_path):
    urdf, toml = biped_pin.shipped_robot_files("rabbit")
    mine = tmp_path / "mine.toml"
    mine.write_text(
        Path(toml).read_text(encoding="utf-8").replace('torso = "torso"', 'torso = "torsoo"'),
        encoding="utf-8",
    )
    with pytest.raises(biped_pin.ModelError) as err:
        biped_pin.load_robot(urdf, mine)
    message = str(err.value)
    assert message.startswith(f"{mine}: description field 'torso': link 'torsoo'"), message
    assert f"is not in the URDF {urdf}" in message
