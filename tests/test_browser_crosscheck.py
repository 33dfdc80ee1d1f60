"""``crosscheck.html`` in headless Chromium: the rigid and MuJoCo replays side by side, one clock.

At a laptop's 1280x800 both panes are in the window at once, side by side, each with its robot
drawn; the two panes' clocks agree to a frame while they play, after a pause and after play
again. The page's clocks are read as the user reads them (every ``.clock`` on the page, in any
frame), and the scenes' clip times from every meshcat viewer on the page.
"""

from __future__ import annotations

import io
import re
import time

import numpy as np
import pytest
from test_browser import MIN_PIXELS, colour_mask, open_page

import biped_pin
from biped_pin.robot.writers import COLORS
from biped_pin.views.visualization import DEFAULT_FPS

pytestmark = [pytest.mark.browser, pytest.mark.mujoco, pytest.mark.slow]

pytest.importorskip("mujoco")

LAPTOP = {"width": 1280, "height": 800}  # the window of the user's report [px]
STEPS = 5  # the 3-link gait's 5 steps last about 4.2 s: the clocks are compared past 3 s
FRAME_S = 1.0 / DEFAULT_FPS  # one frame of the replays [s]
DISPLAY_S = 0.01  # the clocks are shown to 10 ms
SYNC_UNTIL_S = 3.2  # the clocks are compared until they pass this [s]
SAMPLE_EVERY_S = 0.25  # wall time between two readings of the clocks [s]
PAUSE_S = 0.6  # wall time the page stays paused, or plays after play [s]
LOAD_TIMEOUT_MS = 30_000
PLAY_TIMEOUT_S = 40.0  # a loaded machine draws slowly: wall-time bound for the clocks to pass 3 s
SHOT_TIMES_S = (0.3, 2.0, 3.5)  # clock times of the screenshots [s]
LEGS = ("stance_leg", "swing_leg")  # the two physical legs' colours
MIN_HALF = 0.45  # each pane is at least this fraction of the window's width [-]
#: Every displayed clock and every meshcat viewer's clip time, in the frame it runs in (the page
#: itself, or a frame of it).
READ_CLOCKS = """() => {
  const clocks = [...document.querySelectorAll(".clock")].map((e) => e.textContent);
  const viewers = window.bipedPinViewers || (window.viewer ? [window.viewer] : []);
  const clips = viewers.map((v) => v.animator.actions.reduce((m, a) => Math.max(m, a.time), 0));
  return {clocks, clips};
}"""
HIDE_HUDS = """() => document.querySelectorAll("#biped-pin-hud, .biped-pin-pane-hud")
  .forEach((e) => { e.style.visibility = "hidden"; })"""
CLOCK = re.compile(r"t = (-?[0-9.]+) s")


@pytest.fixture(scope="module")
def page_path(tmp_path_factory):
    """``crosscheck.html`` of 5 steps of the 3-link gait, rigid and in MuJoCo (T = 0.002 s)."""
    from biped_pin.mujoco import crosscheck, export_crosscheck_html

    biped = biped_pin.shipped_robot("three_link")
    gait = biped_pin.shipped_gait("three_link")
    controller = biped_pin.FeedbackLinearization(biped, gait)
    check = crosscheck(biped, controller, (0.002,), STEPS)
    assert check.completed, check.points[0].walk.message
    out = tmp_path_factory.mktemp("crosscheck")
    return export_crosscheck_html(biped, controller, check, out)["crosscheck"]


def _open(path, body):
    """Run ``body(page)`` on the page at 1280x800 once it has loaded; returns it and the errors.

    A desktop browser's scrollbars take room (playwright hides them by default): a page that
    overflows the window by a pixel gets one, and panes of half the width wrap."""

    def ready(page) -> None:
        page.wait_for_load_state("load", timeout=LOAD_TIMEOUT_MS)

    return open_page(path, body, ready, viewport=LAPTOP, scrollbars=True)


def _read(page) -> tuple[list[float], list[float]]:
    """The displayed clocks [s] and the scenes' clip times [s], over the page's frames."""
    clocks: list[float] = []
    clips: list[float] = []
    for frame in page.frames:
        got = frame.evaluate(READ_CLOCKS)
        clocks += [float(m.group(1)) for m in map(CLOCK.search, got["clocks"]) if m]
        clips += got["clips"]
    return clocks, clips


def _wait_for_clocks(page, at_least: float) -> tuple[list[float], list[float]]:
    """Read the clocks until both panes show two clocks at ``at_least`` seconds or later."""
    deadline = time.monotonic() + PLAY_TIMEOUT_S
    while True:
        clocks, clips = _read(page)
        if len(clocks) == 2 and min(clocks) >= at_least:
            return clocks, clips
        if time.monotonic() > deadline:
            pytest.fail(f"the page shows no two clocks past {at_least} s: {clocks}")
        time.sleep(SAMPLE_EVERY_S / 5)


def _press(page, button: str) -> None:
    """Click a button of the controls bar at once (playwright's own click waits for the page to
    hold still, seconds on a busy machine while the replay plays on)."""
    page.evaluate(f"document.querySelector('#biped-pin-controls .{button}').click()")


def _assert_in_step(clocks: list[float], clips: list[float], when: str) -> None:
    assert len(clocks) == 2, f"{when}: two displayed clocks, got {clocks}"
    assert len(clips) == 2, f"{when}: two meshcat scenes, got {clips}"
    assert abs(clocks[0] - clocks[1]) <= FRAME_S + DISPLAY_S, f"{when}: clocks {clocks}"
    assert abs(clips[0] - clips[1]) <= FRAME_S, f"{when}: clip times {clips}"
    for shown, clip in zip(clocks, clips, strict=True):  # each pane shows its own scene's time
        assert abs(shown - clip) <= FRAME_S + DISPLAY_S, f"{when}: {clocks} against {clips}"


