"""Gait files: JSON round trip, the shipped default gait, and every malformed file."""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import stat
from pathlib import Path

import numpy as np
import pytest

import biped_pin
from biped_pin import BezierGait, BipedParameters, GaitError, ZeroDynamics, save_gait
from biped_pin.hzd import gait_io

REQUIRED_FIELDS = (
    "format",
    "format_version",
    "convention",
    "joint_order",
    "bezier_order",
    "coefficient_layout",
    "phase",
    "alpha",
    "model",
    "orbit",
)
R = [[1, 1, 0], [0, -1, 0], [0, -1, 1]]


def figures_equal(a: dict, b: dict, tol: float = 0.0) -> None:
    """Assert two orbit-figure dicts are equal: same keys, NaN equal to NaN, floats within tol.

    A file stores the NaN figures of a gait without an orbit as null (None).
    """
    assert set(a) == set(b)

    def nan(v):
        if isinstance(v, list):
            return [math.nan if x is None else x for x in v]
        return math.nan if v is None else v

    for key in a:
        va, vb = nan(a[key]), nan(b[key])
        if isinstance(va, (bool, str)):
            assert va == vb, key
        elif isinstance(va, list):
            np.testing.assert_allclose(va, vb, rtol=0, atol=tol, err_msg=key)
        elif math.isnan(va):
            assert math.isnan(vb), key
        else:
            assert abs(va - vb) <= tol, (key, va, vb)


def strict_json(text: str):
    """Parse RFC 8259 JSON: the NaN / Infinity tokens Python accepts are errors."""

    def reject(token):
        raise ValueError(f"{token} is not JSON")

    return json.loads(text, parse_constant=reject)


def invariant_gait(biped, order: int, seed: int) -> BezierGait:
    rng = np.random.default_rng(seed)
    q1m = rng.uniform(-0.3, -0.18)
    last = np.array([-2 * q1m, math.pi + rng.uniform(-0.1, 0.1)])
    first = np.array([2 * q1m, last[1] + 2 * q1m])
    interior = np.column_stack([first + k / order * (last - first) for k in range(2, order)])
    return BezierGait.impact_invariant(
        biped, q1m, interior + rng.normal(0, 0.03, interior.shape), last
    )


def backward_leaning_gait(biped) -> BezierGait:
    """Impact invariant, but the torso leans back 0.3 rad: no periodic orbit (NaN figures)."""
    q1m = -0.2
    last = np.array([0.4, math.pi + 0.3])
    first = np.array([-0.4, last[1] - 0.4])
    interior = np.column_stack([first + k / 4 * (last - first) for k in (2, 3)])
    return BezierGait.impact_invariant(biped, q1m, interior, last)


@pytest.fixture(scope="module")
def good_doc(biped, tmp_path_factory) -> dict:
    """A parsed gait file written by save_gait (the default gait)."""
    path = tmp_path_factory.mktemp("good") / "gait.json"
    biped_pin.save_gait(path, biped_pin.default_gait(), biped)
    return json.loads(path.read_text(encoding="utf-8"))


# ------------------------------------------------------------------------------ round trip
@pytest.mark.parametrize(
    "make",
    [
        lambda b: biped_pin.default_gait(),
        lambda b: invariant_gait(b, 3, 1),
        lambda b: invariant_gait(b, 4, 0),
        backward_leaning_gait,  # no periodic orbit: NaN figures in the file
        lambda b: invariant_gait(b, 6, 2),
        lambda b: BezierGait.from_seed_vector(),
    ],
    ids=["default", "M3", "M4", "no-orbit", "M6", "seed"],
)
def test_round_trip(biped, tmp_path, make):
    gait = make(biped).with_metadata(note="round trip", values=np.arange(3), scale=np.float64(2))
    path = tmp_path / "gait.json"
    returned = biped_pin.save_gait(path, gait, biped)
    assert returned == path
    loaded = biped_pin.load_gait(path)
    assert isinstance(loaded, BezierGait)
    np.testing.assert_array_equal(loaded.alpha, gait.alpha)  # exact: JSON floats round-trip
    assert loaded.theta_plus == gait.theta_plus
    assert loaded.theta_minus == gait.theta_minus
    params = loaded.metadata["model"]["parameters"]
    assert isinstance(params, BipedParameters)
    assert params == biped.params
    assert loaded.metadata["model"]["name"] == biped.description.name
    recomputed = ZeroDynamics(biped, gait).periodic_orbit().figures()
    figures_equal(loaded.metadata["orbit"], recomputed)
    assert loaded.metadata["note"] == "round trip"
    assert loaded.metadata["values"] == [0, 1, 2]
    assert loaded.metadata["scale"] == 2.0
    # A second save of the loaded gait writes the same document.
    again = tmp_path / "again.json"
    save_gait(again, loaded, biped)
    first, second = json.loads(path.read_text()), json.loads(again.read_text())
    figures_equal(first.pop("orbit"), second.pop("orbit"))
    assert first == second


