"""The commands of one design's plans and of the models' pictures: ``cedo plan`` (optionally
with an operator at the local minima, or the replay of one's log) and ``cedo show`` (``moo.cli``
parses, then imports this module)."""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import re
import sys
from collections.abc import Sequence
from pathlib import Path

from ergo.evaluate import Case
from kinematics import draw
from kinematics.errors import fail
from kinematics.planning import ReplayOperator, TerminalOperator, default_policy
from kinematics.scene import Scene

from .cli import OPERATOR_LOG
from .search.loader import resolve_study
from .space import VariableKind
from .study import Study, plan_design


def _design_values(study: Study, assignments: Sequence[str]) -> dict:
    """The centre of the space with ``NAME=VALUE`` overrides, as the designer's values."""
    space = study.space
    values = space.decode(space.centre())
    variables = {v.name: v for v in space.variables}
    for text in assignments:
        name, sep, raw = text.partition("=")
        name, raw = name.strip(), raw.strip()
        if not sep or not name or not raw:
            raise fail("design", text, "expected NAME=VALUE, e.g. " + f"{space.names[0]}=0.1")
        if name not in variables:
            raise fail("design variable", name, "allowed: " + ", ".join(space.names))
        var = variables[name]
        if var.kind is VariableKind.CHOICE:
            by_text = {str(c): c for c in var.choices}
            values[name] = by_text.get(raw, raw)
        else:
            try:
                values[name] = float(raw)
            except ValueError:
                values[name] = raw          # encode names the variable and says what is allowed
    return values


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.-]+", "_", text).strip("_")


def _draw_case(case: Case, scene: Scene, path: Path) -> Path:
    """A picture of one planned case: the robot's plan in its plane, or the person in 3-D
    (the scene, the final posture and the hand's trace)."""
    result = case.result
    title = (f"{case.label} / {case.task}\n{result.status.value}, {result.n_steps} steps, "
             f"D = {result.distance:.3f} m, {len(result.interventions)} interventions")
    return draw.plan_picture(case.model, result, path, scene=scene, target=case.target, gaze=case.gaze_target,
                             effector=case.effector, title=title)


def _session_operator(kind: str, out: Path, log: Path | None) -> TerminalOperator | ReplayOperator:
    """One operator for the whole planning session: its decisions over every case go to one
    log in order, and a replay reads them back in the same order."""
    if kind == "interactive":
        class SessionOperator(TerminalOperator):
            def begin(self) -> None:        # keep the decisions of the earlier cases in the log
                pass

        path = out / OPERATOR_LOG
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"format": "cedo-operator-log/1", "decisions": []}, indent=1))
        # The dialogue goes to stderr so that stdout holds only the results.
        return SessionOperator(stdin=sys.stdin, stdout=sys.stderr, log=path,
                               picture=functools.partial(draw.plan_state_picture, folder=out / "operator"))

    class SessionReplay(ReplayOperator):
        def begin(self) -> None:            # one position over the cases, not one per case
            pass

    return SessionReplay(log)


def command_plan(args: argparse.Namespace) -> int:
    """``cedo plan STUDY``: plan one design, print and draw each (mannequin, task)."""
    study, _ = resolve_study(args.study)
    values = _design_values(study, args.design or ())
    x = study.space.encode(values)
    design = study.space.decode(x)
    labels = [m.label for m in study.members]
    tasks = [t.name for t in study.tasks]
    for name in args.mannequin or ():
        if name not in labels:
            raise fail("mannequin", name, "allowed: " + ", ".join(repr(n) for n in labels))
    for name in args.task or ():
        if name not in tasks:
            raise fail("task", name, "allowed: " + ", ".join(repr(n) for n in tasks))
    out = Path(args.out) if args.out is not None else Path("results") / study.name / "plan"
    if out.exists() and not out.is_dir():
        raise fail("out", str(out), "expected a folder (it exists and is a file)")
    operator = None
    if args.interactive or args.replay is not None:
        operator = _session_operator("interactive" if args.interactive else "replay", out,
                                     None if args.replay is None else Path(args.replay))
        if study.planner.max_seconds is not None:
            # A wall-time budget would make the plan depend on how long the operator thinks.
            study = dataclasses.replace(study, planner=dataclasses.replace(study.planner, max_seconds=None))
            print("note: the planner's wall-time budget is off while an operator decides", file=sys.stderr)
    print("design: " + ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in design.items())
          + f"  (seed {args.seed})")
    chosen = [(m, t) for m in labels if not args.mannequin or m in args.mannequin
              for t in tasks if not args.task or t in args.task]
    pictures = []
    for label, task in chosen:
        policy = None
        if operator is not None:
            folder = out / "operator" / _slug(f"{label}_{task}")
            operator.picture = (None if args.replay is not None
                                else functools.partial(draw.plan_state_picture, folder=folder))
            policy = default_policy(operator=operator)
        scene, cases = plan_design(study, x, args.seed, members=[label], tasks=[task], policy=policy)
        for case in cases:
            r = case.result
            helped = sum(e.helped for e in r.interventions)
            print(f"{case.label} / {case.task}: status={r.status.value} steps={r.n_steps} "
                  f"distance={r.distance:.4f} m interventions={len(r.interventions)} ({helped} helped)")
            pictures.append(_draw_case(case, scene, out / f"{_slug(case.label + '_' + case.task)}.png"))
    if args.replay is not None and operator.position < len(operator.entries):
        raise fail("replay log", args.replay, f"{len(operator.entries) - operator.position} of its decisions were "
                                              "never asked for: the replay diverged")
    for path in pictures:
        print(f"picture: {path}")
    if args.interactive:
        print(f"operator log: {out / OPERATOR_LOG}")
    return 0


def command_show(args: argparse.Namespace) -> int:
    """``cedo show``: draw the mannequins and the RRR robots."""
    for path in draw.show(args.out, args.mannequin):
        print(path)
    return 0
