"""The public API (``docs/api.md``): every name of every public ``__all__`` is importable, and a
study script written against 0.1's layout (``tests/data/old_layout_study.py``: the modules
before the sub-packages and moo's rooms) still runs, with only DeprecationWarnings, each naming
the new import."""

from __future__ import annotations

import builtins
import importlib
import json
import re
import subprocess
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PUBLIC = ["kinematics", "kinematics.model", "kinematics.scene", "kinematics.planning", "kinematics.mocap", "ergo",
          "moo", "moo.search", "moo.report", "moo.view"]
OLD_LAYOUT = ROOT / "tests" / "data" / "old_layout_study.py"
WARNING = re.compile(r"^(?P<old>[\w.]+) is (?P<new>[\w., ]+?) since 0\.2; import from there")


@pytest.mark.parametrize("package", PUBLIC)
def test_every_public_name_is_importable(package):
    module = importlib.import_module(package)
    names = module.__all__
    assert names and len(names) == len(set(names)), f"{package}.__all__ is empty or repeats a name"
    missing = [n for n in names if not hasattr(module, n)]
    assert not missing, f"{package}.__all__ names what it does not hold: {missing}"
    namespace: dict = {}
    exec(f"from {package} import *", namespace)          # noqa: S102 (the star import is what is tested)
    assert set(names) <= set(namespace)


NAMES_AFTER_EVERY_MODULE = """
import importlib, json, pkgutil, sys
package = importlib.import_module(sys.argv[1])
for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
    importlib.import_module(info.name)
print(json.dumps([n for n in package.__all__ if type(getattr(package, n)).__name__ == "module"]))
"""


@pytest.mark.parametrize("package", PUBLIC)
def test_a_public_name_stays_itself_when_every_module_is_loaded(package):
    """A package's names load lazily (``kinematics.lazy``); one that is also a submodule's name
    (``ergo.evaluate``) must not turn into that module once the module is imported."""
    done = subprocess.run([sys.executable, "-c", NAMES_AFTER_EVERY_MODULE, package], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1]) == [], f"{package}: public names bound to modules"


def test_the_api_document_names_every_public_package():
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    assert all(f"`{p}`" in text for p in PUBLIC)


def _section(text: str, heading: str) -> str:
    start = text.index(heading + "\n")
    end = text.find("\n#", start + len(heading))
    return text[start:end if end != -1 else len(text)]


@pytest.mark.parametrize("package", PUBLIC)
def test_the_api_document_lists_every_name_of_a_package(package):
    section = _section((ROOT / "docs" / "api.md").read_text(encoding="utf-8"), f"### `{package}`")
    missing = [n for n in importlib.import_module(package).__all__ if f"`{n}`" not in section]
    assert not missing, f"docs/api.md's {package} section does not name {missing}"


CODE = re.compile(r"`([^`\s]+)`")
NAME = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*")
NOT_CODE = re.compile(r"\.(csv|json|html|md|png|py|sqlite)$|^cedo$")      # files, the command


def _resolve(name: str, holders: list) -> object | None:
    """``name`` as a module (its longest importable prefix, then attributes) or as an attribute
    of one of ``holders``."""
    parts = name.split(".")
    if parts[0] in ("kinematics", "ergo", "moo"):
        for n in range(len(parts), 0, -1):
            try:
                value = importlib.import_module(".".join(parts[:n]))
            except ImportError:
                continue
            for part in parts[n:]:
                value = getattr(value, part, None)
            return value
    for holder in holders:
        value = holder
        for part in parts:
            value = getattr(value, part, None)
        if value is not None:
            return value
    return None


def test_the_names_of_the_modules_public_as_a_whole_exist():
    """Each backquoted name in an entry of "Modules that are public as a whole" is a module or
    an attribute (``DesignResult.table()``: a method) of a module named in that entry."""
    section = _section((ROOT / "docs" / "api.md").read_text(encoding="utf-8"), "### Modules that are public as a whole")
    entries = re.split(r"\n- ", section)[1:]
    assert entries
    packages = [importlib.import_module(p) for p in PUBLIC]
    bad = []
    for entry in entries:
        modules: list = []
        for code in CODE.findall(entry):
            name = code.split("(")[0]
            if NOT_CODE.search(code) or not NAME.fullmatch(name) or hasattr(builtins, name):
                continue                                        # a file, a pattern, print(...)
            value = _resolve(name, modules + packages)
            if isinstance(value, types.ModuleType):
                modules.append(value)
            elif value is None:
                bad.append(code)
    assert not bad, f"docs/api.md names what no module it names holds: {bad}"


RUNNER = """
import json, runpy, sys, warnings
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    runpy.run_path(sys.argv[1], run_name="__main__")
print(json.dumps([[w.category.__name__, str(w.message), w.filename] for w in caught]))
"""


@pytest.mark.slow
def test_a_study_script_of_the_previous_layout_runs_with_only_deprecation_warnings():
    done = subprocess.run([sys.executable, "-c", RUNNER, str(OLD_LAYOUT)], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert "old layout: ok" in lines
    caught = json.loads(lines[-1])
    assert caught, "the old paths warned nothing"
    assert {category for category, _, _ in caught} == {"DeprecationWarning"}, caught
    for _, text, filename in caught:
        m = WARNING.match(text)
        assert m, f"a warning that does not name the new import: {text!r}"
        for new in re.split(r", | and ", m["new"]):
            importlib.import_module(new)                     # the new home exists
        assert Path(filename) == OLD_LAYOUT, f"{text!r} points at {filename}, not at the script's import"
    old = {WARNING.match(t)["old"] for _, t, _ in caught}
    assert {"kinematics.anthropometry", "kinematics.mdh", "kinematics.robots", "kinematics.collision",
            "kinematics.interventions", "kinematics.human", "moo.run", "moo.plots", "moo.results"} <= old
    assert len(old) == len(caught), "each old path warns once"
