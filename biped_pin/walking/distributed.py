"""Run many independent jobs on local processes or on a Dask cluster, with a resumable journal.

:func:`distribute` maps a picklable top-level function over a list of picklable jobs (each a
tuple of positional arguments) and returns the results in job order, wherever they ran:

* ``scheduler=None``: local processes (``concurrent.futures``, ``workers`` of them; one runs
  the jobs in this process);
* ``scheduler="local"``: an embedded ``dask.distributed.LocalCluster`` (worker processes with
  one thread each, listening on 127.0.0.1 only; no dashboard: Dask's HTTP ports, which it
  always opens, take a free loopback port and serve no route), started and closed by the call;
* ``scheduler="tcp://HOST:PORT"``: a running Dask cluster (the package must be importable on its
  workers); the call fails with a :class:`~biped_pin.ParameterError` when the scheduler cannot
  be reached within ``connect_timeout``.

A ``journal`` file makes a long run resumable: each finished result is appended as one JSON line
(flushed and synced to disk) keyed by the job's index and a digest of the job; a rerun with the
same journal reuses those results and computes only the others. On ``KeyboardInterrupt`` the
pool or cluster is shut down (no child process outlives the call) and the exception propagates.

Dask is imported only when a Dask scheduler is asked for.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import hashlib
import importlib.util
import ipaddress
import json
import logging
import math
import multiprocessing
import os
import pickle
import re
import signal
import socket
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import BipedError, DependencyError, ParameterError

__all__ = [
    "CLUSTER_EXTRA",
    "DEFAULT_CONNECT_TIMEOUT",
    "JOURNAL_FORMAT",
    "MAX_WORKERS",
    "RunOptions",
    "check_scheduler",
    "distribute",
    "job_digest",
    "probe_scheduler",
    "require_dask",
]

#: Seconds to wait for a Dask scheduler (or an embedded cluster) to answer before giving up.
DEFAULT_CONNECT_TIMEOUT = 10.0
#: Most worker processes one call may start.
MAX_WORKERS = 1024
#: The journal's first line names its format.
JOURNAL_FORMAT = "biped-pin journal"
JOURNAL_VERSION = 1
#: Most characters of a scheduler address [-] (a longer one is not an address).
_MAX_ADDRESS = 1000
#: Seconds a stopped worker process gets to end after SIGTERM before it is killed.
TERMINATE_GRACE = 2.0
_LOCAL_HOST = "127.0.0.1"  # the embedded cluster listens here only
_MISSING = object()


# ------------------------------------------------------------------------- JSON for results
def _tag(value: Any) -> Any:
    """``value`` as strict JSON: tuples, non-finite floats and arrays are tagged objects."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else {"__float__": repr(v)}
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, np.ndarray):
        return {"__array__": [_tag(v) for v in value.tolist()], "dtype": value.dtype.str}
    if isinstance(value, tuple):
        return {"__tuple__": [_tag(v) for v in value]}
    if isinstance(value, list):
        return [_tag(v) for v in value]
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise ParameterError("a journal result's dict keys must be strings")
        return {"__dict__": {k: _tag(v) for k, v in value.items()}}
    raise ParameterError(
        f"a journal result must be JSON-like (numbers, strings, lists, tuples, dicts, arrays), "
        f"got {type(value).__name__}"
    )


def _untag(value: Any) -> Any:
    """The inverse of :func:`_tag`."""
    if isinstance(value, list):
        return [_untag(v) for v in value]
    if isinstance(value, dict):
        if "__float__" in value:
            return float(value["__float__"])
        if "__tuple__" in value:
            return tuple(_untag(v) for v in value["__tuple__"])
        if "__array__" in value:
            return np.array(_untag(value["__array__"]), dtype=np.dtype(value["dtype"]))
        if "__dict__" in value:
            return {k: _untag(v) for k, v in value["__dict__"].items()}
    return value


