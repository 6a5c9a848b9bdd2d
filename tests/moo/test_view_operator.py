"""The operator in the browser (paper Fig. 12): a real plan stuck at a real local minimum waits
in its thread while the panel's methods (what the GUI's handles call) change the step, the
joints or the hand's place (casadi IK), or hand the minimum over; the log replays bitwise with
ReplayOperator; the viewer re-plans a front design's case with the person as operator."""

import json
import threading
import urllib.request

import numpy as np
import pytest
import viser

from kinematics import InputError
from kinematics.model import Population
from kinematics.planning import PlannerSettings, PlanStatus, Reach, ReplayOperator, default_policy, plan
from kinematics.scene import CollisionChecker, Scene
from moo.cli import main
from moo.study import plan_design
from moo.view import Viewer, free_port, shape_poses
from moo.view.operator import BrowserOperator, OperatorPanel, log_path, replay_case
from tests.kinematics.test_interventions import CHECKER, GOAL, ROBOT, SETTINGS, START, STUCK_AT, TERMS
from tests.moo import small_study
from tests.moo.browser import CHROMIUM, WireClient, render, until

WAIT = 30.0              # [s] the most a plan of these small cases may take to reach its next minimum
STUDY_REF = "tests.moo.small_study:BEHIND_POST"   # every plan meets a minimum


@pytest.fixture(scope="module")
def server():
    s = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    yield s
    s.stop()


class Session:
    """The RRR of the paper's trap (Figs. 11-12) planned in a thread, with a browser operator
    asked first (the default policy after it) and a panel on the server. The planning thread
    starts at the first ``minimum()``, so that a test sees the panel before anything is planned."""

    def __init__(self, log, server=None, model=ROBOT, checker=CHECKER, start=START, terms=TERMS,
                 settings=SETTINGS, effector="tip", active=None):
        self.operator = BrowserOperator(log=log)
        self.panel = OperatorPanel(self.operator, model, effector, active)
        if server is not None:
            self.panel.attach(server)
        self.result = None
        self.args = (model, checker, start, terms)
        self.kwargs = dict(settings=settings, active=active)
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        self.result = plan(*self.args, policy=default_policy(operator=self.operator), rng=np.random.default_rng(7),
                           **self.kwargs)

    def minimum(self):
        """The next minimum the planner waits at, drawn in the panel (None: the plan ended)."""
        if self.thread.ident is None:
            self.thread.start()
        while self.thread.is_alive():
            m = self.panel.wait_for_minimum(0.05)
            if m is not None:
                return m
        return None

    def finish(self):
        """Hand every further minimum to the agents; the plan's result."""
        while (m := self.minimum()) is not None:
            assert m.view.step >= 0
            self.panel.hand_over()
        self.thread.join(WAIT)
        assert not self.thread.is_alive()
        return self.result

    def replay(self, log):
        return plan(*self.args, policy=default_policy(operator=ReplayOperator(log)), rng=np.random.default_rng(7),
                    **self.kwargs)


def decisions(log):
    return [e["decision"] for e in json.loads(log.read_text())["decisions"]]


def assert_same_plan(a, b):
    assert a.status is b.status
    assert np.array_equal(a.path, b.path) and np.array_equal(a.distances, b.distances)
    events = [[(e.agent, e.step, e.detail, e.helped) for e in r.interventions] for r in (a, b)]
    assert events[0] == events[1]


# --------------------------------------------------------------------------- what the panel shows
def test_the_panel_shows_the_stuck_posture_the_target_and_D_on_a_loopback_server(server, tmp_path):
    assert server.get_host() == "127.0.0.1"
    with urllib.request.urlopen(f"http://127.0.0.1:{server.get_port()}/", timeout=10) as page:
        assert page.status == 200
    s = Session(tmp_path / "log.json", server)
    panel = s.panel
    assert not any(h.visible for h in panel._nodes["stuck"]) and panel._gui["apply_step"].disabled
    m = s.minimum()
    assert m.view.step == STUCK_AT and m.view.distance > 0.05 and np.array_equal(m.view.q, m.state.q)
    assert panel.message.startswith(f"local minimum at step {STUCK_AT}: D = {m.view.distance:.4f} m")
    assert panel._gui["message"].content == panel.message and not panel._gui["apply_step"].disabled
    # the robot drawn at the stuck posture, the target, the line to it labelled with D, the gizmo at the hand
    for h, pose in zip(panel._nodes["stuck"], shape_poses(ROBOT, m.view.q), strict=True):
        assert h.visible and np.allclose(h.position, pose[:3, 3])
    assert np.allclose(panel._nodes["targets"].position, GOAL)
    assert panel._nodes["label"].text == f"D = {m.view.distance:.3f} m"
    assert np.allclose(panel._nodes["gizmo"].position, m.view.effector)
    assert np.allclose(panel._nodes["line"].points[0], [m.view.effector, GOAL])
    assert panel._gui["step"].value == m.view.dq == SETTINGS.step
    assert [round(s.value, 9) for s in panel._sliders.values()] == list(np.round(np.degrees(m.view.q), 9))
    panel.hand_over()
    assert s.finish().status is PlanStatus.REACHED
    assert not any(h.visible for h in panel._nodes["stuck"])
    panel.detach()
    assert panel.server is None and panel.show not in s.operator.listeners


