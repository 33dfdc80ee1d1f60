"""Build the API reference from the docstrings: ``python scripts/build_docs.py [OUT]``.

Writes a static HTML site (pdoc, Google-style docstrings) into OUT (default ``site/``): the
package's public API and every sub-package's modules, without the private ones.
"""

from __future__ import annotations

import subprocess
import sys

MODULES = (
    "biped_pin",
    "biped_pin.robot",
    "biped_pin.hzd",
    "biped_pin.walking",
    "biped_pin.views",
    "biped_pin.mujoco",  # its __all__ names functions, not its modules: list them
    "biped_pin.mujoco.model",
    "biped_pin.mujoco.walk",
    "biped_pin.mujoco.sweep",
    "!biped_pin.views._meshcat_server",
)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = args[0] if args else "site"
    cmd = [sys.executable, "-m", "pdoc", "-d", "google", "-o", out, *MODULES]
    return subprocess.run(cmd, check=False).returncode


if __name__ == "__main__":
    sys.exit(main())
