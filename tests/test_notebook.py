"""inline_replay: the walk's replay page, carried inline for a notebook."""

from __future__ import annotations

import html

import pytest

import biped_pin
from biped_pin.views.notebook import inline_replay
from biped_pin.views.visualization import VisualizationError, export_walk_html


@pytest.fixture(scope="module")
def short_walk(biped, gait, controller, orbit):
    x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
    return biped_pin.simulate(biped, controller, x0, steps=2)


def test_the_inline_page_is_the_exported_page(biped, short_walk, tmp_path):
    replay = inline_replay(biped, short_walk, height=300)
    written = export_walk_html(biped, short_walk, tmp_path / "walk.html")
    assert replay.page == written.read_text(encoding="utf-8")  # the same bytes, deterministic
    frame = replay._repr_html_()
    assert frame.startswith("<iframe ") and frame.endswith("</iframe>")
    assert 'srcdoc="' + html.escape(replay.page) + '"' in frame
    assert "height: 300px" in frame
    assert "2 steps" in replay.title and "completed" in replay.title
    assert len(repr(replay)) < 200


@pytest.mark.parametrize("height", [0, -5, 1.5, True, 10**6])
def test_a_bad_height_is_refused(biped, short_walk, height):
    with pytest.raises(VisualizationError, match="height must be an integer"):
        inline_replay(biped, short_walk, height=height)
