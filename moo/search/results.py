"""What a run found, and its results folder.

A results folder holds ``evaluations.sqlite`` (the archive, :mod:`moo.search.archive`), ``front.csv``
(one row per non-dominated design: its number ``id``, the archive's, then the variables, then the
objectives in their natural sense) and ``study.json`` (configuration, seed, versions, timings, history).
:func:`save` writes the last two; :func:`result_from_archive` reads a result back, from the
archive alone: with no study given it describes the study by the record the run stored
(``moo.summary.StudySummary``) and imports nothing.
"""

from __future__ import annotations

import csv
import json
import math
import platform
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import numpy as np

from kinematics.errors import fail

from ..folder import check_folder, open_for_write, write_file
from ..study import EVERYONE_REACHES, SHARE_ACCOMMODATED, Study
from ..summary import StudySummary, summary_from_record
from .archive import ARCHIVE, read_snapshot
from .indicators import attempts, hypervolume, natural, non_dominated
from .schema import check_snapshot, read_study_json

PACKAGES = ("cedo", "numpy", "pymoo", "python-fcl", "trimesh", "casadi", "joblib", "numba")


def versions() -> dict:
    """{package: version or None} of Python and the packages a result depends on."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


@dataclass(frozen=True)
class StudyResult:
    """What a run found.

    study : Study, or the StudySummary of a results folder read without its code; seed : int;
    out : the results folder or None
    X, F : (E, n_var), (E, n_obj) every evaluated design and its objectives (natural sense)
    G : (E, n_constr) constraint values, feasible when <= 0
    front : indices into X of the non-dominated designs
    designs : the decoded design of each row of X
    breakdowns : per row of X, the breakdown per (mannequin, task) (dicts)
    history : per generation {generation, n_evaluations, front_size, hypervolume, seconds}
    config : the run's settings; versions : package versions; seconds : wall time
    ids : (E,) each row's design number, the archive's id (``evaluations.id``): the number the
        report, ``cedo view``, ``front.csv`` and the command line give a design; None: 1..E
    """

    study: Study | StudySummary
    seed: int
    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    front: np.ndarray
    designs: list
    breakdowns: list
    history: list
    config: dict
    versions: dict = field(default_factory=dict)
    seconds: float = 0.0
    out: Path | None = None
    ids: np.ndarray | None = None

    @property
    def numbers(self) -> np.ndarray:
        """(E,) int: each row's design number (``ids``, or 1..E when the result has none)."""
        if self.ids is None or len(self.ids) != len(self.X):
            return np.arange(1, len(self.X) + 1)
        return np.asarray(self.ids, dtype=int)

    def number(self, index: int) -> int:
        """The design number of row ``index`` of X: the archive's id."""
        return int(self.numbers[int(index)])

    def row_of(self, number: int) -> int:
        """The row of X whose design number is ``number``."""
        rows = np.flatnonzero(self.numbers == int(number))
        if not len(rows):
            raise fail("design number", number, "no evaluated design has it")
        return int(rows[0])

    @property
    def front_X(self) -> np.ndarray:
        return self.X[self.front]

    @property
    def front_F(self) -> np.ndarray:
        return self.F[self.front]

    def front_table(self) -> list[dict]:
        """One dict per front design: its number (``id``, the archive's), variables by name, then
        the objectives (natural sense)."""
        rows = []
        for i in self.front:
            row = {"id": self.number(i), **self.designs[i]}
            row.update({o: float(v) for o, v in zip(self.study.objectives, self.F[i], strict=True)})
            rows.append(row)
        return rows


def reach_counts(result: StudyResult) -> np.ndarray | None:
    """(E,) how well each design reaches: the number of its cases that reached, from its
    accessibility objective when that counts them (one attempt per case), else from the
    breakdowns; None when neither is known."""
    objectives = list(result.study.objectives)
    if "accessibility" in objectives and attempts(result.study) == 1:     # with K > 1 it sums N
        return np.asarray(result.F, dtype=float)[:, objectives.index("accessibility")]
    if len(result.breakdowns) == len(result.X) and all(result.breakdowns):
        return np.array([float(sum(bool(c.get("reached")) for c in b)) for b in result.breakdowns])
    return None


