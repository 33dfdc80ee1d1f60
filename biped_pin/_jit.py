"""Numba kernels cached in the user's cache directory, never inside the installed package.

Numba's ``cache=True`` writes ``__pycache__/*.nbi``/``*.nbc`` next to the source. For an installed
package that is ``site-packages/biped_pin/...``: files pip does not know, so ``pip uninstall``
leaves a ``biped_pin`` directory behind, and that directory then shadows a later editable install
as an empty namespace package (``import biped_pin`` gives a module without the package's names).
The kernels here go to ``$BIPED_PIN_CACHE_DIR`` if set, else the platform's user cache directory
(``~/.cache/biped-pin/numba`` on Linux); ``NUMBA_CACHE_DIR`` and ``NUMBA_CACHE_LOCATOR_CLASSES``
still win when a user sets them. If this numba's (private) cache classes are not the ones this
module knows, kernels fall back to numba's own cache location rather than fail. A cached kernel
is stamped with every Python file of the package, not only its own: kernels inline code from
other modules, and one stale after an edit elsewhere must be compiled again, not loaded.
"""

from __future__ import annotations

import hashlib
import os
import threading
import time
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any, ClassVar

import numba as nb
from numba.core import event as _numba_event

from ._log import COMPILE_LOG

__all__ = ["CACHE_DIR_VARIABLE", "COMPILE_LOG", "c_callback", "cache_directory", "kernel"]


#: Seconds the kernels named here take to compile cold on a 2-core machine, idle (measured; said
#: in the announcement): the planar tree's and the zero dynamics' (a first walk's), and the
#: compiled backend's walk kernels (under load).
KERNEL_COMPILE_ESTIMATES_S = {
    "stance_terms": 2,
    "swing_state": 1,
    "impact": 11,
    "surface_kernel": 4,
    "_surface_algebra": 1,
    "walk_kernel": 200,
    "_walk_many": 200,
}


#: A compile still running says so this often [s] (a cold compiled backend takes minutes).
COMPILE_HEARTBEAT_S = 20.0


def compile_heartbeat(
    name: str, start: float, estimate: float | None, done: threading.Event
) -> None:
    """Say every :data:`COMPILE_HEARTBEAT_S` that ``name`` is still compiling, until ``done``."""
    while not done.wait(COMPILE_HEARTBEAT_S):
        elapsed = time.perf_counter() - start
        of = f" of about {estimate} s" if estimate else ""
        COMPILE_LOG.info("still compiling %s: %.0f s%s so far", name, elapsed, of)


class _CompileAnnouncer(_numba_event.Listener):
    """Says on :data:`COMPILE_LOG` when numba starts compiling one of the package's kernels (a
    cache miss: numba sends no event for a cache hit) and when that outermost compile ends; the
    kernels it compiles on the way are part of it."""

    def __init__(self) -> None:
        self._local = threading.local()

    def on_start(self, event: Any) -> None:
        depth = getattr(self._local, "depth", 0)
        self._local.depth = depth + 1
        if depth:
            return
        func = getattr(event.data.get("dispatcher"), "py_func", None)
        module = getattr(func, "__module__", "") or ""
        self._local.name = func.__name__ if module.startswith("biped_pin") else None
        if self._local.name is None:
            return
        self._local.start = time.perf_counter()
        estimate = KERNEL_COMPILE_ESTIMATES_S.get(self._local.name)
        COMPILE_LOG.info(
            "compiling the kernel %s (once; %s, then cached in %s)",
            self._local.name,
            f"about {estimate} s" if estimate else "seconds",
            cache_directory(),
        )
        self._local.done = threading.Event()
        threading.Thread(
            target=compile_heartbeat,
            args=(self._local.name, self._local.start, estimate, self._local.done),
            name="biped-pin-compile-heartbeat",
            daemon=True,  # never keeps the interpreter alive
        ).start()

    def on_end(self, event: Any) -> None:
        self._local.depth = max(getattr(self._local, "depth", 1) - 1, 0)
        if self._local.depth == 0 and getattr(self._local, "name", None):
            self._local.done.set()
            elapsed = time.perf_counter() - self._local.start
            COMPILE_LOG.info("compiled %s in %.1f s", self._local.name, elapsed)
            self._local.name = None


_numba_event.register("numba:compile", _CompileAnnouncer())

#: What a C callback's compile takes on a 2-core machine [s] (measured: 2.3 and 6.9 s for the
#: fast path's two; announced).
CALLBACK_COMPILE_ESTIMATE_S = 5

CACHE_DIR_VARIABLE = "BIPED_PIN_CACHE_DIR"
"""Environment variable naming the directory for the compiled kernels' cache."""


def cache_directory() -> str:
    """The directory the package's compiled kernels are cached in (read at each compile).

    Returns:
        ``$BIPED_PIN_CACHE_DIR`` if set, else the user cache directory's ``biped-pin/numba``.
    """
    chosen = os.environ.get(CACHE_DIR_VARIABLE)
    if chosen:
        return os.path.abspath(os.path.expanduser(chosen))
    from numba.misc.appdirs import AppDirs

    return os.path.join(AppDirs(appname="biped-pin", appauthor=False).user_cache_dir, "numba")


