"""Views of a run: the running figures (biped_pin.views.running_plots) and the browser replay
with flight (biped_pin.views.visualization.export_run_html).

The gait is RABBIT's shipped running gait (``shipped_hybrid_gait("rabbit", "running")``). The
replay's feet are
checked with Pinocchio's own forward kinematics of the exported configurations (the URDF's foot
links and the description's foot offsets), not with the package's numbers.
"""

from __future__ import annotations

import io
import json
import re

import numpy as np
import pinocchio as pin
import pytest
from matplotlib.figure import Figure

import biped_pin
from biped_pin.exceptions import GaitError, ParameterError
from biped_pin.views.plots import PlotError
from biped_pin.views.running_plots import (
    RUNNING_FIGURES,
    plot_running_com_path,
    plot_running_ground_reaction,
    plot_running_phase,
    save_running_figures,
)
from biped_pin.views.visualization import export_run_html, run_replay_frames
from biped_pin.walking.running import RunResult, RunSamples, simulate_running

STEPS = 3
FPS = 120  # frames per second of the checked replay: several frames in each 0.06 s flight
#: A stance foot in the replay is on the ground to round-off [m] (measured 1.1e-16).
GROUND_TOL = 1e-12
#: In flight (lift-off and touchdown frames excepted) both feet are above the ground by more
#: than this [m]; measured: 1.1e-5 m at the first frame after a lift-off (the foot leaves at
#: rest), with samples every 1/240 s.
MIN_CLEARANCE = 1e-6


# ------------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def rabbit():
    return biped_pin.rabbit()


@pytest.fixture(scope="module")
def gait(rabbit):
    return biped_pin.shipped_hybrid_gait("rabbit", "running")


@pytest.fixture(scope="module")
def run(rabbit, gait):
    out = simulate_running(rabbit, gait, steps=STEPS, sample_step=1 / (2 * FPS))
    assert out.completed, out.message
    return out


@pytest.fixture(scope="module")
def figures(run, gait, tmp_path_factory):
    return save_running_figures(tmp_path_factory.mktemp("running_figures"), run, gait)


@pytest.fixture(scope="module")
def frames(rabbit, run):
    return run_replay_frames(rabbit, run, FPS)


@pytest.fixture(scope="module")
def html(rabbit, run, tmp_path_factory):
    return export_run_html(rabbit, run, tmp_path_factory.mktemp("run_html") / "run.html", fps=30)


def _empty_run(samples=None) -> RunResult:
    return RunResult("completed", "no steps", (), np.zeros(14), np.zeros(14), samples)


def _feet(biped, configuration: np.ndarray) -> np.ndarray:
    """World ``[x, z]`` of each physical leg's foot (description order), by Pinocchio."""
    model = biped.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, configuration)
    out = []
    for leg in biped.description.legs:
        placement = data.oMf[model.getFrameId(leg.foot.link)]
        out.append(placement.act(np.array(leg.foot.offset, dtype=float))[[0, 2]])
    return np.array(out)


# ------------------------------------------------------------------------------ samples
@pytest.mark.slow
def test_the_samples_hold_the_configuration_the_step_and_the_mirroring(rabbit, run):
    s = run.samples
    assert s.q.shape == (len(s.t), rabbit.nq)
    assert set(s.step.tolist()) == set(range(STEPS))
    np.testing.assert_array_equal(s.mirrored, s.step % 2 == 1)
    segments = s.segments()
    assert [(step, domain) for _, _, step, domain in segments] == [
        (k, d) for k in range(STEPS) for d in (0, 1)
    ]
    # The first-leg foot moves in flight: it leaves the ground.
    flight = s.domain == 1
    assert s.stance_foot[flight, 1].max() > 1e-3
    np.testing.assert_allclose(s.stance_foot[~flight, 1], 0.0, atol=1e-12)
    d = s.to_dict()
    assert len(d["q"]) == len(s.t) and d["mirrored"][0] is False and d["step"][-1] == STEPS - 1


