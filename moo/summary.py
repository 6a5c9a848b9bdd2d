"""A study as data: what the report and the plots read, stored in the archive at run time.

``study_record(study)`` is a JSON-able dict of the study's description: name, description,
the design space (names, kinds, bounds, choices, units), objectives, constraint names and the
reach constraint setting, the
population (labels and a line describing each member), the tasks, the evaluation settings the
plots read (aggregate, the RRR eye) and the number of cases. A run stores it in its archive's
meta (``study_record``); :func:`summary_from_record` rebuilds a read-only
:class:`StudySummary` from it. ``moo.report`` and ``moo.report.plots`` accept a StudySummary where a
Study is only read, so ``cedo report FOLDER`` needs no code from the folder: it never imports
the study. Only re-planning a design's pictures needs the Study itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kinematics.errors import InputError, fail
from kinematics.model import Mannequin, PlanarRobot

from .space import DesignSpace, Variable
from .study import Study, Task, check_reach_constraint, constraint_names

RECORD_FORMAT = "cedo-study-record/1"


@dataclass(frozen=True)
class MemberRecord:
    """One member of a population as the report shows it: its label and a line about it."""

    label: str
    text: str


@dataclass(frozen=True)
class EvaluationRecord:
    """The evaluation settings the report and plots read."""

    aggregate: str = "mean"
    rrr_eye: tuple | None = None
    accessibility_attempts: int = 1


@dataclass(frozen=True)
class StudySummary:
    """A study's description without its code, rebuilt from an archive (read-only).

    name, description : str; space : DesignSpace; objectives : tuple of str
    constraints : the constraint functions' names; members : tuple of MemberRecord
    tasks : tuple of Task; evaluation : EvaluationRecord; reference : where the run loaded the
    study from (a hint for messages, never loaded)
    reach_constraint : ``Study.reach_constraint`` ("everyone", "none" or a share of people;
        "none" for a run recorded before it existed, which had no such constraint)
    """

    name: str
    description: str
    space: DesignSpace
    objectives: tuple
    constraints: tuple
    members: tuple
    tasks: tuple
    evaluation: EvaluationRecord
    reference: str | None = None
    reach_constraint: str | float = "none"

    @property
    def population(self) -> tuple:
        return self.members

    @property
    def constraint_names(self) -> tuple:
        """The names of G's columns, as ``Study.constraint_names``."""
        return constraint_names(self.constraints, self.reach_constraint)


def member_text(m: object) -> str:
    """"F5 (female, 1520 mm, 50.0 kg, standing)": one line about a member, for the report."""
    if isinstance(m, MemberRecord):
        return m.text
    if isinstance(m, Mannequin) and getattr(m, "anthropometry", None) is not None:
        a = m.anthropometry
        return f"{m.label} ({a.sex}, {a.stature_m * 1000:.0f} mm, {a.mass_kg:.1f} kg, {m.posture})"
    if isinstance(m, PlanarRobot):
        return f"{m.label} (planar robot, links {', '.join(f'{length:.3g}' for length in m.lengths)} m)"
    return str(m.label)


def _point(value: object) -> object:
    if value is None or isinstance(value, str):
        return value
    return [float(v) for v in np.asarray(value, dtype=float).ravel()]


def study_record(study: Study, reference: str | None = None) -> dict:
    """The JSON-able description of a study that a run stores in its archive's meta."""
    eye = study.evaluation.rrr_eye
    return {
        "format": RECORD_FORMAT,
        "name": study.name, "description": study.description, "reference": reference,
        "variables": [{"name": v.name, "kind": v.kind.value, "low": v.low, "high": v.high, "unit": v.unit,
                       "choices": list(v.choices)} for v in study.space.variables],
        "objectives": list(study.objectives),
        "constraints": [getattr(c, "__name__", type(c).__name__) for c in study.constraints],
        "reach_constraint": study.reach_constraint,
        "members": [{"label": m.label, "text": member_text(m)} for m in study.members],
        "tasks": [{"name": t.name, "effector": t.effector, "target": _point(t.target), "gaze": _point(t.gaze),
                   "load_kg": t.load_kg, "hold_s": t.hold_s, "active": None if t.active is None else list(t.active),
                   "posture": t.posture, "gaze_weight": t.gaze_weight,
                   "start": None if t.start is None else dict(t.start)} for t in study.tasks],
        "evaluation": {"aggregate": study.evaluation.aggregate, "rrr_eye": _point(eye),
                       "accessibility_attempts": study.evaluation.accessibility_attempts},
        "n_cases": len(study.members) * len(study.tasks),
    }


def summary_from_record(record: object, folder: object = None) -> StudySummary:
    """The StudySummary of a stored record; an InputError naming the folder if it is unusable."""
    if not isinstance(record, dict) or record.get("format") != RECORD_FORMAT:
        raise fail("results folder", str(folder), "its archive holds no description of its study "
                                                  f"({RECORD_FORMAT}): it was written by another cedo")
    try:
        space = DesignSpace([Variable(v["name"], v["low"], v["high"], kind=v["kind"], unit=v.get("unit", ""),
                                      choices=tuple(v.get("choices") or ())) for v in record["variables"]])
        tasks = tuple(Task(**{**t, "active": None if t.get("active") is None else tuple(t["active"])})
                      for t in record["tasks"])
        eye = record["evaluation"].get("rrr_eye")
        return StudySummary(
            name=str(record["name"]), description=str(record.get("description") or ""), space=space,
            objectives=tuple(record["objectives"]), constraints=tuple(record.get("constraints") or ()),
            members=tuple(MemberRecord(str(m["label"]), str(m["text"])) for m in record["members"]),
            tasks=tasks, evaluation=EvaluationRecord(str(record["evaluation"].get("aggregate", "mean")),
                                                     None if eye is None else tuple(eye),
                                                     int(record["evaluation"].get("accessibility_attempts", 1))),
            reference=record.get("reference"),
            reach_constraint=check_reach_constraint(record.get("reach_constraint", "none")))
    except InputError as exc:
        raise fail("results folder", str(folder), f"its archive's description of the study is invalid ({exc})") \
            from None
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise fail("results folder", str(folder), f"its archive's description of the study is unreadable "
                                                  f"({type(exc).__name__}: {exc})") from None