def test_file_is_self_describing_json(biped, tmp_path):
    gait = invariant_gait(biped, 5, 3)
    path = tmp_path / "g.json"
    save_gait(path, gait, biped)
    doc = strict_json(path.read_text(encoding="utf-8"))
    assert set(REQUIRED_FIELDS) <= set(doc)
    assert doc["format"] == "biped-pin gait"
    assert doc["format_version"] == 2
    assert doc["joint_order"] == ["q1", "q2", "q3"]
    assert doc["outputs"] == ["q2", "q3"]
    assert doc["bezier_order"] == 5
    assert "row i for outputs[i]" in doc["coefficient_layout"]
    assert doc["model"]["relabel"] == R
    assert doc["convention"]["outputs"] == "y = q[outputs] - h(s)"
    assert doc["phase"] == {
        "variable": "theta",
        "coefficients": {"q1": 1.0},
        "offset": 0.0,
        "theta_plus": gait.theta_plus,
        "theta_minus": gait.theta_minus,
    }
    # The robot is recorded: its URDF's digest and its description.
    assert doc["model"]["urdf_sha256"] == hashlib.sha256(biped.urdf_xml.encode()).hexdigest()
    assert biped_pin.RobotDescription.from_dict(doc["model"]["description"]) == biped.description
    assert doc["alpha"] == gait.alpha.tolist()
    assert np.shape(doc["alpha"]) == (2, 6)
    assert doc["model"]["parameters"] == {
        "leg_mass": 5.0,
        "hip_mass": 15.0,
        "torso_mass": 10.0,
        "leg_length": 1.0,
        "torso_length": 0.5,
        "gravity": 9.81,
        "max_torque": 150.0,
    }
    assert set(doc["orbit"]) >= {"dtheta_minus", "period", "step_length", "speed", "slope"}


def test_file_without_orbit_is_strict_json(biped, tmp_path):
    gait = backward_leaning_gait(biped)
    assert not ZeroDynamics(biped, gait).periodic_orbit().exists
    path = tmp_path / "g.json"
    biped_pin.save_gait(path, gait, biped)
    strict_json(path.read_text(encoding="utf-8"))


def test_save_method_equals_save_gait(biped, tmp_path):
    gait = invariant_gait(biped, 4, 5)
    save_gait(tmp_path / "a.json", gait, biped)
    biped_pin.save_gait(tmp_path / "b.json", gait, biped)
    assert (tmp_path / "a.json").read_text() == (tmp_path / "b.json").read_text()


def test_gait_document_and_from_document(biped):
    gait = biped_pin.default_gait()
    doc = gait_io.gait_document(gait, biped)
    back = gait_io.gait_from_document(json.loads(json.dumps(doc)))
    np.testing.assert_array_equal(back.alpha, gait.alpha)
    assert (back.theta_plus, back.theta_minus) == (gait.theta_plus, gait.theta_minus)
    with pytest.raises(GaitError, match="my document: the top level"):
        gait_io.gait_from_document([doc], where="my document")


def test_saved_file_mode_follows_umask(biped, tmp_path):
    path = tmp_path / "g.json"
    biped_pin.save_gait(path, biped_pin.default_gait(), biped)
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask


