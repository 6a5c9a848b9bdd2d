"""The registry of built-in studies, read without running any study's code: the entry-point
group :data:`GROUP` (``cedo.studies``), where a study module's file is, and the one-line
description ``cedo list`` prints, read from that file's source.

Apart from ``moo.search.loader`` (which imports studies) so that ``cedo list`` answers without
loading the models, the planner or pymoo."""

from __future__ import annotations

import ast
import importlib.util
from importlib import metadata
from pathlib import Path

GROUP = "cedo.studies"     # the entry-point group of the built-in studies (pyproject.toml)
UNREGISTERED = (f"no study is registered in the entry-point group {GROUP!r}: install cedo (pip install -e .) "
                "so that its built-in studies are found")


def builtin_references() -> dict[str, str]:
    """The registry: {name: reference "module:ATTR"} of every entry point in :data:`GROUP`,
    sorted by name (nothing is imported)."""
    found = {ep.name: ep.value for ep in metadata.entry_points(group=GROUP)}
    return dict(sorted(found.items()))


def module_file(module: str) -> Path | None:
    """The file of a module, found without running any of its code (``find_spec`` of a
    top-level name runs none; the sub-modules are looked for in its folders); None if absent."""
    top, *rest = module.split(".")
    try:
        spec = importlib.util.find_spec(top)
    except (ImportError, ValueError):
        return None
    if spec is None:
        return None
    if not rest:
        return Path(spec.origin).resolve() if spec.origin and Path(spec.origin).is_file() else None
    for location in spec.submodule_search_locations or ():
        where = Path(location).joinpath(*rest[:-1])
        for candidate in (where / f"{rest[-1]}.py", where / rest[-1] / "__init__.py"):
            if candidate.is_file():
                return candidate.resolve()
    return None


def source_description(reference: str) -> str | None:
    """The description of the study at ``"module:ATTR"``, read from the module's source: the
    ``description=`` string of the ``Study(...)`` last assigned to ATTR at the module's top
    level, else (no ``description=``) the first line of the module's docstring.

    None when the source cannot say without running it (no such file, ATTR not assigned a
    ``Study(...)`` call, a description that is not a string literal): the caller then loads
    the study."""
    module, _, attr = reference.partition(":")
    path = module_file(module)
    if path is None or not attr:
        return None
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    except (OSError, SyntaxError, UnicodeDecodeError, ValueError):
        return None
    call = None
    for node in tree.body:
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(isinstance(t, ast.Name) and t.id == attr for t in targets):
                call = node.value
    if not (isinstance(call, ast.Call) and _called_name(call.func) == "Study"):
        return None
    for keyword in call.keywords:
        if keyword.arg == "description":
            value = keyword.value
            return value.value if isinstance(value, ast.Constant) and isinstance(value.value, str) else None
        if keyword.arg is None:         # Study(**fields): the description may be in there
            return None
    return ast.get_docstring(tree) or ""


def _called_name(func: ast.expr) -> str | None:
    """``Study`` for ``Study(...)`` and ``moo.study.Study(...)``."""
    if isinstance(func, ast.Name):
        return func.id
    return func.attr if isinstance(func, ast.Attribute) else None
