"""Starting up: ``import biped_pin`` and ``biped-pin --help`` load none of the dynamics stack,
the lazily built parser equals the full one, and a long compile says it is still going."""

from __future__ import annotations

import importlib
import json
import logging
import subprocess
import sys
import threading
import time

import pytest

import biped_pin
from biped_pin._lazy import lazy_exports
from biped_pin.cli.parser import COMMANDS, build_parser, command_of

#: Third-party packages that cost a noticeable part of a second each to import.
HEAVY = (
    "pinocchio",
    "numba",
    "scipy",
    "casadi",
    "yourdfpy",
    "trimesh",
    "matplotlib",
    "mujoco",
    "dask",
    "meshcat",
    "qpsolvers",
)

PROBE = """
import json, sys
{code}
loaded = [m for m in {heavy!r}
          if m in sys.modules and type(sys.modules[m]).__name__ != "_LazyModule"]
print(json.dumps(loaded))
"""


def loaded_after(code: str) -> list[str]:
    """The heavy packages a fresh interpreter has really imported after running ``code``."""
    out = subprocess.run(
        [sys.executable, "-c", PROBE.format(code=code, heavy=HEAVY)],
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


HELP = """
from biped_pin.cli import main
try:
    main({argv!r})
except SystemExit:
    pass
"""


def test_import_biped_pin_loads_no_dynamics():
    assert loaded_after("import biped_pin") == []


def test_top_level_help_loads_no_dynamics():
    assert loaded_after(HELP.format(argv=["--help"])) == []
    assert loaded_after(HELP.format(argv=["--version"])) == []


@pytest.mark.parametrize("command", ["walk", "analyze", "view", "info"])
def test_a_commands_help_loads_only_what_its_defaults_need(command):
    """The defaults shown beside the dynamics (the controller's gains) need Pinocchio; the
    optimizer, MuJoCo, the plots, Dask and the URDF parser stay out."""
    loaded = set(loaded_after(HELP.format(argv=[command, "--help"])))
    assert loaded.isdisjoint({"casadi", "yourdfpy", "trimesh", "matplotlib", "mujoco", "dask"})


def test_every_public_name_resolves_to_its_modules_object():
    for name in biped_pin.__all__:
        value = getattr(biped_pin, name)
        module = getattr(value, "__module__", None)
        if module and module.startswith("biped_pin") and hasattr(value, "__qualname__"):
            home = importlib.import_module(module)
            assert getattr(home, value.__qualname__.split(".")[0]) is value, name
    assert set(dir(biped_pin)) == {*biped_pin.__all__, "bezier"}
    assert biped_pin.bezier.__name__ == "biped_pin.hzd.bezier"
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        _ = biped_pin.not_a_name


def test_a_name_exported_twice_is_refused():
    with pytest.raises(ValueError, match="'x' is re-exported twice"):
        lazy_exports("pkg", {".a": ("x",), ".b": ("x",)})


def _options(parser) -> list[tuple]:
    return [
        (tuple(a.option_strings), a.dest, a.default, a.choices and tuple(a.choices), a.help)
        for a in parser._actions
    ]


@pytest.mark.parametrize("command", list(COMMANDS))
def test_the_parser_built_for_one_command_equals_the_full_one(command):
    full = build_parser().commands[command]
    alone = build_parser(command=command).commands[command]
    assert _options(alone) == _options(full)
    args = build_parser(command=command).parse_args([command])
    assert args.func.__name__ == COMMANDS[command][3]


def test_the_command_is_the_first_word_that_is_not_an_option():
    assert command_of(["walk", "--steps", "3"]) == "walk"
    assert command_of(["--help"]) == ""
    assert command_of(["nonsense"]) == ""
    assert command_of([]) == ""


def test_a_long_compile_says_it_is_still_going(monkeypatch, caplog):
    from biped_pin import _jit

    monkeypatch.setattr(_jit, "COMPILE_HEARTBEAT_S", 0.05)
    done = threading.Event()
    with caplog.at_level(logging.INFO, logger="biped_pin.compile"):
        beat = threading.Thread(
            target=_jit.compile_heartbeat, args=("walk_kernel", time.perf_counter(), 200, done)
        )
        beat.start()
        time.sleep(0.3)
        done.set()
        beat.join(timeout=5)
    lines = [r.getMessage() for r in caplog.records if r.name == "biped_pin.compile"]
    assert not beat.is_alive()
    assert len(lines) >= 2, lines
    assert all(line.startswith("still compiling walk_kernel:") for line in lines)
    assert "of about 200 s so far" in lines[0]
    count = len(lines)
    time.sleep(0.15)
    assert len([r for r in caplog.records if r.name == "biped_pin.compile"]) == count  # stopped


def test_sub_packages_and_their_modules_are_attributes_as_before():
    """``biped_pin.walking``, ``biped_pin.hzd.problem``: an eager ``__init__`` had them as
    attributes, and code and docs use them (the lazy one imports them on first use)."""
    assert loaded_after("import biped_pin") == []
    assert biped_pin.walking.__name__ == "biped_pin.walking"
    assert callable(biped_pin.hzd.problem.shipped_problem)
    assert callable(biped_pin.robot.urdf_xml.read_robot)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        _ = biped_pin.hzd.nothing
