"""Build the documentation site: ``python scripts/build_docs.py [OUT]``.

Sphinx (furo, myst-nb) from ``docs/`` into OUT (default ``site/``), with every warning an error
and every tutorial notebook executed; needs the ``[docs]`` extra (``pip install '.[docs]'``).
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent / "docs"
#: What the build needs beyond the package (the ``[docs]`` extra).
NEEDS = ("sphinx", "furo", "myst_nb", "ipykernel")
EXIT_MISSING = 2


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = args[0] if args else "site"
    missing = [name for name in NEEDS if importlib.util.find_spec(name) is None]
    if missing:
        print(f"build_docs: {', '.join(missing)} missing: pip install '.[docs]'", file=sys.stderr)
        return EXIT_MISSING
    # -W: a warning is an error; --keep-going: report all of them. (Not -n: the references to
    # numpy and the standard library need intersphinx inventories, and CI reaches no web site.)
    # Not -q: Sphinx says what it reads, executes (the tutorials: about a minute) and writes.
    cmd = [sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going"]
    return subprocess.run([*cmd, str(DOCS), out], check=False).returncode


if __name__ == "__main__":
    sys.exit(main())
