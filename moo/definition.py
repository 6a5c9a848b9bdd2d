"""The definition of a study as data: a stable digest of what decides its results.

A run records ``fingerprint(study)`` in its archive's meta: one SHA-256 digest per part of the
study's definition, and one of all of them. ``resume`` (and ``cedo report --study``) refuse a
study whose digest differs, naming the parts that changed. What is hashed, part by part:

* ``space``: each variable's name, kind, bounds, choices and unit, in order;
* ``population``: each member's class, label, home posture (joint values), and for a
  mannequin its anthropometry (stature, mass, sex, measured lengths) and posture, for a planar
  robot its link lengths;
* ``tasks``: every field of every Task (name, effector, target, gaze, sight, load, hold, active
  joints, posture, gaze weight, start: the task's own, else the study's ``start``);
* ``planner``: every field of the PlannerSettings;
* ``policy``: "default", None, or the qualified name and source code of the study's policy
  factory;
* ``evaluation``: every field of the EvaluationSettings; with one attempt per case
  (``accessibility_attempts=1``) without the attempts' settings (``ATTEMPT_FIELDS``), which
  then change nothing, so an archive made before they existed still resumes; never
  ``clearance``, which adds to the breakdown only (``REPORT_FIELDS``); and the version of how
  a design is evaluated (``EVALUATION_VERSION``);
* ``objectives``: their names, in order;
* ``constraints``: each constraint function's qualified name and source code;
* ``reach_constraint``: the study's reach constraint setting ("everyone", "none" or a share of
  people to accommodate, e.g. 0.9);
* ``build_scene``: the qualified name (without the module) and source code of the scene builder function
  (``inspect.getsource``; the bytecode and constants where no source can be found).

Not hashed: the study's name, description and search defaults (``pop_size``, ``n_gen``,
``quick``, ``algorithm``; a run's own settings are checked separately), the meshes or data files a scene
builder reads, and the code of helper functions it calls: a change there is not seen.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import hashlib
import inspect
import json
import textwrap
from collections.abc import Callable, Mapping

import numpy as np

from kinematics.errors import InputError
from kinematics.model import Mannequin, PlanarRobot

from .study import Study

# The parts of a definition and how a message names each when it changed.
PARTS = {
    "space": "the design space",
    "population": "the population (its members, their anthropometry or links)",
    "tasks": "the tasks",
    "planner": "the planner settings",
    "policy": "the planning policy",
    "evaluation": "the evaluation settings",
    "objectives": "the objectives",
    "constraints": "the constraints",
    "reach_constraint": "the reach constraint (Study.reach_constraint)",
    "build_scene": "the scene builder's code",
}


# EvaluationSettings fields that matter only with several attempts per case (moo.attempts).
ATTEMPT_FIELDS = ("accessibility_attempts", "start_spread_rad")
# EvaluationSettings fields that add to the breakdown but change no objective or constraint.
REPORT_FIELDS = ("clearance",)


# Changes of how a design is evaluated that no setting names, so that an archive evaluated
# before one is refused for resuming. 2: a plan that stops short reaches by the way to the held
# posture; with K > 1 attempt 0 is the trajectory scored and the others draw from
# moo.study.ATTEMPT_STREAM; visibility is over the reached cases; a case's random stream is the
# same for every design (moo.study.case_entropy). 3: the hand is flat, sized from ANSUR II
# (kinematics.model.hand), and the forearm's capsule ends at the wrist; each random stream of a
# case names its purpose first (moo.study.PLAN_STREAM, ...), so no two purposes share one.
# 4: the held posture's first solve holds the arm apart from the parts round its target, and a
# box's slot has its 8 corners (ergo.held_posture.POINT_SIZES): IPOPT's answers move within its
# tolerance, and a case may find another posture.
EVALUATION_VERSION = 4


def _evaluation(study: Study) -> dict:
    data = {k: v for k, v in _data(study.evaluation).items() if k not in REPORT_FIELDS}
    if study.evaluation.accessibility_attempts == 1:
        data = {k: v for k, v in data.items() if k not in ATTEMPT_FIELDS}
    return {**data, "version": EVALUATION_VERSION}


def code_text(func: Callable) -> dict:
    """A callable as data: its qualified name and source code (bytecode where there is no source)."""
    if isinstance(func, functools.partial):
        return {"partial": code_text(func.func), "args": _data(func.args), "keywords": _data(func.keywords)}
    target = func if inspect.isfunction(func) or inspect.ismethod(func) or inspect.isclass(func) else type(func)
    # The qualified name without its module: a user's file is "__main__" when run as a script
    # and a generated module name when cedo loads it, and both are the same study.
    name = getattr(target, "__qualname__", type(target).__name__)
    try:
        source = textwrap.dedent(inspect.getsource(target))
    except (OSError, TypeError):
        code = getattr(target, "__code__", None)
        source = "" if code is None else code.co_code.hex() + repr(code.co_consts)
    return {"name": name, "source": source}


def _data(value: object) -> object:
    """A JSON-able, process-independent image of a setting's value."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, enum.Enum):
        return _data(value.value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _data(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): _data(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple, set, frozenset)):
        items = [_data(v) for v in value]
        return sorted(items, key=repr) if isinstance(value, (set, frozenset)) else items
    if callable(value):
        return code_text(value)
    text = repr(value)
    return type(value).__qualname__ if " at 0x" in text else text     # no memory addresses


