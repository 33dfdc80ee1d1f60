"""The documentation site builds (warnings are errors, every tutorial executed), and its reference
tables match what the code reads."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import biped_pin
from biped_pin.robot import description as desc
from biped_pin.robot.motors import MOTOR_KEYS

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
SCRIPT = ROOT / "scripts" / "build_docs.py"
#: The README is the front page: what it is, the two commands, a tour, links.
MAX_README_BYTES = 10_500


def _table_fields(page: Path, section: str) -> list[str]:
    """The first column of the tables under a page's heading ``## section``: the backquoted
    names (a cell with two backquoted names gives both)."""
    text = page.read_text(encoding="utf-8")
    text = text.split(f"\n## {section}\n", 1)[1].split("\n## ", 1)[0]
    fields = []
    for line in text.splitlines():
        m = re.match(r"^\| ((?:`[^`]+`(?:, )?)+) \|", line)
        if m:
            fields += re.findall(r"`([^`]+)`", m.group(1))
    return fields


def test_the_description_reference_lists_exactly_the_keys_the_parser_reads():
    fields = set(
        _table_fields(DOCS / "guide" / "robots.md", "The description file, field by field")
    )
    expected = set(desc.DESCRIPTION_KEYS)
    expected |= {f"legs[].{k}" for k in desc.LEG_KEYS}
    expected |= {f"legs[].foot.{k}" for k in desc.FOOT_KEYS}
    expected |= {f"phase.{k}" for k in desc.PHASE_KEYS}
    expected |= {f"limits.<joint>.{k}" for k in desc.LIMIT_KEYS}
    expected |= {f"chart.{k}" for k in desc.CHART_KEYS}
    expected |= {"motors.enabled", "motors.<joint>"} | {f"motors.{k}" for k in MOTOR_KEYS}
    assert fields == expected


def _flat(doc: dict, prefix: str = "", depth: int = 2) -> set[str]:
    out = set()
    for key, value in doc.items():
        out.add(prefix + key)
        if isinstance(value, dict) and depth > 1 and key not in ("convention", "metadata"):
            out |= _flat(value, f"{prefix}{key}.", depth - 1)
    return out


@pytest.mark.parametrize("name", ["default_gait.json", "rabbit_gait.json"])
def test_the_gait_file_reference_lists_every_field_of_the_shipped_gaits(name):
    fields = set(_table_fields(DOCS / "guide" / "gait-files.md", "Field by field"))
    doc = json.loads((ROOT / "biped_pin" / "data" / name).read_text(encoding="utf-8"))
    assert _flat(doc) - fields == set()


def test_the_version_3_reference_lists_every_field_of_the_running_gait():
    """Every field of the shipped running gait is in the version-3 table or, as the page says,
    in the version-2 one; every field the version-3 table names is in the file."""
    page = DOCS / "guide" / "gait-files.md"
    v3 = set(_table_fields(page, "Version 3: hybrid gaits, field by field"))
    v2 = set(_table_fields(page, "Field by field"))
    doc = json.loads((ROOT / "biped_pin" / "data" / "rabbit_running_gait.json").read_text())
    found = {f for f in _flat(doc) if not f.startswith("phase.coefficients.")}
    for domain in doc["domains"]:
        found |= {f"domains[].{k}" for k in domain}
    assert found - v3 - v2 == set()
    assert v3 - found == set()


def test_no_page_holds_control_characters():
    """A backslash escape read by Python (``\\b`` in ``\\beta``) leaves a control character
    where the LaTeX was: every page and notebook is free of them."""
    bad = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f]")
    pages = [*DOCS.rglob("*.md"), *DOCS.rglob("*.ipynb"), ROOT / "README.md", ROOT / "CHANGELOG.md"]
    assert [str(p) for p in pages if bad.search(p.read_text(encoding="utf-8"))] == []


def test_the_api_reference_names_every_public_name():
    pages = "\n".join(p.read_text(encoding="utf-8") for p in (DOCS / "api").glob("*.md"))
    documented = set(re.findall(r"^\.\. auto(?:class|function|data):: (\w+)", pages, re.M))
    assert set(biped_pin.__all__) - {"__version__"} <= documented


def test_the_readme_is_a_front_page():
    readme = (ROOT / "README.md").read_bytes()
    assert len(readme) <= MAX_README_BYTES, f"README.md is {len(readme)} bytes"
    text = readme.decode("utf-8")
    assert "pip install . && biped-pin walk" in text
    assert 'python3 -m pip install -e ".[test]" && python3 -m pytest' in text
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert 'python3 -m pip install -e ".[test]" && python3 -m pytest' in ci


def test_without_the_docs_extra_the_build_names_it(monkeypatch, capsys):
    spec = importlib.util.spec_from_file_location("build_docs", SCRIPT)
    build_docs = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build_docs)
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda n, *a: None if n == "myst_nb" else real(n, *a)
    )
    assert build_docs.main([str(Path("unused"))]) == build_docs.EXIT_MISSING
    assert "pip install '.[docs]'" in capsys.readouterr().err


@pytest.mark.slow
def test_the_site_builds_with_warnings_as_errors_and_runs_every_tutorial(tmp_path):
    out = tmp_path / "site"
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), str(out)],
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "WARNING: " not in proc.stderr.replace("[IPKernelApp] WARNING", ""), proc.stderr
    pages = {p.relative_to(out).as_posix() for p in out.rglob("*.html")}
    for page in (
        "index.html",
        "installation.html",
        "getting-started.html",
        "guide/robots.html",
        "guide/gait-files.html",
        "guide/cli.html",
        "api/walking.html",
        "theory.html",
        "validation.html",
        "benchmarks.html",
        "changelog.html",
        "gallery.html",
    ):
        assert page in pages, sorted(pages)
    tutorials = ("own-robot", "rabbit", "poincare", "mujoco")
    for name in tutorials:
        html = (out / "tutorials" / f"{name}.html").read_text(encoding="utf-8")
        assert "Traceback" not in html, name  # no cell's output is an exception
    for name in ("own-robot", "rabbit"):  # the walk replayed inline
        assert "<iframe" in (out / "tutorials" / f"{name}.html").read_text(encoding="utf-8")
    for name in ("rabbit", "poincare", "mujoco"):  # the figures drawn
        assert "<img" in (out / "tutorials" / f"{name}.html").read_text(encoding="utf-8")
    api = (out / "api" / "walking.html").read_text(encoding="utf-8")
    assert "simulate" in api and "WalkResult" in api


@pytest.mark.slow
def test_the_readme_tour_runs_and_prints_what_it_says(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    (tour,) = re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)
    namespace: dict = {}
    exec(compile(tour, "README.md tour", "exec"), namespace)
    last = capsys.readouterr().out.strip().splitlines()[-1].split()
    assert last[0] == "stable"
    assert float(last[1]) == pytest.approx(0.8, abs=1e-4)  # the comment's figures
    assert float(last[2]) == pytest.approx(0.8, abs=1e-4)
