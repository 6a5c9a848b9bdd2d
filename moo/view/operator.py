"""The operator in the browser (paper Fig. 12): at a local minimum the planning thread waits
while a person, in a viser panel, changes the step length or the posture (joint sliders, or
the hand dragged with IK), or hands the minimum to the automatic agents.

:class:`BrowserOperator` is the planner's side: an :class:`~kinematics.planning.Operator` whose
callback blocks the planning thread until :meth:`BrowserOperator.decide` is called from
another one. Its decisions are commands of the terminal operator's grammar, logged in the same
file format, so ``ReplayOperator(log)`` replays an interactive session to the identical path.

:class:`OperatorPanel` is the person's side. Its methods (:meth:`~OperatorPanel.set_step`,
:meth:`~OperatorPanel.set_joint`, :meth:`~OperatorPanel.drag_hand`, :meth:`~OperatorPanel.apply`,
:meth:`~OperatorPanel.hand_over`) are what the GUI's handles call and what tests call;
:meth:`~OperatorPanel.attach` adds the panel and its scene nodes (the stuck posture, the
previewed one, the target, D and a gizmo at the hand) to any viser server.
"""

from __future__ import annotations

import dataclasses
import math
import re
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from ergo.evaluate import Case
from kinematics.errors import InputError, check_finite_array, check_finite_number, fail
from kinematics.model import ArticulatedModel, IKSolver, PlanarRobot
from kinematics.planning import (
    Operator,
    OperatorView,
    PlannerState,
    Proposal,
    Reach,
    ReplayOperator,
    default_policy,
)
from kinematics.planning.motion import interpolate
from kinematics.planning.operators import parse_decision, posture_decision

from ..geometry import shape_mesh, shape_poses, wxyz
from ..study import Study, plan_design
from ..text import markdown_text

STUCK_RGB = (220, 20, 60)       # the posture at the minimum (crimson, translucent)
PREVIEW_RGB = (46, 139, 87)     # the posture the person is making (sea green)
TARGET_RGB = (0, 128, 0)
SLIDER_STEP_DEG = 0.5
# IPOPT from the stuck posture can stall against a joint limit (an arm behind the back dragged
# to the front did); a few restarts from random in-limit postures find the reach then.
IK_RESTARTS = 4


@dataclass(frozen=True, eq=False)
class Minimum:
    """A local minimum the planner waits at: what the operator is shown, and the state."""

    view: OperatorView
    state: PlannerState


class BrowserOperator(Operator):
    """An operator whose decisions come from another thread (a browser panel).

    At each local minimum the planning thread calls each of ``listeners`` with the
    :class:`Minimum` and waits until :meth:`decide` gives a command; after it, each listener is
    called with None. :meth:`close` ends the waiting: the open minimum and every later one is
    answered ``abort`` (logged as such).

    Parameters
    ----------
    log : path of the JSON decision log (the terminal operator's format), or None
    picture : as for :class:`~kinematics.planning.Operator`
    """

    def __init__(self, *, log: Any = None, picture: Callable | None = None) -> None:
        super().__init__(self._wait, log=log, picture=picture)
        self.listeners: list[Callable[[Minimum | None], None]] = []
        self._cond = threading.Condition()
        self._state: PlannerState | None = None
        self._pending: Minimum | None = None
        self._answer: str | None = None
        self._closed = False

    @property
    def minimum(self) -> Minimum | None:
        """The local minimum the planner waits at, or None."""
        with self._cond:
            return self._pending

    def propose(self, state: PlannerState) -> Proposal | None:
        self._state = state           # the callback sees the view; the panel also needs the state
        try:
            return super().propose(state)
        finally:
            self._state = None

    def _wait(self, view: OperatorView) -> str:
        minimum = Minimum(view, self._state)
        with self._cond:
            if self._closed:
                return "abort"
            self._pending, self._answer = minimum, None
            self._cond.notify_all()
        for listener in list(self.listeners):
            listener(minimum)
        with self._cond:
            while self._answer is None:
                self._cond.wait()
            text = self._answer
        for listener in list(self.listeners):
            listener(None)
        return text

    def decide(self, text: str) -> None:
        """Answer the open minimum with a command (``COMMANDS``); InputError when it does not
        parse or when the planner is not at a minimum."""
        with self._cond:
            if self._pending is None:
                raise fail("decision", text, "the planner is not waiting at a local minimum")
            parse_decision(text, self._pending.view.joint_names)
            self._pending, self._answer = None, text.strip()
            self._cond.notify_all()

    def wait_for_minimum(self, timeout: float | None = None) -> Minimum | None:
        """Block until the planner waits at a minimum (or ``timeout`` seconds pass: None)."""
        with self._cond:
            self._cond.wait_for(lambda: self._pending is not None or self._closed, timeout)
            return self._pending

    def close(self) -> None:
        """Answer ``abort`` now and at every later minimum (the viewer is stopping)."""
        with self._cond:
            self._closed = True
            if self._pending is not None:
                self._pending, self._answer = None, "abort"
            self._cond.notify_all()


