"""The package's layout shows its flow: no module imports one above it.

Layers, bottom to top: the shared helpers, ``robot``, ``hzd``, ``walking``, the top-level
package (``""``: ``biped_pin/__init__.py``), ``views``, the CLI. Inside a sub-package the modules
have an order too. Every import of the package is checked: relative ones, ``from biped_pin...
import`` and ``import biped_pin...``, including imports inside functions and under
``TYPE_CHECKING``.
"""

from __future__ import annotations

import ast
import importlib
import types
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "biped_pin"

ORDER = [
    "_version",
    "exceptions",
    "_lazy",
    "_log",
    "_validation",
    "_io",
    "_jit",
    "_chebyshev",
    "_quiet",
    "_repr",
    "codec",
    "robot.parameters",
    "robot.motors",
    "robot.description",
    "robot.urdf_xml",
    "robot.urdf",
    "robot.mirror",
    "robot.impact",
    "robot.terrain",
    "robot.writers",
    "robot.model",
    "robot.flight",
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
    "hzd.collocation",
    "hzd.hybrid_check",
    "hzd.hybrid_gait",
    "hzd.hybrid_io",
    "hzd",
    "walking.controller",
    "walking.pd",
    "walking.clf_qp",
    "walking.events",
    "walking.results",
    "walking.backends.base",
    "walking.backends",
    "walking.backends.fast_path",
    "walking.backends.compiled",
    "walking.backends.reference",
    "walking.simulation",
    "walking.design",
    "walking.reports",
    "walking.batch",
    "walking.poincare",
    "walking.run_update",
    "walking.running",
    "walking.run_regulation",
    "walking.run_design",
    "walking.distributed",
    "walking.robustness",
    "walking.studies",
    "walking.analysis",
    "walking.library",
    "walking.seed",
    "walking",
    "",
    "views.plots",
    "views.running_plots",
    "views._meshcat_server",
    "views.visualization",
    "views.notebook",
    "views",
    "mujoco.model",
    "mujoco.chart",
    "mujoco.walk",
    "mujoco.run",
    "mujoco.sweep",
    "mujoco",
    "cli.base",
    "cli.common",
    "cli.info",
    "cli.run",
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


def _public_modules() -> list[str]:
    """Dotted names of the modules that are part of the API: no part of the name is private."""
    return sorted(
        f"biped_pin.{n}" if n else "biped_pin"
        for n in _modules()
        if not any(part.startswith("_") for part in n.split(".") if part)
    )


@pytest.mark.parametrize("module", _public_modules())
def test_every_public_module_says_what_it_exports(module):
    """``__all__`` exists, names only what the module has, no name twice, and no module
    (``from biped_pin.views.plots import *`` must not bring ``np``, ``os`` or ``re``)."""
    mod = importlib.import_module(module)
    assert hasattr(mod, "__all__"), f"{module} has no __all__"
    names = list(mod.__all__)
    assert all(isinstance(n, str) for n in names)
    assert len(set(names)) == len(names), f"{module}.__all__ names something twice"
    missing = [n for n in names if not hasattr(mod, n)]
    assert missing == [], f"{module}.__all__ names what it does not have: {missing}"
    modules = [n for n in names if isinstance(getattr(mod, n), types.ModuleType)]
    assert modules == [], f"{module}.__all__ exports modules: {modules}"


def test_the_public_module_list_is_every_module_without_a_private_part():
    found = _public_modules()
    assert "biped_pin.views.plots" in found and "biped_pin.cli.walk" in found
    assert "biped_pin" in found and "biped_pin.walking" in found
    assert not any("._" in m for m in found)  # _io, _jit, __main__, views._meshcat_server
    assert len(found) == len([n for n in ORDER if not any(p.startswith("_") for p in n.split("."))])


def test_top_level_init_reexports_with_all():
    import biped_pin

    assert biped_pin.__all__ == sorted(biped_pin.__all__, key=lambda s: (not s.isupper(), s))
    for name in biped_pin.__all__:
        assert hasattr(biped_pin, name), name


# ------------------------------------------------------------------------- private names
#: Private attributes of other packages that a module uses on purpose: numba's cache internals
#: (biped_pin/_jit.py relocates its cache) and ``os._exit`` (the meshcat server's child ends
#: without running the parent's exit handlers).
FOREIGN_PRIVATES = {
    ("_jit", "caching.CompileResultCacheImpl._locator_classes"),
    ("_jit", "dispatcher._cache"),
    ("_jit", "callback._cache"),
    ("_jit", "callback._sig"),  # the cache lookup that tells a hit from a compile
    ("_jit", "callback._targetdescr"),
    ("views._meshcat_server", "os._exit"),
    ("cli.app", "command._actions"),  # argparse's list of a parser's options (no public form)
    ("cli.parser", "p._actions"),
}


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _private_crossings(name: str, path: Path) -> list[str]:
    """Where module ``name`` imports another module's private name, or uses a private
    attribute of anything but ``self``, ``cls`` and its own classes (another module's function,
    class or object)."""
    parts = name.split(".") if name else []
    package = parts if path.name == "__init__.py" else parts[:-1]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    own = {"self", "cls"} | {n.name for n in tree.body if isinstance(n, ast.ClassDef)}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                base = [*base, *(node.module.split(".") if node.module else [])]
            else:
                base = _absolute(node.module or "")
                if base is None:
                    continue
            for alias in node.names:
                if _private(alias.name):
                    found.append(f"{name} imports {alias.name} from {'.'.join(base)}")
        elif isinstance(node, ast.Attribute) and _private(node.attr):
            owner = ast.unparse(node.value)
            if owner not in own and (name, f"{owner}.{node.attr}") not in (FOREIGN_PRIVATES):
                found.append(f"{name}:{node.lineno} uses {owner}.{node.attr}")
    return found


@pytest.mark.parametrize("name", ORDER, ids=lambda n: n or "biped_pin")
def test_no_module_reaches_into_another_modules_private_names(name):
    assert _private_crossings(name, _modules()[name]) == []


def test_the_private_name_check_sees_imports_and_attributes(tmp_path):
    source = tmp_path / "studies.py"
    source.write_text(
        "from .robustness import _run, Trial\n"
        "from ..hzd.gait_io import _strict\n"
        "from biped_pin.views.plots import _save\n"
        "class Mine:\n"
        "    pass\n"
        "def f(biped):\n"
        "    biped._init_info(1)\n"
        "    self._mine = Mine._own = 1\n",
        encoding="utf-8",
    )
    assert _private_crossings("walking.studies", source) == [
        "walking.studies imports _run from walking.robustness",
        "walking.studies imports _strict from hzd.gait_io",
        "walking.studies imports _save from views.plots",
        "walking.studies:7 uses biped._init_info",
    ]


# ----------------------------------------------------------------------- robots, one way
#: The robot classes: only biped_pin/robot/ may tell them apart (every robot is built one way,
#: biped_pin.robot.robots.robot_from_urdf_text; nothing else needs to know which one it holds).
ROBOT_CLASSES = {"ThreeLinkBiped"}


def _robot_class_checks(name: str, path: Path) -> list[str]:
    """Where module ``name`` asks whether a robot is of a particular robot class (isinstance,
    issubclass or ``type(x) is``), or builds one bypassing its constructor (``__new__``)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call) and ast.unparse(node.func) in ("isinstance", "issubclass"):
            if len(node.args) == 2 and set(ast.unparse(node.args[1]).strip("()").split(", ")) & (
                ROBOT_CLASSES
            ):
                found.append((node.lineno, f"{name}:{node.lineno} {ast.unparse(node)}"))
        elif isinstance(node, ast.Attribute) and node.attr == "__new__":
            if ast.unparse(node.value) in ROBOT_CLASSES:
                found.append((node.lineno, f"{name}:{node.lineno} {ast.unparse(node)}"))
        elif isinstance(node, ast.Compare) and any(
            ast.unparse(c) in ROBOT_CLASSES for c in node.comparators
        ):
            found.append((node.lineno, f"{name}:{node.lineno} {ast.unparse(node)}"))
    return [text for _, text in sorted(found)]


@pytest.mark.parametrize(
    "name", [n for n in ORDER if not n.startswith("robot")], ids=lambda n: n or "biped_pin"
)
def test_only_the_robot_package_tells_robot_classes_apart(name):
    assert _robot_class_checks(name, _modules()[name]) == []


def test_the_robot_class_check_sees_isinstance_and_new(tmp_path):
    source = tmp_path / "robustness.py"
    source.write_text(
        "def f(biped, p):\n"
        "    isinstance(biped, ThreeLinkBiped)\n"
        "    isinstance(biped, (PlanarBiped, ThreeLinkBiped))\n"
        "    isinstance(p, BipedParameters)\n"
        "    ThreeLinkBiped.__new__(ThreeLinkBiped)\n"
        "    type(biped) is ThreeLinkBiped\n",
        encoding="utf-8",
    )
    assert _robot_class_checks("walking.robustness", source) == [
        "walking.robustness:2 isinstance(biped, ThreeLinkBiped)",
        "walking.robustness:3 isinstance(biped, (PlanarBiped, ThreeLinkBiped))",
        "walking.robustness:5 ThreeLinkBiped.__new__",
        "walking.robustness:6 type(biped) is ThreeLinkBiped",
    ]
