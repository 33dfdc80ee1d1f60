"""The package's two loggers of what a long run is doing (standard :mod:`logging`, so a script
sees them like any library's): :data:`COMPILE_LOG` and :data:`PROGRESS_LOG`.

Both log at INFO; nothing is shown until a handler is added. The CLI adds one on a terminal's
stderr (``--quiet`` leaves it out).
"""

from __future__ import annotations

import logging

__all__ = ["COMPILE_LOG", "PROGRESS_LOG"]

#: Announces a kernel compile before it starts (with its estimate), says it is still going
#: while it runs, and when it ended. A cache hit says nothing.
COMPILE_LOG = logging.getLogger("biped_pin.compile")

#: The stages of a long computation (analysis, cross-check, sweeps): one line per stage, with
#: counts where it has them.
PROGRESS_LOG = logging.getLogger("biped_pin.progress")
