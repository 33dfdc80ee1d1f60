"""distribute(): local processes, a two-worker Dask LocalCluster, the journal and Ctrl+C."""

from __future__ import annotations

import json
import multiprocessing
import os
import time
from pathlib import Path

import numpy as np
import pytest

import biped_pin
from biped_pin.walking.distributed import check_scheduler, distribute, job_digest

try:
    import psutil
except ImportError:  # pragma: no cover - psutil comes with distributed
    psutil = None

STEPS = 8  # steps per walk: short walks, the same ones on every scheduler


def _kicks() -> np.ndarray:
    k = np.zeros((6, 6))
    k[:, 3] = np.linspace(-0.25, 0.25, 6)  # velocity kicks on dq1 [rad/s], some fall
    return k


def _same(a: list, b: list) -> None:
    """Trials equal field by field (arrays exactly)."""
    assert len(a) == len(b)
    for s, t in zip(a, b, strict=True):
        assert s.status == t.status
        assert s.steps_completed == t.steps_completed
        np.testing.assert_array_equal(s.dtheta_minus, t.dtheta_minus)
        assert s.converged == t.converged
        assert np.array_equal([s.rate, s.final_error], [t.rate, t.final_error], equal_nan=True)
        assert tuple(s.perturbation) == tuple(t.perturbation)


def _children() -> list:
    if psutil is not None:
        return psutil.Process().children(recursive=True)
    return multiprocessing.active_children()


def _live_workers() -> list:
    """Worker processes of this test process still running, as the OS sees them: /proc where
    there is one (multiprocessing's own list can keep a worker that another thread reaped: its
    pid is gone but its record says "started"), else multiprocessing's list."""
    proc = Path("/proc")
    if not proc.is_dir():
        return multiprocessing.active_children()
    me, live = str(os.getpid()), []
    for status in proc.glob("[0-9]*/status"):
        try:
            fields = dict(
                line.split(":", 1) for line in status.read_text().splitlines() if ":" in line
            )
        except OSError:  # ended while we looked
            continue
        state = fields.get("State", "").strip()[:1]  # Z: a zombie, X: dead
        if fields.get("PPid", "").strip() == me and state not in ("Z", "X", ""):
            live.append(int(status.parent.name))
    return live


@pytest.fixture(scope="module")
def local_study(biped, controller):
    """The kick study in this process (workers=1): the reference of every other run."""
    return biped_pin.kick_study(biped, controller, _kicks(), steps=STEPS, workers=1)


def test_local_study_has_falls_and_survivors(local_study):
    survived = [t.survived for t in local_study.trials]
    assert any(survived) and not all(survived)  # the comparison covers both kinds of trial


def test_two_local_processes_equal_one(biped, controller, local_study):
    study = biped_pin.kick_study(biped, controller, _kicks(), steps=STEPS, workers=2)
    _same(study.trials, local_study.trials)


def test_a_two_worker_local_cluster_gives_the_local_results(biped, controller, local_study):
    from distributed import LocalCluster

    cluster = LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    )
    try:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        done = []
        study = biped_pin.kick_study(
            biped,
            controller,
            _kicks(),
            steps=STEPS,
            scheduler=cluster.scheduler_address,
            progress=lambda k, n: done.append((k, n)),
        )
    finally:
        cluster.close()
    _same(study.trials, local_study.trials)
    assert done[-1] == (len(_kicks()), len(_kicks()))


def test_an_embedded_cluster_is_closed_with_the_call(biped, controller, local_study):
    before = {p.pid for p in _children()}
    study = biped_pin.kick_study(
        biped, controller, _kicks()[:3], steps=STEPS, scheduler="local", workers=2
    )
    _same(study.trials, local_study.trials[:3])
    time.sleep(0.5)
    assert {p.pid for p in _children()} <= before


class _StopAfter:
    """A progress callback that presses Ctrl+C after ``k`` results."""

    def __init__(self, k: int) -> None:
        self.k = k

    def __call__(self, done: int, total: int) -> None:
        if done >= self.k:
            raise KeyboardInterrupt


