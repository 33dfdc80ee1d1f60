"""The package's layout shows its flow: no module imports one above it.

Layers, bottom to top: the shared helpers, ``robot``, ``hzd``, ``walking``, ``views``, the CLI.
Inside a sub-package the modules have an order too. Every relative import is checked, including
imports inside functions and under ``TYPE_CHECKING``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "biped_pin"

ORDER = [
    "exceptions",
    "_validation",
    "_io",
    "_chebyshev",
    "robot.parameters",
    "robot.description",
    "robot.urdf",
    "robot.impact",
    "robot.writers",
    "robot.model",
    "robot.robots",
    "robot",
    "hzd.bezier",
    "hzd.gait",
    "hzd.zero_dynamics",
    "hzd.gait_io",
    "hzd.optimization",
    "hzd",
    "walking.controller",
    "walking.simulation",
    "walking.poincare",
    "walking.robustness",
    "walking.seed",
    "walking",
    "views.plots",
    "views.visualization",
    "views",
    "cli",
    "__main__",
]


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if parts:
            out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path) -> set[str]:
    """Package modules that ``name`` imports (relative imports resolved)."""
    package = name.split(".")[:-1] if path.name != "__init__.py" else name.split(".")
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package[: len(package) - (node.level - 1)] if node.level > 1 else package
            if node.module:
                found.add(".".join([*base, node.module]))
            else:
                found.update(".".join([*base, alias.name]) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("biped_pin"):
            found.add(node.module.removeprefix("biped_pin").lstrip("."))
    return found


def test_every_module_has_a_place_in_the_order():
    assert sorted(_modules()) == sorted(ORDER)


@pytest.mark.parametrize("name", [n for n in ORDER if n])
def test_no_module_imports_one_above_it(name):
    path = _modules()[name]
    rank = ORDER.index(name)
    for target in _imports(name, path):
        while target not in ORDER:  # "from .hzd import bezier" names a module in a package
            target = target.rsplit(".", 1)[0]
        assert ORDER.index(target) < rank, f"{name} imports {target}, which is above it"


def test_top_level_init_reexports_with_all():
    import biped_pin

    assert biped_pin.__all__ == sorted(biped_pin.__all__, key=lambda s: (not s.isupper(), s))
    for name in biped_pin.__all__:
        assert hasattr(biped_pin, name), name