def accommodation(result: StudyResult) -> np.ndarray:
    """(E,) the share of people each design accommodates (every task of theirs reached, 0-1):
    its accommodation objective, or else from its breakdown; NaN for a design without one (a
    failed design)."""
    objectives = list(result.study.objectives)
    if "accommodation" in objectives:
        return np.asarray(result.F, dtype=float)[:, objectives.index("accommodation")]
    out = np.full(len(result.X), np.nan)
    for i, cases in enumerate(result.breakdowns[:len(result.X)]):
        every: dict = {}
        for c in cases or ():
            every[c.get("label")] = every.get(c.get("label"), True) and bool(c.get("reached"))
        if every:
            out[i] = sum(every.values()) / len(every)
    return out


def _people(share: float, n: int) -> str:
    return f"{share * n:.0f} of {n} ({share:.0%})"


def accommodation_line(result: StudyResult) -> str:
    """One line on the share of the population accommodated (a person is accommodated when every
    one of their tasks reached): the best design and the front's range, for the report, ``cedo
    view`` and the command line."""
    n = len(result.study.members)
    share = accommodation(result)
    known = share[np.isfinite(share)]
    if not len(known):
        return "accommodated (every task reached): — (no design has a breakdown)"
    front = share[np.asarray(result.front, dtype=int)]
    front = front[np.isfinite(front)]
    text = f"people accommodated (every task reached): best design {_people(float(known.max()), n)}"
    if len(front):
        lo, hi = float(front.min()), float(front.max())
        span = _people(lo, n) if lo == hi else f"{lo * n:.0f}\u2013{hi * n:.0f} of {n} ({lo:.0%}\u2013{hi:.0%})"
        text += f"; front designs {span}"
    return text


def reach_rule(result: StudyResult) -> str:
    """One line on how reach limits the front, for the report, ``cedo view`` and the command
    line: the reach constraint (``Study.reach_constraint``), how many designs meet it, and
    what the front is drawn from."""
    study = result.study
    names = list(study.constraint_names)
    G = np.asarray(result.G, dtype=float).reshape(len(result.X), -1)
    posture = "RULA and fatigue are over the cases that reached (none reached: RULA 7, fatigue 1)"
    column = next((c for c in (EVERYONE_REACHES, SHARE_ACCOMMODATED) if c in names), None)
    if column is None or names.index(column) >= G.shape[1]:
        return ("no reach constraint (reach_constraint='none'): designs where some case does not reach compete "
                f"on the objectives; {posture}")
    missed = G[:, names.index(column)]
    meet = int(np.sum(missed <= 0))
    feasible = int(np.sum(np.all(G <= 0, axis=1)))
    if column == EVERYONE_REACHES:
        rule = (f"constraint: everyone reaches (reach_constraint='everyone'); {meet} of {len(result.X)} designs "
                "have every (person, task) case reached")
        fewest = "cases missed"
    else:
        s, n = float(study.reach_constraint), len(study.members)
        rule = (f"constraint: at least {s:.0%} of the people accommodated (reach_constraint={s:g}: "
                f"{math.ceil(s * n - 1e-9)} of {n} people with every task reached); {meet} of {len(result.X)} "
                "designs meet it")
        fewest = "people short"
    if feasible:
        front = "the front holds only designs that meet every constraint"
    else:
        front = (f"no design meets every constraint, so the front is drawn from all designs (the fewest {fewest}: "
                 f"{format(float(missed.min()), 'g') if len(missed) else '-'})")
    return f"{rule}; {front}; {posture}"