@pytest.mark.parametrize("workers", [1, 2])
def test_an_interrupted_study_resumes_from_its_journal(
    biped, controller, local_study, tmp_path, workers
):
    journal = tmp_path / "kicks.jsonl"
    k = 2
    with pytest.raises(KeyboardInterrupt):
        biped_pin.kick_study(
            biped,
            controller,
            _kicks(),
            steps=STEPS,
            workers=workers,
            journal=journal,
            progress=_StopAfter(k),
        )
    time.sleep(0.2)
    assert not multiprocessing.active_children()  # the pool's workers were stopped
    lines = journal.read_text().splitlines()
    header, records = json.loads(lines[0]), [json.loads(line) for line in lines[1:]]
    assert header["format"] == "biped-pin journal"
    assert len(records) >= k
    kept = {r["index"] for r in records}
    calls = []
    study = biped_pin.kick_study(
        biped,
        controller,
        _kicks(),
        steps=STEPS,
        workers=workers,
        journal=journal,
        progress=lambda d, n: calls.append(d),
    )
    assert len(calls) == len(_kicks()) - len(kept)  # only the rest was walked
    _same(study.trials, local_study.trials)
    again = []
    biped_pin.kick_study(
        biped, controller, _kicks(), steps=STEPS, journal=journal, progress=again.append
    )
    assert again == []  # everything is in the journal now
    assert len(journal.read_text().splitlines()) == 1 + len(_kicks())


def test_a_journal_of_other_jobs_is_not_reused(biped, controller, tmp_path):
    journal = tmp_path / "j.jsonl"
    first = biped_pin.kick_study(biped, controller, _kicks()[:2], steps=STEPS, journal=journal)
    other = _kicks()[:2] + 0.01  # other kicks: other digests
    calls = []
    second = biped_pin.kick_study(
        biped, controller, other, steps=STEPS, journal=journal, progress=lambda *a: calls.append(a)
    )
    assert len(calls) == 2
    assert not np.array_equal(first.trials[0].dtheta_minus, second.trials[0].dtheta_minus)


def test_a_journal_cut_short_is_read_and_extended(tmp_path):
    journal = tmp_path / "j.jsonl"
    jobs = [(float(i),) for i in range(4)]
    distribute(abs, jobs[:2], journal=journal, workers=1)
    with open(journal, "a") as fh:
        fh.write('{"index": 2, "dig')  # a kill in the middle of a line
    calls = []
    out = distribute(abs, jobs, journal=journal, workers=1, progress=lambda d, n: calls.append(d))
    assert out == [0.0, 1.0, 2.0, 3.0]
    assert calls == [3, 4]


def test_a_journal_of_another_function_is_an_error(tmp_path):
    journal = tmp_path / "j.jsonl"
    distribute(abs, [(1.0,)], journal=journal, workers=1)
    with pytest.raises(biped_pin.ParameterError, match="holds results of"):
        distribute(round, [(1.0,)], journal=journal, workers=1)


def test_non_finite_results_and_tuples_survive_the_journal(tmp_path):
    journal = tmp_path / "j.jsonl"
    jobs = [(float("nan"),), (float("inf"),), (-2.5,)]
    first = distribute(abs, jobs, journal=journal, workers=1)
    again = distribute(abs, jobs, journal=journal, workers=1)
    assert np.array_equal(first, again, equal_nan=True)
    assert "NaN" not in journal.read_text() and "Infinity" not in journal.read_text()


def test_the_job_digest_sees_every_number(biped, controller):
    assert job_digest(abs, (0.1,)) == job_digest(abs, (0.1,))
    assert job_digest(abs, (0.1,)) != job_digest(abs, (float(np.nextafter(0.1, 1.0)),))
    assert job_digest(abs, (1,)) != job_digest(round, (1,))


@pytest.mark.parametrize(
    "address",
    ["tcp://", "tcp://host", "udp://127.0.0.1:8786", "127.0.0.1:8786", "tcp://h:0", 3, "tcp://h:x"],
)
def test_malformed_scheduler_addresses_are_parameter_errors(address):
    with pytest.raises(biped_pin.ParameterError, match="scheduler"):
        check_scheduler(address)


def test_an_unreachable_scheduler_fails_quickly_with_the_packages_error():
    t0 = time.perf_counter()
    with pytest.raises(biped_pin.ParameterError, match="cannot connect to the Dask scheduler"):
        distribute(abs, [(1.0,)], scheduler="tcp://127.0.0.1:9", connect_timeout=1.0)
    assert time.perf_counter() - t0 < 10.0


