"""The package's layout shows its flow: no module imports one above it.

Layers, bottom to top: the shared helpers, ``robot``, ``hzd``, ``walking``, the top-level
package (``""``: ``biped_pin/__init__.py``), ``views``, the CLI. Inside a sub-package the modules
have an order too. Every import of the package is checked: relative ones, ``from biped_pin...
import`` and ``import biped_pin...``, including imports inside functions and under
``TYPE_CHECKING``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "biped_pin"

ORDER = [
    "_version",
    "exceptions",
    "_validation",
    "_io",
    "_jit",
    "_chebyshev",
    "_quiet",
    "codec",
    "robot.parameters",
    "robot.motors",
    "robot.description",
    "robot.urdf",
    "robot.impact",
    "robot.terrain",
    "robot.writers",
    "robot.model",
    "robot.planar_tree",
    "robot.symbolic",
    "robot.robots",
    "robot",
    "hzd.bezier",
    "hzd.gait",
    "hzd.zero_dynamics",
    "hzd.gait_io",
    "hzd.problem",
    "hzd.constraints",
    "hzd.dense_check",
    "hzd.transcription",
    "hzd.solvers.base",
    "hzd.solvers.slsqp",
    "hzd.solvers.ipopt",
    "hzd.solvers",
    "hzd.optimization",
    "hzd",
    "walking.controller",
    "walking.pd",
    "walking.clf_qp",
    "walking.events",
    "walking.results",
    "walking.backends",
    "walking.backends.fast_path",
    "walking.backends.compiled",
    "walking.simulation",
    "walking.design",
    "walking.reports",
    "walking.batch",
    "walking.poincare",
    "walking.distributed",
    "walking.robustness",
    "walking.studies",
    "walking.analysis",
    "walking.library",
    "walking.seed",
    "walking",
    "",
    "views.plots",
    "views._meshcat_server",
    "views.visualization",
    "views",
    "mujoco.model",
    "mujoco.walk",
    "mujoco.sweep",
    "mujoco",
    "cli.common",
    "cli.info",
    "cli.walk",
    "cli.design",
    "cli.analyze",
    "cli.crosscheck",
    "cli.parser",
    "cli.app",
    "cli",
    "__main__",
]


def _modules() -> dict[str, Path]:
    """Every module of the package by dotted name ("" for the top-level ``__init__``)."""
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _absolute(module: str) -> list[str] | None:
    """The parts of ``biped_pin.x.y`` after the package (None for another package)."""
    if module == "biped_pin":
        return []
    if module.startswith("biped_pin."):
        return module.split(".")[1:]
    return None


def _imports(name: str, path: Path) -> set[str]:
    """Dotted names (below the package) that the module ``name`` imports: modules, or names in
    them (``from .model import PlanarBiped`` gives ``robot.model.PlanarBiped``)."""
    parts = name.split(".") if name else []
    package = parts if path.name == "__init__.py" else parts[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target = _absolute(alias.name)
                if target is not None:
                    found.add(".".join(target))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                base = [*base, *(node.module.split(".") if node.module else [])]
            else:
                base = _absolute(node.module or "")
                if base is None:
                    continue
            found.update(".".join([*base, alias.name]) for alias in node.names)
    return found


def _resolve(target: str) -> str:
    """The module of ORDER that holds ``target``: its longest prefix in ORDER ("" at worst)."""
    parts = target.split(".") if target else []
    for k in range(len(parts), 0, -1):
        candidate = ".".join(parts[:k])
        if candidate in ORDER:
            return candidate
    return ""


def _violations(name: str, path: Path) -> list[str]:
    rank = ORDER.index(name)
    return [
        f"{name} imports {_resolve(t) or 'biped_pin'}, which is above it"
        for t in sorted(_imports(name, path))
        if ORDER.index(_resolve(t)) >= rank and _resolve(t) != name
    ]


def test_every_module_has_a_place_in_the_order():
    assert sorted(_modules()) == sorted(ORDER)


@pytest.mark.parametrize("name", ORDER, ids=lambda n: n or "biped_pin")
def test_no_module_imports_one_above_it(name):
    assert _violations(name, _modules()[name]) == []


def test_every_import_form_is_seen(tmp_path):
    """``import biped_pin.x.y``, ``from biped_pin import x`` and a bare ``import biped_pin``
    are imports too, and resolving them ends (no endless loop on the top-level package)."""
    source = tmp_path / "model.py"
    source.write_text(
        "import numpy\n"
        "import biped_pin.views.plots\n"
        "from biped_pin import views\n"
        "import biped_pin\n"
        "from biped_pin.hzd.gait import BezierGait\n"
        "from .. import cli\n"
        "from . import urdf\n"
        "def f():\n"
        "    import biped_pin.walking as w\n",
        encoding="utf-8",
    )
    found = _imports("robot.model", source)
    assert found == {
        "views.plots",
        "views",
        "",
        "hzd.gait.BezierGait",
        "cli",
        "robot.urdf",
        "walking",
    }
    assert {_resolve(t) for t in found} == {
        "views.plots",
        "views",
        "",
        "hzd.gait",
        "cli",
        "robot.urdf",
        "walking",
    }
    assert _violations("robot.model", source) == [
        "robot.model imports biped_pin, which is above it",
        "robot.model imports cli, which is above it",
        "robot.model imports hzd.gait, which is above it",
        "robot.model imports views, which is above it",
        "robot.model imports views.plots, which is above it",
        "robot.model imports walking, which is above it",
    ]
    assert _resolve("__version__") == "" and _resolve("robot.model.PlanarBiped") == "robot.model"


def test_top_level_init_reexports_with_all():
    import biped_pin

    assert biped_pin.__all__ == sorted(biped_pin.__all__, key=lambda s: (not s.isupper(), s))
    for name in biped_pin.__all__:
        assert hasattr(biped_pin, name), name