def _canonical(value: Any) -> Any:
    """A JSON-ready canonical form of a job, for its digest (floats exactly, as hex)."""
    if isinstance(value, (bool, np.bool_)):
        return ["b", bool(value)]
    if isinstance(value, (int, np.integer)):
        return ["i", int(value)]
    if isinstance(value, (float, np.floating)):
        return ["f", float(value).hex()]
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, enum.Enum):
        return ["e", type(value).__qualname__, _canonical(value.value)]
    if isinstance(value, np.ndarray):
        return ["a", value.dtype.str, list(value.shape), [_canonical(v) for v in value.ravel()]]
    if isinstance(value, (tuple, list)):
        return ["t", [_canonical(v) for v in value]]
    if isinstance(value, dict):
        items = sorted((repr(k), _canonical(v)) for k, v in value.items())
        return ["d", items]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = [(f.name, _canonical(getattr(value, f.name))) for f in dataclasses.fields(value)]
        return ["dc", type(value).__qualname__, fields]
    return ["p", pickle.dumps(value, protocol=4).hex()]


def job_digest(function: Callable, job: Sequence) -> str:
    """SHA-256 of a function's name and a job's canonical form (the journal's key of a job)."""
    name = f"{getattr(function, '__module__', '?')}.{getattr(function, '__qualname__', '?')}"
    text = json.dumps([name, _canonical(tuple(job))], separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


# --------------------------------------------------------------------------------- journal
class _Journal:
    """An append-only JSON-lines file of finished results (one line per result)."""

    def __init__(self, path: Path, function: Callable, total: int) -> None:
        self.path = path
        self.name = f"{function.__module__}.{function.__qualname__}"
        self.total = total
        self._fh = None

    def read(self) -> dict[tuple[int, str], Any]:
        """``{(index, digest): tagged result}`` of the results already journaled (several runs
        of the same function, with other jobs, may share a journal)."""
        if not self.path.exists():
            return {}
        if not self.path.is_file():
            raise ParameterError(f"journal {self.path} is not a file")
        try:
            text = self.path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ParameterError(f"cannot read journal {self.path}: {exc}") from exc
        lines = text.split("\n")
        if not text.strip():
            return {}
        try:
            header = json.loads(lines[0])
        except (json.JSONDecodeError, RecursionError) as exc:
            raise ParameterError(
                f"journal {self.path} is not a biped-pin journal (its first line is not JSON)"
            ) from exc
        if not isinstance(header, dict) or header.get("format") != JOURNAL_FORMAT:
            raise ParameterError(f"journal {self.path} is not a biped-pin journal")
        if header.get("function") != self.name:
            raise ParameterError(
                f"journal {self.path} holds results of {header.get('function')!r}, not of "
                f"{self.name!r}: give another journal file"
            )
        done: dict[tuple[int, str], Any] = {}
        for number, line in enumerate(lines[1:], start=2):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
                index, digest, result = record["index"], record["digest"], record["result"]
            except (json.JSONDecodeError, RecursionError, KeyError, TypeError) as exc:
                if number == len(lines):  # a last line cut short by a kill: recomputed
                    continue
                raise ParameterError(f"journal {self.path}: line {number} is malformed") from exc
            if isinstance(index, int) and isinstance(digest, str):
                done[(index, digest)] = result
        return done

    def open(self) -> None:
        new = not self.path.exists() or self.path.stat().st_size == 0
        if not self.path.parent.is_dir():
            raise ParameterError(f"cannot write journal {self.path}: its folder does not exist")
        try:
            self._fh = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - closed in close()
            if new:
                header = {"format": JOURNAL_FORMAT, "version": JOURNAL_VERSION}
                header.update(function=self.name, total=self.total)
                self._write(json.dumps(header))
            elif not self.path.read_bytes().endswith(b"\n"):
                self._write("")  # end a line cut short before appending
        except OSError as exc:
            self.close()
            raise ParameterError(f"cannot write journal {self.path}: {exc}") from exc

    def _write(self, line: str) -> None:
        if self._fh is None:
            raise ParameterError(f"journal {self.path} is not open")
        self._fh.write(line + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def append(self, index: int, digest: str, tagged: Any) -> None:
        line = json.dumps({"index": index, "digest": digest, "result": tagged}, allow_nan=False)
        try:
            self._write(line)
        except OSError as exc:
            raise ParameterError(f"cannot write journal {self.path}: {exc}") from exc

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


# ------------------------------------------------------------------------------- checking
def _check_workers(workers: object) -> int | None:
    if workers is None:
        return None
    if not isinstance(workers, int) or isinstance(workers, bool) or not 1 <= workers <= MAX_WORKERS:
        raise ParameterError(
            f"workers must be None or an integer from 1 to {MAX_WORKERS}, got {workers!r}"
        )
    return workers


def check_scheduler(scheduler: object) -> str | None:
    """``scheduler`` validated: None, ``"local"`` or ``"tcp://HOST:PORT"``.

    Raises:
        ParameterError: naming what is wrong with it.
    """
    if scheduler is None or scheduler == "local":
        return scheduler  # type: ignore[return-value]
    hint = "scheduler must be None, 'local' or a Dask scheduler address 'tcp://HOST:PORT'"
    if not isinstance(scheduler, str) or len(scheduler) > _MAX_ADDRESS:
        raise ParameterError(f"{hint}, got {scheduler!r}"[: _MAX_ADDRESS // 4])
    scheme, sep, rest = scheduler.partition("://")
    host, colon, port = rest.rpartition(":")
    if (
        not sep
        or scheme != "tcp"
        or not colon
        or not host
        or not port.isdecimal()
        or not port.isascii()
        or not 1 <= int(port) <= 65535
        or not _valid_host(host)
    ):
        raise ParameterError(f"{hint}, got {scheduler!r}")
    return scheduler


_LABEL = re.compile(r"^(?!-)[A-Za-z0-9-]{1,63}(?<!-)$")


def _valid_host(host: str) -> bool:
    """An IPv4 or bracketed IPv6 address, or a host name of RFC 1123 labels."""
    if host.startswith("[") and host.endswith("]"):
        try:
            ipaddress.IPv6Address(host[1:-1])
        except ValueError:
            return False
        return True
    if host.replace(".", "").isdecimal():  # all digits: an IPv4 address or nothing
        try:
            ipaddress.IPv4Address(host)
        except ValueError:
            return False
        return True
    return len(host) <= 253 and all(_LABEL.match(label) for label in host.split("."))


def probe_scheduler(address: str, timeout: float) -> None:
    """A Dask scheduler sends its handshake as soon as it accepts a connection: an address
    that accepts and then says nothing within ``timeout`` is not one (Dask's own connect
    timeout does not cover that wait, which then lasted forever).

    Raises:
        ParameterError: naming the address and what it did.
    """
    host, _, port = address.partition("://")[2].rpartition(":")
    host = host.strip("[]")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout) as sock:
            sock.settimeout(timeout)
            if not sock.recv(1):
                raise ParameterError(
                    f"the Dask scheduler at {address} closed the connection without a word"
                )
    except TimeoutError as exc:
        raise ParameterError(
            f"cannot reach a Dask scheduler at {address} within {timeout:g} s: it does not "
            "answer (is it a Dask scheduler?)"
        ) from exc
    except OSError as exc:
        raise ParameterError(
            f"cannot connect to the Dask scheduler at {address} within {timeout:g} s: {exc}"
        ) from exc


def _check_timeout(value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"connect_timeout must be a number of seconds > 0, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(f"connect_timeout must be a number of seconds > 0, got {value!r}")
    return float(value)


# ---------------------------------------------------------------------------- run options
@dataclass(frozen=True)
class RunOptions:
    """Where and how a study's many walks run: one validated object for every study.

    Every study (:func:`~biped_pin.kick_study`, :func:`~biped_pin.mismatch_study`,
    :func:`~biped_pin.basin_of_attraction`, :func:`~biped_pin.terrain_study`,
    :func:`~biped_pin.largest_ledge`, :func:`~biped_pin.torque_limit_study`,
    :func:`~biped_pin.build_library`, :func:`~biped_pin.analyze`) and :func:`distribute` take it
    as ``run=``. Their keyword arguments ``workers``, ``progress``, ``scheduler`` and ``journal``
    stay as a convenience: they are mapped onto a ``RunOptions`` (:meth:`resolve`), so they are
    validated here, once.

    Attributes:
        workers: processes (``None``: every core); for ``scheduler="local"`` the embedded
            cluster's workers; ignored for a scheduler address (its cluster has its own).
        scheduler: ``None`` (local processes), ``"local"`` (an embedded Dask ``LocalCluster``)
            or ``"tcp://HOST:PORT"`` (a running Dask scheduler).
        journal: a JSON-lines file that keeps every finished walk; a rerun with the same file
            computes only the others (an interrupted study resumes). Its folder must exist.
        progress: called as ``progress(done, total)`` as results come.

    Raises:
        ParameterError: for a worker count outside 1 to :data:`MAX_WORKERS`, a bad scheduler,
            a journal that is not a file path (or is a folder, or has no folder), or a progress
            that is not callable.
    """

    workers: int | None = None
    scheduler: str | None = None
    journal: str | os.PathLike | None = None
    progress: Callable[[int, int], None] | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        _check_workers(self.workers)
        check_scheduler(self.scheduler)
        if self.scheduler is not None:
            require_dask()  # before any work, naming the extra
        if self.journal is not None:
            if not isinstance(self.journal, (str, os.PathLike)):
                raise ParameterError(
                    f"journal must be None or a file path, got {type(self.journal).__name__}"
                )
            path = Path(self.journal)
            if path.is_dir():
                raise ParameterError(f"journal {path} is a folder; give the journal file's name")
            if not path.parent.is_dir():
                raise ParameterError(f"cannot write journal {path}: no folder {path.parent}")
        if self.progress is not None and not callable(self.progress):
            raise ParameterError(
                f"progress must be None or a function progress(done, total), got {self.progress!r}"
            )

    @classmethod
    def resolve(
        cls,
        run: object = None,
        *,
        workers: object = None,
        scheduler: object = None,
        journal: object = None,
        progress: object = None,
    ) -> RunOptions:
        """The one ``RunOptions`` of a call that takes ``run=`` and the keyword arguments.

        Args:
            run: a ``RunOptions``, or ``None``.
            workers: as the attribute (the convenience keyword argument).
            scheduler: likewise.
            journal: likewise.
            progress: likewise.

        Returns:
            ``run`` when given, else a ``RunOptions`` of the keyword arguments.

        Raises:
            ParameterError: for a ``run`` that is not a ``RunOptions``, both ``run`` and a
                keyword argument, or bad values.
        """
        given = {
            k: v
            for k, v in (
                ("workers", workers),
                ("scheduler", scheduler),
                ("journal", journal),
                ("progress", progress),
            )
            if v is not None
        }
        if run is None:
            return cls(**given)  # type: ignore[arg-type]
        if not isinstance(run, cls):
            raise ParameterError(f"run must be None or a RunOptions, got {type(run).__name__}")
        if given:
            raise ParameterError(
                f"give either run= or {', '.join(sorted(given))}, not both "
                "(put them in the RunOptions)"
            )
        return run


# --------------------------------------------------------------------------------- runners
def _worker_signals() -> None:
    """Worker initializer: Ctrl+C goes to the parent, which shuts the workers down; SIGTERM
    ends a worker at once (a forked worker may inherit a parent's handler that raises)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _call(function: Callable, job: tuple) -> Any:
    return function(*job)


def _run_processes(function, todo, count, on_result) -> None:
    """Local processes (fork where available: workers inherit the imported package)."""
    ctx = multiprocessing.get_context(
        "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    )
    pool = ProcessPoolExecutor(
        max_workers=min(count, len(todo)), mp_context=ctx, initializer=_worker_signals
    )
    clean = False
    try:
        pending = {pool.submit(_call, function, job): i for i, job in todo}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                i = pending.pop(fut)
                on_result(i, fut.result())
        clean = True
    finally:
        if clean:
            pool.shutdown(wait=True)
        else:  # interrupted or failed: stop the workers now, do not wait for their walks
            procs = list((getattr(pool, "_processes", None) or {}).values())
            for p in procs:
                if p.is_alive():
                    p.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            # The executor's manager thread reaps the stopped workers too: let it finish before
            # looking at them, or both threads wait on one pid and a live worker can look
            # reaped (a worker outlived the study about one run in five).
            manager = getattr(pool, "_executor_manager_thread", None)
            if manager is not None:
                manager.join(TERMINATE_GRACE)
            for p in procs:
                p.join(TERMINATE_GRACE)
                if p.is_alive():  # a worker that ignores SIGTERM
                    p.kill()
                    p.join()


#: What ``pip install`` adds for a Dask scheduler (the optional extra).
CLUSTER_EXTRA = "biped-pin[cluster]"


def require_dask() -> None:
    """Check that Dask's distributed scheduler is installed (the ``[cluster]`` extra).

    Raises:
        DependencyError: naming the extra to install.
    """
    # Found, not imported: Dask takes about a second to import, and the walks may not need it yet.
    missing = [name for name in ("dask", "distributed") if importlib.util.find_spec(name) is None]
    if missing:
        raise DependencyError(
            f"a Dask scheduler (--scheduler / scheduler=) needs {' and '.join(missing)}: pip "
            f"install '{CLUSTER_EXTRA}'; without a scheduler the walks run in local processes"
        )


def _dask():
    require_dask()
    from dask import config
    from distributed import Client, LocalCluster, as_completed

    return config, Client, LocalCluster, as_completed


#: Dask's HTTP routes (dashboard, health, metrics, ...): none, in the embedded cluster.
_NO_HTTP = {"distributed.scheduler.http.routes": [], "distributed.worker.http.routes": []}


def _run_dask(function, todo, scheduler, count, timeout, on_result) -> None:
    config, Client, LocalCluster, as_completed = _dask()
    cluster = client = None
    futures: dict = {}
    try:
        with config.set({"distributed.comm.timeouts.connect": f"{timeout}s", **_NO_HTTP}):
            if scheduler == "local":
                # Dask's scheduler and workers always open an HTTP port (dashboard_address=None
                # still meant 8787): on loopback, on a free port, serving no route at all.
                cluster = LocalCluster(
                    n_workers=count,
                    threads_per_worker=1,
                    processes=True,
                    host=_LOCAL_HOST,
                    dashboard_address=f"{_LOCAL_HOST}:0",
                    worker_dashboard_address=f"{_LOCAL_HOST}:0",
                    scheduler_kwargs={"dashboard": False},
                    silence_logs=logging.ERROR,
                )
                client = Client(cluster, timeout=timeout, set_as_default=False)
            else:
                probe_scheduler(scheduler, timeout)
                try:
                    client = Client(scheduler, timeout=timeout, set_as_default=False)
                except (OSError, TimeoutError) as exc:
                    raise ParameterError(
                        f"cannot connect to the Dask scheduler at {scheduler} within "
                        f"{timeout:g} s: {exc}"
                    ) from exc
        for i, job in todo:
            futures[client.submit(_call, function, job, pure=False)] = i
        for fut in as_completed(list(futures), loop=client.loop):
            on_result(futures[fut], fut.result())
    finally:
        if client is not None:
            if futures:
                with contextlib.suppress(Exception):  # best effort on the way out
                    client.cancel(list(futures))
            client.close()
        if cluster is not None:
            cluster.close()


def distribute(
    function: Callable[..., Any],
    jobs: Sequence[tuple],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    journal: str | os.PathLike | None = None,
    encode: Callable[[Any], Any] | None = None,
    decode: Callable[[Any], Any] | None = None,
    connect_timeout: float = DEFAULT_CONNECT_TIMEOUT,
    run: RunOptions | None = None,
) -> list[Any]:
    """``[function(*job) for job in jobs]``, in parallel, results in job order.

    Args:
        function: a picklable top-level function.
        jobs: tuples of positional arguments (picklable).
        scheduler: ``None`` (local processes), ``"local"`` (an embedded Dask ``LocalCluster``)
            or ``"tcp://HOST:PORT"`` (a running Dask scheduler).
        workers: processes (``None``: every core); for ``"local"`` the cluster's worker count.
            Ignored for a scheduler address (the cluster has its own workers).
        progress: called as ``progress(done, total)`` as results come (``done`` counts the
            results reused from the journal too).
        journal: a JSON-lines file of finished results; existing results whose job digest
            matches are reused, new ones are appended as they come.
        encode: result -> JSON-like value (numbers, strings, lists, tuples, dicts of str keys,
            arrays) for the journal; ``None``: the result itself.
        decode: the inverse of ``encode``; ``None``: identity.
        connect_timeout: seconds to wait for a Dask scheduler [s].
        run: ``scheduler``, ``workers``, ``progress`` and ``journal`` as one
            :class:`RunOptions` (give either it or those keyword arguments).

    Returns:
        The results, ``results[i] = function(*jobs[i])``.

    Raises:
        ParameterError: for a bad scheduler, worker count, journal or an unreachable scheduler.
        KeyboardInterrupt: after shutting down the workers; the journal keeps what finished.
        Exception: whatever ``function`` raised for a job (the other jobs are cancelled).
    """
    if not callable(function):
        raise ParameterError(f"function must be callable, got {type(function).__name__}")
    if not isinstance(jobs, (list, tuple)) or not all(isinstance(j, tuple) for j in jobs):
        raise ParameterError("jobs must be a list of tuples of positional arguments")
    opts = RunOptions.resolve(
        run, workers=workers, scheduler=scheduler, journal=journal, progress=progress
    )
    scheduler, journal, progress = opts.scheduler, opts.journal, opts.progress
    count = opts.workers or (os.cpu_count() or 1)
    timeout = _check_timeout(connect_timeout)
    for name, fn in (("encode", encode), ("decode", decode)):
        if fn is not None and not callable(fn):
            raise ParameterError(f"{name} must be None or a function, got {fn!r}")
    enc = encode or (lambda r: r)
    dec = decode or (lambda r: r)
    n = len(jobs)
    results: list[Any] = [None] * n
    digests = [job_digest(function, job) for job in jobs] if journal is not None else []
    book = None
    have: set[int] = set()
    if journal is not None:
        book = _Journal(Path(journal), function, n)
        journaled = book.read()
        for i in range(n):
            tagged = journaled.get((i, digests[i]), _MISSING)
            if tagged is not _MISSING:
                try:
                    results[i] = dec(_untag(tagged))
                except (BipedError, TypeError, ValueError, KeyError):
                    continue  # a stale line: the job is computed again
                have.add(i)
    todo = [(i, tuple(job)) for i, job in enumerate(jobs) if i not in have]
    done = [len(have)]

    def on_result(i: int, result: Any) -> None:
        results[i] = result
        if book is not None:
            book.append(i, digests[i], _tag(enc(result)))
        done[0] += 1
        if progress is not None:
            progress(done[0], n)

    if not todo:
        return results
    if book is not None:
        book.open()
    try:
        if scheduler is not None:
            _run_dask(function, todo, scheduler, count, timeout, on_result)
        elif count == 1 or len(todo) == 1:
            for i, job in todo:
                on_result(i, function(*job))
        else:
            _run_processes(function, todo, count, on_result)
    finally:
        if book is not None:
            book.close()
    return results