# ------------------------------------------------------------------------------ figures
@pytest.mark.slow
def test_the_figures_are_written(figures):
    assert [p.stem for p in figures] == list(RUNNING_FIGURES)
    for path in figures:
        data = path.read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 10_000, path


@pytest.mark.slow
def test_without_the_gait_the_phase_figure_is_left_out(run, tmp_path):
    files = save_running_figures(tmp_path, run)
    assert [p.stem for p in files] == ["running_ground_reaction", "running_com_path"]


@pytest.mark.slow
def test_the_axes_are_titled_and_the_flights_shaded(run, gait):
    fig = Figure()
    axes = fig.subplots(1, 3)
    plot_running_phase(axes[0], run, gait)
    plot_running_ground_reaction(axes[1], run, mu=0.7)
    plot_running_com_path(axes[2], run)
    for ax in axes:
        assert ax.get_title() and ax.get_xlabel() and ax.get_ylabel()
    for ax in axes[:2]:  # one shaded span per flight
        assert len(ax.patches) == STEPS


@pytest.mark.slow
def test_the_phase_runs_from_0_to_1_in_each_domain(run, gait):
    ax = Figure().subplots()
    plot_running_phase(ax, run, gait)
    lines = [ln for ln in ax.lines if len(ln.get_xdata()) > 2]
    assert len(lines) == 2 * STEPS  # a stance and a flight per step
    for line in lines:
        y = np.asarray(line.get_ydata())
        assert abs(y[0]) < 1e-3 and abs(y[-1] - 1.0) < 1e-3  # the closed loop is near the orbit
        assert np.all(np.diff(y) > 0)


@pytest.mark.slow
def test_the_normal_force_is_exactly_zero_in_flight_and_the_cone_is_drawn(run):
    ax = Figure().subplots()
    plot_running_ground_reaction(ax, run, mu=0.7)
    lines = {ln.get_label(): ln for ln in ax.lines}
    fn = np.asarray(lines["$F_N$"].get_ydata())
    flight = run.samples.domain == 1
    np.testing.assert_array_equal(np.asarray(lines["$F_N$"].get_xdata()), run.samples.t)
    assert flight.sum() > 0 and np.all(fn[flight] == 0.0)
    # In stance the foot is pushed (down to about zero at the lift-off samples).
    assert fn[~flight].min() > -1e-6 and fn[~flight].max() > 100.0
    cone = next(ln for label, ln in lines.items() if "mu" in label)
    np.testing.assert_allclose(cone.get_ydata(), 0.7 * fn)


@pytest.mark.slow
def test_the_com_path_marks_the_flights_and_the_touchdowns(run):
    ax = Figure().subplots()
    plot_running_com_path(ax, run)
    labels = [ln.get_label() for ln in ax.lines]
    assert "flight" in labels and "lift-off" in labels
    assert sum(label.startswith("touchdown") for label in labels) == 2  # one label per leg
    # A touchdown marker per step at the landing foot's x.
    marks = [ln for ln in ax.lines if ln.get_marker() == "^"]
    xs = sorted(float(ln.get_xdata()[0]) for ln in marks)
    lengths = np.cumsum([0.0] + [s.step_length for s in run.steps])
    np.testing.assert_allclose(xs, lengths, atol=1e-9)


# ------------------------------------------------------------------------------ replay
@pytest.mark.slow
def test_in_flight_both_feet_are_above_the_ground(rabbit, run, frames):
    ends = frames.domain_ends
    event = np.array([np.min(np.abs(ends - t)) < 1e-9 for t in frames.t])
    flight = (frames.domain == 1) & ~event
    assert flight.sum() >= STEPS * 4, "several frames in each flight"
    feet = np.array([_feet(rabbit, c) for c in frames.configurations])
    assert feet[flight][:, :, 1].min() > MIN_CLEARANCE
    # ... and the flights are really flights: the lift-off foot rises by centimetres.
    assert feet[flight][:, :, 1].max() > 5e-3