# --------------------------------------------------------------------------- the three actions
def test_a_longer_step_gets_past_the_trap_as_in_fig_12(server, tmp_path):
    s = Session(tmp_path / "log.json", server)
    s.minimum()
    s.panel._gui["step"].value = 0.1                   # the number input, as a browser sets it
    assert s.panel.step_value == 0.1 and s.panel.last == "step"
    assert s.panel.apply() == "step 0.1"
    r = s.finish()
    assert r.status is PlanStatus.REACHED and r.interventions[0].agent == "operator"
    assert r.interventions[0].detail == "operator: step 0.1" and r.interventions[0].helped
    assert decisions(tmp_path / "log.json")[0] == "step 0.1"
    s.panel.detach()


def test_a_joint_moved_on_its_slider_makes_the_planner_go_on(server, tmp_path):
    s = Session(tmp_path / "log.json", server)
    m = s.minimum()
    slider = s.panel._sliders[1]
    slider.value = round(float(np.degrees(m.view.q[1])) - 20.0)       # the slider, as a browser moves it
    assert s.panel.draft[1] == np.radians(slider.value) and s.panel.last == "posture"
    assert np.array_equal(s.panel.draft[[0, 2]], m.view.q[[0, 2]])
    text = s.panel.apply()
    assert text == f"posture q2={float(np.radians(slider.value))!r}"
    r = s.finish()
    assert r.n_steps > STUCK_AT + 1 and r.interventions[0].agent == "operator"
    assert np.array_equal(r.path[STUCK_AT + 1:STUCK_AT + 6][:, [0, 2]], np.tile(m.view.q[[0, 2]], (5, 1)))
    s.panel.detach()


def test_handing_over_leaves_the_minimum_to_the_agents(tmp_path):
    s = Session(tmp_path / "log.json")                  # the panel's logic needs no server
    s.minimum()
    assert s.panel.hand_over() == "auto"
    r = s.finish()
    assert r.status is PlanStatus.REACHED and r.interventions[0].agent == "step_escalation"
    assert decisions(tmp_path / "log.json")[0] == "auto"


# --------------------------------------------------------------------------- the hand dragged with IK
def test_dragging_the_hand_solves_ik_from_the_stuck_posture(server, tmp_path):
    s = Session(tmp_path / "log.json", server)
    m = s.minimum()
    stuck = m.view.q.copy()
    point = np.array([-0.12, 0.36, 0.0])
    q = s.panel.drag_hand(point)
    assert np.linalg.norm(s.panel.hand(q) - point) < 1e-3 and ROBOT.tree.within_limits(q).all()
    assert np.array_equal(m.view.q, stuck) and not np.array_equal(q, stuck)
    assert [round(sl.value, 9) for sl in s.panel._sliders.values()] == list(np.round(np.degrees(q), 9))
    for h, pose in zip(s.panel._nodes["preview"], shape_poses(ROBOT, q), strict=True):
        assert np.allclose(h.position, pose[:3, 3])
    assert s.panel.message.startswith("previewed posture: D = ")
    # far out of reach: the nearest posture, and the panel says how far off
    s.panel.drag_hand([2.0, 2.0, 0.0])
    assert s.panel.message.startswith("the hand cannot reach there")
    s.panel.abort()
    assert s.finish().status is PlanStatus.ABORTED
    s.panel.detach()


