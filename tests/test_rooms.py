"""The rooms of ``moo`` (read from the source, as ``test_architecture``): the shared core at the
top of ``moo`` imports no room; ``moo.search`` never imports the report or the viewers;
``moo.report`` never imports the viewers; ``moo`` never names the ``studies`` package (the
built-in studies come from the ``cedo.studies`` entry points); the live design evaluates
through ``moo.study.evaluate_design``."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MOO = ROOT / "moo"
ROOMS = ("search", "report", "view")
FORBIDDEN = {"search": {"report", "view"}, "report": {"view"}, "view": set()}
# the old paths of 0.1 (deprecation shims, kept for one release) may import any room
SHIMS = {"run", "problem", "archive", "lock", "faults", "indicators", "results", "loader", "plots", "decision",
         "decision_page", "drivers", "page", "style", "embed", "replay3d", "outputs"}
# folder (writing into a results folder) and text (escaping per context): the search, the report
# and the view all need them, so they sit where every room may import them (issue 26);
# algorithm_names: the search algorithms' names, for the study and the parser alike; starts: a
# case's start posture, part of the study's evaluation
CORE = {"space", "study", "design_scene", "algorithm_names", "attempts", "definition", "summary", "geometry", "folder",
        "text", "starts"}


def _moo_imports(path: Path) -> list[tuple[int, str]]:
    """(line, "moo.x.y") of every import of a moo module in a file, relative ones resolved."""
    package = list(path.relative_to(ROOT).with_suffix("").parts)
    package = package[:-1]          # the package a relative import starts from
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "moo"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module.split(".")[0] == "moo":
                out += [(node.lineno, module)] + [(node.lineno, f"{module}.{a.name}") for a in node.names]
        elif isinstance(node, ast.Call) and getattr(node.func, "id", None) == "lazy_names":
            # a package's lazy table (kinematics.lazy): {module: names}, imported on first use
            for key in node.args[1].keys:
                level = len(key.value) - len(key.value.lstrip("."))
                base = package[:len(package) - level + 1] if level else []
                module = ".".join(base + [key.value.lstrip(".")])
                if module.split(".")[0] == "moo":
                    out.append((node.lineno, module))
    return out


def _room(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in ROOMS else None


@pytest.mark.parametrize("room", ROOMS)
def test_a_room_imports_only_the_rooms_below_it(room):
    bad = [f"{p.relative_to(ROOT)}:{line} imports {m}" for p in sorted((MOO / room).rglob("*.py"))
           for line, m in _moo_imports(p) if _room(m) in FORBIDDEN[room]]
    assert not bad, f"moo.{room} must not import {sorted(FORBIDDEN[room])}:\n" + "\n".join(bad)


def test_the_search_never_imports_the_report_or_the_viewers():
    assert FORBIDDEN["search"] == {"report", "view"}
    test_a_room_imports_only_the_rooms_below_it("search")


def test_the_shared_core_imports_no_room():
    bad = [f"{name}.py:{line} imports {m}" for name in sorted(CORE)
           for line, m in _moo_imports(MOO / f"{name}.py") if _room(m)]
    assert not bad, "the top of moo is shared by the rooms and imports none of them:\n" + "\n".join(bad)


def test_the_top_of_moo_holds_the_core_the_cli_and_the_old_paths_only():
    top = {p.stem for p in MOO.glob("*.py")} - {"__init__"}
    cli = {"cli", "cli_options", "cli_run", "cli_plan", "cli_serve"}     # the command line: parser, options, commands
    assert top <= CORE | SHIMS | cli, sorted(top - CORE - SHIMS - cli)


def _strings(tree: ast.AST) -> list[tuple[int, str]]:
    return [(n.lineno, n.value) for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)]


def test_moo_never_names_the_studies_package():
    """Not by an import (``test_architecture``) and not by a string given to importlib: the
    built-in studies are the ``cedo.studies`` entry points (pyproject.toml)."""
    pattern = re.compile(r"^studies(\.|$)")
    bad = [f"{p.relative_to(ROOT)}:{line}: {value!r}" for p in sorted(MOO.rglob("*.py"))
           for line, value in _strings(ast.parse(p.read_text(encoding="utf-8"))) if pattern.match(value)]
    assert not bad, "\n".join(bad)
    assert 'project.entry-points."cedo.studies"' in (ROOT / "pyproject.toml").read_text(encoding="utf-8")


def test_the_live_design_evaluates_through_evaluate_design_only():
    """No second evaluation path: ``cedo design`` (moo.view.design) never plans, scores or
    aggregates a case itself; ``moo.study.evaluate_design`` does, its cases on the workers."""
    own = {"plan_case", "score_case", "design_result", "aggregate"}
    bad = []
    for p in [MOO / "view" / "design.py"]:
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                bad += [f"{p.relative_to(ROOT)}:{node.lineno} imports {a.name}" for a in node.names if a.name in own]
    assert not bad, "\n".join(bad)
    assert "evaluate_design" in (MOO / "view" / "design.py").read_text(encoding="utf-8")