def _member(m: object) -> dict:
    out = {"class": type(m).__name__, "label": getattr(m, "label", None),
           "q_home": _data(np.asarray(getattr(m, "q_home", []), dtype=float))}
    if isinstance(m, Mannequin):
        out.update(anthropometry=_data(m.anthropometry), posture=m.posture)
    if isinstance(m, PlanarRobot):
        out["lengths"] = _data(m.lengths)
    return out


def definition(study: Study) -> dict:
    """The study's definition as data, by part (see the module docstring)."""
    space = [{"name": v.name, "kind": v.kind.value, "low": v.low, "high": v.high, "choices": _data(v.choices),
              "unit": v.unit} for v in study.space.variables]
    policy = study.policy if study.policy is None or study.policy == "default" else code_text(study.policy)
    return {
        "space": space,
        "population": [_member(m) for m in study.members],
        "tasks": [_data(t if t.start is not None else dataclasses.replace(t, start=study.start))
                  for t in study.tasks],
        "planner": _data(study.planner),
        "policy": policy,
        "evaluation": _evaluation(study),
        "objectives": list(study.objectives),
        "constraints": [code_text(c) for c in study.constraints],
        "reach_constraint": study.reach_constraint,
        "build_scene": code_text(study.build_scene),
    }


def _digest(value: object) -> str:
    text = json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def fingerprint(study: Study) -> dict:
    """{"digest": of the whole definition, "parts": {part: digest}}, as a run records it."""
    parts = {name: _digest(value) for name, value in definition(study).items()}
    return {"digest": _digest(parts), "parts": parts}


def changed_parts(recorded: dict | None, study: Study) -> list[str]:
    """The parts (their names in ``PARTS``) where ``study`` differs from a recorded fingerprint."""
    now = fingerprint(study)
    if not isinstance(recorded, dict) or not isinstance(recorded.get("parts"), dict):
        return list(PARTS)
    if recorded.get("digest") == now["digest"]:
        return []
    return [p for p in PARTS if recorded["parts"].get(p) != now["parts"][p]] or ["the definition"]


def check_same_definition(recorded: dict | None, study: Study, what: str, folder: object) -> None:
    """Raise an InputError naming what changed if ``study`` is not the study the run recorded."""
    changed = changed_parts(recorded, study)
    if not changed:
        return
    if not isinstance(recorded, dict):
        raise InputError(f"results folder={str(folder)!r}: its archive records no definition of its study, so "
                         f"cedo cannot tell that {study.name!r} is the same study: {what} refused")
    said = ", ".join(f"{PARTS.get(p, p)} changed" for p in changed)
    raise InputError(f"study={study.name!r}: is not the study this run used ({said} since the run): {what} needs "
                     "the same study; run the changed study into another folder with --out")
