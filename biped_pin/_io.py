"""Atomic file writing shared by every writer of the package (internal).

A file is written to a temporary name in its destination folder and renamed over the
destination only when complete, so a crash or a full disk never leaves a half-written file; the
temporary file is removed on any failure. The result gets the permissions of an ordinary new file
(``0o666`` less the umask), which ``mkstemp``'s 0600 would not give.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from .exceptions import BipedError

try:  # Python 3.11+
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(
    path: str | os.PathLike,
    write: Callable[[str], None],
    error: type[BipedError],
    what: str = "file",
    suffix: str = ".tmp",
) -> Path:
    """Call ``write(temporary_path)`` and move the result to ``path`` atomically.

    Args:
        path: destination; its folder must exist.
        write: writes the complete file at the temporary path it is given.
        error: the package exception to raise on failure.
        what: what is written, for the message.
        suffix: suffix of the temporary file (some writers choose the format by it).

    Raises:
        error: when the folder does not exist or the file cannot be written.
    """
    dest = Path(path)
    if not dest.parent.is_dir():
        raise error(f"cannot write {what} to {dest}: folder {dest.parent} does not exist")
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=suffix, dir=dest.parent)
        os.close(fd)
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, dest)
        tmp = None
    except OSError as exc:
        raise error(f"cannot write {what} to {dest}: {exc}") from exc
    finally:
        if tmp is not None:  # never leave a half-written temporary file behind
            Path(tmp).unlink(missing_ok=True)
    return dest


def atomic_write_text(
    path: str | os.PathLike, text: str, error: type[BipedError], what: str = "file"
) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; see :func:`atomic_write`."""

    def write(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)

    return atomic_write(path, write, error, what)


@contextlib.contextmanager
def all_or_nothing(folder: str | os.PathLike, error: type[BipedError]) -> Iterator[Path]:
    """A staging folder whose files appear in ``folder`` together when the block ends, or none
    of them when it raises (and ``folder`` itself is removed again if the block made it).

    Args:
        folder: the destination folder (made, with its parents, if it does not exist).
        error: the package exception to raise when the folder cannot be made.

    Yields:
        The staging folder (inside ``folder``: the final moves are renames).
    """
    dest = Path(folder)
    made = []
    for part in reversed([dest, *dest.parents]):
        if not part.exists():
            made.append(part)
    try:
        dest.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=dest))
    except OSError as exc:
        raise error(f"cannot create the output folder {dest}: {exc}") from exc
    done = False
    try:
        yield stage
        for item in sorted(stage.iterdir()):
            os.replace(item, dest / item.name)
        done = True
    finally:
        shutil.rmtree(stage, ignore_errors=True)
        if not done:  # leave nothing: the folders this call made, emptied again
            for part in reversed(made):
                with contextlib.suppress(OSError):
                    part.rmdir()


def read_text_file(path: Path, what: str, error: type[BipedError]) -> str:
    """The UTF-8 text of the file ``path``, or ``error`` naming ``what`` (``"gait file"``):
    ``"<what> not found: <path>"`` for a missing file or a folder, ``"cannot read <what>
    <path>: ..."`` for one that cannot be read or is not UTF-8."""
    if not path.is_file():
        raise error(f"{what} not found: {path}")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"cannot read {what} {path}: {exc}") from exc


def parse_toml(text: str, what: str, error: type[BipedError]) -> dict:
    """TOML text as a dict, or ``error`` naming ``what`` (bad TOML, or nested deeper than the
    parser recurses: Python's ``RecursionError`` never escapes)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{what} is not valid TOML: {exc}") from exc
    except RecursionError as exc:
        raise error(f"{what} is nested too deeply to be read") from exc


def parse_json(text: str, what: str, error: type[BipedError]) -> object:
    """JSON text as Python values, or ``error`` naming ``what`` (bad JSON, or nested deeper
    than the parser recurses)."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(f"{what} is not valid JSON: {exc}") from exc
    except RecursionError as exc:
        raise error(f"{what} is nested too deeply to be read") from exc
