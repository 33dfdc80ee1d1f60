"""The package's two loggers of what a long run is doing (standard :mod:`logging`, so a script
sees them like any library's): :data:`COMPILE_LOG` and :data:`PROGRESS_LOG`.

Both log at INFO; nothing is shown until a handler is added. The CLI adds one on a terminal's
stderr (``--quiet`` leaves it out).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable

__all__ = ["COMPILE_LOG", "COUNT_LINES", "PROGRESS_LOG", "count_progress"]

#: Announces a kernel compile before it starts (with its estimate), says it is still going
#: while it runs, and when it ended. A cache hit says nothing.
COMPILE_LOG = logging.getLogger("biped_pin.compile")

#: The stages of a long computation (analysis, cross-check, sweeps): one line per stage, with
#: counts where it has them.
PROGRESS_LOG = logging.getLogger("biped_pin.progress")


#: A counter says at most this many lines per stage (a basin is dozens of walks) [-].
COUNT_LINES = 10


def count_progress(stage: str) -> Callable[[int, int], None]:
    """A ``progress(done, total)`` callback that says ``stage: done/total`` on
    :data:`PROGRESS_LOG`, about :data:`COUNT_LINES` times per stage and at its end.

    Args:
        stage: what is being counted, in words (``"analyze: kicks"``).
    """

    def progress(done: int, total: int) -> None:
        every = max(1, math.ceil(total / COUNT_LINES))
        if done == total or done % every == 0:
            PROGRESS_LOG.info("%s: %d/%d walks done", stage, done, total)

    return progress
