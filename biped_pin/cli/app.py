"""``main``: parse the command line, run the subcommand, turn errors into exit codes."""

from __future__ import annotations

import logging
import sys
from collections.abc import Sequence

from .._jit import COMPILE_LOG
from ..exceptions import BipedError
from .common import EXIT_INTERRUPTED, EXIT_OK, report_error
from .parser import build_parser

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``biped-pin``; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(json_errors="--json" in argv)
    args, extra = parser.parse_known_args(argv)
    if extra:  # report unknown arguments against the subcommand's own help
        commands = getattr(parser, "commands", {})
        (commands.get(args.command) or parser).error(f"unrecognized arguments: {' '.join(extra)}")
    if args.command is None:
        parser.print_help()
        return EXIT_OK
    # A compile is said on a terminal's stderr, one line before it starts and one when done
    # (piped or captured, stderr keeps to the one-line errors scripts read).
    announce = logging.StreamHandler(sys.stderr)
    announce.setFormatter(logging.Formatter("biped-pin: %(message)s"))
    level = COMPILE_LOG.level
    if sys.stderr.isatty():
        COMPILE_LOG.addHandler(announce)
        COMPILE_LOG.setLevel(logging.INFO)
    try:
        return int(args.func(args))
    except BipedError as exc:
        return report_error(str(exc), bool(getattr(args, "json", False)))
    except KeyboardInterrupt:
        journal = getattr(args, "journal", None)
        kept = f"; the finished walks are in {journal}, rerun with it to resume" if journal else ""
        print(f"biped-pin: interrupted{kept}", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        COMPILE_LOG.removeHandler(announce)
        COMPILE_LOG.setLevel(level)