def test_a_mannequins_hand_dragged_in_3d(tmp_path):
    """A person stuck reaching behind the back with the right arm: the hand dragged to a
    point before them lands there, moving the arm's joints only."""
    person = list(Population.ansur_percentiles(["M50"]))[0]
    arm = list(person.joints(["right_arm"]))
    shoulder = person.fk(person.q_home)[0, arm[0] + 1, :3, 3]
    s = Session(tmp_path / "log.json", model=person, checker=CollisionChecker(Scene("empty"), person.body),
                start=person.q_home, terms=[Reach("right_hand", shoulder + [-0.4, 0.0, 0.0])],
                settings=PlannerSettings(step=0.05, eps=0.02), effector="right_hand", active=arm)
    m = s.minimum()
    assert m is not None and m.view.distance > 0.1
    point = shoulder + np.array([0.3, -0.1, -0.2])
    q = s.panel.drag_hand(point)
    assert np.linalg.norm(s.panel.hand(q) - point) < 1e-3
    others = np.setdiff1d(np.arange(person.tree.n), arm)
    assert np.array_equal(q[others], m.view.q[others]) and not np.array_equal(q[arm], m.view.q[arm])
    s.panel.apply()
    r = s.finish()
    assert r.interventions[0].agent == "operator" and r.interventions[0].detail.startswith("operator: posture")
    assert_same_plan(r, s.replay(tmp_path / "log.json"))


# --------------------------------------------------------------------------- refusals
def test_a_posture_in_collision_or_outside_the_limits_is_refused_and_the_planner_waits(tmp_path):
    s = Session(tmp_path / "log.json")
    m = s.minimum()
    # the first value of q1, from the stuck posture toward its upper limit, where the arm hits the scene
    hi = ROBOT.tree.qlim[0, 1]
    trial = np.tile(m.view.q, (200, 1))
    trial[:, 0] = np.linspace(m.view.q[0], hi, 200)
    hit = np.flatnonzero(CHECKER.check(ROBOT.fk(trial)).in_collision)
    assert len(hit), "the trap has an obstacle beside the stuck arm"
    s.panel.set_joint("q1", float(trial[hit[0], 0]))
    with pytest.raises(InputError, match="in collision"):
        s.panel.apply()
    assert s.panel.message.startswith("refused: posture='the draft': in collision with the scene")
    with pytest.raises(InputError, match=r"joint q1='185.7 deg': outside its limits \[-180, 180\] deg"):
        s.panel.set_joint("q1", float(hi) + 0.1)
    with pytest.raises(InputError, match="allowed: q1, q2, q3"):
        s.panel.set_joint("elbow", 0.0)
    s.panel.set_joint("q1", float(m.view.q[0]))
    with pytest.raises(InputError, match="change at least one joint"):
        s.panel.apply_posture()
    with pytest.raises(InputError, match="step"):
        s.panel.set_step(-0.1)
    assert s.operator.minimum is m and s.thread.is_alive()        # still waiting for a decision
    assert not (tmp_path / "log.json").exists()                  # no decision was made
    s.panel.hand_over()
    s.finish()
    with pytest.raises(InputError, match="not waiting"):
        s.panel.hand_over()
    with pytest.raises(InputError, match="not waiting"):
        s.operator.decide("auto")


# --------------------------------------------------------------------------- the log replays
def test_an_interactive_session_replays_to_the_identical_path(server, tmp_path):
    log = tmp_path / "session.json"
    s = Session(log, server)
    m = s.minimum()
    s.panel.set_joint("q3", float(m.view.q[2]) - 0.4)           # (b) a joint, then more at the next minima
    s.panel.apply()
    actions = [lambda p: p.drag_hand(p.hand() + [0.03, -0.05, 0.0]), lambda p: p.set_step(0.1)]
    n = 1
    while (m := s.minimum()) is not None:
        if actions:
            actions.pop(0)(s.panel)
            s.panel.apply()
        else:
            s.panel.hand_over()
        n += 1
    live = s.finish()
    assert len(decisions(log)) == n >= 2
    assert_same_plan(live, s.replay(log))
    s.panel.detach()


def test_a_session_driven_over_the_websocket_as_a_browser_drives_it(server, tmp_path):
    """The messages a browser sends (the gizmo dragged and released, a slider moved, the
    buttons clicked) reach the panel's methods through viser; the log replays bitwise."""
    log = tmp_path / "wire.json"
    s = Session(log, server)
    client = WireClient(server)
    try:
        m = s.minimum()
        point = np.array([-0.12, 0.36, 0.0])
        client.drag(s.panel._nodes["gizmo"], point)                 # released: IK moves the arm there
        # the draft is set before the panel says so (viser's thread): wait for both
        until(lambda: s.panel.draft is not None and np.linalg.norm(s.panel.hand() - point) < 1e-3
              and s.panel.message.startswith("previewed posture"))
        client.click(s.panel._gui["apply_posture"])
        until(lambda: log.exists() and decisions(log))
        assert decisions(log)[0].startswith("posture q1=") and s.panel.minimum is not m
        while (m := s.minimum()) is not None:
            n = len(decisions(log))
            client.click(s.panel._gui["hand_over"])
            until(lambda n=n: len(decisions(log)) > n)
        live = s.finish()
    finally:
        client.close()
    assert all(d == "auto" for d in decisions(log)[1:])
    assert_same_plan(live, s.replay(log))
    s.panel.detach()