class OperatorPanel:
    """The operator's panel for one model: the step, the active joints, the hand dragged by IK.

    Parameters
    ----------
    operator : the BrowserOperator whose minima the panel shows (it adds itself as a listener)
    model : the model being planned (its shapes are drawn; IK moves its active joints)
    effector : the effector the hand gizmo drags (e.g. "right_hand", "tip")
    active : the joints the planner moves (slider per joint); None: all
    """

    def __init__(self, operator: BrowserOperator, model: ArticulatedModel, effector: str,
                 active: Sequence[int] | None = None) -> None:
        if not isinstance(operator, BrowserOperator):
            raise fail("operator", operator, "expected a BrowserOperator")
        self.operator, self.model, self.effector = operator, model, effector
        self.tree = model.tree
        self.active = tuple(range(self.tree.n)) if active is None else tuple(int(j) for j in active)
        self.names = self.tree.names
        model.effector(effector)                                   # an unknown effector fails here
        self._ik: IKSolver | None = None                           # built on the first drag
        self.minimum: Minimum | None = None
        self.step_value = 0.0
        self.draft: np.ndarray | None = None                       # the posture being made
        self.last: str | None = None                               # "step" or "posture": what apply applies
        self.message = "waiting for the planner to reach a local minimum"
        self.server: Any = None
        self.prefix = "/operator"
        self._lock = threading.RLock()
        self._shown = threading.Condition(self._lock)
        self._gui: dict = {}
        self._sliders: dict[int, Any] = {}
        self._nodes: dict = {}
        operator.listeners.append(self.show)

    # ----------------------------------------------------------------- what is shown
    def show(self, minimum: Minimum | None) -> None:
        """The planner waits at ``minimum`` (None: it went on): reset the drafts and redraw."""
        with self._lock:
            self.minimum = minimum
            if minimum is None:
                self.draft, self.last = None, None
            else:
                v = minimum.view
                self.step_value, self.draft, self.last = float(v.dq), v.q.copy(), None
                self.say(f"local minimum at step {v.step}: D = {v.distance:.4f} m (best {v.best_distance:.4f}), "
                         f"step {v.dq:.4g} rad")
            self._redraw()
            self._shown.notify_all()

    def wait_for_minimum(self, timeout: float | None = None) -> Minimum | None:
        """Block until the panel shows a local minimum, drawn (or ``timeout`` seconds pass: None)."""
        with self._shown:
            self._shown.wait_for(lambda: self.minimum is not None, timeout)
            return self.minimum

    def distance(self, q: np.ndarray | None = None) -> float:
        """D of a posture (default the draft) by the plan's objective [m]."""
        m = self._need()
        return float(m.state.objective((self.draft if q is None else q)[None])[0])

    def hand(self, q: np.ndarray | None = None) -> np.ndarray:
        """Where the dragged effector is at a posture (default the draft) (3,) [m]."""
        q = self._need_draft() if q is None else q
        return self.model.effector(self.effector).position(self.tree.fk(q))[0]

    def targets(self) -> list[np.ndarray]:
        """The reach targets of the plan's objective."""
        m = self._need()
        return [t.target for t in m.state.terms if isinstance(t, Reach)]

    # ----------------------------------------------------------------- the actions
    def set_step(self, dq: float) -> None:
        """(a) The step length to apply [rad], > 0."""
        with self._lock:
            self._need()
            self.step_value = check_finite_number("step", dq, low=0.0, low_open=True)
            self.last = "step"
            self._sync(self._gui.get("step"), self.step_value)
            self.say(f"step {self.step_value:.4g} rad: apply it to go on")

    def set_joint(self, name: str, value: float) -> np.ndarray:
        """(b) One active joint of the draft posture to ``value`` [rad], within its limits;
        returns the draft."""
        with self._lock:
            self._need_draft()
            if name not in self.names or self.names.index(name) not in self.active:
                raise fail("joint", name, "allowed: " + ", ".join(self.names[j] for j in self.active))
            j = self.names.index(name)
            value = check_finite_number(f"joint {name}", value)
            if not self.tree.qlim[j, 0] <= value <= self.tree.qlim[j, 1]:
                self._refuse_limits(j, value)
            self.draft[j] = value
            self.last = "posture"
            self._preview()
            return self.draft.copy()

    def drag_hand(self, position: Sequence[float]) -> np.ndarray:
        """(b) The hand dragged to ``position`` (3,) [m]: casadi IK of the active joints from the
        stuck posture (moving as little as it can; ``IK_RESTARTS`` seeded restarts when it
        stalls) gives the draft; returns it. A point the hand
        cannot reach gives the nearest posture found, and the message says how far off it is."""
        with self._lock:
            m = self._need()
            target = check_finite_array("hand position", position, (3,))
            if self._ik is None:
                self._ik = IKSolver(self.tree, self.model.effector(self.effector), active=self.active, tol=1e-3,
                                    n_restarts=IK_RESTARTS)
            # A fixed seed: the same drag gives the same posture (the log holds the posture anyway).
            result = self._ik.solve(target, m.view.q, rng=np.random.default_rng(0))
            self.draft, self.last = np.array(result.q, dtype=float), "posture"
            self._preview(None if result.success else
                          f"the hand cannot reach there: the nearest posture is {1000 * result.residual:.0f} mm off")
            return self.draft.copy()

    def apply_step(self) -> str:
        """Go on with the step length set; returns the decision."""
        with self._lock:
            self._need()
            return self._decide(f"step {self.step_value!r}")

    def apply_posture(self) -> str:
        """Go on from the draft posture; refused (InputError, and the message says why) when it
        is outside the joint limits, in collision or unchanged. Returns the decision."""
        with self._lock:
            m, q = self._need(), self._need_draft()
            lo, hi = self.tree.qlim[:, 0], self.tree.qlim[:, 1]
            out = [j for j in range(self.tree.n) if not lo[j] <= q[j] <= hi[j]]
            if out:
                self._refuse_limits(out[0], q[out[0]])
            if not m.state.free(q)[0]:
                self._refuse("posture", "the draft", "in collision with the scene or with the body itself: "
                                                     "move it clear, then apply")
            if np.array_equal(q, m.view.q):
                self._refuse("posture", "the stuck posture", "change at least one joint, then apply")
            way = interpolate(m.view.q, q, m.view.dq)
            free = m.state.reachable_prefix(way)
            text = self._decide(posture_decision(q, m.view.q, self.names))
            if free < len(way):
                self.say(f"moved {free} of {len(way)} steps toward the posture (the way is blocked after)")
            return text

    def apply(self) -> str:
        """Apply what was changed last: the step or the posture."""
        with self._lock:
            self._need()
            if self.last == "step":
                return self.apply_step()
            if self.last == "posture":
                return self.apply_posture()
            self._refuse("apply", "nothing changed", "set the step or change the posture first")

    def hand_over(self) -> str:
        """(c) Leave this minimum to the automatic agents."""
        with self._lock:
            self._need()
            return self._decide("auto")

    def abort(self) -> str:
        """End the plan here."""
        with self._lock:
            self._need()
            return self._decide("abort")

    def _decide(self, text: str) -> str:
        self.operator.decide(text)
        self.minimum, self.draft, self.last = None, None, None      # answered: no second decision here
        self.say(f"decided: {text.split(' ', 1)[0] if len(text) > 60 else text}; the planner goes on")
        self._redraw()
        return text

    def _need(self) -> Minimum:
        if self.minimum is None:
            raise fail("operator", "no local minimum", "the planner is not waiting for a decision")
        return self.minimum

    def _need_draft(self) -> np.ndarray:
        self._need()
        return self.draft

    def _refuse(self, field: str, value: Any, why: str) -> NoReturn:
        error = fail(field, value, why)
        self.say(f"refused: {error}")
        raise error

    def _refuse_limits(self, j: int, value: float) -> NoReturn:
        lo, hi = np.degrees(self.tree.qlim[j])
        self._refuse(f"joint {self.names[j]}", f"{math.degrees(value):.1f} deg",
                     f"outside its limits [{lo:.0f}, {hi:.0f}] deg")

    def say(self, text: str) -> None:
        """Show a line in the panel (and keep it in ``message``)."""
        self.message = text
        handle = self._gui.get("message")
        if handle is not None:
            handle.content = markdown_text(text)      # a message may quote any value: shown as text

    def _preview(self, note: str | None = None) -> None:
        D = self.distance()
        stuck = self.minimum.view.distance
        self.say(note or f"previewed posture: D = {D:.4f} m (stuck at {stuck:.4f}); apply to go on")
        self._redraw()

    # ----------------------------------------------------------------- the server
    def attach(self, server: Any, prefix: str = "/operator") -> OperatorPanel:
        """Add the panel (a GUI folder) and its scene nodes to a viser server; returns self."""
        with self._lock:
            self.server, self.prefix = server, prefix
            gui = server.gui
            folder = gui.add_folder("Operator")
            self._gui["folder"] = folder
            with folder:
                self._gui["message"] = gui.add_markdown(markdown_text(self.message))
                self._gui["step"] = gui.add_number("Step dq [rad]", 0.05, min=1e-4, max=1.0, step=1e-3)
                self._gui["apply_step"] = gui.add_button("Apply step")
                with gui.add_folder("Posture (deg)"):
                    for j in self.active:
                        lo, hi = np.degrees(self.tree.qlim[j])
                        slider = gui.add_slider(self.names[j], float(lo), float(hi), SLIDER_STEP_DEG,
                                                float(np.clip(0.0, lo, hi)))
                        slider.on_update(lambda e, j=j: self._slid(j, e.target.value))
                        self._sliders[j] = slider
                    self._gui["apply_posture"] = gui.add_button("Apply posture")
                self._gui["hand_over"] = gui.add_button("Hand over to the agents")
                self._gui["abort"] = gui.add_button("End the plan")
            self._gui["step"].on_update(lambda e: self._gui_call(self._stepped, e.target.value))
            self._gui["apply_step"].on_click(lambda _: self._gui_call(self.apply_step))
            self._gui["apply_posture"].on_click(lambda _: self._gui_call(self.apply_posture))
            self._gui["hand_over"].on_click(lambda _: self._gui_call(self.hand_over))
            self._gui["abort"].on_click(lambda _: self._gui_call(self.abort))
            self._build_nodes()
            self._redraw()
            return self

    def detach(self) -> None:
        """Remove the panel and its nodes from the server."""
        with self._lock:
            if self.operator.listeners.count(self.show):
                self.operator.listeners.remove(self.show)
            if self.server is None:
                return
            for h in [*self._nodes.get("stuck", []), *self._nodes.get("preview", []),
                      *(self._nodes.get(k) for k in ("targets", "line", "label", "gizmo"))]:
                if h is not None:
                    h.remove()
            self._gui["folder"].remove()
            self._gui, self._sliders, self._nodes, self.server = {}, {}, {}, None

    def _gui_call(self, method: Callable, *args: Any) -> None:
        """A GUI handle's call: a refusal is shown in the panel, not raised in viser's thread."""
        try:
            method(*args)
        except InputError as exc:
            if not self.message.startswith("refused"):
                self.say(f"refused: {exc}")

    def _stepped(self, value: float) -> None:
        if self.minimum is not None and value != self.step_value:
            self.set_step(value)

    def _slid(self, j: int, degrees: float) -> None:
        # Setting a slider to show the draft calls back with the same value: nothing to do.
        if self.draft is None or abs(degrees - math.degrees(self.draft[j])) < 1e-9:
            return
        self._gui_call(self.set_joint, self.names[j], math.radians(degrees))

    def _build_nodes(self) -> None:
        scene = self.server.scene
        shapes = self.model.body.shapes
        meshes = [shape_mesh(s) for s in shapes]
        self._nodes["stuck"] = [scene.add_mesh_simple(f"{self.prefix}/stuck/{s.name}", m.vertices, m.faces,
                                                      color=STUCK_RGB, opacity=0.35, visible=False)
                                for s, m in zip(shapes, meshes, strict=True)]
        self._nodes["preview"] = [scene.add_mesh_simple(f"{self.prefix}/preview/{s.name}", m.vertices, m.faces,
                                                        color=PREVIEW_RGB, visible=False)
                                  for s, m in zip(shapes, meshes, strict=True)]
        self._nodes["line"] = scene.add_line_segments(f"{self.prefix}/distance", np.zeros((1, 2, 3)), TARGET_RGB,
                                                      thickness=0.003, visible=False)
        self._nodes["label"] = scene.add_label(f"{self.prefix}/D", "", visible=False)
        self._nodes["targets"] = None
        planar = isinstance(self.model, PlanarRobot)        # its hand moves in its plane only
        gizmo = scene.add_transform_controls(f"{self.prefix}/hand", scale=0.15, disable_rotations=True,
                                             active_axes=(True, True, not planar), visible=False)
        gizmo.on_update(lambda e: self._gui_call(self.drag_hand, np.asarray(e.target.position))
                        if e.phase == "end" and self.minimum is not None else None)
        self._nodes["gizmo"] = gizmo

    def _redraw(self) -> None:
        """The nodes and controls for the current minimum and draft (hidden without one)."""
        if self.server is None:
            return
        m, shown = self.minimum, self.minimum is not None
        for name in ("apply_step", "apply_posture", "hand_over", "abort", "step"):
            self._gui[name].disabled = not shown
        for slider in self._sliders.values():
            slider.disabled = not shown
        for h in self._nodes["stuck"] + self._nodes["preview"] + [self._nodes["line"], self._nodes["label"],
                                                                   self._nodes["gizmo"]]:
            h.visible = shown
        if self._nodes["targets"] is not None:
            self._nodes["targets"].remove()
            self._nodes["targets"] = None
        if not shown:
            return
        self._sync(self._gui["step"], self.step_value)
        for j, slider in self._sliders.items():
            self._sync(slider, math.degrees(self.draft[j]))
        self._pose(self._nodes["stuck"], m.view.q)
        self._pose(self._nodes["preview"], self.draft)
        targets = self.targets()
        if targets:
            self._nodes["targets"] = self.server.scene.add_icosphere(
                f"{self.prefix}/target", 0.02, TARGET_RGB, position=tuple(targets[0]))
            hand = self.hand()
            self._nodes["line"].points = np.array([[hand, targets[0]]])
            self._nodes["label"].text = f"D = {self.distance():.3f} m"
            self._nodes["label"].position = tuple((hand + targets[0]) / 2)
        self._nodes["gizmo"].position = tuple(self.hand())

    def _pose(self, handles: list, q: np.ndarray) -> None:
        for h, pose in zip(handles, shape_poses(self.model, q), strict=True):
            h.position = tuple(pose[:3, 3])
            h.wxyz = tuple(wxyz(pose[:3, :3]))

    @staticmethod
    def _sync(handle: Any, value: Any) -> None:
        if handle is not None and handle.value != value:
            handle.value = value