@pytest.mark.slow
def test_in_stance_the_stance_foot_is_on_the_ground_where_it_landed(rabbit, run, frames):
    feet = np.array([_feet(rabbit, c) for c in frames.configurations])
    stance = frames.domain == 0
    leg = frames.step % 2  # the physical stance leg: the legs swap at every impact
    foot = feet[np.arange(len(feet)), leg]
    np.testing.assert_allclose(foot[stance, 1], 0.0, atol=GROUND_TOL)
    landed = np.cumsum([0.0] + [s.step_length for s in run.steps])
    np.testing.assert_allclose(foot[stance, 0], landed[frames.step[stance]], atol=1e-9)
    assert len(frames.footprints) == STEPS + 1
    np.testing.assert_allclose([x for x, _ in frames.footprints], landed, atol=1e-9)
    assert [leg for _, leg in frames.footprints] == [k % 2 for k in range(STEPS + 1)]


@pytest.mark.slow
def test_the_touchdown_frame_lands_the_other_foot(rabbit, run, frames):
    """At each touchdown the second leg's foot is on the ground, the first leg's in the air."""
    for k, step in enumerate(run.steps):
        t_td = frames.step_ends[k]
        i = int(np.argmin(np.abs(frames.t - t_td)))
        assert abs(frames.t[i] - t_td) < 1e-9 and frames.domain[i] == 1
        feet = _feet(rabbit, frames.configurations[i])
        landing, leaving = (k + 1) % 2, k % 2
        assert abs(feet[landing, 1]) < 1e-9
        assert feet[leaving, 1] > 5e-3
        assert feet[landing, 0] == pytest.approx(sum(s.step_length for s in run.steps[: k + 1]))
        assert step.period == pytest.approx(t_td - (frames.step_ends[k - 1] if k else 0.0))


@pytest.mark.slow
def test_the_replay_page_is_written_with_the_domains(html, run):
    text = html.read_text(encoding="utf-8")
    assert "<title>biped-pin: " in text and f"run, {STEPS} steps, completed" in text
    data = json.loads(re.search(r'id="biped-pin-walk">(.*?)</script>', text).group(1))
    assert [name for _, name in data["domains"]] == ["stance", "flight"] * STEPS
    assert data["duration"] == pytest.approx(run.duration, abs=1e-9)
    assert data["ends"] == pytest.approx(np.cumsum(run.periods), abs=1e-9)
    assert data["motion"] == "running" and data["completed"]


# ------------------------------------------------------------------------------ bad input
def test_bad_input_raises_the_package_errors(rabbit, tmp_path):
    with pytest.raises(ParameterError, match="RunResult"):
        save_running_figures(tmp_path, "not a run")
    with pytest.raises(ParameterError, match="record=False"):
        save_running_figures(tmp_path, _empty_run())
    with pytest.raises(ParameterError, match="RunResult"):
        run_replay_frames(rabbit, object())
    with pytest.raises(ParameterError, match="record=True"):
        export_run_html(rabbit, _empty_run(), tmp_path / "x.html")
    with pytest.raises(ParameterError, match="PlanarBiped"):
        run_replay_frames("rabbit", _empty_run())
    e = np.zeros((0, 2))
    empty = RunSamples(
        np.zeros(0), np.zeros(0, int), np.zeros(0, int), np.zeros((0, 7)), np.zeros(0, bool),
        e, e, e, e, np.zeros((0, 4)), e, np.zeros(0),
    )  # fmt: skip
    with pytest.raises(ParameterError, match="no samples"):
        run_replay_frames(rabbit, _empty_run(empty))
    with pytest.raises(ParameterError, match="no samples"):
        plot_running_com_path(Figure().subplots(), _empty_run(empty))
    assert not list(tmp_path.iterdir()), "nothing written"


