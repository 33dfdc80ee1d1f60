"""The exported HTML replay in headless Chromium: it draws the robot and the robot walks.

Needs Debian's ``chromium`` (``.ci/run`` installs it) and the ``playwright`` Python package (test
extra), which drives the system browser; no browser is downloaded. Outside CI the test skips when
Chromium is missing; in CI (``CI`` set) it fails instead.
"""

from __future__ import annotations

import io
import os
import shutil
import time

import numpy as np
import pytest

import biped_pin
from biped_pin.robot.writers import COLORS
from biped_pin.views.visualization import export_walk_html

pytestmark = [pytest.mark.browser]

CHROMIUM_ARGS = [
    "--headless=new",
    "--no-sandbox",  # CI runs as root
    "--disable-gpu",
    "--use-gl=angle",
    "--use-angle=swiftshader",  # software WebGL
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",  # this machine's network is closed
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
VIEWPORT = {"width": 960, "height": 540}
PLAY_FRACTIONS = (0.25, 0.75)  # of the clip's duration, when the two shots are taken
CLIP_TIME = "viewer.animator.actions.reduce((m, a) => Math.max(m, a.time), 0)"
HUD_TIMEOUT_MS = 20_000
COLOUR_TOLERANCE = 60  # Lambert shading darkens and lightens the material colour
MIN_PIXELS = 150  # the robot's legs and torso each cover at least this many pixels
MIN_SHIFT_PX = 20  # the torso must move at least this far between the shots


def require(what: str, hint: str) -> None:
    if os.environ.get("CI"):
        pytest.fail(f"{what} is missing in CI: {hint}")
    pytest.skip(f"{what} is missing: {hint}")


def chromium() -> str:
    path = os.environ.get("BIPED_PIN_CHROMIUM") or shutil.which("chromium")
    if path is None:
        require("chromium", "apt-get install chromium (.ci/run does)")
    return path


def colour_mask(image: np.ndarray, rgba) -> np.ndarray:
    target = np.array(rgba[:3]) * 255
    return np.abs(image[..., :3].astype(float) - target).max(axis=-1) < COLOUR_TOLERANCE


@pytest.fixture(scope="module", params=["three_link", "rabbit"])
def html(request, tmp_path_factory):
    """The exported replay of 6 steps of a shipped robot's shipped gait (RABBIT's knees fold)."""
    biped = biped_pin.shipped_robot(request.param)
    gait = biped_pin.shipped_gait(request.param)
    controller = biped_pin.FeedbackLinearization(biped, gait)
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    walk = biped_pin.simulate(biped, controller, gait.state(gait.theta_plus, orbit.dtheta_plus), 6)
    return export_walk_html(biped, walk, tmp_path_factory.mktemp("html") / "walk.html")


def open_page(page_path, body, ready, viewport=VIEWPORT, scrollbars: bool = False):
    """Run ``body(page)`` on a page in headless Chromium once ``ready(page)`` has waited for
    it; returns what ``body`` returned and the errors the page logged. ``scrollbars``: keep the
    desktop scrollbars that playwright hides by default (they take room)."""
    exe = chromium()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        require("playwright", "pip install -e '.[test]'")
    errors: list[str] = []
    hidden = ["--hide-scrollbars"] if scrollbars else None
    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=exe, args=CHROMIUM_ARGS, ignore_default_args=hidden
        )
        try:
            page = browser.new_page(viewport=viewport)
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(page_path.as_uri())
            ready(page)
            return body(page), errors
        finally:
            browser.close()


def _open(page_path, body, animated: bool = True):
    """Run ``body(page)`` on the loaded page in headless Chromium; returns it and the errors."""

    def ready(page) -> None:
        page.wait_for_selector("canvas", timeout=20_000)
        if animated:  # the replay's clip is loaded
            page.wait_for_function("viewer.animator.duration > 0", timeout=20_000)

    return open_page(page_path, body, ready)


def _screenshots(page_path, times_s: tuple[float, ...]) -> tuple[list[np.ndarray], list[str]]:
    """Screenshots of a page at the given seconds after it drew, and the errors it logged."""
    from PIL import Image

    def shoot(page):
        start = time.monotonic()
        pngs = []
        for when in times_s:
            time.sleep(max(0.0, when - (time.monotonic() - start)))
            pngs.append(page.screenshot())
        return pngs

    pngs, errors = _open(page_path, shoot, animated=False)
    return [np.asarray(Image.open(io.BytesIO(png)).convert("RGB")) for png in pngs], errors


def test_replay_plays_in_headless_chromium(html):
    """The clip plays by itself and the robot moves forward on screen between two shots taken
    at a quarter and at three quarters of the clip (by the clip's clock: a loaded machine draws
    late, and wall-clock shots landed after the end). The HUD is hidden for the shots: its green
    "completed" border matches the torso's colour."""
    from PIL import Image

    def shoot(page):
        page.evaluate("document.getElementById('biped-pin-hud').style.visibility = 'hidden'")
        out = []
        for fraction in PLAY_FRACTIONS:
            page.wait_for_function(
                f"{CLIP_TIME} >= {fraction} * viewer.animator.duration", timeout=HUD_TIMEOUT_MS
            )
            out.append(page.screenshot())
        return out

    pngs, errors = _open(html, shoot)
    centroids = []
    for png in pngs:
        image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
        legs = [colour_mask(image, COLORS[name]) for name in ("stance_leg", "swing_leg")]
        torso = colour_mask(image, COLORS["torso"])
        for mask in (*legs, torso):
            assert mask.sum() >= MIN_PIXELS, "the robot (both leg colours and the torso) is drawn"
        _, xs = np.nonzero(torso)
        centroids.append(xs.mean())
    assert centroids[1] - centroids[0] >= MIN_SHIFT_PX, f"the robot moved forward: {centroids}"
    assert not errors, f"the page logged errors: {errors}"