# -------------------------------------------------------------------------- default gait
def test_default_gait(biped):
    path = biped_pin.default_gait_path()
    assert path.is_file()
    assert path.name == "default_gait.json"
    gait = biped_pin.default_gait()
    np.testing.assert_array_equal(gait.alpha, biped_pin.load_gait(path).alpha)
    assert biped_pin.impact_invariance_residual(biped, gait).max_abs < 1e-9
    orbit = ZeroDynamics(biped, gait).periodic_orbit()
    assert orbit.exists
    assert orbit.stable
    assert abs(orbit.slope) < 1.0
    assert orbit.dtheta_minus < 0.0
    stored = json.loads(path.read_text(encoding="utf-8"))["orbit"]
    assert gait.metadata["orbit"] == stored
    figures_equal(orbit.figures(), stored, tol=1e-9)
    assert gait.metadata["model"]["parameters"] == biped.params


# ------------------------------------------------------------------------- malformed files
def _set(path: tuple, value):
    def edit(doc):
        target = doc
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return edit


def _delete(path: tuple):
    def edit(doc):
        target = doc
        for key in path[:-1]:
            target = target[key]
        del target[path[-1]]

    return edit


def _alpha_entry(value):
    def edit(doc):
        doc["alpha"][1][2] = value

    return edit


def _equal_q1(doc):
    doc["phase"]["theta_plus"] = doc["phase"]["theta_minus"]


def _reverse_joints(doc):
    doc["joint_order"] = doc["joint_order"][:2] + doc["joint_order"][:1]  # a duplicate name


def _drop_alpha_column(doc):
    doc["alpha"] = [row[:-1] for row in doc["alpha"]]


def _ragged_alpha(doc):
    doc["alpha"][0] = doc["alpha"][0][:-1]


MALFORMED = {
    "wrong-format": (_set(("format",), "other gait"), ["'format'"]),
    "format-version-4": (_set(("format_version",), 4), ["format_version", "not supported"]),
    "format-version-3": (_set(("format_version",), 3), ["format_version", "load_hybrid_gait"]),
    "format-version-string": (_set(("format_version",), "1"), ["'format_version'", "int"]),
    "format-version-bool": (_set(("format_version",), True), ["'format_version'"]),
    "format-version-float": (_set(("format_version",), 1.0), ["'format_version'"]),
    "convention-not-object": (_set(("convention",), "CONVENTIONS.md"), ["'convention'"]),
    "convention-phase": (
        _set(("convention", "phase"), "s = (q1 - theta_minus) / (theta_plus - theta_minus)"),
        ["convention", "'phase'"],
    ),
    "urdf-digest-missing": (_delete(("model", "urdf_sha256")), ["'urdf_sha256'", "missing"]),
    "description-not-object": (_set(("model", "description"), "rabbit"), ["'description'"]),
    "outputs-unknown": (_set(("outputs",), ["q2", "q9"]), ["outputs"]),
    "phase-coefficient-unknown": (
        _set(("phase", "coefficients"), {"q7": 1.0}),
        ["unknown coordinates", "q7"],
    ),
    "bezier-order-1000": (_set(("bezier_order",), 1000), ["'bezier_order'", "up to"]),
    "joint-order-reversed": (_reverse_joints, ["'joint_order'"]),
    "layout-changed": (_set(("coefficient_layout",), "alpha[k][i]"), ["'coefficient_layout'"]),
    "bezier-order-2": (_set(("bezier_order",), 2), ["'bezier_order'", ">= 3"]),
    "bezier-order-string": (_set(("bezier_order",), "4"), ["'bezier_order'"]),
    "bezier-order-vs-alpha": (_drop_alpha_column, ["'alpha'", "bezier_order 4", "(2, 5)"]),
    "bezier-order-5": (_set(("bezier_order",), 5), ["'alpha'", "bezier_order 5"]),
    "alpha-null": (_alpha_entry(None), ["'alpha'"]),
    "alpha-string": (_alpha_entry("three"), ["'alpha'"]),
    "alpha-list-entry": (_alpha_entry([1.0, 2.0]), ["'alpha'"]),
    "alpha-ragged": (_ragged_alpha, ["'alpha'"]),
    "alpha-not-list": (_set(("alpha",), {"q2": [1, 2]}), ["'alpha'"]),
    "alpha-nan": (_alpha_entry(math.nan), ["'alpha'", "non-finite"]),
    "alpha-infinity": (_alpha_entry(math.inf), ["'alpha'", "non-finite"]),
    "phase-not-object": (_set(("phase",), [0.2, -0.2]), ["'phase'"]),
    "phase-variable": (_set(("phase", "variable"), "s"), ["phase", "'variable'"]),
    "phase-missing-q1-minus": (
        _delete(("phase", "theta_minus")),
        ["phase", "'theta_minus'", "missing"],
    ),
    "phase-q1-plus-string": (_set(("phase", "theta_plus"), "0.2"), ["'theta_plus'"]),
    "phase-q1-plus-nan": (_set(("phase", "theta_plus"), math.nan), ["'theta_plus'", "finite"]),
    "phase-equal": (_equal_q1, ["theta_plus", "theta_minus", "differ"]),
    "model-not-object": (_set(("model",), "three_link_biped"), ["'model'"]),
    "model-missing-name": (_delete(("model", "name")), ["model", "'name'"]),
    "model-parameters-list": (_set(("model", "parameters"), [5, 15]), ["'parameters'"]),
    "negative-mass": (
        _set(("model", "parameters", "leg_mass"), -5.0),
        ["'parameters'", "leg_mass"],
    ),
    "unknown-parameter": (
        _set(("model", "parameters", "wheel_count"), 2),
        ["'parameters'", "wheel_count"],
    ),
    "orbit-not-object": (_set(("orbit",), [1, 2]), ["'orbit'"]),
    "orbit-missing-slope": (_delete(("orbit", "slope")), ["orbit", "'slope'"]),
    "orbit-slope-string": (_set(("orbit", "slope"), "0.8"), ["orbit", "'slope'"]),
    "orbit-period-bool": (_set(("orbit", "period"), True), ["orbit", "'period'"]),
    "metadata-list": (_set(("metadata",), ["a", "b"]), ["'metadata'", "object"]),
    "metadata-string": (_set(("metadata",), "notes"), ["'metadata'"]),
}
for _field in REQUIRED_FIELDS:
    MALFORMED[f"missing-{_field}"] = (_delete((_field,)), [f"'{_field}'", "missing"])


