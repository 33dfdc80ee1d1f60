"""The meshcat replay: physical legs keep their identity, the scene and the HTML export."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import biped_pin
from biped_pin.robot.writers import COLORS
from biped_pin.views.visualization import (
    close_visualizer,
    create_visualizer,
    export_side_by_side_html,
    export_walk_html,
    replay_frames,
)


@pytest.fixture(scope="module")
def walk(biped):
    gait = biped_pin.default_gait()
    controller = biped_pin.FeedbackLinearization(biped, gait)
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    return biped_pin.simulate(biped, controller, gait.state(gait.theta_plus, orbit.dtheta_plus), 4)


def true_points(biped, walk, t):
    """World hip, torso and both physical feet at time t, from the walk itself."""
    for step in walk.steps:
        if step.t[0] <= t <= step.t[-1]:
            q = np.array([np.interp(t, step.t, step.x[:, i]) for i in range(3)])
            base = np.array([step.stance_foot_x, 0.0])
            stance, swing = base, base + biped.swing_foot_position(q)
            feet = (stance, swing) if step.index % 2 == 0 else (swing, stance)
            return base + biped.hip_position(q), base + biped.torso_position(q), feet
    raise AssertionError(t)


def displayed_points(biped, configuration):
    """Hip, torso and the two physical legs' feet of a displayed floating configuration."""
    model, data = biped.model, biped.data
    pin.framesForwardKinematics(model, data, configuration)

    def at(name):
        return data.oMf[model.getFrameId(name)].translation[[0, 2]].copy()

    return at("torso"), at("biped_pin/torso"), at("right_foot"), at("left_foot")


def test_displayed_pose_is_the_physical_pose_with_fixed_legs(biped, walk):
    frames = replay_frames(biped, walk, fps=30)
    assert frames.configurations.shape == (len(frames.t), biped.model.nq)
    for k in range(0, len(frames.t), 3):
        hip, torso, right, left = displayed_points(biped, frames.configurations[k])
        hip_ref, torso_ref, (foot_a, foot_b) = true_points(biped, walk, frames.t[k])
        np.testing.assert_allclose(hip, hip_ref, atol=1e-12)
        np.testing.assert_allclose(torso, torso_ref, atol=1e-12)
        # The right leg (blue in the URDF) is always the first physical leg ...
        np.testing.assert_allclose(right, foot_a, atol=1e-12)
        # ... and the left leg (orange) always the other physical leg.
        np.testing.assert_allclose(left, foot_b, atol=1e-12)


def test_parity_and_footprints(biped, walk):
    frames = replay_frames(biped, walk, fps=20)
    # A frame shows the first step that has not ended by its time (a touchdown ends its step).
    steps_of_frames = np.array(
        [next(s.index for s in walk.steps if t <= s.t[-1] + 1e-9) for t in frames.t]
    )
    np.testing.assert_array_equal(frames.step, steps_of_frames)
    np.testing.assert_array_equal(frames.first_leg_stance, steps_of_frames % 2 == 0)
    xs = [x for x, _ in frames.footprints]
    legs = [leg for _, leg in frames.footprints]
    np.testing.assert_allclose(np.diff(xs), [s.step_length for s in walk.steps], atol=1e-12)
    assert legs == [k % 2 for k in range(len(walk.steps) + 1)]
    # The feet never jump between frames (no teleporting leg at a step change).
    feet = np.array([displayed_points(biped, c)[2] for c in frames.configurations])
    assert np.abs(np.diff(feet[:, 0])).max() < 0.1  # m per frame, far above walking speed / fps
    assert np.all(np.diff(frames.t) > 0)


def test_visualizer_loads_the_urdf_geometry_and_colours(biped):
    viz = create_visualizer(biped)
    try:
        names = [g.name for g in viz.visual_model.geometryObjects]
        kinds = {type(g.geometry).__name__ for g in viz.visual_model.geometryObjects}
        assert {"Cylinder", "Sphere"} <= kinds
        # Pinocchio names visuals <link>_<k>: each leg and the torso has a coloured cylinder.
        for link, colour in (
            ("right_leg", "stance_leg"),
            ("left_leg", "swing_leg"),
            ("torso", "torso"),
        ):
            rods = [
                g
                for g in viz.visual_model.geometryObjects
                if g.name.startswith(f"{link}_") and type(g.geometry).__name__ == "Cylinder"
            ]
            assert len(rods) == 1, link
            np.testing.assert_allclose(rods[0].meshColor, COLORS[colour], atol=1e-6)
        assert viz.visual_model.ngeoms == len(names) >= 8
        assert isinstance(viz.visual_data, pin.GeometryData)
    finally:
        close_visualizer(viz)
    assert viz.biped_pin_server.poll() is not None  # the server is gone


def test_html_export(biped, walk, tmp_path):
    path = export_walk_html(biped, walk, tmp_path / "walk.html")
    html = path.read_text(encoding="utf-8")
    assert len(html) > 100_000 and "<html" in html.lower()
    assert "set_animation" in html  # the animation travels inside the page
    assert "http://" not in html.split("<script", 1)[0]  # no server or CDN needed to load it
    assert [p.name for p in tmp_path.iterdir()] == ["walk.html"]  # nothing half-written left


