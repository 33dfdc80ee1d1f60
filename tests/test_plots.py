"""The matplotlib helpers draw the walk's own data, and save_walk_figures writes the PNG set."""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure

import biped_pin
from biped_pin.views import plots
from biped_pin.views.plots import FIGURES, LEG_COLORS, PlotError, save_walk_figures

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def walk(biped, gait, controller, orbit):
    return biped_pin.simulate(
        biped, controller, gait.state(gait.theta_plus, orbit.dtheta_plus), steps=4
    )


@pytest.fixture(scope="module")
def poincare(biped, controller):
    return biped_pin.poincare_analysis(biped, controller)


@pytest.fixture
def ax():
    return Figure().subplots()


def concat(walk, field):
    return (
        np.concatenate([s.t for s in walk.steps]),
        np.concatenate([getattr(s, field) for s in walk.steps]),
    )


def labelled(ax, label):
    lines = [line for line in ax.get_lines() if line.get_label() == label]
    assert len(lines) == 1, [line.get_label() for line in ax.get_lines()]
    return lines[0]


def step_boundaries(ax):
    """x positions of the vertical step separators."""
    xs = []
    for line in ax.get_lines():
        x = np.asarray(line.get_xdata(), dtype=float)
        label = line.get_label()
        if (label.startswith("_") or label == "impact") and x.size == 2 and x[0] == x[1]:
            xs.append(float(x[0]))
    return xs


# -------------------------------------------------------------------------- same axis back
@pytest.mark.parametrize(
    "draw",
    [
        lambda ax, b, w, g, p, o: plots.plot_joint_angles(ax, w),
        lambda ax, b, w, g, p, o: plots.plot_joint_velocities(ax, w),
        lambda ax, b, w, g, p, o: plots.plot_phase_portrait(ax, w, p.limit_cycle),
        lambda ax, b, w, g, p, o: plots.plot_torques(ax, w, 30.0),
        lambda ax, b, w, g, p, o: plots.plot_ground_reaction(ax, w),
        lambda ax, b, w, g, p, o: plots.plot_constraint_errors(ax, w),
        lambda ax, b, w, g, p, o: plots.plot_poincare_convergence(ax, p),
        lambda ax, b, w, g, p, o: plots.plot_eigenvalues(ax, p, o.slope),
        lambda ax, b, w, g, p, o: plots.plot_bezier(ax, g),
        lambda ax, b, w, g, p, o: plots.plot_strobe(ax, b, w),
    ],
    ids=[
        "joint_angles",
        "joint_velocities",
        "phase_portrait",
        "torques",
        "ground_reaction",
        "constraint_errors",
        "poincare_convergence",
        "eigenvalues",
        "bezier",
        "strobe",
    ],
)
def test_every_helper_draws_into_the_given_axis_and_returns_it(
    ax, biped, walk, gait, poincare, orbit, draw
):
    assert draw(ax, biped, walk, gait, poincare, orbit) is ax
    assert ax.get_lines()
    assert ax.get_title()


def test_all_helpers_are_exported():
    names = {n for n in plots.__all__ if n.startswith("plot_")}
    assert names == {n for n in dir(plots) if n.startswith("plot_")}


# ------------------------------------------------------------------------ the walk's data
@pytest.mark.parametrize(
    ("helper", "offset", "labels"),
    [
        (plots.plot_joint_angles, 0, ["$q_1$", "$q_2$", r"$q_3$ $-$ $\pi$"]),
        (plots.plot_joint_velocities, 3, [r"$\dot q_1$", r"$\dot q_2$", r"$\dot q_3$"]),
    ],
    ids=["angles", "velocities"],
)
def test_joint_plots_show_the_concatenated_steps(ax, walk, helper, offset, labels):
    helper(ax, walk)
    t, x = concat(walk, "x")
    shift = np.round(np.mean(x[:, :3], axis=0) / np.pi) * np.pi if offset == 0 else np.zeros(3)
    assert shift.tolist() == ([0.0, 0.0, np.pi] if offset == 0 else [0.0, 0.0, 0.0])
    for i, label in enumerate(labels):
        line = labelled(ax, label)
        np.testing.assert_array_equal(line.get_xdata(), t)
        np.testing.assert_array_equal(line.get_ydata(), x[:, offset + i] - shift[i])
    assert step_boundaries(ax) == [s.t[0] for s in walk.steps[1:]]


