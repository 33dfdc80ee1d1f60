"""Example 6: the walk as a meshcat animation, in a self-contained HTML page.

Run: ``python examples/06_browser_replay.py``. Writes ``example_output/walk.html``
(``BIPED_PIN_EXAMPLE_OUT`` overrides the folder): open it in any browser, from ``file://``, no
server needed; meshcat's "Animations" panel has the time slider. Each physical leg keeps its
colour across steps (blue: the leg that starts on the ground; orange: the other) and the
footprints show where each foot landed. With Chromium and the playwright package present, a
screenshot of the page is saved beside it. ``biped-pin view`` plays the same animation live.
"""

import os
import shutil
import time
from pathlib import Path

import biped_pin
from biped_pin.views.visualization import export_walk_html

OUT = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example_output"))
OUT.mkdir(parents=True, exist_ok=True)

biped = biped_pin.ThreeLinkBiped()
gait = biped_pin.default_gait()
controller = biped_pin.FeedbackLinearization(biped, gait)
orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
walk = biped_pin.simulate(biped, controller, gait.state(gait.q1_plus, orbit.dq1_plus), steps=10)
print(walk.message)

page = export_walk_html(biped, walk, OUT / "walk.html")
print(f"wrote {page} ({page.stat().st_size / 1e6:.1f} MB); open it in a browser")

chromium = shutil.which("chromium")
try:
    from playwright.sync_api import sync_playwright
except ImportError:
    sync_playwright = None
if chromium and sync_playwright is not None:
    args = [
        "--headless=new",
        "--no-sandbox",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
    ]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=args)
        view = browser.new_page(viewport={"width": 1200, "height": 500})
        view.goto(page.resolve().as_uri())
        view.wait_for_selector("canvas")
        time.sleep(3.0)  # let the animation play into its second step
        view.screenshot(path=str(OUT / "walk_browser.png"))
        browser.close()
    print("wrote", OUT / "walk_browser.png")
else:
    print("no chromium/playwright here: skipped the screenshot")
