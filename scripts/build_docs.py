"""Build the API reference from the docstrings: ``python scripts/build_docs.py [OUT]``.

Writes a static HTML site (pdoc, Google-style docstrings) into OUT (default ``site/``): the
package's public API and every sub-package's modules, without the private ones.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "biped_pin"
#: The sub-packages whose public modules get a page each (a package's ``__all__`` names no
#: modules, so pdoc would not find them by itself); the command line (biped_pin.cli) has none.
DOCUMENTED = ("robot", "hzd", "walking", "views", "mujoco")
#: Pages go this deep: ``biped_pin.walking.backends`` has one, the modules inside it do not
#: (their API is the package's).
MAX_DEPTH = 2


def public_modules() -> list[str]:
    """``biped_pin`` and the modules of :data:`DOCUMENTED`, down to :data:`MAX_DEPTH`, whose
    dotted name has no private part (``views._meshcat_server`` stays out)."""
    names = ["biped_pin"]
    for package in DOCUMENTED:
        for path in sorted((PACKAGE / package).rglob("*.py")):
            parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if len(parts) <= MAX_DEPTH and not any(part.startswith("_") for part in parts):
                names.append(".".join(["biped_pin", *parts]))
    return names


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = args[0] if args else "site"
    cmd = [sys.executable, "-m", "pdoc", "-d", "google", "-o", out, *public_modules()]
    return subprocess.run(cmd, check=False).returncode


if __name__ == "__main__":
    sys.exit(main())
