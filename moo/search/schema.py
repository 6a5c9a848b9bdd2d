"""The schema of what a results folder holds, checked before anything uses it.

A results folder is data, and hostile (DESIGN.md): its archive's rows, meta, failures and events
and its ``study.json`` may hold any type (SQLite stores text in an INTEGER column), NaN,
infinities, ragged or huge vectors. :func:`check_meta`, :func:`check_snapshot` and
:func:`check_study_json` check types, finiteness, shapes and bounded sizes, and raise one
``InputError`` naming the folder, the table, the row and what is wrong. Sizes are bounded by
the study: every vector has the length of the study's variables, objectives or constraints,
and a population or a number of generations is at most ``MAX_POP_SIZE`` / ``MAX_N_GEN``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from kinematics.errors import InputError

from ..folder import check_entry
from ..study import ALGORITHMS
from ..text import terminal_text

MAX_POP_SIZE = 100_000           # a recorded pop_size beyond this is not a run cedo made
MAX_N_GEN = 100_000
MAX_SEED = 2**63 - 1
MAX_TEXT = 1_000_000             # characters of one recorded string (a traceback, a message)
MAX_VARIABLES = 10_000           # entries of a study record's lists
BACKENDS = (None, "loky", "dask", "threading", "multiprocessing", "sequential")


class _Bad(Exception):
    """What is wrong with one value (turned into the folder's InputError)."""


def _shown(value: object) -> str:
    text = repr(value)
    return terminal_text(text if len(text) <= 60 else text[:57] + "...")


def is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def integer(value: object, what: str, low: int = 0, high: int = MAX_SEED) -> int:
    if not is_int(value) or not low <= value <= high:
        raise _Bad(f"{what} is {_shown(value)}, expected an integer {low}..{high}")
    return value


def number(value: object, what: str, *, low: float = -math.inf, high: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not low <= value <= high:
        raise _Bad(f"{what} is {_shown(value)}, expected a finite number" + (
            f" in {low:g}..{high:g}" if math.isfinite(low) or math.isfinite(high) else ""))
    return float(value)


def text(value: object, what: str, *, optional: bool = False, limit: int = MAX_TEXT) -> str | None:
    if value is None and optional:
        return None
    if not isinstance(value, str) or len(value) > limit:
        raise _Bad(f"{what} is {_shown(value)}, expected text" + (" (or null)" if optional else ""))
    return value


def vector(value: object, what: str, n: int | None) -> list:
    """A list of ``n`` finite numbers (any length with ``n=None``, up to MAX_VARIABLES)."""
    if not isinstance(value, list) or (n is not None and len(value) != n) or len(value) > MAX_VARIABLES:
        size = f"of {n} numbers" if n is not None else "of numbers"
        got = f"a list of {len(value)}" if isinstance(value, list) else _shown(value)
        raise _Bad(f"{what} is {got}, expected a list {size}")
    for k, v in enumerate(value):
        number(v, f"{what}[{k}]")
    return value


def matrix(value: object, what: str, n_cols: int, max_rows: int) -> list:
    if not isinstance(value, list) or len(value) > max_rows:
        raise _Bad(f"{what} is {_shown(value) if not isinstance(value, list) else f'{len(value)} rows'}, "
                   f"expected at most {max_rows} rows")
    for k, row in enumerate(value):
        vector(row, f"{what}[{k}]", n_cols)
    return value


def design(value: object, what: str, names: Sequence[str] | None) -> dict:
    """A decoded design: {name: number or text}, the study's variables."""
    if not isinstance(value, dict) or len(value) > MAX_VARIABLES:
        raise _Bad(f"{what} is {_shown(value)}, expected an object of the design variables")
    if names is not None and list(value) != list(names):
        raise _Bad(f"{what} names {_shown(list(value))}, expected the study's variables {_shown(list(names))}")
    for name, v in value.items():
        if isinstance(v, str):
            text(v, f"{what}[{terminal_text(repr(name))}]", limit=10_000)
        elif not isinstance(v, bool):
            number(v, f"{what}[{terminal_text(repr(name))}]")
    return value


def _kinds(values: dict, study: Any) -> None:
    """A design's values of the kinds of the study's variables: a choice among its choices, a number else."""
    for variable in study.space.variables:
        v = values[variable.name]
        if getattr(variable.kind, "value", variable.kind) == "choice":
            if v not in tuple(variable.choices):
                raise _Bad(f"design[{_shown(variable.name)}] is {_shown(v)}, not one of its choices")
        elif isinstance(v, (str, bool)):
            raise _Bad(f"design[{_shown(variable.name)}] is {_shown(v)}, expected a number")


def _breakdown(value: object, what: str, n_cases: int | None) -> list:
    if not isinstance(value, list) or len(value) > (n_cases if n_cases is not None else MAX_VARIABLES):
        raise _Bad(f"{what} is {_shown(value)}, expected a list of at most "
                   f"{n_cases if n_cases is not None else MAX_VARIABLES} cases")
    for k, case in enumerate(value):
        if not isinstance(case, dict) or not all(isinstance(key, str) for key in case):
            raise _Bad(f"{what}[{k}] is {_shown(case)}, expected an object")
        for key in ("label", "task", "status", "why", "rula_driver", "fatigue_joint"):
            if key in case and case[key] is not None:
                text(case[key], f"{what}[{k}][{key!r}]", limit=10_000)
    return value


def _failing(folder: object, where: str, exc: _Bad) -> InputError:
    return InputError(f"results folder={terminal_text(repr(str(folder)))}: {where}: {exc}; cedo reads "
                      "nothing more from it (is it a folder cedo wrote?)")


# --------------------------------------------------------------------------- the archive
def check_meta(meta: object, folder: object) -> dict:
    """The archive's meta: seed, config (pop_size, n_gen bounded, algorithm, n_jobs, backend, study_ref)."""
    try:
        if not isinstance(meta, dict):
            raise _Bad(f"it is {_shown(meta)}")
        if "seed" in meta:
            integer(meta["seed"], "seed")
        config = meta.get("config", {})
        if not isinstance(config, dict):
            raise _Bad(f"config is {_shown(config)}, expected an object")
        if "pop_size" in config:
            integer(config["pop_size"], "config.pop_size", 2, MAX_POP_SIZE)
        if "n_gen" in config:
            integer(config["n_gen"], "config.n_gen", 1, MAX_N_GEN)
        if config.get("algorithm", ALGORITHMS[0]) not in ALGORITHMS:
            raise _Bad(f"config.algorithm is {_shown(config.get('algorithm'))}, "
                       f"expected one of {', '.join(ALGORITHMS)}")
        n_jobs = config.get("n_jobs")
        if n_jobs is not None and (not is_int(n_jobs) or n_jobs == 0 or not -1 <= n_jobs <= 100_000):
            raise _Bad(f"config.n_jobs is {_shown(n_jobs)}, expected a number of workers or -1")
        if config.get("backend") not in BACKENDS:
            raise _Bad(f"config.backend is {_shown(config.get('backend'))}, expected one of loky, dask")
        text(config.get("study_ref"), "config.study_ref", optional=True, limit=4096)
        if "study" in meta:
            text(meta["study"], "study", limit=10_000)
        record = meta.get("study_record")
        if isinstance(record, dict):
            for key in ("variables", "objectives", "members", "tasks", "constraints"):
                if isinstance(record.get(key), list) and len(record[key]) > MAX_VARIABLES:
                    raise _Bad(f"study_record.{key} holds {len(record[key])} entries (at most {MAX_VARIABLES})")
    except _Bad as exc:
        raise _failing(folder, "its archive's meta", exc) from None
    return meta


def check_rows(rows: list, study: Any, folder: object) -> None:
    """Every evaluation: x, F, G the study's lengths and finite, its design, breakdown, numbers."""
    names = list(study.space.names)
    n_obj, n_con = len(study.objectives), len(study.constraint_names)
    n_cases = len(study.members) * len(study.tasks)
    for k, r in enumerate(rows):
        try:
            integer(r.get("generation"), "generation", 0, MAX_N_GEN)
            vector(r.get("x"), "x", len(names))
            _kinds(design(r.get("design"), "design", names), study)
            vector(r.get("F"), "F", n_obj)
            vector(r.get("G"), "G", n_con)
            if not isinstance(r.get("objectives"), dict):
                raise _Bad(f"objectives is {_shown(r.get('objectives'))}, expected an object")
            _breakdown(r.get("breakdown"), "breakdown", n_cases)
            number(r.get("seconds"), "seconds", low=0.0)
        except _Bad as exc:
            raise _failing(folder, f"its archive's evaluation {k + 1}", exc) from None


def check_generations(generations: list, study: Any, folder: object, pop_size: int) -> None:
    n_var, n_obj = len(study.space.names), len(study.objectives)
    if len(generations) > MAX_N_GEN:
        raise _failing(folder, "its archive's generations", _Bad(f"{len(generations)} of them"))
    for k, g in enumerate(generations):
        try:
            integer(g.get("generation"), "generation", 1, MAX_N_GEN)
            matrix(g.get("X"), "X", n_var, pop_size)
            matrix(g.get("F"), "F", n_obj, pop_size)
            integer(g.get("n_evaluations"), "n_evaluations", 0, MAX_POP_SIZE * MAX_N_GEN)
            number(g.get("seconds"), "seconds", low=0.0)
        except _Bad as exc:
            raise _failing(folder, f"its archive's generation {k + 1}", exc) from None


def check_incidents(failures: list, events: list, folder: object, n_var: int | None = None) -> None:
    """The failures (x, design, message, traceback) and events (kind, detail, counts)."""
    for k, f in enumerate(failures):
        try:
            text(f.get("x_key"), "x_key", limit=100_000)
            integer(f.get("generation"), "generation", 0, MAX_N_GEN)
            vector(f.get("x"), "x", n_var)
            design(f.get("design"), "design", None)
            text(f.get("message"), "message")
            text(f.get("traceback"), "traceback")
            number(f.get("seconds"), "seconds", low=0.0)
        except _Bad as exc:
            raise _failing(folder, f"its archive's failure {k + 1}", exc) from None
    for k, e in enumerate(events):
        try:
            number(e.get("created"), "created")
            integer(e.get("generation"), "generation", 0, MAX_N_GEN)
            text(e.get("kind"), "kind", limit=1000)
            text(e.get("detail"), "detail", limit=10_000)
            integer(e.get("n_designs"), "n_designs", 0, MAX_POP_SIZE)
        except _Bad as exc:
            raise _failing(folder, f"its archive's event {k + 1}", exc) from None


def check_snapshot(snapshot: Any, study: Any, folder: object) -> None:
    """A whole archive snapshot against the study (a Study or the record's StudySummary)."""
    meta = check_meta(snapshot.meta, folder)
    pop_size = (meta.get("config") or {}).get("pop_size", MAX_POP_SIZE)
    check_rows(snapshot.evaluations, study, folder)
    check_generations(snapshot.generations, study, folder, pop_size)
    check_incidents(snapshot.failures, snapshot.events, folder, len(study.space.names))


# --------------------------------------------------------------------------- study.json
def check_study_json(doc: object, folder: object) -> dict:
    """``study.json`` as the report reads it: history, versions, seconds (other keys unread)."""
    try:
        if not isinstance(doc, dict):
            raise _Bad(f"it is {_shown(doc)}, expected an object")
        history = doc.get("history")
        if history is not None:
            if not isinstance(history, list) or len(history) > MAX_N_GEN:
                raise _Bad(f"history is {_shown(history)}, expected a list of generations")
            for k, h in enumerate(history):
                if not isinstance(h, dict):
                    raise _Bad(f"history[{k}] is {_shown(h)}, expected an object")
                integer(h.get("generation"), f"history[{k}].generation", 0, MAX_N_GEN)
                integer(h.get("n_evaluations"), f"history[{k}].n_evaluations", 0, MAX_POP_SIZE * MAX_N_GEN)
                integer(h.get("front_size"), f"history[{k}].front_size", 0, MAX_POP_SIZE * MAX_N_GEN)
                number(h.get("hypervolume"), f"history[{k}].hypervolume", low=0.0)
                number(h.get("seconds"), f"history[{k}].seconds", low=0.0)
        versions = doc.get("versions", {})
        if not isinstance(versions, dict) or len(versions) > 1000:
            raise _Bad(f"versions is {_shown(versions)}, expected an object")
        for name, v in versions.items():
            text(v, f"versions[{_shown(name)}]", optional=True, limit=1000)
        if "seconds" in doc:
            number(doc["seconds"], "seconds", low=0.0)
    except _Bad as exc:
        raise _failing(folder, "its study.json", exc) from None
    return doc


def read_study_json(out: Path) -> dict:
    """``out/study.json`` checked (:func:`check_study_json`); {} when there is none."""
    path = Path(out) / "study.json"
    if not path.exists() and not path.is_symlink():
        return {}
    check_entry(path)
    try:
        raw = path.read_bytes()
        if len(raw) > 200_000_000:
            raise _Bad(f"it is {len(raw)} bytes")
        doc = json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
    except (_Bad, ValueError, RecursionError) as exc:
        raise _failing(out, "its study.json", _Bad(f"it is not JSON ({terminal_text(type(exc).__name__)})")) \
            from None
    return check_study_json(doc, out)


def _no_constant(name: str) -> None:
    raise ValueError(f"{name} is not JSON")
