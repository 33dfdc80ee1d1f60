"""Example 6: the walk as a meshcat animation, in a self-contained HTML page.

Run: ``python examples/06_browser_replay.py``. Writes ``example_output/walk.html``
(``BIPED_PIN_EXAMPLE_OUT`` overrides the folder): open it in any browser, from ``file://``, no
server needed; meshcat's "Animations" panel has the time slider. Each physical leg keeps its
colour across steps (blue: the leg that starts on the ground; orange: the other) and the
footprints show where each foot landed. With Chromium and the playwright package present, a
screenshot of the page is saved beside it. ``biped-pin view`` plays the same animation live.
"""

import os
from pathlib import Path

import biped_pin
from biped_pin.views.visualization import VisualizationError, export_walk_html, save_screenshot

OUT = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example_output"))
OUT.mkdir(parents=True, exist_ok=True)

biped = biped_pin.ThreeLinkBiped()
gait = biped_pin.default_gait()
controller = biped_pin.FeedbackLinearization(biped, gait)
orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
walk = biped_pin.simulate(
    biped, controller, gait.state(gait.theta_plus, orbit.dtheta_plus), steps=10
)
print(walk.message)

page = export_walk_html(biped, walk, OUT / "walk.html")
print(f"wrote {page} ({page.stat().st_size / 1e6:.1f} MB); open it in a browser")

try:
    print("wrote", save_screenshot(page, OUT / "walk_browser.png", delay=3.0))
except VisualizationError as exc:  # no Chromium or playwright here
    print(f"skipped the screenshot: {exc}")
