"""Sphinx configuration of the biped-pin documentation (``python scripts/build_docs.py``)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
# The tutorials run in a kernel of their own: it imports the package from this checkout too.
os.environ["PYTHONPATH"] = os.pathsep.join(
    p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p
)

from biped_pin import __version__  # noqa: E402

project = "biped-pin"
author = "biped-pin developers"
copyright = "biped-pin developers, BSD-3-Clause"
release = version = __version__

extensions = [
    "myst_nb",  # Markdown pages and the tutorials (MyST notebooks, executed at build)
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",  # Google-style docstrings
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
]

exclude_patterns = ["_build", "jupyter_execute", "**.ipynb_checkpoints"]
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# Every tutorial runs at every build; a cell that raises fails the build (and CI).
nb_execution_mode = "force"
nb_execution_raise_on_error = True
nb_execution_timeout = 600  # s per cell: a cold first walk compiles kernels
nb_merge_streams = True

autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_typehints = "description"
autodoc_member_order = "bysource"
autodoc_mock_imports = []
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
# Attributes as fields of their class: dataclass fields are not described twice.
napoleon_use_ivar = True

intersphinx_mapping = {
    "python": ("https://docs.python.org/3", None),
    "numpy": ("https://numpy.org/doc/stable", None),
}
# CI reaches only the package registries: no inventories are fetched there.
if os.environ.get("BIPED_PIN_DOCS_OFFLINE", "1") == "1":
    intersphinx_mapping = {}

html_theme = "furo"
html_title = f"biped-pin {release}"
html_static_path: list[str] = []