# --------------------------------------------------------------------------- one case re-planned
def log_path(out: str | Path, design: int, label: str, task: str) -> Path:
    """Where the viewer writes the log of an operator session: ``OUT/operator/
    design<number>-<person>-<task>.json``, the design's number the archive's id."""
    slug = [re.sub(r"[^A-Za-z0-9.-]+", "_", t).strip("_") for t in (label, task)]
    return Path(out) / "operator" / f"design{int(design)}-{slug[0]}-{slug[1]}.json"


def plan_with_operator(study: Study, x: np.ndarray, seed: int, label: str, task: str, operator: Operator) -> Case:
    """Re-plan one (person, task) of design x with an operator asked first at each local
    minimum (``default_policy(operator=...)``, as ``cedo plan --interactive`` does) and no
    wall-time budget, so the plan does not depend on how long the person thinks."""
    if study.planner.max_seconds is not None:
        study = dataclasses.replace(study, planner=dataclasses.replace(study.planner, max_seconds=None))
    _, cases = plan_design(study, x, seed, members=[label], tasks=[task], policy=default_policy(operator=operator))
    return cases[0]


def replay_case(study: Study, x: np.ndarray, seed: int, label: str, task: str, log: str | Path) -> Case:
    """The case of an operator session replayed from its log: the identical trajectory."""
    return plan_with_operator(study, x, seed, label, task, ReplayOperator(log))