def _write(tmp_path, doc) -> os.PathLike:
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc, indent=1, allow_nan=True), encoding="utf-8")
    return path


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_file(good_doc, tmp_path, case):
    edit, fragments = MALFORMED[case]
    doc = copy.deepcopy(good_doc)
    edit(doc)
    assert json.dumps(doc, sort_keys=True) != json.dumps(good_doc, sort_keys=True)
    path = _write(tmp_path, doc)
    with pytest.raises(GaitError) as info:
        biped_pin.load_gait(path)
    message = str(info.value)
    assert str(path) in message  # the file is named ...
    for fragment in fragments:  # ... and so is the field
        assert fragment in message


def test_nan_is_written_as_json_token(good_doc, tmp_path):
    doc = copy.deepcopy(good_doc)
    doc["alpha"][0][1] = math.nan
    path = _write(tmp_path, doc)
    assert "NaN" in path.read_text()
    with pytest.raises(GaitError, match="'alpha' has non-finite"):
        biped_pin.load_gait(path)


def test_good_document_loads(good_doc, tmp_path):
    """The malformed cases start from a document that is itself valid."""
    gait = biped_pin.load_gait(_write(tmp_path, copy.deepcopy(good_doc)))
    np.testing.assert_array_equal(gait.alpha, biped_pin.default_gait().alpha)
    doc = copy.deepcopy(good_doc)
    del doc["metadata"]  # optional
    doc["model"]["parameters"] = None  # allowed: unknown model parameters
    gait = biped_pin.load_gait(_write(tmp_path, doc))
    assert gait.metadata["model"]["parameters"] is None


@pytest.mark.parametrize("entry", ["3.1", True], ids=["numeric-string", "bool"])
def test_alpha_numeric_string_or_bool_rejected(good_doc, tmp_path, entry):
    doc = copy.deepcopy(good_doc)
    doc["alpha"][1][2] = entry
    with pytest.raises(GaitError, match="'alpha'"):
        biped_pin.load_gait(_write(tmp_path, doc))


def test_missing_file(tmp_path):
    with pytest.raises(GaitError, match="not found"):
        biped_pin.load_gait(tmp_path / "nothing.json")
    with pytest.raises(GaitError, match="not found"):
        biped_pin.load_gait(tmp_path)  # a folder is not a gait file