def test_bad_arguments_are_parameter_errors():
    for kwargs in (
        {"workers": 0},
        {"workers": True},
        {"connect_timeout": -1},
        {"progress": 3},
        {"journal": 3},
    ):
        with pytest.raises(biped_pin.ParameterError):
            distribute(abs, [(1.0,)], **kwargs)
    with pytest.raises(biped_pin.ParameterError, match="tuples"):
        distribute(abs, [1.0])


def test_a_failing_job_raises_its_error_and_leaves_no_worker():
    with pytest.raises(TypeError):
        distribute(abs, [(1.0,), ("x",), (2.0,)], workers=2)
    time.sleep(0.2)
    assert not multiprocessing.active_children()


def test_workers_stop_even_when_the_parent_handles_sigterm(biped, controller, tmp_path):
    """A SIGTERM handler that raises (the CLI's viewer installs one) is not inherited by the
    workers: an interrupted study still ends its workers at once."""
    import signal

    def raising(signum, frame):
        raise KeyboardInterrupt

    before = set(_live_workers())  # other tests' servers and clusters may be running
    previous = signal.signal(signal.SIGTERM, raising)
    try:
        t0 = time.perf_counter()
        with pytest.raises(KeyboardInterrupt):
            biped_pin.kick_study(
                biped, controller, _kicks(), steps=STEPS, workers=2, progress=_StopAfter(1)
            )
        assert time.perf_counter() - t0 < 30.0
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert not set(_live_workers()) - before


# ------------------------------------------------------------------------------ RunOptions
def test_run_options_are_validated_once_and_frozen(tmp_path):
    import dataclasses

    from biped_pin import RunOptions

    run = RunOptions(workers=2, scheduler="local", journal=tmp_path / "j.jsonl")
    with pytest.raises(dataclasses.FrozenInstanceError):
        run.workers = 3  # type: ignore[misc]
    assert RunOptions.resolve(run) is run
    assert RunOptions.resolve(None, workers=2) == RunOptions(workers=2)
    assert RunOptions.resolve() == RunOptions()
    for kwargs, match in [
        ({"workers": 0}, "workers"),
        ({"workers": True}, "workers"),
        ({"workers": 2.0}, "workers"),
        ({"scheduler": "udp://h:1"}, "scheduler"),
        ({"journal": 3}, "journal"),
        ({"journal": tmp_path}, "is a folder"),
        ({"journal": tmp_path / "no" / "j.jsonl"}, "no folder"),
        ({"progress": "loud"}, "progress"),
    ]:
        with pytest.raises(biped_pin.ParameterError, match=match):
            RunOptions(**kwargs)
        with pytest.raises(biped_pin.ParameterError, match=match):
            RunOptions.resolve(None, **kwargs)
    with pytest.raises(biped_pin.ParameterError, match="not both"):
        RunOptions.resolve(run, workers=1)
    with pytest.raises(biped_pin.ParameterError, match="RunOptions"):
        RunOptions.resolve({"workers": 1})


def test_every_study_takes_run_options(biped, controller, local_study):
    """run= is the same as the keyword arguments (here one worker and a progress)."""
    from biped_pin import RunOptions

    seen = []
    run = RunOptions(workers=1, progress=lambda d, n: seen.append((d, n)))
    study = biped_pin.kick_study(biped, controller, _kicks(), steps=STEPS, run=run)
    assert [t.to_dict() for t in study.trials] == [t.to_dict() for t in local_study.trials]
    assert seen[-1] == (len(_kicks()), len(_kicks()))
    fl = controller
    terrains = [biped_pin.Flat()]
    assert biped_pin.terrain_study(biped, fl, terrains, steps=3, run=run).survived.all()
    with pytest.raises(biped_pin.ParameterError, match="not both"):
        biped_pin.torque_limit_study(biped, fl, [5.0], run=run, workers=1)
    with pytest.raises(biped_pin.ParameterError, match="not both"):
        biped_pin.build_library(biped, [0.5], run=run, journal="x.jsonl")
    assert distribute(abs, [(-1,), (2,)], run=RunOptions(workers=1)) == [1, 2]