def _write_front_csv(result: StudyResult, out: Path) -> None:
    """One row per front design, ordered by its values: the design number (``id``, the archive's),
    the variables and the objectives at full precision (``evaluate_design`` on a row's values
    gives its objectives again)."""
    names = list(result.study.space.names) + list(result.study.objectives)
    rows = sorted(result.front_table(), key=lambda r: [r[n] for n in names])
    with open_for_write(out, "front.csv", text=True, newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["id", *names])
        for r in rows:
            w.writerow([_fmt(r[n]) for n in ["id", *names]])


def _fmt(v) -> str:
    """A value at full precision: a float's shortest repr that reads back to the same float."""
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


def save(result: StudyResult) -> None:
    """Write front.csv and study.json into the result's folder."""
    out = result.out
    check_folder(out)
    _write_front_csv(result, out)
    doc = {
        "study": result.study.name, "description": result.study.description, "seed": result.seed,
        "config": result.config, "versions": result.versions, "seconds": result.seconds,
        "variables": [{"name": v.name, "kind": v.kind.value, "low": v.low, "high": v.high, "unit": v.unit,
                       "choices": list(v.choices)} for v in result.study.space.variables],
        "objectives": list(result.study.objectives),
        "population": [m.label for m in result.study.members], "tasks": [t.name for t in result.study.tasks],
        "n_evaluations": int(len(result.X)), "front_size": int(len(result.front)),
        "hypervolume": result.history[-1]["hypervolume"] if result.history else None,
        "history": result.history,
    }
    write_file(out, "study.json", json.dumps(doc, indent=1))


def _history(study: Study | StudySummary, generations: list) -> list:
    """The history of a run from its archive's checkpoints (when study.json has none yet, e.g.
    while it runs): each generation's non-dominated population and its hypervolume."""
    out = []
    for g in generations:
        F = np.asarray(g["F"], dtype=float)
        front = F[non_dominated(F)] if len(F) else F
        out.append({"generation": g["generation"], "n_evaluations": g["n_evaluations"],
                    "front_size": int(len(front)), "hypervolume": hypervolume(study, front),
                    "seconds": g["seconds"]})
    return out


def result_from_archive(study: Study | StudySummary | None, out: Path) -> StudyResult:
    """Rebuild a StudyResult from a results folder's archive (for reports of finished runs, or of
    runs still going: the archive is read as one consistent snapshot, without a lock).

    ``study=None`` describes the study by the record stored in the archive (a StudySummary):
    nothing from the folder is imported or run.
    """
    out = Path(out)
    if not out.is_dir():
        raise fail("results folder", str(out), "no such folder")
    check_folder(out)
    if not (out / ARCHIVE).is_file():
        raise fail("results folder", str(out), f"holds no {ARCHIVE} (not a cedo run)")
    snapshot = read_snapshot(out / ARCHIVE)
    meta, rows = snapshot.meta, snapshot.evaluations
    if study is None:
        study = summary_from_record(meta.get("study_record"), out)
    check_snapshot(snapshot, study, out)          # types, finiteness, the study's lengths, bounded sizes
    if not rows:
        raise fail("results folder", str(out), "its archive holds no evaluation")
    n_var, n_obj = len(study.space.names), len(study.objectives)
    X = np.array([r["x"] for r in rows], dtype=float).reshape(len(rows), n_var)
    Fmin = np.array([r["F"] for r in rows], dtype=float).reshape(len(rows), n_obj)
    G = np.array([r["G"] for r in rows], dtype=float).reshape(len(rows), -1)
    doc = read_study_json(out)
    history = doc.get("history") or _history(study, snapshot.generations)
    return StudyResult(study=study, seed=int(meta.get("seed", 0)), X=X, F=natural(study, Fmin), G=G,
                       front=non_dominated(Fmin, G), designs=[r["design"] for r in rows],
                       breakdowns=[r["breakdown"] for r in rows], history=history,
                       config=meta.get("config", {}), versions=doc.get("versions", {}),
                       seconds=float(doc.get("seconds", 0.0)), out=out,
                       ids=np.array([int(r["id"]) for r in rows], dtype=int))
