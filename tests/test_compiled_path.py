"""The compiled path's rules (docs: DESIGN.md, "The compiled path"), read from the source of
the library (``kinematics``, ``ergo``, ``moo``): no compiled function takes more than 12
parameters (its inputs come in named structures of arrays: ``TreeArrays``, ``SceneArrays``,
``ObjectiveArrays``, ``SearchState``), no module reads another module's private names or another
object's private attributes, and no checker is probed with ``getattr`` (what the planner needs
of one is the ``ScreeningChecker`` protocol, checked once)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("kinematics", "ergo", "moo")
MAX_PARAMETERS = 12

# Private attributes read on something other than self/cls, each kept inside its own module
# (the object is that module's own): (module, attribute).
ALLOWED_PRIVATE_READS = {
    # the interpreter's frame, to resolve a mesh path beside the calling script
    ("kinematics/scene/scene.py", "_getframe"),
    # loky's reusable pool, looked at without starting one (loky has no public way to ask)
    ("moo/search/run.py", "_executor"),
    # numba's cache index of a kernel: numba has no public way to ask whether a kernel is cached
    ("kinematics/compiled.py", "_cache"), ("kinematics/compiled.py", "_cache_file"),
    ("kinematics/compiled.py", "_index_path"),
}
# The public API of named tuples (``tup._replace(...)``), whose names start with an underscore.
NAMEDTUPLE_API = {"_replace", "_asdict", "_fields", "_make"}


def _modules() -> list[Path]:
    return sorted(p for package in PACKAGES for p in (ROOT / package).rglob("*.py"))


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _id(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _compiled(fn: ast.FunctionDef) -> bool:
    return any("jit" in ast.unparse(d) for d in fn.decorator_list)


def _functions(path: Path):
    return [n for n in ast.walk(_tree(path)) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]


def test_the_rules_see_the_kernels():
    """The checks below read something: the compiled functions are found."""
    assert sum(_compiled(fn) for p in _modules() for fn in _functions(p)) > 40


def test_no_compiled_function_takes_more_than_12_parameters():
    bad = [f"{_id(p)}:{fn.lineno} {fn.name}() takes {len(fn.args.args)}" for p in _modules() for fn in _functions(p)
           if _compiled(fn) and len(fn.args.args) + len(fn.args.kwonlyargs) > MAX_PARAMETERS]
    assert not bad, "bundle a kernel's inputs in named tuples:\n" + "\n".join(bad)


def test_no_module_imports_another_modules_private_name():
    bad = []
    for p in _modules():
        for n in ast.walk(_tree(p)):
            if isinstance(n, ast.ImportFrom):
                bad += [f"{_id(p)}:{n.lineno} imports {a.name} from {n.module}" for a in n.names if _private(a.name)]
    assert not bad, "give the name a public name in its home module:\n" + "\n".join(bad)


def _private_reads(path: Path) -> list[tuple[int, str]]:
    """Private attributes read or written on anything but self, cls, ``other`` (a method's
    argument of the same class, as ``__eq__`` compares) or a class of the module."""
    tree = _tree(path)
    own = {n.name for n in ast.walk(tree) if isinstance(n, ast.ClassDef)}
    out = []
    for n in ast.walk(tree):
        if isinstance(n, ast.Attribute) and _private(n.attr) and n.attr not in NAMEDTUPLE_API:
            base = n.value
            if isinstance(base, ast.Name) and (base.id in ("self", "cls", "other") or base.id in own):
                continue
            out.append((n.lineno, f"{ast.unparse(base)}.{n.attr}"))
    return out


def test_no_module_reads_private_attributes_of_other_objects():
    bad = [f"{_id(p)}:{line} reads {what}" for p in _modules() for line, what in _private_reads(p)
           if (_id(p), what.rsplit(".", 1)[1]) not in ALLOWED_PRIVATE_READS]
    assert not bad, "read a public attribute (or a named tuple the object owns):\n" + "\n".join(bad)


def test_no_checker_is_probed_with_getattr():
    bad = []
    for p in _modules():
        for n in ast.walk(_tree(p)):
            if (isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id in ("getattr", "hasattr")
                    and n.args and "checker" in ast.unparse(n.args[0]).lower()):
                bad.append(f"{_id(p)}:{n.lineno} {ast.unparse(n)}")
    assert not bad, "what a checker must offer is a protocol (ScreeningChecker), checked once:\n" + "\n".join(bad)


@pytest.mark.parametrize("name", ["_int_key", "_free_motion_prefix_plain", "propose_plain", "_Plain", "greedy",
                                  "sorted_candidates"])
def test_the_plain_fallbacks_are_gone(name):
    """The kernels' Python twins live in the tests' reference (tests/kinematics/plain_reference.py),
    one per algorithm; the library keeps the kernels and their thin wrappers only."""
    for p in _modules():
        for n in ast.walk(_tree(p)):
            assert not (isinstance(n, (ast.FunctionDef, ast.ClassDef)) and n.name == name), f"{_id(p)} defines {name}"