def test_html_export_to_a_missing_folder_raises(biped, walk, tmp_path):
    with pytest.raises(biped_pin.BipedError, match="does not exist"):
        export_walk_html(biped, walk, tmp_path / "nope" / "walk.html")


def test_bad_fps_raises(biped, walk):
    with pytest.raises(biped_pin.ParameterError):
        replay_frames(biped, walk, fps=0)


def test_the_same_walk_exports_the_same_bytes(biped, walk, tmp_path):
    a = export_walk_html(biped, walk, tmp_path / "a.html").read_bytes()
    b = export_walk_html(biped, walk, tmp_path / "b.html").read_bytes()
    assert a == b


@pytest.fixture(scope="module")
def replay(biped, walk, tmp_path_factory):
    """One replay page (the side-by-side tests put it in two panes)."""
    return export_walk_html(biped, walk, tmp_path_factory.mktemp("replay") / "walk.html")


def test_side_by_side_page_holds_both_scenes_once_each_and_one_viewer_script(replay, tmp_path):
    import json
    import re

    single = replay.read_text(encoding="utf-8")
    path = export_side_by_side_html(
        [("left <a>", replay), ("right", replay)], tmp_path / "b.html", "T"
    )
    page = path.read_text(encoding="utf-8")
    viewer_script = "For license information please see main.min.js"  # meshcat's bundle opens so
    assert single.count(viewer_script) == 1 and page.count(viewer_script) == 1
    commands = single.count('fetch("data:')
    assert commands > 0 and page.count('fetch("data:') == 2 * commands  # each scene, whole
    assert page.count('class="pane"') == 2 and "left &lt;a&gt;" in page  # labels escaped
    assert page.count('id="biped-pin-controls"') == 1  # one set of controls, one clock
    assert "<iframe" not in page and "http://" not in page.split("<script", 1)[0]
    assert f'href="../{replay.parent.name}/walk.html"' in page  # each replay's own page
    walks = json.loads(re.search(r'id="biped-pin-walks">(.*?)</script>', page).group(1))
    data = json.loads(re.search(r'id="biped-pin-walk">(.*?)</script>', single).group(1))
    assert walks == [data, data]
    again = export_side_by_side_html(
        [("left <a>", replay), ("right", replay)], tmp_path / "c.html", "T"
    )
    assert again.read_bytes() == path.read_bytes()  # the same replays, the same bytes


def test_side_by_side_refuses_what_is_not_a_replay(replay, tmp_path):
    other = tmp_path / "other.html"
    other.write_text("<html><body>not a replay</body></html>", encoding="utf-8")
    with pytest.raises(biped_pin.BipedError, match="not a walk replay"):
        export_side_by_side_html([("a", replay), ("b", other)], tmp_path / "x.html", "T")
    with pytest.raises(biped_pin.BipedError, match="cannot read"):
        export_side_by_side_html([("a", tmp_path / "missing.html")], tmp_path / "x.html", "T")
    with pytest.raises(biped_pin.ParameterError):
        export_side_by_side_html([], tmp_path / "x.html", "T")
    with pytest.raises(biped_pin.BipedError, match="does not exist"):
        export_side_by_side_html([("a", replay)], tmp_path / "nope" / "x.html", "T")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.html"]  # nothing written


def test_frames_keep_the_walks_clock_and_show_every_touchdown(biped, walk):
    """One uniform grid over the whole walk (no frames lost at a step's end) plus each touchdown:
    the replay lasts as long as the walk and every touchdown is a frame of its own."""
    fps = 30
    frames = replay_frames(biped, walk, fps=fps)
    t0, t_end = walk.steps[0].t[0], walk.steps[-1].t[-1]
    assert frames.t[0] == t0 and frames.t[-1] == pytest.approx(t_end, abs=1e-12)
    grid = t0 + np.arange(int(np.floor((t_end - t0) * fps)) + 1) / fps
    ends = np.array([s.t[-1] for s in walk.steps])
    for t in np.concatenate([grid, ends]):
        assert np.abs(frames.t - t).min() < 1e-9  # every grid point and every step end is a frame
    assert np.diff(frames.t).max() <= 1 / fps + 1e-12
    np.testing.assert_allclose(frames.step_ends, ends)
    # At each touchdown frame both feet are on the ground (the pose at the touchdown itself).
    for end in ends:
        k = int(np.argmin(np.abs(frames.t - end)))
        _, _, right, left = displayed_points(biped, frames.configurations[k])
        assert abs(right[1]) < 1e-9 and abs(left[1]) < 1e-9
        assert frames.step[k] == walk.steps[int(np.searchsorted(ends, end))].index


