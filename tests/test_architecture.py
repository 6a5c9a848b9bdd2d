"""The house rules, read from the source: imports run one way (kinematics <- ergo <- moo <-
studies; a package's lazy table, ``kinematics.lazy``, counts as its imports), no first-party
import hides inside a function, modules stay small, library code never sets the matplotlib
backend, public functions are annotated and every ``# noqa`` says why."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("kinematics", "ergo", "moo", "studies")      # each may import only those before it
LIBRARY = ("kinematics", "ergo", "moo")
MAX_LINES = 700


def _modules(*packages: str) -> list[Path]:
    return sorted(p for pkg in packages for p in (ROOT / pkg).rglob("*.py"))


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _lazy_table(node: ast.AST) -> list[str] | None:
    """The modules of a package's lazy table, ``lazy_names(__name__, {module: names})``
    (``kinematics.lazy``), as written; None if ``node`` is no such call."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "lazy_names":
        return [k.value if isinstance(k, ast.Constant) else None for k in getattr(node.args[1], "keys", [None])]
    return None


def _imported(node: ast.AST, path: Path) -> list[str]:
    """Top-level package names an import statement or a lazy table brings in (relative
    imports resolved)."""
    if isinstance(node, ast.Import):
        return [a.name.split(".")[0] for a in node.names]
    if isinstance(node, ast.ImportFrom):
        if node.level:
            return [path.relative_to(ROOT).parts[0]]
        return [node.module.split(".")[0]] if node.module else []
    table = _lazy_table(node)
    if table:
        return [path.relative_to(ROOT).parts[0] if m.startswith(".") else m.split(".")[0] for m in table if m]
    return []


def _id(path: Path) -> str:
    return str(path.relative_to(ROOT))


@pytest.mark.parametrize("layer", LAYERS)
def test_imports_point_down(layer):
    allowed = set(LAYERS[:LAYERS.index(layer) + 1])
    forbidden = set(LAYERS) - allowed | {"bench", "tests"}
    bad = [f"{_id(p)}:{n.lineno} imports {name}" for p in _modules(layer) for n in ast.walk(_tree(p))
           for name in _imported(n, p) if name in forbidden]
    assert not bad, "imports must point down (kinematics <- ergo <- moo <- studies):\n" + "\n".join(bad)


def test_no_first_party_import_inside_a_function():
    """A cycle dodged by a local import means a concept is in the wrong file; heavy optional
    third-party libraries (matplotlib, plotly, ezc3d, ...) may still be imported lazily."""
    first_party = set(LAYERS) | {"bench"}
    bad = []
    for p in _modules(*LAYERS):
        for fn in ast.walk(_tree(p)):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                bad += [f"{_id(p)}:{n.lineno} in {fn.name}()" for n in ast.walk(fn)
                        if any(name in first_party for name in _imported(n, p))]
    assert not bad, "first-party imports inside functions:\n" + "\n".join(sorted(set(bad)))


def test_lazy_tables_are_literal():
    """A package's lazy table is a dict literal of module names, passed as written, so that the
    import rules above (and ``test_rooms``) read it as they read import statements."""
    calls = [(p, n) for p in _modules(*LAYERS) for n in ast.walk(_tree(p)) if _lazy_table(n) is not None]
    assert calls, "no package uses kinematics.lazy.lazy_names"
    bad = [f"{_id(p)}:{n.lineno}" for p, n in calls if not isinstance(n.args[1], ast.Dict) or None in _lazy_table(n)]
    assert not bad, "lazy tables that are not a dict literal of module names:\n" + "\n".join(bad)


def test_library_modules_are_small():
    long = [f"{_id(p)}: {n} lines" for p in _modules(*LIBRARY)
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES]
    assert not long, f"modules over {MAX_LINES} lines:\n" + "\n".join(long)


def test_library_never_sets_the_matplotlib_backend():
    bad = [f"{_id(p)}:{i}" for p in _modules(*LAYERS)
           for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
           if re.search(r"matplotlib\.use\(|pyplot\.switch_backend\(", line)]
    assert not bad, "library code must leave the backend to the user:\n" + "\n".join(bad)


def test_tests_do_not_use_bench_or_study_scripts_as_fixtures():
    """Only tests/studies test the study scripts; nothing in tests imports bench/."""
    bad = []
    for p in sorted((ROOT / "tests").rglob("*.py")):
        in_studies = p.relative_to(ROOT / "tests").parts[0] == "studies"
        for n in ast.walk(_tree(p)):
            for name in _imported(n, p):
                if name == "bench" or (name == "studies" and not in_studies):
                    bad.append(f"{_id(p)}:{n.lineno} imports {name}")
    assert not bad, "\n".join(bad)


def _unannotated(fn: ast.FunctionDef, method: bool) -> list[str]:
    args = fn.args
    params = args.posonlyargs + args.args + args.kwonlyargs
    if method and params and params[0].arg in ("self", "cls"):
        params = params[1:]
    missing = [a.arg for a in params if a.annotation is None]
    missing += [f"*{a.arg}" for a in (args.vararg, args.kwarg) if a is not None and a.annotation is None]
    if fn.returns is None and fn.name != "__init__":
        missing.append("return")
    return missing


def test_public_functions_are_annotated():
    """Every public function and public method of a public class in the library annotates its
    parameters and its return."""
    bad = []
    for p in _modules(*LIBRARY):
        tree = _tree(p)
        for node in tree.body:
            items = []
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not node.name.startswith("_"):
                items.append((node, False))
            elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                items += [(m, not any(isinstance(d, ast.Name) and d.id == "staticmethod" for d in m.decorator_list))
                          for m in node.body if isinstance(m, (ast.FunctionDef, ast.AsyncFunctionDef))
                          and (not m.name.startswith("_") or m.name == "__init__")]
            for fn, method in items:
                missing = _unannotated(fn, method)
                if missing:
                    bad.append(f"{_id(p)}:{fn.lineno} {fn.name}: {', '.join(missing)}")
    assert not bad, "public functions without annotations:\n" + "\n".join(bad)


def test_every_noqa_says_why():
    """``# noqa: CODE`` must be followed by a reason, e.g. ``# noqa: E402 (numba threads first)``."""
    bad = []
    for p in _modules(*LAYERS, "bench", "tests"):
        for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
            m = re.search(r"#\s*noqa\b(:\s*[A-Z]+[0-9]+(,\s*[A-Z]+[0-9]+)*)?(.*)$", line)
            if m and len(m.group(3).strip(" -:()")) < 3:
                bad.append(f"{_id(p)}:{i}: {line.strip()}")
    assert not bad, "every noqa needs a reason:\n" + "\n".join(bad)