def test_torque_plot_shows_u_and_the_limit(ax, walk):
    plots.plot_torques(ax, walk, u_max=30.0)
    t, u = concat(walk, "u")
    for i, label in enumerate(["$u_1$ (on $q_2$)", "$u_2$ (on $q_3$)"]):
        line = labelled(ax, label)
        np.testing.assert_array_equal(line.get_xdata(), t)
        np.testing.assert_array_equal(line.get_ydata(), u[:, i])
    limits = sorted(
        float(line.get_ydata()[0])
        for line in ax.get_lines()
        if np.ptp(line.get_ydata()) == 0 and line.get_label().startswith("_")
    )
    assert limits == [-30.0, 30.0]


def test_torque_plot_without_limit_has_no_limit_lines(ax, walk):
    plots.plot_torques(ax, walk)
    assert not [line for line in ax.get_lines() if np.ptp(line.get_ydata()) == 0]


def test_constraint_error_plot_is_abs_y_floored_on_a_log_axis(ax, walk):
    plots.plot_constraint_errors(ax, walk)
    t, y = concat(walk, "y")
    assert ax.get_yscale() == "log"
    for i, label in enumerate(["$|y_1|$ ($q_2$)", "$|y_2|$ ($q_3$)"]):
        line = labelled(ax, label)
        np.testing.assert_array_equal(line.get_xdata(), t)
        np.testing.assert_array_equal(line.get_ydata(), np.maximum(np.abs(y[:, i]), 1e-16))
        assert np.all(line.get_ydata() > 0)


def test_ground_reaction_plot_shows_forces_and_friction_ratio(ax, walk):
    plots.plot_ground_reaction(ax, walk)
    t, f = concat(walk, "grf")
    _, ratio = concat(walk, "friction_ratio")
    np.testing.assert_array_equal(labelled(ax, "$F_N$").get_ydata(), f[:, 1])
    np.testing.assert_array_equal(labelled(ax, "$F_T$").get_ydata(), f[:, 0])
    np.testing.assert_array_equal(labelled(ax, "$F_N$").get_xdata(), t)
    (twin,) = [other for other in ax.figure.axes if other is not ax]
    np.testing.assert_array_equal(labelled(twin, "$|F_T|/F_N$").get_ydata(), ratio)
    mu_line = labelled(twin, rf"$\mu$ = {walk.options.mu:g} (limit of the ratio)")
    assert list(mu_line.get_ydata()) == [walk.options.mu] * 2
    assert twin.get_ylim()[1] >= max(1.2 * walk.options.mu, ratio.max())


def test_phase_portrait_is_q1_against_dq1_per_step(ax, walk, poincare):
    plots.plot_phase_portrait(ax, walk, poincare.limit_cycle)
    solid = [line for line in ax.get_lines() if line.get_linestyle() == "-"]
    assert len(solid) == len(walk.steps)
    portrait = biped_pin.phase_portrait(walk)
    for line, s, q1, dq1 in zip(solid, walk.steps, portrait.theta, portrait.dtheta, strict=True):
        np.testing.assert_array_equal(line.get_xdata(), s.x[:, 0])
        np.testing.assert_array_equal(line.get_ydata(), s.x[:, 3])
        np.testing.assert_array_equal(line.get_xdata(), q1)
        np.testing.assert_array_equal(line.get_ydata(), dq1)
    jumps = [line for line in ax.get_lines() if line.get_linestyle() == ":"]
    assert len(jumps) == len(walk.steps)
    for line, s in zip(jumps, walk.steps, strict=True):
        np.testing.assert_array_equal(line.get_xdata(), [s.x_minus[0], s.x_plus[0]])
        np.testing.assert_array_equal(line.get_ydata(), [s.x_minus[3], s.x_plus[3]])
    cycle = labelled(ax, "limit cycle")
    np.testing.assert_array_equal(cycle.get_xdata(), poincare.limit_cycle.steps[0].x[:, 0])
    np.testing.assert_array_equal(cycle.get_ydata(), poincare.limit_cycle.steps[0].x[:, 3])