def test_not_json(tmp_path):
    path = tmp_path / "g.json"
    path.write_text('{"format": "biped-pin gait",', encoding="utf-8")
    with pytest.raises(GaitError, match="not valid JSON"):
        biped_pin.load_gait(path)


def test_not_utf8(tmp_path):
    path = tmp_path / "g.json"
    path.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(GaitError, match=r"g\.json"):
        biped_pin.load_gait(path)


@pytest.mark.parametrize("top", [[], [1, 2], "gait", 4, None])
def test_top_level_not_object(tmp_path, top):
    path = _write(tmp_path, top)
    with pytest.raises(GaitError, match="top level must be a JSON object"):
        biped_pin.load_gait(path)


# -------------------------------------------------------------------------------- saving
def test_save_into_missing_folder(biped, tmp_path):
    dest = tmp_path / "no" / "such" / "gait.json"
    with pytest.raises(GaitError, match="does not exist"):
        biped_pin.save_gait(dest, biped_pin.default_gait(), biped)
    assert list(tmp_path.iterdir()) == []


def test_save_leaves_no_temporary_file(biped, tmp_path):
    gait = biped_pin.default_gait()
    biped_pin.save_gait(tmp_path / "g.json", gait, biped)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json"]
    biped_pin.save_gait(tmp_path / "g.json", BezierGait.from_seed_vector(), biped)  # overwrite
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json"]
    assert biped_pin.load_gait(tmp_path / "g.json").theta_minus == -0.2819


def test_failed_write_leaves_nothing_and_keeps_old_file(biped, tmp_path, monkeypatch):
    dest = tmp_path / "g.json"
    biped_pin.save_gait(dest, biped_pin.default_gait(), biped)
    before = dest.read_text()

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(gait_io.os, "replace", broken_replace)
    with pytest.raises(GaitError, match="disk full"):
        biped_pin.save_gait(dest, BezierGait.from_seed_vector(), biped)
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.json"]
    assert dest.read_text() == before


def test_save_onto_a_folder(biped, tmp_path):
    (tmp_path / "taken").mkdir()
    with pytest.raises(GaitError, match="cannot write"):
        biped_pin.save_gait(tmp_path / "taken", biped_pin.default_gait(), biped)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]
    assert list((tmp_path / "taken").iterdir()) == []


def test_unserialisable_metadata(biped, tmp_path):
    gait = biped_pin.default_gait().with_metadata(bad=object())
    with pytest.raises(GaitError, match="cannot save gait"):
        biped_pin.save_gait(tmp_path / "g.json", gait, biped)
    assert list(tmp_path.iterdir()) == []


def test_save_without_a_model_uses_the_recorded_design_model(tmp_path):
    """save_gait(path, gait): the model comes from the gait's record, else the shipped robot."""
    heavy = biped_pin.BipedParameters(torso_mass=12.0)
    robot = biped_pin.ThreeLinkBiped.from_parameters(heavy)
    gait = biped_pin.BezierGait.impact_invariant(robot, -0.25, [[0.0, 0.3], [3.0, 3.1]], [0.5, 3.2])
    save_gait(tmp_path / "heavy.json", gait)
    loaded = biped_pin.load_gait(tmp_path / "heavy.json")
    assert loaded.designed_for == heavy
    expected = biped_pin.ZeroDynamics(robot, gait).periodic_orbit().figures()
    assert loaded.metadata["orbit"]["dtheta_minus"] == expected["dtheta_minus"]
    seed = biped_pin.BezierGait.from_seed_vector()  # no model recorded: the shipped robot
    save_gait(tmp_path / "seed.json", seed)
    assert biped_pin.load_gait(tmp_path / "seed.json").designed_for == biped_pin.BipedParameters()


def test_version_1_files_of_biped_pin_0_1_still_load(biped):
    """The 3-link gait files written by 0.1 (format version 1) read to the same gait."""
    old = biped_pin.load_gait(Path(__file__).parent / "data" / "default_gait_v1.json")
    new = biped_pin.default_gait()
    np.testing.assert_array_equal(old.alpha, new.alpha)
    assert (old.theta_plus, old.theta_minus) == (new.theta_plus, new.theta_minus)
    assert old.outputs == new.outputs
    assert gait_io.design_robot(old).params == biped.params