class OperatorSession:
    """One case re-planned in a background thread with the person in the browser as operator.

    Parameters
    ----------
    study, x, seed : the design and the seed to plan it with (the archive's, for the run's own rng)
    case : the case as planned before (its model, effector and active joints make the panel)
    log : where the decisions go
    on_done : called in the planning thread with the new Case when the plan ends
    """

    def __init__(self, study: Study, x: np.ndarray, seed: int, case: Case, log: str | Path,
                 on_done: Callable[[Case], None] | None = None) -> None:
        self.study, self.x, self.seed = study, np.asarray(x, float), int(seed)
        self.label, self.task = case.label, case.task
        self.log = Path(log)
        self.operator = BrowserOperator(log=self.log)
        self.panel = OperatorPanel(self.operator, case.model, case.effector, case.active)
        self.on_done = on_done
        self.case: Case | None = None
        self.error: Exception | None = None
        self.thread = threading.Thread(target=self._run, name="cedo-operator-plan", daemon=True)

    def start(self, server: Any = None) -> OperatorSession:
        """Attach the panel to ``server`` (when given) and start planning; returns self."""
        if server is not None:
            self.panel.attach(server)
        self.log.parent.mkdir(parents=True, exist_ok=True)
        self.thread.start()
        return self

    def _run(self) -> None:
        try:
            self.case = plan_with_operator(self.study, self.x, self.seed, self.label, self.task, self.operator)
            r = self.case.result
            self.panel.say(f"done: {r.status.value} in {r.n_steps} steps, D = {r.distance:.4f} m, "
                            f"{len(self.operator.decisions)} decisions; log: {self.log}")
            if self.on_done is not None:
                self.on_done(self.case)
        except Exception as exc:            # shown in the panel; the viewer goes on
            self.error = exc
            self.panel.say(f"the plan failed: {exc}")

    @property
    def running(self) -> bool:
        return self.thread.is_alive()

    def wait_for_minimum(self, timeout: float | None = None) -> Minimum | None:
        """Block until the panel shows a local minimum; None when the plan ends first (or
        ``timeout`` seconds pass)."""
        end = None if timeout is None else time.monotonic() + timeout
        while self.thread.is_alive() and (end is None or time.monotonic() < end):
            m = self.panel.wait_for_minimum(0.05)
            if m is not None:
                return m
        return self.panel.minimum

    def join(self, timeout: float | None = None) -> Case | None:
        """Wait for the plan to end; the new case (None while running or after a failure)."""
        self.thread.join(timeout)
        return self.case

    def stop(self) -> None:
        """Abort the plan (the open minimum is answered ``abort``) and wait for the thread."""
        self.operator.close()
        if self.thread.is_alive():
            self.thread.join(timeout=30)