# --------------------------------------------------------------------------- in cedo view
@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("operate") / "run"
    assert main(["run", STUDY_REF, "--quick", "--out", str(out), "--n-jobs", "1", "--no-progress"]) == 0
    return out


def test_the_viewer_replans_a_case_with_me_as_operator(folder, tmp_path, capsys):
    v = Viewer(folder, small_study.BEHIND_POST)
    v.start()
    try:
        assert v.case_labels() == ["RRR(20,20,25) / pick"] and v._gui["case"].value == v.case_labels()[0]
        session = None
        client = WireClient(v.server)
        for k in range(len(v.front)):             # a front design whose case meets a local minimum
            v.choose_design(k)
            client.click(v._gui["operate"])        # the button, clicked as a browser clicks it
            session = until(lambda prev=session: v.session is not prev and v.session)
            if session.wait_for_minimum(WAIT) is not None:
                break
            session.join(WAIT)
        else:
            pytest.fail("no front design of the (seeded) quick run meets a local minimum")
        assert session.running and not any(h.visible for h in v._people[0])
        with pytest.raises(InputError, match="a session is running"):
            v.operate(0)
        while session.wait_for_minimum(WAIT) is not None:
            session.panel.set_step(session.panel.step_value * 1.25)
            session.panel.apply()
        case = session.join(WAIT)
        assert case is not None and session.error is None and session.panel.message.startswith("done: ")
        # the timeline plays the new trajectory, the breakdown scores it
        assert v.cases[0] is case and v._gui["frame"].max == max(len(case.result.path) - 1, 1)
        assert v.scores[0].status == case.result.status.value
        number = v.result.number(v.front[v.design])           # the archive's id, as the report names it
        log = log_path(folder, number, case.label, case.task)
        assert log == folder / "operator" / f"design{number}-RRR_20_20_25-pick.json" and log.exists()
        assert decisions(log) and all(d.startswith("step ") for d in decisions(log))
        x = v.result.X[v.front[v.design]]
        replayed = replay_case(small_study.BEHIND_POST, x, v.seed, case.label, case.task, log)
        assert_same_plan(case.result, replayed.result)
        # the command line replays it too, given the design's exact values and the archive's seed
        design = [f"{n}={float(val)!r}" for n, val in zip(small_study.BEHIND_POST.space.names, x, strict=True)]
        capsys.readouterr()
        assert main(["plan", STUDY_REF, "--design", *design, "--seed", str(v.seed), "--replay", str(log),
                     "--out", str(tmp_path / "replayed")]) == 0
        r = case.result
        assert f"status={r.status.value} steps={r.n_steps} distance={r.distance:.4f} m" in capsys.readouterr().out
        _, again = plan_design(small_study.BEHIND_POST, x, v.seed)
        assert len(again) == 1                     # the archive's own plan is untouched
    finally:
        client.close()
        v.stop()


def test_stopping_the_viewer_ends_a_waiting_session(folder):
    v = Viewer(folder, small_study.BEHIND_POST)
    v.start()
    try:
        for k in range(len(v.front)):
            v.choose_design(k)
            session = v.operate(0)
            if session.wait_for_minimum(WAIT) is not None:
                break
            session.join(WAIT)
        else:
            pytest.fail("no front design of the (seeded) quick run meets a local minimum")
    finally:
        v.stop()
    assert not session.running and session.case.result.status is PlanStatus.ABORTED
    assert decisions(session.log)[-1] == "abort"


@pytest.mark.skipif(not CHROMIUM.exists(), reason="headless Chromium (/usr/bin/chromium) is not installed")
def test_the_operator_panel_renders_in_headless_chromium(server, tmp_path):
    s = Session(tmp_path / "log.json", server)
    s.minimum()
    try:
        texts = ("Operator", "Apply step", "Apply posture", "Hand over to the agents", "q2")
        dom, pixels = render(f"http://127.0.0.1:{server.get_port()}/", tmp_path, attempts=4, dom_has=texts)
        for text in texts:
            assert text in dom, text
        assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 50        # a rendered scene and panel, not blank
    finally:
        s.panel.hand_over()
        s.finish()
        s.panel.detach()