def test_rabbit_pose_with_bent_knees_is_drawn(rabbit, tmp_path):
    """Any loaded robot in any posture: RABBIT mid-stride, the swing knee bent by 0.9 rad."""
    from biped_pin.views.visualization import export_pose_html

    q = rabbit.standing_configuration(0.3)
    q[4] += 0.9  # the swing knee (q2_left)
    (image,), errors = _screenshots(export_pose_html(rabbit, q, tmp_path / "rabbit.html"), (1.0,))
    right = colour_mask(image, COLORS["stance_leg"])
    left = colour_mask(image, COLORS["swing_leg"])
    torso = colour_mask(image, COLORS["torso"])
    for mask in (right, left, torso):
        assert mask.sum() >= MIN_PIXELS
    rows = {name: np.nonzero(m)[0] for name, m in (("r", right), ("l", left), ("t", torso))}
    cols = {name: np.nonzero(m)[1] for name, m in (("r", right), ("l", left), ("t", torso))}
    # The torso is above the legs (medians: shading lets a few stray pixels match a colour).
    assert np.median(rows["t"]) < min(np.percentile(rows["r"], 10), np.percentile(rows["l"], 10))
    # The swing leg is forward (to the right on screen) and its bent shin swings back, so its
    # lowest pixels (the toe) are behind its knee: the leg's lowest point is left of its top.
    assert cols["l"].mean() > cols["r"].mean()
    low = rows["l"] > np.percentile(rows["l"], 90)
    knee_band = np.abs(rows["l"] - np.percentile(rows["l"], 50)) < 5
    assert cols["l"][low].mean() < cols["l"][knee_band].mean()
    assert not errors, f"the page logged errors: {errors}"


def test_the_replay_lasts_as_long_as_the_walk_and_says_how_it_ended(html):
    page_path = html
    import json
    import re

    data = json.loads(
        re.search(
            r'id="biped-pin-walk">(.*?)</script>', page_path.read_text(encoding="utf-8")
        ).group(1)
    )

    def body(page):
        duration = page.evaluate("viewer.animator.duration")
        title = page.title()
        page.evaluate("viewer.animator.seek(viewer.animator.duration * 0.5)")
        mid = page.inner_text("#biped-pin-hud")
        return duration, title, mid

    (duration, title, mid), errors = _open(page_path, body)
    # meshcat's clip runs on the walk's clock: as long as the walk, to float precision.
    assert duration == pytest.approx(data["duration"], abs=1e-6)
    assert title.startswith("biped-pin: ") and "walk, 6 steps, completed" in title
    assert "walking" in mid and "step " in mid
    assert not errors, errors


@pytest.fixture(scope="module")
def fall_html(tmp_path_factory):
    """A walk that falls early: the 3-link robot started at 30 % of the orbit's speed."""
    biped = biped_pin.shipped_robot("three_link")
    gait = biped_pin.shipped_gait("three_link")
    controller = biped_pin.FeedbackLinearization(biped, gait)
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    x = gait.state(gait.theta_plus, 0.3 * orbit.dtheta_plus)
    walk = biped_pin.simulate(biped, controller, x, 10)
    assert walk.status is biped_pin.WalkStatus.FELL
    return export_walk_html(biped, walk, tmp_path_factory.mktemp("fall") / "fall.html"), walk


def test_a_fall_stays_on_screen_in_red_and_loop_replays_it(fall_html):
    page_path, walk = fall_html

    def body(page):
        # Played to the end: the HUD turns red with the walk's message, the last frame held.
        page.wait_for_function(
            "document.getElementById('biped-pin-hud').className === 'failed'",
            timeout=HUD_TIMEOUT_MS,
        )
        end = {
            "text": page.inner_text("#biped-pin-hud"),
            "time": page.evaluate(CLIP_TIME),
            "duration": page.evaluate("viewer.animator.duration"),
            "playing": page.evaluate("viewer.animator.playing"),
        }
        # Loop on and play: the replay starts again (and keeps playing).
        page.check("#biped-pin-hud .loop")
        page.click("#biped-pin-hud .play")
        page.wait_for_function("viewer.animator.playing", timeout=HUD_TIMEOUT_MS)
        page.wait_for_timeout(int(2500 * end["duration"]) + 500)  # more than two passes
        looping = page.evaluate("viewer.animator.playing")
        return end, looping

    (end, looping), errors = _open(page_path, body)
    assert walk.message in end["text"]
    assert end["time"] == pytest.approx(end["duration"], abs=1e-6)  # not rewound to the start
    assert not end["playing"]
    assert looping, "with loop on, the replay is still playing after two passes"
    assert not errors, errors