@cache
def _package_stamp() -> str:
    """The SHA-256 of every Python file of the package (paths and contents), read once per
    process.

    numba stamps a cached kernel with its own source file's modification time and size only,
    while the kernels inline code and constants from other modules (and call the fast path's C
    callbacks by an ABI that another module defines): a kernel cached before any of those files
    changed must not load. Contents, not times: reinstalling the same version (``pip install
    '.[mujoco]'`` to add an extra) rewrites every file with a new time and must keep the cache.
    """
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def _package_stamped(locator: type) -> type:
    """``locator`` whose source stamp is the package's contents (see :func:`_package_stamp`),
    in place of numba's time and size of the kernel's own file (which the contents cover)."""

    class _Stamped(locator):
        def get_source_stamp(self) -> Any:
            return _package_stamp()

    _Stamped.__name__ = f"PackageStamped{locator.__name__}"
    return _Stamped


def _cache_class() -> type | None:
    """A numba ``FunctionCache`` whose first own locator is the package's cache directory."""
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - a numba without the module
        return None
    needed = ("FunctionCache", "CompileResultCacheImpl", "UserWideCacheLocator")
    if not all(hasattr(caching, name) for name in needed):  # pragma: no cover - another numba
        return None

    class _PackageCacheLocator(caching.UserWideCacheLocator):
        """numba's user-wide locator with the package's directory instead of numba's."""

        def __init__(self, py_func: Callable, py_file: str) -> None:
            super().__init__(py_func, py_file)
            self._cache_path = os.path.join(
                cache_directory(), self.get_suitable_cache_subpath(py_file)
            )

    defaults = list(caching.CompileResultCacheImpl._locator_classes)
    # After the user's NUMBA_CACHE_DIR locator where numba has it (first), before the in-tree one.
    user = [c for c in defaults if c.__name__.endswith("UserProvidedCacheLocator")][:1]
    rest = [c for c in defaults if c not in user]
    located = [*user, _PackageCacheLocator, *rest]

    class _PackageCacheImpl(caching.CompileResultCacheImpl):
        _locator_classes: ClassVar[list] = [_package_stamped(c) for c in located]

    class _PackageFunctionCache(caching.FunctionCache):
        _impl_class = _PackageCacheImpl

    return _PackageFunctionCache


_CACHE_CLASS = _cache_class()


def kernel(**options: Any) -> Callable[[Callable], Any]:
    """``numba.njit(cache=True, **options)``, with the cache in :func:`cache_directory`.

    Args:
        **options: Further ``numba.njit`` options (``nogil``, ``inline``, ``error_model``, ...).

    Returns:
        A decorator turning a Python function into a cached numba dispatcher.
    """

    def decorate(func: Callable) -> Any:
        # Made without numba's cache first, so that its in-tree locator never creates anything
        # beside the source; then the cache ``enable_caching`` would set, located by the package
        # (an unwritable package directory falls through to numba's own locators).
        dispatcher = nb.njit(**options)(func)
        if _CACHE_CLASS is None:
            dispatcher.enable_caching()
        else:
            dispatcher._cache = _CACHE_CLASS(dispatcher.py_func)
        return dispatcher

    return decorate


def c_callback(signature: Any, **options: Any) -> Callable[[Callable], Any]:
    """``numba.cfunc(signature, cache=True, **options)``, with the cache in :func:`cache_directory`.

    A C callback is called through its address (``.address``), so that a kernel compiled once can
    call functions compiled later, per robot shape, without being compiled again itself. A
    closure's captured values are part of numba's cache key: each set of them gets its own entry.

    Args:
        signature: The C signature (numba types).
        **options: Further ``numba.cfunc`` options (``nogil``, ``error_model``, ...).

    Returns:
        A decorator turning a Python function into a compiled (or cache-loaded) C callback.
    """
    from numba.core import sigutils
    from numba.core.ccallback import CFunc

    def decorate(func: Callable) -> Any:
        # As kernel(): made without numba's cache, then given the package's (numba's own
        # cfunc(cache=True) would write beside the source, inside the installed package).
        callback = CFunc(func, sigutils.normalize_signature(signature), {}, options)
        if _CACHE_CLASS is None:
            callback.enable_caching()
        else:
            callback._cache = _CACHE_CLASS(func)
        try:  # numba's (private) cache lookup, as CFunc.compile makes it: is this a hit?
            hit = callback._cache.load_overload(callback._sig, callback._targetdescr.target_context)
        except Exception:  # an unknown numba: announce, as for a miss
            hit = None
        start = time.perf_counter()
        if hit is None:
            COMPILE_LOG.info(
                "compiling %s for this shape of robot tree (once per shape; about %d s, then "
                "cached in %s)",
                func.__name__,
                CALLBACK_COMPILE_ESTIMATE_S,
                cache_directory(),
            )
        callback.compile()
        if hit is None:
            COMPILE_LOG.info("compiled %s in %.1f s", func.__name__, time.perf_counter() - start)
        return callback

    return decorate
