"""Whether numba's on-disk cache already holds cedo's kernels, and compiling them on a second core.

Every kernel is ``@njit(cache=True)``: the first process that calls it with a new type signature
compiles it (about a minute of CPU for a design's evaluation, all kernels together) and writes
the machine code to numba's cache (``NUMBA_CACHE_DIR``, else ``__pycache__`` beside the source);
later processes load it in milliseconds. :func:`kernels_cached` says whether that first compile
is still to come, so that a run can compile once, before the workers all start, and say so
(``moo.search.run``).

Compiling is single-threaded, so a first run's worker that evaluates the first design leaves
the second core idle. :func:`compile_planned` uses it: it compiles the kernels of
``compiled_kernels.json`` (each with the exact type signature an evaluation calls it with), in
the reverse of the order an evaluation first calls them. The evaluating worker compiles from the
front (forward kinematics, collision screening, the greedy planner), this one from the back
(visibility, statics, the connect planner), and each loads from the cache what the other has
written (numba looks there before it compiles): they meet in the middle, and the first design
costs about half the compile time. The plan is recorded from a real evaluation by
``python -m moo.search.compile_plan`` (``tests/moo/test_compile_plan.py`` fails when an
evaluation calls a kernel the plan lacks); a stale entry only costs a useless compile.
"""

from __future__ import annotations

import importlib
import json
import os
from pathlib import Path

from kinematics.model.fk_kernels import fk_batch
from kinematics.planning.connect_kernels import connect_run
from kinematics.planning.greedy_kernels import greedy_run
from kinematics.planning.walk_kernels import walk_tries
from kinematics.scene.collision_kernels import screen_many

PLAN = Path(__file__).with_name("compiled_kernels.json")
PACKAGES = ("kinematics", "ergo", "moo")     # the modules whose kernels the plan holds


def _probes() -> tuple:
    # The largest kernels of a design's evaluation: if their cache indexes exist, so do the others'.
    return greedy_run, screen_many, walk_tries, connect_run, fk_batch


def kernels_cached() -> bool:
    """True when numba's cache holds an index for each of the probe kernels (a run loads them
    instead of compiling them); False on a first run, or after an upgrade changed their source.
    An index that exists says nothing of its CPU or numba version: a stale one is recompiled as
    usual, only without the note."""
    try:
        return all(os.path.isfile(k._cache._cache_file._index_path) for k in _probes())
    except AttributeError:      # another numba's internals (or caching off): say nothing, compile as usual
        return True


# ----------------------------------------------------------------------------- signatures as JSON
def encode_type(t: object) -> object:
    """A numba type of a kernel's argument as JSON: a scalar's name, a literal's value, an
    array's dtype, ndim, layout and read-only flag, a named tuple's class and items."""
    from numba.core import types

    if isinstance(t, types.Array):
        return {"array": str(t.dtype), "ndim": t.ndim, "layout": t.layout, "readonly": not t.mutable}
    if isinstance(t, types.BaseNamedTuple):
        cls = t.instance_class
        return {"tuple": f"{cls.__module__}:{cls.__qualname__}", "items": [encode_type(u) for u in t.types]}
    if isinstance(t, types.Literal):
        return {"literal": t.literal_value}
    if isinstance(t, (types.Integer, types.Float, types.Boolean)):
        return str(t)
    raise TypeError(f"no JSON form for the numba type {t!r}")


def decode_type(data: object) -> object:
    """The numba type that :func:`encode_type` wrote."""
    from numba.core import types

    if isinstance(data, str):
        return types.boolean if data == "bool" else getattr(types, data)
    if "literal" in data:
        return types.literal(data["literal"])
    if "array" in data:
        return types.Array(decode_type(data["array"]), data["ndim"], data["layout"], readonly=data["readonly"])
    module, name = data["tuple"].split(":")
    cls = getattr(_cedo_module(module), name)
    return types.BaseTuple.from_types([decode_type(u) for u in data["items"]], cls)


def _cedo_module(module: str):
    """A module of cedo's packages (the plan names nothing else)."""
    if module.split(".")[0] not in PACKAGES:
        raise ValueError(f"{module!r} is not a module of {', '.join(PACKAGES)}")
    return importlib.import_module(module)


def _dispatcher(name: str):
    module, _, attr = name.rpartition(".")
    return getattr(_cedo_module(module), attr)


def planned() -> list[tuple[str, list]]:
    """The recorded plan: (kernel's dotted name, encoded signature) in the order an evaluation
    first calls them; empty when the file is missing or unreadable (nothing is compiled ahead)."""
    try:
        entries = json.loads(PLAN.read_text())["kernels"]
        return [(str(e["kernel"]), list(e["signature"])) for e in entries]
    except (OSError, ValueError, KeyError, TypeError):
        return []


def compile_planned(reverse: bool = True, entries: list[tuple[str, list]] | None = None) -> int:
    """Compile (or load from numba's cache) every planned kernel (``entries``, default
    :func:`planned`), by default from the last one an evaluation calls to the first; returns how
    many were compiled or loaded. An entry whose kernel or types no longer exist is skipped: the
    plan only saves time, it never decides."""
    done = 0
    entries = planned() if entries is None else entries
    for name, signature in reversed(entries) if reverse else entries:
        try:
            _dispatcher(name).compile(tuple(decode_type(t) for t in signature))
        except Exception:       # noqa: BLE001 - a stale entry: the evaluation compiles what it needs
            continue
        done += 1
    return done