def test_a_walk_recorded_at_touchdowns_only_cannot_be_replayed(biped):
    gait = biped_pin.default_gait()
    controller = biped_pin.FeedbackLinearization(biped, gait)
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    opts = biped_pin.SimulationOptions(record="touchdowns")
    short = biped_pin.simulate(
        biped, controller, gait.state(gait.theta_plus, orbit.dtheta_plus), 2, options=opts
    )
    with pytest.raises(biped_pin.ParameterError, match="record='full'"):
        replay_frames(biped, short)


def test_the_page_has_a_title_and_a_heads_up_display(biped, walk, tmp_path):
    import json
    import re

    html = export_walk_html(biped, walk, tmp_path / "walk.html").read_text(encoding="utf-8")
    title = re.search(r"<title>(.*?)</title>", html).group(1)
    assert title == f"biped-pin: {biped.model.name} walk, {len(walk.steps)} steps, completed"
    assert 'id="biped-pin-hud"' in html
    for control in ("play", "restart", "loop", "speed"):
        assert f'class="{control}"' in html
    blob = re.search(r'<script type="application/json" id="biped-pin-walk">(.*?)</script>', html)
    data = json.loads(blob.group(1))
    t0 = walk.steps[0].t[0]
    np.testing.assert_allclose(data["ends"], [s.t[-1] - t0 for s in walk.steps], atol=1e-12)
    assert data["duration"] == pytest.approx(walk.steps[-1].t[-1] - t0, abs=1e-12)
    assert data["completed"] is True and walk.message in data["outcome"]
    # The HUD comes after meshcat's viewer script (it uses the viewer object).
    assert html.index("new MeshCat.Viewer") < html.index('id="biped-pin-hud"')


def test_the_leg_masses_are_not_drawn_like_joints(biped):
    """A point mass on a leg is a block, joints (the hip here, RABBIT's knees) are balls."""
    viz = create_visualizer(biped)
    try:
        kinds = {g.name: type(g.geometry).__name__ for g in viz.visual_model.geometryObjects}
    finally:
        close_visualizer(viz)
    masses = {name: kind for name, kind in kinds.items() if name.endswith("_1") and "leg" in name}
    assert masses and set(masses.values()) == {"Box"}, kinds


# ---------------------------------------------------- pages embed only the URDF's own meshes
#: A valid one-triangle mesh: it stands for any file elsewhere on the machine (a page that read
#: it would carry its bytes).
SECRET = (
    b"solid secret\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 0.01 0 0\n"
    b"  vertex 0 0.01 0\n endloop\nendfacet\nendsolid secret\n"
)


def _robot_with_mesh(tmp_path, filename: str):
    """The shipped 3-link robot, copied into its own folder, its torso drawn by a mesh."""
    import xml.etree.ElementTree as ET

    urdf, toml = biped_pin.shipped_robot_files("three_link")
    folder = tmp_path / "robot"
    folder.mkdir()
    root = ET.fromstring(urdf.read_text(encoding="utf-8"))
    link = next(link for link in root.iter("link") if link.find("visual") is not None)
    geometry = link.find("visual").find("geometry")
    for child in list(geometry):
        geometry.remove(child)
    ET.SubElement(geometry, "mesh", filename=filename)
    path = folder / "robot.urdf"
    path.write_text(ET.tostring(root, encoding="unicode"), encoding="utf-8")
    return biped_pin.load_robot(path, toml)


@pytest.mark.parametrize(
    "name",
    ["{outside}", "file://{outside}", "../outside/secret.stl", "package://pkg/secret.stl"],
    ids=["absolute", "file-url", "dot-dot", "package"],
)
def test_a_mesh_outside_the_urdfs_folder_is_refused_and_never_embedded(tmp_path, name):
    """The class: a replay page (info --html, walk.html) of a URDF whose mesh lies outside the
    URDF's folder is refused; the file's bytes appear in no page."""
    from biped_pin.views.visualization import VisualizationError, export_pose_html

    outside = tmp_path / "outside" / "secret.stl"
    outside.parent.mkdir()
    outside.write_bytes(SECRET)
    biped = _robot_with_mesh(tmp_path, name.replace("{outside}", str(outside)))
    page = tmp_path / "pose.html"
    with pytest.raises(VisualizationError, match="mesh"):
        export_pose_html(biped, biped.standing_configuration(0.2), page)
    assert not page.exists()
    gait = biped_pin.shipped_gait("three_link")
    controller = biped_pin.FeedbackLinearization(biped, gait)
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    walk = biped_pin.simulate(biped, controller, gait.state(gait.theta_plus, orbit.dtheta_plus), 1)
    with pytest.raises(VisualizationError, match="mesh"):
        export_walk_html(biped, walk, tmp_path / "walk.html")
    assert not (tmp_path / "walk.html").exists()


def test_a_mesh_inside_the_urdfs_folder_is_taken(tmp_path):
    from biped_pin.robot.urdf import mesh_files

    biped = _robot_with_mesh(tmp_path, "meshes/torso.stl")
    folder = tmp_path / "robot"
    assert mesh_files(biped.urdf_xml, folder) == [(folder / "meshes" / "torso.stl").resolve()]
