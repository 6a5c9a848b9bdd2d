"""The human operator: a callback at each local minimum, on the command line, or replayed.

:class:`Operator` asks a callback for a command (``COMMANDS``); :class:`TerminalOperator` asks
on the command line; every decision goes to a JSON log, and :class:`ReplayOperator` replays a
log exactly. The operator draws nothing: a ``picture`` callback supplied by the caller does.
"""

from __future__ import annotations

import enum
import json
import math
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from kinematics.errors import InputError, check_finite_number, fail
from kinematics.mocap import Demonstration, read_bvh, retarget_arm, retarget_planar
from kinematics.model import ArticulatedModel, PlanarRobot
from kinematics.planning.contracts import PlannerState, Proposal
from kinematics.planning.guidance import MotionCaptureGuidance
from kinematics.planning.motion import free_prefix, interpolate

COMMANDS = "step DQ | joint J DELTA | posture J=Q ... | mocap FILE | auto | abort"


class Command(str, enum.Enum):
    """The verb of an operator's decision (a str, so ``Command.STEP == "step"``)."""

    STEP = "step"      # a new joint step
    JOINT = "joint"    # move one joint
    POSTURE = "posture"  # move to a posture: some joints to given values
    MOCAP = "mocap"    # follow a motion capture file
    AUTO = "auto"      # leave the minimum to the automatic agents
    ABORT = "abort"    # end the plan


@dataclass(frozen=True)
class OperatorView:
    """What the operator is shown at a local minimum."""

    step: int
    distance: float
    best_distance: float
    dq: float
    joint_names: tuple
    q: np.ndarray
    qlim: np.ndarray
    active: tuple
    effector: np.ndarray
    picture: str | None = None

    def describe(self) -> str:
        lines = [f"local minimum at step {self.step}: D = {self.distance:.4f} (best {self.best_distance:.4f}), "
                 f"step dq = {self.dq:.4g} rad, effector at {np.round(self.effector, 3).tolist()}"]
        if self.picture:
            lines.append(f"picture: {self.picture}")
        lines.append("  #  joint                          q [deg]    limits [deg]")
        for j in self.active:
            lo, hi = np.degrees(self.qlim[j])
            lines.append(f"{j + 1:3d}  {self.joint_names[j]:28s} {math.degrees(self.q[j]):8.2f}   [{lo:.0f}, {hi:.0f}]")
        lines.append(f"commands: {COMMANDS}")
        return "\n".join(lines)


def parse_decision(text: str, joint_names: Sequence[str]) -> tuple:
    """Parse an operator command into a tuple led by its :class:`Command`: (STEP, dq),
    (JOINT, index, delta), (POSTURE, ((index, value), ...)), (MOCAP, path), (AUTO,), (ABORT,).
    Joints are numbered from 1 or named; a posture gives joint values [rad], ``J=Q`` each, the
    joints not named keep theirs.

    The verbs compare equal to their strings: ``parse_decision("auto", names) == ("auto",)``.
    """
    words = text.strip().split()
    if not words:
        raise fail("decision", text, f"allowed: {COMMANDS}")
    verb, args = words[0].lower(), words[1:]
    try:
        command = Command(verb)          # an unknown verb is a ValueError, answered below
        if command is Command.STEP and len(args) == 1:
            return (Command.STEP, check_finite_number("step", float(args[0]), low=0.0, low_open=True))
        if command is Command.JOINT and len(args) == 2:
            return (Command.JOINT, _joint(args[0], joint_names), check_finite_number("delta", float(args[1])))
        if command is Command.POSTURE and args and all(a.count("=") == 1 for a in args):
            values = {}
            for a in args:
                ref, value = a.split("=")
                values[_joint(ref, joint_names)] = check_finite_number(f"joint {ref}", float(value))
            return (Command.POSTURE, tuple(sorted(values.items())))
        if command is Command.MOCAP and len(args) == 1:
            return (Command.MOCAP, args[0])
        if command in (Command.AUTO, Command.ABORT) and not args:
            return (command,)
    except ValueError as exc:
        if isinstance(exc, InputError):
            raise
        raise fail("decision", text, f"allowed: {COMMANDS}") from None
    raise fail("decision", text, f"allowed: {COMMANDS}")


def _joint(ref: str, joint_names: Sequence[str]) -> int:
    """A joint's index from its name or its number (from 1)."""
    if ref in joint_names:
        return list(joint_names).index(ref)
    j = int(ref) - 1
    if not 0 <= j < len(joint_names):
        raise fail("joint", ref, f"expected a joint number 1..{len(joint_names)} or a joint name")
    return j


def posture_decision(q: np.ndarray, q_now: np.ndarray, joint_names: Sequence[str]) -> str:
    """The ``posture`` command that moves from ``q_now`` to ``q`` (n,) [rad]: the joints that
    differ, by name, their values written exactly (``repr``), so a replay lands bitwise on q."""
    moved = [f"{joint_names[j]}={float(q[j])!r}" for j in range(len(q)) if q[j] != q_now[j]]
    if not moved:
        raise fail("posture", "the current posture", "change at least one joint")
    return "posture " + " ".join(moved)


