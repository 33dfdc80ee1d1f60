"""The ``biped-pin`` command line: a thin layer over the API.

Subcommands: ``walk`` (the main job: simulate, write figures and an HTML replay), ``optimize``,
``library``, ``analyze``, ``view``, ``seed``, ``crosscheck`` (MuJoCo against the rigid
prediction) and ``info``. Every subcommand has ``--help`` and ``--json``; what a subcommand
computes is an API call (:func:`~biped_pin.analyze`, :func:`~biped_pin.optimize_gait`,
:func:`~biped_pin.build_library`, ...) and its ``--json`` is that result's ``to_dict()`` (or
:mod:`biped_pin.walking.reports` for the results that have none) through the package's one JSON
codec, :mod:`biped_pin.codec`.

One module per subcommand: :mod:`~biped_pin.cli.walk` (``walk``, ``view``),
:mod:`~biped_pin.cli.design` (``optimize``, ``library``), :mod:`~biped_pin.cli.analyze`,
:mod:`~biped_pin.cli.crosscheck`, :mod:`~biped_pin.cli.info` (``info``, ``seed``); what they
share is :mod:`~biped_pin.cli.common`, the parser :mod:`~biped_pin.cli.parser`, the entry point
:mod:`~biped_pin.cli.app`.

Exit codes: 0 success; 1 the job ran but did not succeed (a walk that fell, an infeasible
optimization, an unstable gait, a library speed that failed); 2 bad input (missing or malformed
file, bad option), with a one-line reason on stderr; 130 interrupted (Ctrl+C), with one line.
"""

from __future__ import annotations

from .app import main
from .parser import build_parser

__all__ = ["build_parser", "main"]
