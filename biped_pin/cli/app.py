"""``main``: parse the command line, run the subcommand, turn errors into exit codes."""

from __future__ import annotations

import argparse
import logging
import signal
import sys
from collections.abc import Sequence

import numpy as np

from .._log import COMPILE_LOG, PROGRESS_LOG
from ..exceptions import BipedError
from .base import EXIT_INTERRUPTED, EXIT_OK, report_error, robot_option_error
from .parser import build_parser, command_of

__all__ = ["main"]


#: The signals a command ends on like on Ctrl+C.
_ENDING_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def _ignore_unraisable(unraisable: object) -> None:
    """``sys.unraisablehook`` for a process that is ending on an interrupt."""


def given_empty(command: argparse.ArgumentParser, args: argparse.Namespace) -> str | None:
    """The first option of ``command`` given an empty (or blank) text, or None."""
    for action in command._actions:  # argparse's documented attribute has no public form
        value = getattr(args, action.dest, None)
        values = value if isinstance(value, list) else [value]
        if action.option_strings and any(isinstance(v, str) and not v.strip() for v in values):
            return "/".join(action.option_strings)
    return None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``biped-pin``; returns the exit code."""
    command_line = argv is None  # the console script, not a call from Python
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(json_errors="--json" in argv, command=command_of(argv))
    args, extra = parser.parse_known_args(argv)
    if extra:  # report unknown arguments against the subcommand's own help
        commands = getattr(parser, "commands", {})
        (commands.get(args.command) or parser).error(f"unrecognized arguments: {' '.join(extra)}")
    if args.command is None:
        parser.print_help()
        return EXIT_OK
    command = getattr(parser, "commands", {}).get(args.command)
    empty = given_empty(command, args) if command is not None else None
    if empty is not None:  # an option given is an option used or refused
        command.error(f"{empty} is empty: give it a value or leave the option out")
    robot_problem = robot_option_error(args)
    if robot_problem is not None:  # before any work: a URDF never goes without its description
        command.error(robot_problem)
    # Compiles and the stages of long runs are said on a terminal's stderr (piped or captured,
    # stderr keeps to the one-line errors scripts read); --quiet keeps a terminal quiet too.
    announce = logging.StreamHandler(sys.stderr)
    # On a terminal a line starts by clearing the line: a progress bar drawn there (optimize's,
    # library's) gives way to it, and is drawn again below at its next update.
    announce.setFormatter(logging.Formatter("\r\033[Kbiped-pin: %(message)s"))
    loggers = (COMPILE_LOG, PROGRESS_LOG)
    levels = [log.level for log in loggers]
    # SIGTERM and SIGHUP end a command as Ctrl+C does: its worker processes, servers and
    # temporary files are cleaned up on the way out (the default handler would leave workers
    # running, re-parented, after the command is gone).
    previous = {sig: signal.getsignal(sig) for sig in _ENDING_SIGNALS}
    for sig in _ENDING_SIGNALS:
        signal.signal(sig, _interrupt)
    if sys.stderr.isatty() and not getattr(args, "quiet", False):
        for log in loggers:
            log.addHandler(announce)
            log.setLevel(logging.INFO)
    try:
        # numpy's floating-point warnings of a near-degenerate gait stay out of stderr: what
        # went wrong is the command's own one-line error (or its table).
        with np.errstate(all="ignore"):
            return int(args.func(args))
    except BipedError as exc:
        return report_error(str(exc), bool(getattr(args, "json", False)))
    except KeyboardInterrupt:
        journal = getattr(args, "journal", None)
        kept = f"; the finished walks are in {journal}, rerun with it to resume" if journal else ""
        print(f"biped-pin: interrupted{kept}", file=sys.stderr)
        # An interrupt inside a compile leaves llvmlite objects half made, whose destructors
        # complain as the process ends: the one line above is the command's last word. Only
        # on the command line itself (argv from sys.argv), whose process is ending.
        if command_line:
            sys.unraisablehook = _ignore_unraisable
        return EXIT_INTERRUPTED
    finally:
        for log, level in zip(loggers, levels, strict=True):
            log.removeHandler(announce)
            log.setLevel(level)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