def test_robot_mismatch_names_what_differs(biped, rabbit):
    """A gait's recorded robot against another: the URDF digest differs (RABBIT's gait on the
    3-link robot and back); against its own robot nothing differs."""
    three_link_gait, rabbit_gait = biped_pin.default_gait(), biped_pin.rabbit_gait()
    assert biped_pin.robot_mismatch(three_link_gait, biped) is None
    assert biped_pin.robot_mismatch(rabbit_gait, rabbit) is None
    for gait, other in ((rabbit_gait, biped), (three_link_gait, rabbit)):
        reason = biped_pin.robot_mismatch(gait, other)
        assert reason is not None and "another URDF" in reason and "sha256" in reason


# ------------------------------------------------------------- files that cannot lie
SHIPPED_FILE = Path(biped_pin.__file__).parent / "data" / "default_gait.json"


def _edited(tmp_path, edit) -> Path:
    doc = json.loads(SHIPPED_FILE.read_text(encoding="utf-8"))
    edit(doc)
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


def test_an_edited_coefficient_is_found_by_recomputing_the_recorded_orbit(biped, tmp_path):
    """The class: what a gait file records (its orbit's rate, period, length, speed, slope)
    is recomputed on load against the robot; an edit anywhere that changes the gait is named."""

    def nudge(doc):
        doc["alpha"][0][2] += 0.01  # rad

    gait = biped_pin.load_gait(_edited(tmp_path, nudge))
    why = gait_io.robot_mismatch(gait, biped)
    assert why is not None and "recorded orbit" in why and "speed" in why
    assert gait_io.robot_mismatch(biped_pin.load_gait(SHIPPED_FILE), biped) is None


def test_a_forged_urdf_digest_does_not_let_a_gait_walk_on_another_robot(biped, tmp_path):
    """A 3-link gait whose digest was replaced by a heavier robot's: the digest and the
    description agree, the recomputed orbit does not."""
    heavy_urdf = tmp_path / "heavy.urdf"
    biped_pin.write_three_link_urdf(heavy_urdf, BipedParameters(leg_mass=6.0))
    toml = biped_pin.shipped_robot_files("three_link")[1]
    heavy = biped_pin.load_robot(heavy_urdf, toml)

    def forge(doc):
        doc["model"]["urdf_sha256"] = gait_io.urdf_digest(heavy)
        doc["model"]["parameters"] = None

    gait = biped_pin.load_gait(_edited(tmp_path, forge))
    why = gait_io.robot_mismatch(gait, heavy)
    assert why is not None and "recorded orbit" in why


def test_edited_model_parameters_are_found(biped, tmp_path):
    def heavier(doc):
        if doc["model"].get("parameters"):
            doc["model"]["parameters"]["leg_mass"] = 6.0

    path = _edited(tmp_path, heavier)
    gait = biped_pin.load_gait(path)
    robot = gait_io.design_robot(gait)  # the robot the file's parameters rebuild
    if robot is None:
        pytest.skip("the shipped file records no parameters")
    why = gait_io.robot_mismatch(gait, robot)
    # The rebuilt robot's URDF is not the one the file's digest names (or, were the digest
    # edited too, its orbit is not the recorded one).
    assert why is not None and ("another URDF" in why or "recorded orbit" in why)


@pytest.mark.parametrize(
    "garbage", [{"legs": "no"}, {"name": 3}, {}], ids=["legs", "name", "empty"]
)
def test_a_garbage_model_description_does_not_load(tmp_path, garbage):
    def spoil(doc):
        doc["model"]["description"] = garbage

    with pytest.raises(GaitError, match="model field 'description' is not a description"):
        biped_pin.load_gait(_edited(tmp_path, spoil))


def test_the_cli_refuses_an_edited_gait_file(capsys, tmp_path):
    from biped_pin.cli import main

    def nudge(doc):
        doc["alpha"][1][3] -= 0.02

    path = _edited(tmp_path, nudge)
    code = main(["walk", "--gait", str(path), "--no-figures", "--no-html", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "recorded orbit" in err and len(err.strip().splitlines()) == 1, err
