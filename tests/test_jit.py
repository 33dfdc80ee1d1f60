"""The compiled kernels' cache lives outside the installed package (biped_pin._jit)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from biped_pin._jit import CACHE_DIR_VARIABLE, cache_directory

pytestmark = [pytest.mark.compiled, pytest.mark.slow]

PACKAGE = Path(__file__).resolve().parent.parent / "biped_pin"

# Compiles one small kernel (the Chebyshev recurrence, ~2 s) and reports where its cache went and
# whether this process loaded it from disk.
_PROBE = """
import numpy as np
from biped_pin._chebyshev import _clenshaw
assert np.allclose(_clenshaw(np.ones((1, 3)), np.array([0.5])), [[1.0]])
print(_clenshaw._cache.cache_path)
print(_clenshaw.stats.cache_hits.get(_clenshaw.signatures[0], 0))
"""


# Compiles (or loads) the compiled backend's fast path for one robot shape: two C callbacks.
_CALLBACK_PROBE = """
from biped_pin.walking.backends.fast_path import _callbacks
stage, sample = _callbacks(3, 3, 2, 5, 64, 48)
assert stage.address and sample.address
print(stage._cache._cache_path)
print(stage._cache_hits + sample._cache_hits)
"""


def _probe(site: Path, env_extra: dict[str, str], probe: str = _PROBE) -> tuple[Path, int]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    env.update(env_extra, PYTHONPATH=str(site), PYTHONDONTWRITEBYTECODE="1")
    out = subprocess.run(
        [sys.executable, "-c", probe],
        cwd=site,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    ).stdout.split()
    return Path(out[0]), int(out[1])


def _files(root: Path) -> set[Path]:
    return {p.relative_to(root) for p in root.rglob("*") if p.is_file()}


def test_an_installed_copy_gets_no_files_and_a_second_process_loads_the_cache(tmp_path):
    # A copy of the package stands in for site-packages: pip records exactly these files, so
    # anything the kernels add there would survive `pip uninstall` (and shadow a later editable
    # install as an empty namespace package, which is how this was found).
    site = tmp_path / "site-packages"
    shutil.copytree(PACKAGE, site / "biped_pin", ignore=shutil.ignore_patterns("__pycache__"))
    before = _files(site)
    cache = tmp_path / "cache"

    path, hits = _probe(site, {CACHE_DIR_VARIABLE: str(cache)})
    assert _files(site) == before
    assert path.parent == cache
    assert hits == 0  # compiled in this process
    assert any(p.suffix == ".nbi" and "_clenshaw" in p.name for p in path.iterdir())

    path_again, hits_again = _probe(site, {CACHE_DIR_VARIABLE: str(cache)})
    assert path_again == path
    assert hits_again == 1  # loaded from the cache, not compiled again
    assert _files(site) == before


def test_numbas_own_cache_variable_still_wins(tmp_path):
    site = tmp_path / "site-packages"
    shutil.copytree(PACKAGE, site / "biped_pin", ignore=shutil.ignore_patterns("__pycache__"))
    ours, numbas = tmp_path / "ours", tmp_path / "numbas"
    path, _ = _probe(site, {CACHE_DIR_VARIABLE: str(ours), "NUMBA_CACHE_DIR": str(numbas)})
    assert path.parent == numbas
    assert not ours.exists() or not any(ours.rglob("*.nbi"))


def test_cache_directory_follows_the_variable_then_the_user_cache(monkeypatch, tmp_path):
    monkeypatch.setenv(CACHE_DIR_VARIABLE, str(tmp_path / "x"))
    assert cache_directory() == str(tmp_path / "x")
    monkeypatch.delenv(CACHE_DIR_VARIABLE)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    if sys.platform.startswith("linux"):
        assert cache_directory() == str(tmp_path / "xdg" / "biped-pin" / "numba")
    else:  # macOS/Windows: the platform's user cache directory
        assert cache_directory().endswith(os.path.join("biped-pin", "numba"))


def test_an_unusable_cache_directory_falls_back_to_numbas_own(tmp_path):
    # A read-only or bogus cache location (here: a path under a regular file) must not stop the
    # kernels: numba's own locations take over.
    site = tmp_path / "site-packages"
    shutil.copytree(PACKAGE, site / "biped_pin", ignore=shutil.ignore_patterns("__pycache__"))
    blocker = tmp_path / "not-a-directory"
    blocker.write_text("")
    path, _ = _probe(site, {CACHE_DIR_VARIABLE: str(blocker / "cache")})
    assert blocker not in path.parents
    assert any(p.suffix == ".nbi" for p in path.iterdir())


def test_the_fast_paths_callbacks_are_cached_outside_the_package_too(tmp_path):
    """The per-shape C callbacks of the compiled backend's fast path go to the same cache
    directory, never into the installed package, and a second process loads both."""
    site = tmp_path / "site-packages"
    shutil.copytree(PACKAGE, site / "biped_pin", ignore=shutil.ignore_patterns("__pycache__"))
    before = _files(site)
    cache = tmp_path / "cache"
    env = {CACHE_DIR_VARIABLE: str(cache)}
    path, hits = _probe(site, env, _CALLBACK_PROBE)
    assert _files(site) == before
    assert cache in path.parents or path.parent == cache
    assert hits == 0
    path_again, hits_again = _probe(site, env, _CALLBACK_PROBE)
    assert path_again == path
    assert hits_again == 2  # both callbacks loaded, none compiled
    assert _files(site) == before


def test_an_edit_anywhere_in_the_package_invalidates_the_cached_kernels(tmp_path):
    """Kernels inline code from other modules (and call the fast path by an ABI another module
    defines): a kernel cached before another package file changed must be compiled again."""
    site = tmp_path / "site-packages"
    shutil.copytree(PACKAGE, site / "biped_pin", ignore=shutil.ignore_patterns("__pycache__"))
    env = {CACHE_DIR_VARIABLE: str(tmp_path / "cache")}
    _probe(site, env)
    assert _probe(site, env)[1] == 1  # unchanged: loaded
    other = site / "biped_pin" / "walking" / "events.py"  # not the probed kernel's own file
    other.write_text(other.read_text() + "\n# an edit\n")
    assert _probe(site, env)[1] == 0  # compiled again
    assert _probe(site, env)[1] == 1


def test_a_reinstall_of_the_same_files_keeps_the_cached_kernels(tmp_path):
    """``pip install '.[mujoco]'`` over an install rewrites every file with a new time and the
    same contents: the kernels stay cached (numba's own stamp, the file's time, would not)."""
    site = tmp_path / "site-packages"
    shutil.copytree(PACKAGE, site / "biped_pin", ignore=shutil.ignore_patterns("__pycache__"))
    env = {CACHE_DIR_VARIABLE: str(tmp_path / "cache")}
    assert _probe(site, env)[1] == 0  # compiled
    later = os.stat(site / "biped_pin" / "_chebyshev.py").st_mtime + 3600.0
    for path in (site / "biped_pin").rglob("*.py"):
        path.write_bytes(path.read_bytes())  # as pip does: a new file, the same bytes
        os.utime(path, (later, later))
    assert _probe(site, env)[1] == 1  # loaded from the cache


def _logged_runs(probe: str, tmp_path: Path):
    """A function that runs ``probe`` in a fresh process on one new cache, with the package's
    INFO logging on, and returns its stderr."""
    code = "import logging; logging.basicConfig(level=logging.INFO)\n" + probe
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    env.update({CACHE_DIR_VARIABLE: str(tmp_path / "cache")}, PYTHONPATH=str(PACKAGE.parent))

    def run() -> str:
        return subprocess.run(
            [sys.executable, "-c", code],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
            check=True,
        ).stderr

    return run


def test_a_compile_is_announced_before_it_starts_and_a_cache_hit_is_silent(tmp_path):
    """The fast path's callbacks: the first process logs "compiling ..." for each before the
    compile and how long it took after; the second, loading them from the cache, logs none."""
    run = _logged_runs(_CALLBACK_PROBE, tmp_path)
    first = run()
    for name in ("stage", "sample"):
        start = first.index(f"compiling {name} for this shape of robot tree")
        assert first.index(f"compiled {name} in ", start) > start
    assert "compil" not in run()


def test_a_kernel_compile_is_announced_and_a_cache_hit_is_silent(tmp_path):
    """numba's compile event, for the package's kernels: "compiling the kernel _clenshaw" and
    how long it took in the first process; nothing in the second, which loads it."""
    run = _logged_runs(_PROBE, tmp_path)
    first = run()
    start = first.index("compiling the kernel _clenshaw")
    assert first.index("compiled _clenshaw in ", start) > start
    assert "compil" not in run()