def test_phase_portrait_without_limit_cycle(ax, walk):
    plots.plot_phase_portrait(ax, walk)
    assert "limit cycle" not in [line.get_label() for line in ax.get_lines()]


def test_bezier_plot_shows_the_curves_and_the_control_points(ax, gait):
    plots.plot_bezier(ax, gait)
    k = np.arange(gait.order + 1) / gait.order
    for row, label in enumerate(["$h_2$ ($q_2$)", "$h_3$ ($q_3$)"]):
        curve = labelled(ax, label)
        s = np.asarray(curve.get_xdata())
        assert s[0] == 0.0 and s[-1] == 1.0
        np.testing.assert_allclose(curve.get_ydata(), gait.h(s)[row], rtol=0, atol=1e-15)
        points = [
            line
            for line in ax.get_lines()
            if line.get_marker() == "s" and line.get_color() == curve.get_color()
        ]
        assert len(points) == 1
        np.testing.assert_allclose(points[0].get_xdata(), k, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(points[0].get_ydata(), gait.alpha[row])
    # The curve starts and ends at the end control points (Bezier property).
    np.testing.assert_allclose(gait.h(0.0), gait.alpha[:, 0], atol=1e-12)
    np.testing.assert_allclose(gait.h(1.0), gait.alpha[:, -1], atol=1e-12)


def test_eigenvalue_plot_shows_eigenvalues_unit_circle_and_slope(ax, poincare, orbit):
    plots.plot_eigenvalues(ax, poincare, orbit.slope)
    circle = labelled(ax, "unit circle")
    radius = np.hypot(circle.get_xdata(), circle.get_ydata())
    np.testing.assert_allclose(radius, 1.0, atol=1e-12)
    markers = labelled(ax, "eigenvalues")
    np.testing.assert_array_equal(markers.get_xdata(), poincare.eigenvalues.real)
    np.testing.assert_array_equal(markers.get_ydata(), poincare.eigenvalues.imag)
    slope = labelled(ax, "zero-dynamics slope")
    assert list(slope.get_xdata()) == [orbit.slope]
    assert list(slope.get_ydata()) == [0.0]
    assert "stable" in ax.get_title() and "not stable" not in ax.get_title()


def test_eigenvalue_plot_without_slope(ax, poincare):
    plots.plot_eigenvalues(ax, poincare)
    assert "zero-dynamics slope" not in [line.get_label() for line in ax.get_lines()]


def test_eigenvalue_plot_shows_an_unstable_eigenvalue(ax, poincare):
    unstable = dataclasses.replace(
        poincare, eigenvalues=np.array([-2.5 + 0j, 0.5 + 1.8j, 0.5 - 1.8j]), stable=False
    )
    plots.plot_eigenvalues(ax, unstable, zd_slope=-2.5)
    assert "not stable" in ax.get_title()
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    for e in unstable.eigenvalues:
        assert x0 <= e.real <= x1 and y0 <= e.imag <= y1, (e, ax.get_xlim(), ax.get_ylim())


def test_poincare_convergence_plot_shows_the_history(ax, poincare):
    plots.plot_poincare_convergence(ax, poincare)
    (line,) = ax.get_lines()
    h = np.asarray(poincare.history)
    np.testing.assert_array_equal(line.get_xdata(), np.arange(1, h.size + 1))
    np.testing.assert_array_equal(line.get_ydata(), np.maximum(h, 1e-18))
    assert ax.get_yscale() == "log"


def test_strobe_marks_each_footprint_with_its_leg_colour(ax, biped, walk):
    plots.plot_strobe(ax, biped, walk)
    feet = [line for line in ax.get_lines() if line.get_marker() == "^"]
    assert len(feet) == len(walk.steps)
    for line, s in zip(feet, walk.steps, strict=True):
        assert list(line.get_xdata()) == [s.stance_foot_x]
        assert list(line.get_ydata()) == [0.0]
        assert to_rgb(line.get_color()) == pytest.approx(LEG_COLORS[s.index % 2])
    # Footprints advance by the step lengths.
    xs = [s.stance_foot_x for s in walk.steps]
    np.testing.assert_allclose(np.diff(xs), [s.step_length for s in walk.steps[:-1]])


def test_strobe_stick_figures_stand_on_the_stance_foot(ax, biped, walk):
    interval = 0.2
    plots.plot_strobe(ax, biped, walk, interval=interval)
    sticks = [line for line in ax.get_lines() if line.get_marker() in ("None", "", None)]
    sticks = [line for line in sticks if np.asarray(line.get_xdata()).size == 2]
    sticks = [line for line in sticks if line.get_alpha() == 0.8]
    frames = [np.arange(s.t[0], s.t[-1], interval) for s in walk.steps]
    assert len(sticks) == 3 * sum(len(f) for f in frames)  # two legs and the torso per frame
    i = 0
    for s, times in zip(walk.steps, frames, strict=True):
        for t in times:
            q = np.array([np.interp(t, s.t, s.x[:, j]) for j in range(3)])
            hip = np.array([s.stance_foot_x, 0.0]) + biped.hip_position(q)
            # Each physical leg keeps its colour; the stance leg runs from the hip to the foot
            # on the ground, at this step's footprint.
            legs = sticks[i : i + 2]
            assert [to_rgb(leg.get_color()) for leg in legs] == [
                pytest.approx(c) for c in LEG_COLORS
            ]
            stance = legs[s.index % 2]
            np.testing.assert_allclose(stance.get_xdata(), [hip[0], s.stance_foot_x], atol=1e-12)
            np.testing.assert_allclose(stance.get_ydata(), [hip[1], 0.0], atol=1e-12)
            i += 3


# ------------------------------------------------------------------------ save_walk_figures
def _check_pngs(folder, names, files):
    assert set(files) == set(names)
    assert {p.name for p in folder.iterdir()} == {f"{n}.png" for n in names}  # no temp files
    umask = os.umask(0)
    os.umask(umask)
    for name in names:
        path = folder / f"{name}.png"
        assert files[name] == path
        data = path.read_bytes()
        assert len(data) > 1000
        assert data.startswith(PNG_SIGNATURE)
        assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_save_walk_figures_writes_the_standard_set(tmp_path, biped, walk, gait, poincare, orbit):
    files = save_walk_figures(tmp_path, biped, walk, gait, poincare, orbit.slope, 30.0)
    _check_pngs(tmp_path, FIGURES, files)


def test_save_walk_figures_without_poincare(tmp_path, biped, walk, gait):
    files = save_walk_figures(str(tmp_path), biped, walk, gait)
    _check_pngs(tmp_path, set(FIGURES) - {"poincare"}, files)


def test_save_walk_figures_of_a_walk_that_fell_at_once(tmp_path, biped, gait, controller, orbit):
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus) + np.array([0, 0, 0, 0, 0, -30.0])
    fell = biped_pin.simulate(biped, controller, x0, steps=3)
    assert not fell.completed
    assert len(fell.steps) == 1 and fell.steps[0].t.size == 1  # one sample only
    files = save_walk_figures(tmp_path, biped, fell, gait)
    _check_pngs(tmp_path, set(FIGURES) - {"poincare"}, files)


def test_save_walk_figures_needs_an_existing_folder(tmp_path, biped, walk, gait):
    missing = tmp_path / "missing"
    with pytest.raises(biped_pin.BipedError, match="does not exist") as exc:
        save_walk_figures(missing, biped, walk, gait)
    assert isinstance(exc.value, PlotError)
    assert not missing.exists()
    a_file = tmp_path / "file.png"
    a_file.write_bytes(b"x")
    with pytest.raises(PlotError):
        save_walk_figures(a_file, biped, walk, gait)


def test_save_walk_figures_cleans_up_when_a_file_cannot_be_written(tmp_path, biped, walk, gait):
    (tmp_path / "joint_angles.png").mkdir()  # the first figure cannot replace a folder
    with pytest.raises(PlotError, match=r"joint_angles\.png"):
        save_walk_figures(tmp_path, biped, walk, gait)
    assert [p.name for p in tmp_path.iterdir()] == ["joint_angles.png"]