@pytest.mark.slow
def test_bad_options_raise_the_package_errors(rabbit, run, gait, tmp_path):
    with pytest.raises(ParameterError, match="fps"):
        export_run_html(rabbit, run, tmp_path / "x.html", fps=0)
    with pytest.raises(ParameterError, match="fps"):
        run_replay_frames(rabbit, run, fps=2.5)
    with pytest.raises(GaitError, match="HybridGait"):
        save_running_figures(tmp_path, run, gait="running")
    with pytest.raises(ParameterError, match="mu"):
        save_running_figures(tmp_path, run, mu=-1.0)
    with pytest.raises(PlotError, match="does not exist"):
        save_running_figures(tmp_path / "missing", run)
    from biped_pin.views.visualization import VisualizationError

    with pytest.raises(VisualizationError, match="does not exist"):
        export_run_html(rabbit, run, tmp_path / "missing" / "x.html")
    assert not list(tmp_path.iterdir()), "nothing written"


# ------------------------------------------------------------------------------ browser
CLIP_TIME = "viewer.animator.actions.reduce((m, a) => Math.max(m, a.time), 0)"


@pytest.mark.slow
@pytest.mark.browser
def test_the_run_replay_loads_and_animates_in_headless_chromium(html, run):
    """The clip plays (its clock advances), the robot is drawn and moves forward between a fifth
    and four fifths of the clip, and the HUD names the domain: stance mid-stance, flight
    mid-flight."""
    from PIL import Image
    from test_browser import MIN_PIXELS, colour_mask, open_page

    from biped_pin.robot.writers import COLORS

    first = run.steps[0]
    mid_stance = 0.5 * first.stance_time
    mid_flight = first.stance_time + 0.5 * first.flight_time

    def ready(page) -> None:
        page.wait_for_selector("canvas", timeout=20_000)
        page.wait_for_function("viewer.animator.duration > 0", timeout=20_000)

    def body(page):
        # It plays by itself: restarted at a quarter of the speed (a loaded machine draws late;
        # the 1.7 s clip could end before a check), the clip's clock advances.
        page.select_option("#biped-pin-hud .speed", "0.25")
        page.click("#biped-pin-hud .restart")
        page.wait_for_function(f"viewer.animator.playing && {CLIP_TIME} > 0.05", timeout=20_000)
        times = [page.evaluate(CLIP_TIME)]
        page.wait_for_function(f"{CLIP_TIME} > {times[0]} + 0.05", timeout=20_000)
        times.append(page.evaluate(CLIP_TIME))
        # Paused, at a fifth and at four fifths of the clip: the robot moved forward.
        page.evaluate("viewer.animator.pause()")
        page.evaluate("document.getElementById('biped-pin-hud').style.visibility = 'hidden'")
        shots = []
        for fraction in (0.2, 0.8):
            page.evaluate(f"viewer.animator.seek({fraction} * viewer.animator.duration)")
            page.wait_for_timeout(300)
            shots.append(page.screenshot())
        page.evaluate("document.getElementById('biped-pin-hud').style.visibility = 'visible'")
        hud = {}
        for name, t in (("stance", mid_stance), ("flight", mid_flight)):
            page.evaluate(f"viewer.animator.seek({t})")
            page.wait_for_function(
                f"document.getElementById('biped-pin-hud').dataset.domain === '{name}'",
                timeout=5_000,
            )
            hud[name] = page.inner_text("#biped-pin-hud")
        return shots, times, hud, page.evaluate("viewer.animator.duration")

    (shots, times, hud, duration), errors = open_page(html, body, ready)
    assert duration == pytest.approx(run.duration, abs=1e-6)
    assert times[1] > times[0]
    centroids = []
    for png in shots:
        image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
        torso = colour_mask(image, COLORS["torso"])
        legs = [colour_mask(image, COLORS[name]) for name in ("stance_leg", "swing_leg")]
        for mask in (torso, *legs):
            assert mask.sum() >= MIN_PIXELS, "the robot (both legs and the torso) is drawn"
        centroids.append(np.nonzero(torso)[1].mean())
    assert centroids[1] - centroids[0] >= 20, f"the robot moved forward: {centroids}"
    assert "flight" in hud["flight"] and "step 0" in hud["flight"] and "running" in hud["flight"]
    assert "stance" in hud["stance"] and "t = " in hud["stance"]
    assert not errors, errors
