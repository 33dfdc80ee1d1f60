"""What the parser and the entry point need, without the dynamics stack: exit codes, default
output names, the one-line error and the parser class (``biped-pin --help`` imports only this)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..codec import dumps
from ..exceptions import BipedError

__all__ = [
    "CONTROLLERS",
    "DEFAULT_ANALYZE_OUT",
    "DEFAULT_CROSSCHECK_OUT",
    "DEFAULT_LIBRARY_OUT",
    "DEFAULT_LIBRARY_SPEEDS",
    "DEFAULT_OUT",
    "EXAMPLE_ROBOT",
    "EXIT_BAD_INPUT",
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "Parser",
    "UsageError",
    "description_hint",
    "output_file",
    "output_folder",
    "report_error",
    "robot_option_error",
]

#: The CLI's --controller choices.
CONTROLLERS = ("fl", "clf-qp", "pd")

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for Ctrl+C

DEFAULT_OUT = "biped-pin-walk"  # folder of `walk`'s figures and replay
DEFAULT_ANALYZE_OUT = "biped-pin-analyze"  # folder of `analyze`'s figures
DEFAULT_CROSSCHECK_OUT = "biped-pin-crosscheck"  # folder of `crosscheck`'s figure and replays
DEFAULT_LIBRARY_OUT = "gait-library.json"  # library's file
#: ``library``'s default speed grids ``low:high:step`` [m/s] for the shipped robots: the 3-link
#: biped's free optimum walks about 0.50 m/s and the range below verifies entirely (0.35 and
#: slower are infeasible: stall or slope limits); RABBIT's shipped gait walks 0.27 m/s.
DEFAULT_LIBRARY_SPEEDS = {"three_link": "0.3:1.2:0.05", "rabbit": "0.2:1.3:0.05"}


class UsageError(BipedError):
    """A command-line option is malformed."""


def output_file(text: str, option: str = "--out") -> Path:
    """The file an option names, checked before any work: its folder exists and is writable,
    it is not a folder, and ``a/../b`` is ``b`` (nothing is made on the way).

    Raises:
        UsageError: naming what is wrong.
    """
    path = Path(os.path.normpath(text))
    if path.is_dir():
        raise UsageError(f"{option} {text} is a folder; give a file's name")
    if not path.parent.is_dir():
        raise UsageError(f"cannot write {text}: folder {path.parent} does not exist")
    if not os.access(path.parent, os.W_OK | os.X_OK) or (
        path.exists() and not os.access(path, os.W_OK)
    ):
        raise UsageError(f"cannot write {text}: permission denied")
    return path


def output_folder(text: str, option: str = "--out") -> Path:
    """The folder an option names, checked before any work: not a file, and it or the nearest
    folder above it that exists is writable (it is made only when something is written into
    it; ``a/../b`` is ``b``).

    Raises:
        UsageError: naming what is wrong.
    """
    path = Path(os.path.normpath(text))
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option} {text} is a file, not a folder")
    anchor = path
    while not anchor.exists() and anchor != anchor.parent:
        anchor = anchor.parent
    if not anchor.is_dir():
        raise UsageError(f"cannot write into {text}: {anchor} is a file, not a folder")
    if not os.access(anchor, os.W_OK | os.X_OK):
        raise UsageError(f"cannot write into {text}: {anchor} is not writable")
    return path


def report_error(message: str, json_output: bool) -> int:
    """One line on stderr, and with ``--json`` the same as a JSON object on stdout."""
    print(f"biped-pin: error: {message}", file=sys.stderr)
    if json_output:
        print(dumps({"error": message, "exit_code": EXIT_BAD_INPUT}, indent=None))
    return EXIT_BAD_INPUT


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error (and exit code 2) instead of usage plus message."""

    def __init__(self, *args, json_errors: bool = False, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.json_errors = json_errors

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.exit(report_error(f"{message} (see {self.prog} --help)", self.json_errors))


#: The shipped robot whose description the errors that ask for one point to.
EXAMPLE_ROBOT = "rabbit"


def description_hint() -> str:
    """Where a description comes from: the installed shipped one's path, to copy."""
    # Imported here: only an error needs it, and --help must not load the robot layer.
    from ..robot.writers import shipped_robot_files

    return f"copy a shipped one, e.g. {shipped_robot_files(EXAMPLE_ROBOT)[1]}"


def robot_option_error(args: argparse.Namespace) -> str | None:
    """What is wrong with the robot options (``--urdf``, ``--description``, ``--robot``) of any
    command, before any work, or None.

    A URDF never goes without its description: the description names the legs, feet and torso,
    and no default fits another robot's URDF (the shipped 3-link biped's would only report that
    its joints are not in the file).
    """
    urdf, description = getattr(args, "urdf", None), getattr(args, "description", None)
    if urdf is not None and getattr(args, "robot", None) is not None:
        return "give either --robot or --urdf, not both"
    if urdf is not None and description is None:
        return (
            f"--urdf needs --description (the TOML robot description beside the URDF: "
            f"legs, feet, torso; {description_hint()})"
        )
    if description is not None and urdf is None:
        return "--description needs --urdf (the robot's URDF)"
    return None
