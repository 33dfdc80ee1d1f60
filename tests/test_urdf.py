"""The shipped URDF, URDF writing and reading, and the errors on bad input."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import math
import pkgutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

import biped_pin
from biped_pin import (
    BipedError,
    BipedParameters,
    ModelError,
    ParameterError,
    StateError,
    ThreeLinkBiped,
    shipped_urdf_path,
    three_link_urdf,
    write_three_link_urdf,
)
from biped_pin.robot.urdf import MAX_URDF_LINKS, parse_urdf

REPO_URDF = Path(__file__).resolve().parent.parent / "urdf" / "three_link_biped.urdf"

# Pinocchio's joint models for a bounded revolute joint (nq = 1); the unbounded ("continuous")
# ones are JointModelRUBX/Y/Z and JointModelRevoluteUnboundedUnaligned, with nq = 2.
REVOLUTE_SHORTNAMES = {
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
}


@pytest.fixture(scope="module")
def shipped_text() -> str:
    return REPO_URDF.read_text(encoding="utf-8")


# ------------------------------------------------------------------------------ shipped file
def test_shipped_file_is_generated_text():
    assert REPO_URDF.is_file()
    assert REPO_URDF.read_bytes() == three_link_urdf().encode("utf-8")
    assert three_link_urdf(BipedParameters()) == three_link_urdf()


def test_shipped_urdf_path_reads_the_same_text():
    path = shipped_urdf_path()
    assert path.is_file()
    assert path.read_text(encoding="utf-8") == REPO_URDF.read_text(encoding="utf-8")
    assert path.samefile(REPO_URDF)


def test_generated_text_depends_on_parameters():
    assert three_link_urdf(BipedParameters(leg_mass=6.0)) != three_link_urdf()


# ----------------------------------------------------------------------- writing and reading
def test_write_and_read_back(tmp_path):
    params = BipedParameters(
        leg_mass=3.5,
        hip_mass=11.0,
        torso_mass=8.25,
        leg_length=0.9,
        torso_length=0.35,
        gravity=1.62,
        max_torque=80.0,
    )
    dest = tmp_path / "x.urdf"
    assert write_three_link_urdf(dest, params) == dest
    assert dest.read_text(encoding="utf-8") == three_link_urdf(params)
    # A URDF does not carry gravity: it is given again on loading.
    got = ThreeLinkBiped.from_urdf(dest, gravity=1.62).params
    for field in (f.name for f in dataclasses.fields(BipedParameters)):
        assert getattr(got, field) == pytest.approx(getattr(params, field), rel=1e-14), field
    assert [p.name for p in tmp_path.iterdir()] == ["x.urdf"]  # no temporary file left


def test_write_overwrites_existing_file(tmp_path):
    dest = tmp_path / "x.urdf"
    dest.write_text("old", encoding="utf-8")
    write_three_link_urdf(dest)
    assert dest.read_text(encoding="utf-8") == three_link_urdf()


def test_write_into_missing_folder(tmp_path):
    dest = tmp_path / "missing" / "x.urdf"
    with pytest.raises(ModelError, match="does not exist"):
        write_three_link_urdf(dest, BipedParameters())
    assert not dest.exists()
    assert not dest.parent.exists()
    assert list(tmp_path.iterdir()) == []


def test_failed_write_leaves_no_temporary_file(tmp_path):
    dest = tmp_path / "existing_dir"
    dest.mkdir()
    with pytest.raises(ModelError, match="cannot write URDF"):
        write_three_link_urdf(dest)
    assert [p.name for p in tmp_path.iterdir()] == ["existing_dir"]


def test_written_file_has_ordinary_permissions(tmp_path):
    reference = tmp_path / "plain.txt"
    reference.write_text("x", encoding="utf-8")
    dest = write_three_link_urdf(tmp_path / "x.urdf")
    assert dest.stat().st_mode & 0o777 == reference.stat().st_mode & 0o777


# ------------------------------------------------------------------------ structure of the file
def test_pinocchio_sees_two_revolute_hip_joints():
    """Rooted at the hip (torso), as a real robot's URDF is: two joints, the legs' hips."""
    model = pin.buildModelFromUrdf(str(REPO_URDF))
    assert model.nq == 2 and model.nv == 2
    assert sorted(model.names[1:]) == ["left_hip", "right_hip"]
    for joint in list(model.joints)[1:]:
        assert joint.shortname() in REVOLUTE_SHORTNAMES
        assert joint.nq == 1 and joint.nv == 1


def test_joint_sign_convention(biped):
    """All joints about -y: a positive q1 tips the hip toward -x (CONVENTIONS.md)."""
    assert biped.hip_position([0.1, 0.0, math.pi])[0] < 0.0
    assert biped.swing_foot_position([0.0, 0.1, math.pi])[0] > 0.0
    assert biped.torso_position([0.0, 0.0, math.pi + 0.1])[0] < 0.0  # torso leans back


def test_links_and_joints(shipped_text):
    root = ET.fromstring(shipped_text)
    links = {link.get("name") for link in root.findall("link")}
    assert links == {"torso", "hip", "right_leg", "left_leg", "right_foot", "left_foot"}
    # The root link is the torso (no joint has it as child).
    assert "torso" not in {j.find("child").get("link") for j in root.findall("joint")}
    joints = {j.get("name"): j for j in root.findall("joint")}
    for name in ("right_hip", "left_hip"):
        assert joints[name].get("type") == "revolute"
        axis = [float(v) for v in joints[name].find("axis").get("xyz").split()]
        assert axis == [0.0, -1.0, 0.0]
        assert float(joints[name].find("limit").get("effort")) == BipedParameters().max_torque
    others = [j.get("type") for n, j in joints.items() if n not in ("right_hip", "left_hip")]
    assert others and set(others) == {"fixed"}


def test_visual_geometry_and_colours(shipped_text):
    root = ET.fromstring(shipped_text)
    visuals = root.findall("link/visual")
    assert len(root.findall("link/visual/geometry/cylinder")) >= 3  # two legs and the torso
    assert len(root.findall("link/visual/geometry/sphere")) >= 4  # the point masses
    colours: dict[str, tuple[float, ...]] = {}
    for visual in visuals:
        material = visual.find("material")
        assert material is not None
        rgba = tuple(float(v) for v in material.find("color").get("rgba").split())
        assert len(rgba) == 4
        name = material.get("name")
        # the same material name always has the same colour
        assert colours.setdefault(name, rgba) == rgba
    for name in ("stance_leg", "swing_leg", "torso"):
        assert name in colours
    picked = [colours[n] for n in ("stance_leg", "swing_leg", "torso")]
    assert len(set(picked)) == 3


# ------------------------------------------------------------------------------- bad URDFs
def _edited(text: str, edit) -> str:
    root = etree.fromstring(text.encode("utf-8"))
    edit(root)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8").decode()


def _remove(xpath: str):
    def edit(root):
        found = root.xpath(xpath)
        assert found, xpath
        for element in found:
            element.getparent().remove(element)

    return edit


def _set(xpath: str, attribute: str, value: str):
    def edit(root):
        found = root.xpath(xpath)
        assert len(found) == 1, xpath
        found[0].set(attribute, value)

    return edit


def _chain(*edits):
    def edit(root):
        for e in edits:
            e(root)

    return edit


BAD_URDFS = {
    "missing_left_hip": (
        _chain(
            _remove("joint[@name='left_hip']"),
            _remove("link[@name='left_leg']"),
            _remove("joint[@name='left_foot_fixed']"),
            _remove("link[@name='left_foot']"),
        ),
        "joint 'left_hip' is not in the URDF",
    ),
    "dangling_joint": (
        _remove("link[@name='left_foot']"),
        "refers to a missing link 'left_foot'",
    ),
    "left_hip_prismatic": (
        _set("joint[@name='left_hip']", "type", "prismatic"),
        "joint 'left_hip' has type 'prismatic'",
    ),
    "right_hip_axis_z": (
        _set("joint[@name='right_hip']/axis", "xyz", "0 0 1"),
        "joint 'right_hip' turns about axis [0.0, 0.0, 1.0] in the world frame",
    ),
    # The axis is -y in the joint's frame, but the frame is rolled by 90 degrees: world z.
    "right_hip_frame_rolled": (
        _set("joint[@name='right_hip']/origin", "rpy", "1.5707963267948966 0 0"),
        "joint 'right_hip' turns about axis [0.0, 0.0, -1.0] in the world frame (axis "
        "[0.0, -1.0, 0.0] in its own frame",
    ),
    "axes_of_both_signs": (
        _set("joint[@name='right_hip']/axis", "xyz", "0 1 0"),
        "joints 'right_hip' and 'left_hip' (a left/right pair of the description) turn about "
        "different axes in the world frame (+y and -y)",
    ),
    "axis_two_numbers": (
        _set("joint[@name='left_hip']/axis", "xyz", "0 -1"),
        "joint 'left_hip' has <axis xyz=\"0.0 -1.0\">; it must be three finite numbers",
    ),
    "negative_hip_mass": (
        _set("link[@name='hip']/inertial/mass", "value", "-15.0"),
        "link 'hip': <inertial> has mass -15.0; it must be finite and >= 0 kg",
    ),
    "nan_torso_mass": (
        _set("link[@name='torso']/inertial/mass", "value", "nan"),
        "link 'torso': <inertial> has mass nan",
    ),
    "joint_named_universe": (
        _set("joint[@name='hip_fixed']", "name", "universe"),
        "joint name 'universe' is reserved",
    ),
    "far_foot": (
        _set("joint[@name='left_foot_fixed']/origin", "xyz", "0 0 -1e200"),
        "joint 'left_foot_fixed' has an <origin> 1e+200 m away",
    ),
    "asymmetric_legs": (
        _set("link[@name='left_leg']/inertial/mass", "value", "6.0"),
        "are not mirror images",
    ),
    "shorter_left_leg": (
        _set("joint[@name='left_foot_fixed']/origin", "xyz", "0 0 -0.9"),
        "are not mirror images",
    ),
    "extra_revolute": (
        _set("joint[@name='hip_fixed']", "type", "revolute"),
        "are in no leg of the description",
    ),
    "two_roots": (
        _remove("joint[@name='hip_fixed']"),
        "one root link",
    ),
}


def test_edits_change_the_text(shipped_text):
    """Each edit really changes the file, and the unedited copy loads."""
    for edit, _ in BAD_URDFS.values():
        assert _edited(shipped_text, edit) != _edited(shipped_text, lambda root: None)
    ThreeLinkBiped.from_urdf(REPO_URDF)


@pytest.mark.parametrize("case", sorted(BAD_URDFS))
def test_bad_urdf_raises_model_error(tmp_path, shipped_text, case):
    edit, message = BAD_URDFS[case]
    path = tmp_path / f"{case}.urdf"
    path.write_text(_edited(shipped_text, edit), encoding="utf-8")
    with pytest.raises(ModelError) as info:
        ThreeLinkBiped.from_urdf(path)
    assert message in str(info.value)
    assert str(path) in str(info.value)  # the message names the file


@pytest.mark.parametrize("hips", [("right_hip",), ("right_hip", "left_hip")])
def test_joint_frames_yawed_by_pi_are_the_same_robot(tmp_path, shipped_text, biped, hips):
    """A hip frame yawed by pi with axis +y turns about the world's -y, as the shipped hips do:
    the same robot, to the last digit of its dynamics, with one hip so (joint-frame axes +y and
    -y mixed) or both."""
    edits = []
    for hip in hips:
        edits.append(_set(f"joint[@name='{hip}']/origin", "rpy", f"0 0 {math.pi!r}"))
        edits.append(_set(f"joint[@name='{hip}']/axis", "xyz", "0 1 0"))
    path = tmp_path / "yawed.urdf"
    path.write_text(_edited(shipped_text, _chain(*edits)), encoding="utf-8")
    robot = ThreeLinkBiped.from_urdf(path)
    assert robot.axis_sign == -1.0
    np.testing.assert_array_equal(robot.joint_axis_signs, [-1.0, -1.0, -1.0])
    np.testing.assert_allclose(
        robot.standing_configuration(0.25), biped.standing_configuration(0.25)
    )
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = np.array([0.0, 0.0, math.pi]) + rng.uniform(-0.4, 0.4, 3)
        dq = rng.uniform(-2, 2, 3)
        np.testing.assert_allclose(robot.mass_matrix(q), biped.mass_matrix(q), atol=1e-13)
        np.testing.assert_allclose(
            robot.nonlinear_effects(q, dq), biped.nonlinear_effects(q, dq), atol=1e-12
        )
        np.testing.assert_allclose(
            robot.swing_foot_position(q), biped.swing_foot_position(q), atol=1e-15
        )
        np.testing.assert_allclose(
            robot.impact_map(np.r_[q, dq]).x_plus, biped.impact_map(np.r_[q, dq]).x_plus, atol=1e-12
        )


def test_floating_base_has_its_own_joint_name(biped, rabbit):
    for robot in (biped, rabbit):
        assert list(robot.model.names)[:2] == ["universe", "biped_pin/root"]


def test_missing_file(tmp_path):
    path = tmp_path / "nope.urdf"
    with pytest.raises(ModelError, match="not found"):
        ThreeLinkBiped.from_urdf(path)


def test_directory(tmp_path):
    with pytest.raises(ModelError, match="not a file"):
        ThreeLinkBiped.from_urdf(tmp_path)


def test_not_xml(tmp_path):
    path = tmp_path / "junk.urdf"
    path.write_text("this is not < xml at all", encoding="utf-8")
    with pytest.raises(ModelError, match="not a valid URDF XML"):
        ThreeLinkBiped(path)


def test_not_utf8(tmp_path):
    path = tmp_path / "binary.urdf"
    path.write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(ModelError, match="cannot read URDF file"):
        ThreeLinkBiped(path)


def test_xml_but_not_urdf(tmp_path):
    path = tmp_path / "page.urdf"
    path.write_text("<html><body><p>hello</p></body></html>", encoding="utf-8")
    with pytest.raises(ModelError, match="not a valid URDF XML"):
        ThreeLinkBiped(path)


def test_from_parameters_wants_parameters():
    with pytest.raises(ModelError, match="BipedParameters"):
        ThreeLinkBiped.from_parameters({"leg_mass": 5.0})


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"leg_mass": -1}, "leg_mass"),
        ({"leg_length": float("nan")}, "leg_length"),
        ({"hip_mass": 0.0}, "hip_mass"),
        ({"torso_length": float("inf")}, "torso_length"),
        ({"gravity": "lots"}, "gravity"),
    ],
)
def test_bad_parameters(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        BipedParameters(**kwargs)


def test_bad_gravity_for_model():
    with pytest.raises(ParameterError, match="gravity"):
        ThreeLinkBiped(gravity=-9.81)


# ------------------------------------------------------------------------------ bad states
Q = np.array([0.1, -0.2, 3.0])
DQ = np.array([-0.5, 0.3, 0.2])
U = np.array([1.0, -2.0])
# A pre-impact state: swing foot on the ground ahead of the stance foot (q2 = -2 q1).
X_MINUS = np.array([-0.2, 0.4, 3.0, -1.0, 2.0, 0.5])

BAD_VALUES = {
    "too_short": lambda good: good[:-1],
    "two_d": lambda good: good.reshape(1, -1),
    "column": lambda good: good.reshape(-1, 1),
    "nan": lambda good: np.where(np.arange(good.size) == 1, np.nan, good),
    "inf": lambda good: np.where(np.arange(good.size) == 0, np.inf, good),
    "minus_inf": lambda good: np.where(np.arange(good.size) == good.size - 1, -np.inf, good),
    "string": lambda good: "abc",
    "strings": lambda good: ["a"] * good.size,
    "none": lambda good: None,
}

# function name -> (arguments, names of the arguments in the error message)
CALLS = {
    "mass_matrix": ((Q,), ("q",)),
    "coriolis_matrix": ((Q, DQ), ("q", "dq")),
    "forward_dynamics": ((Q, DQ, U), ("q", "dq", "u")),
    "impact_map": ((X_MINUS,), ("x_minus",)),
}
STATE_CASES = [
    (func, position, bad)
    for func, (args, _) in CALLS.items()
    for position in range(len(args))
    for bad in BAD_VALUES
]


@pytest.mark.parametrize(("func", "position", "bad"), STATE_CASES)
def test_bad_state_raises_state_error(biped, func, position, bad):
    args, names = CALLS[func]
    args = list(args)
    args[position] = BAD_VALUES[bad](args[position])
    with pytest.raises(StateError) as info:
        getattr(biped, func)(*args)
    message = str(info.value)
    assert message.startswith(names[position] + " ")
    if bad in ("nan", "inf", "minus_inf"):
        assert "non-finite" in message
    elif bad in ("too_short", "two_d", "column"):
        assert "shape" in message
    assert isinstance(info.value, ValueError)


def test_numeric_strings_rejected(biped):
    with pytest.raises(StateError):
        biped.mass_matrix(["0.1", "-0.2", "3.0"])


@pytest.mark.parametrize("func", sorted(CALLS))
def test_good_state_accepted_as_list(biped, func):
    """The valid arguments of the bad-state test pass, as arrays and as plain lists."""
    args, _ = CALLS[func]
    a = getattr(biped, func)(*args)
    b = getattr(biped, func)(*[x.tolist() for x in args])
    if func == "impact_map":
        a, b = a.x_plus, b.x_plus
    np.testing.assert_array_equal(a, b)


NO_MUTATION_CALLS = [
    ("mass_matrix", (Q,)),
    ("coriolis_matrix", (Q, DQ)),
    ("gravity_vector", (Q,)),
    ("nonlinear_effects", (Q, DQ)),
    ("forward_dynamics", (Q, DQ, U)),
    ("kinetic_energy", (Q, DQ)),
    ("potential_energy", (Q,)),
    ("total_energy", (X_MINUS,)),
    ("hip_position", (Q,)),
    ("torso_position", (Q,)),
    ("swing_foot_position", (Q,)),
    ("swing_foot_jacobian", (Q,)),
    ("swing_foot_velocity", (Q, DQ)),
    ("com_position", (Q,)),
    ("impact_map", (X_MINUS,)),
]


@pytest.mark.parametrize(("func", "args"), NO_MUTATION_CALLS, ids=[c[0] for c in NO_MUTATION_CALLS])
def test_inputs_not_mutated_and_outputs_not_aliased(biped, func, args):
    inputs = [np.array(a) for a in args]
    saved = [a.copy() for a in inputs]
    first = getattr(biped, func)(*inputs)
    for a, s in zip(inputs, saved, strict=True):
        np.testing.assert_array_equal(a, s)
    if func == "impact_map":
        first = first.x_plus
        assert np.shares_memory(first, inputs[0]) is False
    first_copy = np.array(first, copy=True)
    # A call at another state must not overwrite an earlier result (no views on Pinocchio data).
    other = [a + 0.05 for a in inputs]
    second = getattr(biped, func)(*other)
    np.testing.assert_array_equal(first, first_copy)
    if func != "impact_map":
        assert not np.array_equal(np.asarray(second), first_copy)


def test_impact_result_does_not_alias_input(biped):
    x = X_MINUS.copy()
    result = biped.impact_map(x)
    np.testing.assert_array_equal(result.x_minus, X_MINUS)
    x[0] = 5.0
    assert result.x_minus[0] == X_MINUS[0]


# ------------------------------------------------------------------------ exception hierarchy
def test_exception_hierarchy():
    for cls in (ModelError, ParameterError, StateError, biped_pin.GaitError):
        assert issubclass(cls, BipedError)
    for cls in (ParameterError, StateError, biped_pin.GaitError):
        assert issubclass(cls, ValueError)
    assert issubclass(BipedError, Exception)


def test_every_package_exception_derives_from_biped_error():
    found = []
    for info in pkgutil.walk_packages(biped_pin.__path__, biped_pin.__name__ + "."):
        if info.name.endswith(".__main__"):
            continue  # importing it runs the command line
        module = importlib.import_module(info.name)
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if issubclass(obj, BaseException) and obj.__module__.startswith("biped_pin"):
                found.append(obj)
                if issubclass(obj, Warning):  # warnings have their own base
                    assert issubclass(obj, biped_pin.BipedWarning), obj
                    continue
                assert issubclass(obj, BipedError), obj
    assert {ModelError, ParameterError, StateError, biped_pin.GaitError} <= set(found)


def _with_fixed_chain(count: int) -> str:
    """The shipped 3-link URDF with a chain of ``count`` massless fixed links on its torso."""
    xml = biped_pin.shipped_robot_files("three_link")[0].read_text(encoding="utf-8")
    root = ET.fromstring(xml)
    torso = next(link.get("name") for link in root.iter("link") if "torso" in link.get("name", ""))
    parent = torso
    for i in range(count):
        ET.SubElement(root, "link", name=f"extra_{i}")
        joint = ET.SubElement(root, "joint", name=f"extra_joint_{i}", type="fixed")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=f"extra_{i}")
        parent = f"extra_{i}"
    return ET.tostring(root, encoding="unicode")


@pytest.mark.parametrize("count", [MAX_URDF_LINKS, 5_000])
def test_a_urdf_with_more_links_than_a_biped_holds_is_refused_before_pinocchio(
    tmp_path, count, monkeypatch
):
    """The class: a URDF's size is bounded before any parser builds a model (5,000 fixed links
    ended the process inside Pinocchio's URDF parser, and loading grew quadratically)."""
    from biped_pin.robot import urdf as urdf_module

    path = tmp_path / "long.urdf"
    path.write_text(_with_fixed_chain(count), encoding="utf-8")

    def no_parse(*args, **kwargs):
        raise AssertionError("a URDF parser ran")

    monkeypatch.setattr(urdf_module, "read_robot", no_parse)
    monkeypatch.setattr(pin, "buildModelFromXML", no_parse)
    description = biped_pin.shipped_robot_files("three_link")[1]
    with pytest.raises(ModelError, match=f"at most {MAX_URDF_LINKS}"):
        biped_pin.load_robot(path, description)


def test_a_few_fixed_links_still_load():
    xml = _with_fixed_chain(10)
    info = parse_urdf(xml)
    assert len(info.links) >= 13