class Operator:
    """A human in the loop: ``callback(view) -> command string`` at each local minimum.

    Parameters
    ----------
    callback : receives an :class:`OperatorView`, returns a command (see ``COMMANDS``)
    log : path of a JSON log; every decision is appended (step, distance, decision) and the
        file rewritten at once, so a killed session keeps it
    picture : ``state -> path`` (or None), called at each local minimum before the view is
        made: it writes a picture of the state (the command line passes one from
        ``kinematics.draw``) and the view shows its path; None: no picture
    demonstration_loader : ``(path, model) -> demonstration`` for ``mocap FILE`` (defaults to
        reading a BVH with ``kinematics.mocap`` and retargeting it to the model)
    """

    name = "operator"

    def __init__(self, callback: Callable[[OperatorView], str], *, log: str | os.PathLike | None = None,
                 picture: Callable[[PlannerState], str | os.PathLike | None] | None = None,
                 demonstration_loader: Callable[[str, ArticulatedModel], Any] | None = None) -> None:
        if not callable(callback):
            raise fail("callback", callback, "expected a callable taking an OperatorView")
        if picture is not None and not callable(picture):
            raise fail("picture", picture, "expected None or a callable taking a PlannerState")
        self.callback = callback
        self.log = None if log is None else Path(log)
        self.picture = picture
        self.demonstration_loader = demonstration_loader
        self.attempts = 1_000_000
        self.decisions: list[dict] = []

    def begin(self) -> None:
        self.decisions = []

    def _view(self, state: PlannerState) -> OperatorView:
        tree = state.model.tree
        T = tree.fk(state.q)
        first = state.terms[0]
        effector = state.model.effector(first.effector).position(T)[0]
        made = None if self.picture is None else self.picture(state)
        picture = None if made is None else os.fspath(made)
        return OperatorView(step=state.step, distance=state.distance, best_distance=state.best_distance,
                            dq=state.dq, joint_names=tree.names, q=state.q, qlim=tree.qlim,
                            active=state.active, effector=effector, picture=picture)

    def _record(self, state: PlannerState, text: str) -> None:
        self.decisions.append({"step": state.step, "distance": state.distance, "decision": text})
        if self.log is not None:
            self.log.parent.mkdir(parents=True, exist_ok=True)
            self.log.write_text(json.dumps({"format": "cedo-operator-log/1", "decisions": self.decisions},
                                           indent=1))

    def propose(self, state: PlannerState) -> Proposal | None:
        view = self._view(state)
        text = str(self.callback(view))
        decision = parse_decision(text, view.joint_names)
        self._record(state, text.strip())
        kind = decision[0]
        if kind is Command.AUTO:
            return None          # the policy's automatic agents take this one
        if kind is Command.ABORT:
            return Proposal(abort=True, detail="operator: abort")
        if kind is Command.STEP:
            return Proposal(step=decision[1], detail=f"operator: step {decision[1]:g}")
        if kind is Command.JOINT:
            _, j, delta = decision
            goal = state.q.copy()
            goal[j] += delta
            moves = free_prefix(state, interpolate(state.q, goal, state.dq))
            return Proposal(postures=moves, detail=f"operator: joint {j + 1} {delta:+g} ({len(moves)} postures)")
        if kind is Command.POSTURE:
            goal = state.q.copy()
            for j, value in decision[1]:
                goal[j] = value
            moves = free_prefix(state, interpolate(state.q, goal, state.dq))
            return Proposal(postures=moves, detail=f"operator: posture of {len(decision[1])} joints "
                                                   f"({len(moves)} postures)")
        loader = self.demonstration_loader or _load_demonstration
        demo = loader(decision[1], state.model)
        proposal = MotionCaptureGuidance(demo, label=Path(decision[1]).name).propose(state)
        return proposal if proposal is not None else Proposal(detail="operator: mocap gave no free posture")


class TerminalOperator(Operator):
    """The command-line operator: prints the state, asks on ``stdin`` until a command parses."""

    def __init__(self, *, stdin: TextIO | None = None, stdout: TextIO | None = None, **kwargs: Any) -> None:
        self.stdin = stdin
        self.stdout = stdout
        super().__init__(self._ask, **kwargs)

    def _ask(self, view: OperatorView) -> str:
        inp = self.stdin or sys.stdin
        out = self.stdout or sys.stdout
        print(view.describe(), file=out, flush=True)
        while True:
            print("> ", end="", file=out, flush=True)
            line = inp.readline()
            if not line:
                return "abort"     # end of input: nobody is there to decide
            try:
                parse_decision(line, view.joint_names)
                return line.strip()
            except InputError as exc:
                print(f"not understood: {exc}", file=out, flush=True)


class ReplayOperator(Operator):
    """Replays an operator log; the trajectory is the same as when the log was written.

    A log written at other steps than the planner now reaches is an InputError (the
    replay has diverged), never a silent different plan.
    """

    def __init__(self, log: str | os.PathLike, **kwargs: Any) -> None:
        path = Path(log)
        try:
            data = json.loads(path.read_text())
            entries = list(data["decisions"])
            self.entries = [(int(e["step"]), str(e["decision"])) for e in entries]
        except FileNotFoundError:
            raise fail("replay log", str(path), "no such file") from None
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise fail("replay log", str(path),
                       f"expected a cedo operator log (JSON with 'decisions'): {exc}") from None
        self.position = 0
        super().__init__(self._next, **kwargs)

    def begin(self) -> None:
        super().begin()
        self.position = 0

    def _next(self, view: OperatorView) -> str:
        if self.position >= len(self.entries):
            raise fail("replay log", f"{len(self.entries)} decisions",
                       f"the planner reached another local minimum (step {view.step}) than the log holds")
        step, text = self.entries[self.position]
        if step != view.step:
            raise fail("replay log", f"decision {self.position + 1} at step {step}",
                       f"the planner is at step {view.step}: the replay diverged")
        self.position += 1
        return text


def _load_demonstration(path: str, model: ArticulatedModel) -> Demonstration:
    """Read a BVH and retarget it to the model (planar robots read the arm in its sagittal plane)."""
    motion = read_bvh(path)
    if isinstance(model, PlanarRobot):
        return retarget_planar(motion, model)
    return retarget_arm(motion, model)
