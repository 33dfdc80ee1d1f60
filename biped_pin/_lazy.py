"""Lazy re-exports for the package's ``__init__`` modules (PEP 562).

``import biped_pin`` and ``biped-pin --help`` should not pay for Pinocchio, numba, CasADi, SciPy
and the URDF parser: a name re-exported by a package is imported from its module the first time
it is used, then kept on the package like an eager import would.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable, Mapping

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, exports: Mapping[str, tuple[str, ...]]
) -> tuple[list[str], Callable[[str], object]]:
    """The lazily re-exported names of a package and its module ``__getattr__``.

    Args:
        package: the package's ``__name__``.
        exports: module path relative to the package (``".hzd.gait"``) to the names it re-exports;
            an empty name re-exports the module itself under its last name (``{".hzd.bezier":
            ("",)}`` is ``package.bezier``), kept out of the names for ``__all__`` (a star
            import gives names, not modules).

    Returns:
        ``(names, __getattr__)``: the re-exported names, constants first (for ``__all__``) and the
        function that imports one on first use.
    """
    origin: dict[str, tuple[str, str]] = {}
    for module, names in exports.items():
        for name in names:
            public = name or module.rsplit(".", 1)[-1]
            if public in origin:
                raise ValueError(f"{package}: {public!r} is re-exported twice")
            origin[public] = (module, name)
    # Constants first, then the rest: the order the package's ``__all__`` lists have.
    everything = sorted(
        (n for n, (_, a) in origin.items() if a), key=lambda s: (not s.isupper(), s)
    )

    def get_attribute(name: str) -> object:
        if name not in origin:
            # A sub-package or module (``biped_pin.walking``), as an eager ``__init__`` had them.
            if not name.startswith("__") and importlib.util.find_spec(f"{package}.{name}"):
                return importlib.import_module(f"{package}.{name}")
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, attribute = origin[name]
        value = importlib.import_module(module, package)
        if attribute:
            value = getattr(value, attribute)
        # Kept on the package: the next use is an ordinary attribute read.
        setattr(importlib.import_module(package), name, value)
        return value

    return everything, get_attribute
