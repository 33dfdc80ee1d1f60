"""A walk's browser replay shown inside a Jupyter notebook: :func:`inline_replay`.

The replay is the same self-contained page as :func:`~biped_pin.views.visualization.
export_walk_html` writes, carried in an ``<iframe srcdoc=...>``: it plays in the notebook, in
a notebook rendered to HTML (the documentation's tutorials) and offline, with no server.
"""

from __future__ import annotations

import html
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from ..robot.model import PlanarBiped
from ..walking.results import WalkResult
from .visualization import DEFAULT_FPS, VisualizationError, export_walk_html

__all__ = ["DEFAULT_HEIGHT_PX", "InlineReplay", "inline_replay"]

#: Height of the replay's frame in the notebook [px] (the width is the cell's).
DEFAULT_HEIGHT_PX = 480
#: The tallest frame accepted [px].
MAX_HEIGHT_PX = 4000


@dataclass(frozen=True)
class InlineReplay:
    """A replay page that a notebook shows inline (its ``_repr_html_``).

    Attributes:
        page: the self-contained HTML page of the replay.
        height: height of the frame [px].
        title: what the page's title says (robot, steps, status).
    """

    page: str = field(repr=False)
    height: int = DEFAULT_HEIGHT_PX
    title: str = ""

    def __repr__(self) -> str:
        return f"InlineReplay({self.title!r}, {len(self.page) / 1e6:.1f} MB, height={self.height})"

    def _repr_html_(self) -> str:
        return (
            f'<iframe title="{html.escape(self.title)}" srcdoc="{html.escape(self.page)}" '
            f'style="width: 100%; height: {self.height}px; border: 0;" '
            'sandbox="allow-scripts"></iframe>'
        )


def inline_replay(
    biped: PlanarBiped,
    walk: WalkResult,
    fps: int = DEFAULT_FPS,
    height: int = DEFAULT_HEIGHT_PX,
) -> InlineReplay:
    """The walk's replay, for a notebook to show inline (the last expression of a cell).

    Args:
        biped: the robot that walked.
        walk: the walk (:func:`~biped_pin.simulate`).
        fps: frames per second of the replay.
        height: height of the frame in the notebook [px].

    Returns:
        An :class:`InlineReplay`; its ``page`` is what ``export_walk_html`` writes.

    Raises:
        VisualizationError: for a bad height, or when meshcat fails.
    """
    if isinstance(height, bool) or not isinstance(height, int) or not 1 <= height <= MAX_HEIGHT_PX:
        raise VisualizationError(
            f"height must be an integer number of pixels in [1, {MAX_HEIGHT_PX}], got {height!r}"
        )
    with tempfile.TemporaryDirectory(prefix="biped-pin-replay-") as folder:
        path = export_walk_html(biped, walk, Path(folder) / "walk.html", fps=fps)
        page = path.read_text(encoding="utf-8")
    start, end = page.find("<title>"), page.find("</title>")
    title = html.unescape(page[start + len("<title>") : end]) if 0 <= start < end else ""
    return InlineReplay(page=page, height=height, title=title)