def test_both_panes_are_side_by_side_in_a_laptop_window_with_their_robots(page_path):
    """At 1280x800 both panes lie inside the window, left and right, each about half its width;
    each pane's part of a screenshot has the robot's colours (the torso and the legs; each leg's
    own colour in some shot) near the start, in the middle and near the end of the walk (the
    robot walks across its pane, in view)."""
    from PIL import Image

    def body(page):
        boxes = [pane.bounding_box() for pane in page.query_selector_all(".pane")]
        shots = []
        for at in SHOT_TIMES_S:
            _wait_for_clocks(page, at)
            for frame in page.frames:  # the green "completed" border matches the torso
                frame.evaluate(HIDE_HUDS)
            shots.append(page.screenshot())
        scroll = page.evaluate("[document.documentElement.scrollWidth, window.innerWidth]")
        return boxes, shots, scroll

    (boxes, shots, scroll), errors = _open(page_path, body)
    assert len(boxes) == 2, boxes
    left, right = boxes
    for box in boxes:
        assert box["x"] >= 0 and box["y"] >= 0, box
        assert box["x"] + box["width"] <= LAPTOP["width"], f"past the right edge: {box}"
        assert box["y"] + box["height"] <= LAPTOP["height"], f"below the fold: {box}"
        assert box["width"] >= MIN_HALF * LAPTOP["width"], box
    assert left["x"] + left["width"] <= right["x"] + 1, f"side by side: {boxes}"
    assert abs(left["y"] - right["y"]) <= 1, f"on one row: {boxes}"
    assert scroll[0] <= scroll[1], f"no horizontal scrolling: {scroll}"
    seen = np.zeros((len(boxes), len(LEGS)), dtype=int)  # each leg's most pixels in a pane
    for png in shots:
        image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
        for k, box in enumerate(boxes):
            x0, y0 = int(box["x"]), int(box["y"])
            region = image[y0 : y0 + int(box["height"]), x0 : x0 + int(box["width"])]
            legs = [colour_mask(region, COLORS[name]) for name in LEGS]
            torso = colour_mask(region, COLORS["torso"]).sum()
            # At mid-stance one leg passes behind the other: both legs together in every shot.
            assert torso >= MIN_PIXELS, f"the torso in the pane at {box}: {torso} pixels"
            both = np.logical_or(*legs).sum()
            assert both >= MIN_PIXELS, f"the legs in the pane at {box}: {both} pixels"
            seen[k] = np.maximum(seen[k], [leg.sum() for leg in legs])
    assert (seen >= MIN_PIXELS).all(), f"each leg drawn in each pane: {seen}"
    assert not errors, f"the page logged errors: {errors}"


def test_the_two_clocks_agree_to_a_frame_while_playing_paused_and_played_again(page_path):
    """The two panes' clocks and clip times agree to one frame (1/30 s) at every reading, from
    the start to past 3 s; pause stops both at one time, play runs both on from it."""

    def body(page):
        readings = []
        clocks, clips = _wait_for_clocks(page, 0.0)
        while max(clocks) < SYNC_UNTIL_S:
            readings.append((clocks, clips))
            time.sleep(SAMPLE_EVERY_S)
            clocks, clips = _read(page)
        readings.append((clocks, clips))
        _press(page, "play")  # pause
        paused = [_read(page)]
        time.sleep(PAUSE_S)
        paused.append(_read(page))
        _press(page, "restart")
        time.sleep(PAUSE_S)
        restarted = _read(page)
        return readings, paused, restarted

    (readings, paused, restarted), errors = _open(page_path, body)
    assert max(readings[-1][0]) >= SYNC_UNTIL_S
    for i, (clocks, clips) in enumerate(readings):
        _assert_in_step(clocks, clips, f"reading {i}")
    for clocks, clips in paused:
        _assert_in_step(clocks, clips, "paused")
    assert paused[0] == paused[1], f"pause stops both clocks: {paused}"
    _assert_in_step(*restarted, "after restart")
    assert 0 < max(restarted[0]) < SYNC_UNTIL_S, f"restart plays from the start: {restarted}"
    assert not errors, f"the page logged errors: {errors}"


def test_play_after_pause_keeps_the_clocks_together(page_path):
    """Pause, wait, play: both clocks go on from where they stopped, together; at the end of the
    replay (the longer walk's end: the shorter holds its last frame) both still show one time."""

    def body(page):
        _wait_for_clocks(page, 1.0)
        _press(page, "play")  # pause
        stopped = _read(page)
        time.sleep(PAUSE_S)
        _press(page, "play")  # play
        time.sleep(PAUSE_S)
        going = _read(page)
        page.wait_for_function(
            "document.querySelector('#biped-pin-controls .play').textContent === 'play'",
            timeout=PLAY_TIMEOUT_S * 1000,
        )
        return stopped, going, _read(page)

    (stopped, going, ended), errors = _open(page_path, body)
    _assert_in_step(*stopped, "paused")
    _assert_in_step(*going, "played again")
    assert max(going[0]) > max(stopped[0]), f"play runs the clocks on: {stopped} then {going}"
    clocks, clips = ended
    assert len(clocks) == 2 and clocks[0] == clocks[1], f"one time at the end: {clocks}"
    assert max(clips) == pytest.approx(clocks[0], abs=DISPLAY_S), "the longer walk's end"
    assert not errors, f"the page logged errors: {errors}"
