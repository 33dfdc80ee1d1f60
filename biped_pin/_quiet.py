"""Silence C and Python output of third-party parsers (internal).

urdfdom (inside Pinocchio) prints warnings to the process's stdout and stderr; a CLI
that promises one error line must not let them through. :func:`quiet` redirects file
descriptors 1 and 2 (and ``sys.stdout``/``sys.stderr``) to a temporary file and hands back
what was printed, so an error message can still quote it.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
from collections.abc import Iterator

__all__ = ["quiet"]

#: How much of the silenced output an error message may quote [characters].
MAX_QUOTED = 500


@contextlib.contextmanager
def quiet() -> Iterator[list[str]]:
    """Run the block with stdout and stderr silenced; the list receives what they printed."""
    captured: list[str] = []
    with tempfile.TemporaryFile(mode="w+b") as sink:
        try:
            saved = [os.dup(1), os.dup(2)]
        except OSError:  # no real descriptors (an embedding host): silence Python only
            saved = None
        py_out, py_err = sys.stdout, sys.stderr
        text = io.StringIO()
        try:
            for stream in (sys.stdout, sys.stderr):
                with contextlib.suppress(Exception):
                    stream.flush()
            if saved is not None:
                os.dup2(sink.fileno(), 1)
                os.dup2(sink.fileno(), 2)
            sys.stdout = sys.stderr = text
            yield captured
        finally:
            sys.stdout, sys.stderr = py_out, py_err
            if saved is not None:
                os.dup2(saved[0], 1)
                os.dup2(saved[1], 2)
                for fd in saved:
                    os.close(fd)
            sink.seek(0)
            raw = sink.read().decode("utf-8", "replace") + text.getvalue()
            captured.append(raw.strip()[:MAX_QUOTED])