def _http_seen_from_a_worker(_: int) -> tuple[int | None, list[int]]:
    """From inside a Dask worker: what 127.0.0.1:8787 answers (None: refused), and the HTTP
    status of the scheduler's and this worker's HTTP ports for the usual routes."""
    import socket
    import urllib.error
    import urllib.request

    from distributed import get_worker

    probe = socket.socket()
    try:
        code = probe.connect_ex(("127.0.0.1", 8787))
    finally:
        probe.close()
    worker = get_worker()
    ports = [worker.http_server.port if hasattr(worker.http_server, "port") else None]
    statuses = []
    link = worker.client.dashboard_link if hasattr(worker, "client") else None
    urls = [link] if link else []
    for port in ports:
        if port:
            urls.append(f"http://127.0.0.1:{port}/health")
    for url in urls:
        for path in ("/status", "/health", "/metrics", "/"):
            target = url.rsplit("/", 1)[0] + path
            try:
                statuses.append(urllib.request.urlopen(target, timeout=2).status)
            except urllib.error.HTTPError as exc:
                statuses.append(exc.code)
    return (None if code != 0 else code), statuses


def test_an_embedded_cluster_serves_no_http_route_and_nothing_on_8787():
    """The class: no HTTP server nobody asked for. Dask's scheduler always listens for HTTP;
    here it is a free loopback port that answers 404 to every route (dashboard, health,
    metrics), and 8787 stays closed."""
    ((refused, statuses),) = distribute(_http_seen_from_a_worker, [(0,)], scheduler="local")
    assert refused is None, "something listens on 127.0.0.1:8787"
    assert statuses and all(code == 404 for code in statuses), statuses


# ------------------------------------------------------------------ scheduler addresses
@pytest.fixture
def silent_server():
    """A TCP server on loopback that accepts connections and never says a word."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    accepted = []
    stop = threading.Event()

    def serve():
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                accepted.append(server.accept()[0])
            except OSError:
                continue

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    thread.join(timeout=5)
    for conn in accepted:
        conn.close()
    server.close()


def test_a_scheduler_that_accepts_and_never_answers_is_an_error_within_the_timeout(
    silent_server,
):
    t0 = time.perf_counter()
    with pytest.raises(biped_pin.ParameterError, match="does not answer"):
        distribute(abs, [(1.0,)], scheduler=silent_server, connect_timeout=1.0)
    assert time.perf_counter() - t0 < 10.0


def test_the_cli_probes_the_scheduler_before_any_work(capsys, silent_server, monkeypatch):
    from biped_pin.cli import analyze as cli_analyze
    from biped_pin.cli import main
    from biped_pin.walking import distributed

    monkeypatch.setattr(distributed, "DEFAULT_CONNECT_TIMEOUT", 1.0)
    monkeypatch.setattr("biped_pin.cli.common.DEFAULT_CONNECT_TIMEOUT", 1.0)

    def no_work(*args, **kwargs):
        raise AssertionError("the analysis started")

    monkeypatch.setattr(cli_analyze, "analyze", no_work)
    assert main(["analyze", "--scheduler", silent_server]) == 2
    assert "does not answer" in capsys.readouterr().err


@pytest.mark.parametrize(
    "address",
    [
        "tcp://999.1.1.1:8786",
        "tcp://-bad-.example:8786",
        "tcp://a..b:8786",
        "tcp://[::zz]:8786",
        "tcp://host_name:8786",
        "tcp://" + "a" * 64 + ":8786",
    ],
)
def test_a_malformed_scheduler_address_is_refused_at_once(address):
    with pytest.raises(biped_pin.ParameterError, match="tcp://HOST:PORT"):
        check_scheduler(address)


@pytest.mark.parametrize(
    "address", ["tcp://127.0.0.1:8786", "tcp://[::1]:8786", "tcp://node-3.cluster.local:8786"]
)
def test_well_formed_scheduler_addresses_pass(address):
    assert check_scheduler(address) == address


def _without_dask(monkeypatch):
    """As on an install without the [cluster] extra: Dask's packages are not found."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a, **k: None if name in ("dask", "distributed") else real(name, *a, **k),
    )


def test_a_scheduler_without_dask_names_the_extra(monkeypatch):
    _without_dask(monkeypatch)
    with pytest.raises(biped_pin.DependencyError, match=r"pip install 'biped-pin\[cluster\]'"):
        biped_pin.RunOptions(scheduler="local")
    assert biped_pin.RunOptions(workers=1).scheduler is None  # local processes need no Dask


def test_the_cli_says_which_extra_a_scheduler_needs(monkeypatch, capsys, tmp_path):
    from biped_pin.cli import main

    _without_dask(monkeypatch)
    code = main(["analyze", "--scheduler", "local", "--out", str(tmp_path / "a")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "biped-pin[cluster]" in err
