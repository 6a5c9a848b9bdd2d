"""Intervention agents, the human operator and its replay log, the co-operation policy."""

import io
import json

import numpy as np
import pytest

from kinematics import InputError, planar_robot
from kinematics.model import PAPER_LENGTHS
from kinematics.planning import (
    Backtrack,
    CooperationPolicy,
    MotionCaptureGuidance,
    Operator,
    PlannerSettings,
    PlanStatus,
    PosturePerturbation,
    Reach,
    ReplayOperator,
    SamplingEscape,
    StepEscalation,
    TerminalOperator,
    default_policy,
    plan,
)
from kinematics.planning.motion import interpolate
from kinematics.planning.operators import Command, parse_decision, posture_decision
from kinematics.scene import CollisionChecker, Scene

# The trap of the paper's Figs. 11-12 (as in studies/rrr_paper.py): the (20, 20, 40) cm RRR with
# step 0.08 is caught in a local minimum short of the destination, step 0.1 passes.
START = np.radians([10.0, 20.0, 20.0])
GOAL = np.array([-0.25, 0.30, 0.0])
EPS = 0.02
SLAB = (-0.05, 0.05)


def trap_scene() -> Scene:
    s = Scene("paper figs. 11-12")
    s.add_prism("triangle_1", [[-0.395, 0.393], [-0.407, 0.262], [-0.287, 0.317]], z=SLAB)
    s.add_prism("triangle_2", [[-0.317, 0.348], [-0.263, 0.305], [-0.252, 0.373]], z=SLAB)
    s.add_prism("block", [[-0.498, 0.320], [-0.374, 0.320], [-0.374, 0.418], [-0.498, 0.418]], z=SLAB)
    s.add_target("destination", GOAL)
    return s


ROBOT = planar_robot(PAPER_LENGTHS[2])
CHECKER = CollisionChecker(trap_scene(), ROBOT.body)
TERMS = [Reach("tip", GOAL)]
SETTINGS = PlannerSettings(step=0.08, eps=EPS)
STUCK_AT = plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS).n_steps
STUCK_Q = plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS).path[-1]


def run(*agents, seed=0, settings=SETTINGS):
    return plan(ROBOT, CHECKER, START, TERMS, settings=settings, policy=CooperationPolicy(agents),
                rng=np.random.default_rng(seed))


def assert_feasible(result, max_step):
    """Every posture within limits and collision-free, no joint jumping more than max_step."""
    assert ROBOT.tree.within_limits(result.path).all()
    assert not CHECKER.check(ROBOT.fk(result.path)).in_collision.any()
    assert np.abs(np.diff(result.path, axis=0)).max() <= max_step + 1e-12


def test_the_trap_is_real():
    r = plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS)
    assert r.status is PlanStatus.NO_PATH and r.distance > 0.05


def test_step_escalation_passes_the_trap_and_returns_to_the_base_step():
    r = run(StepEscalation(factor=1.25))
    assert r.status is PlanStatus.REACHED
    event = r.interventions[0]
    assert event.agent == "step_escalation" and event.step == STUCK_AT and event.helped
    assert event.distance_after < event.distance_before
    steps = np.abs(np.diff(r.path, axis=0)).max(axis=1)
    assert steps[STUCK_AT] == pytest.approx(0.1)                  # Fig. 12: 0.08 -> 0.1
    after_escape = np.flatnonzero(r.distances[STUCK_AT + 1:] < event.distance_before)[0] + STUCK_AT + 1
    assert np.all(np.isclose(steps[after_escape:], 0.08))          # back to the base step
    assert_feasible(r, 0.1)


def test_step_escalation_stops_at_its_cap():
    r = run(StepEscalation(factor=1.1, max_step=0.085))
    assert all(e.agent == "step_escalation" for e in r.interventions)
    assert np.abs(np.diff(r.path, axis=0)).max() <= 0.085 + 1e-12


def test_posture_perturbation_is_seeded_and_collision_free():
    a, b = run(PosturePerturbation(), seed=3), run(PosturePerturbation(), seed=3)
    assert np.array_equal(a.path, b.path) and a.interventions == b.interventions
    c = run(PosturePerturbation(), seed=4)
    assert not np.array_equal(a.path, c.path)
    assert a.interventions and a.interventions[0].agent == "posture_perturbation"
    assert_feasible(a, 0.08)


def test_backtrack_goes_back_and_never_reselects_the_tabu_postures():
    r = run(Backtrack(k=4, attempts=1))
    e = r.interventions[0]
    assert e.agent == "backtrack"
    stuck = r.path[:STUCK_AT + 1]
    # the four postures after the minimum retrace the trajectory backwards
    assert np.allclose(r.path[STUCK_AT + 1:STUCK_AT + 5], stuck[-5:-1][::-1])
    tabu = {tuple(np.round(q, 9)) for q in stuck[-4:]}
    later = [tuple(np.round(q, 9)) for q in r.path[STUCK_AT + 5:]]
    assert not tabu & set(later)
    assert_feasible(r, 0.08)


def test_motion_capture_guidance_follows_a_joint_path():
    fig12 = plan(ROBOT, CHECKER, START, TERMS, settings=PlannerSettings(step=0.1, eps=EPS))
    r = run(MotionCaptureGuidance(fig12.path, label="fig12 path"))
    assert r.status is PlanStatus.REACHED
    assert r.interventions[0].agent == "mocap_guidance" and r.interventions[0].helped
    assert "fig12 path" in r.interventions[0].detail
    assert_feasible(r, 0.08)


def test_motion_capture_guidance_skips_failed_frames_and_checks_the_joint_count():
    class Demo:
        q = np.array([[0.0, 0.0, 0.0], [9.0, 9.0, 9.0], [0.1, 0.1, 0.1]])
        success = np.array([True, False, True])
        label = "demo"

    guide = MotionCaptureGuidance(Demo())
    assert guide.q.shape == (2, 3) and not np.any(guide.q == 9.0)
    with pytest.raises(InputError, match="demonstration"):
        plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS,
             policy=CooperationPolicy([MotionCaptureGuidance(np.zeros((5, 4)))]))


def test_sampling_escape_finds_a_way_out():
    r = run(SamplingEscape(max_nodes=400), seed=2)
    assert r.interventions[0].agent == "sampling_escape" and r.interventions[0].helped
    assert r.status is PlanStatus.REACHED
    assert_feasible(r, 0.08)
    assert np.array_equal(r.path, run(SamplingEscape(max_nodes=400), seed=2).path)


def test_default_policy_escalates_in_order():
    policy = default_policy()
    assert [a.name for a in policy.agents] == ["step_escalation", "posture_perturbation", "backtrack",
                                               "sampling_escape", "rrt_connect"]
    r = plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS, policy=policy, rng=np.random.default_rng(0))
    assert r.status is PlanStatus.REACHED and r.interventions[0].agent == "step_escalation"


def test_policy_skips_agents_that_cannot_help_and_respects_attempts():
    class Never:
        name, attempts = "never", 5

        def propose(self, state):
            return None

    r = run(Never(), Backtrack(k=2, attempts=1))
    assert r.interventions and all(e.agent == "backtrack" for e in r.interventions)
    # one attempt per episode: two backtracks in a row only after the trajectory got below its best
    for a, b in zip(r.interventions[:-1], r.interventions[1:], strict=True):
        assert b.distance_before < a.distance_before
    with pytest.raises(InputError, match="agents"):
        CooperationPolicy([])
    with pytest.raises(InputError, match="unique"):
        CooperationPolicy([Backtrack(), Backtrack()])
    with pytest.raises(InputError, match="agents"):
        CooperationPolicy([object()])


# --------------------------------------------------------------------------- the operator
def test_operator_decisions_step_joint_auto_abort(tmp_path):
    seen = []

    def step_up(view):
        seen.append(view)
        return "step 0.1"

    r = plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS, policy=CooperationPolicy([Operator(step_up)]))
    assert r.status is PlanStatus.REACHED and r.interventions[0].agent == "operator"
    assert seen[0].step == STUCK_AT and seen[0].distance > 0.05 and seen[0].joint_names == ("q1", "q2", "q3")
    assert "local minimum" in seen[0].describe()

    r = plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS, policy=CooperationPolicy([Operator(lambda v: "abort")]))
    assert r.status is PlanStatus.ABORTED and r.n_steps == STUCK_AT

    r = plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS, policy=CooperationPolicy(
        [Operator(lambda v: "joint 2 -0.3")]))
    moved = r.path[STUCK_AT + 1:STUCK_AT + 5]
    assert np.allclose(moved[:, [0, 2]], r.path[STUCK_AT, [0, 2]]) and np.all(np.diff(moved[:, 1]) < 0)

    # "auto" hands the minimum to the automatic agents after the operator
    r = plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS,
             policy=CooperationPolicy([Operator(lambda v: "auto"), StepEscalation()]))
    assert r.status is PlanStatus.REACHED and r.interventions[0].agent == "step_escalation"


def test_operator_picture_comes_from_the_callers_callback(tmp_path):
    views, states = [], []

    def picture(state):
        states.append(state)
        path = tmp_path / f"local_minimum_step{state.step:05d}.txt"
        path.write_text(f"{state.step} {state.distance!r} {len(state.checker.scene.obstacles)}")
        return path

    op = Operator(lambda v: views.append(v) or "abort", picture=picture)
    plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS, policy=CooperationPolicy([op]))
    # The callback saw the state at the minimum, its scene reached through the public checker...
    assert len(states) == 1 and states[0].step == STUCK_AT and states[0].checker is CHECKER
    # ...and the view carries the path it returned, as a str.
    expected = tmp_path / f"local_minimum_step{STUCK_AT:05d}.txt"
    assert views[0].picture == str(expected) and isinstance(views[0].picture, str)
    assert expected.read_text() == f"{STUCK_AT} {states[0].distance!r} 3"
    assert f"picture: {expected}" in views[0].describe()

    views.clear()
    op = Operator(lambda v: views.append(v) or "abort", picture=lambda state: None)
    plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS, policy=CooperationPolicy([op]))
    assert views[0].picture is None and "picture:" not in views[0].describe()
    with pytest.raises(InputError, match="picture"):
        Operator(lambda v: "abort", picture=str(tmp_path))


def test_terminal_operator_log_and_replay_give_the_identical_trajectory(tmp_path):
    log = tmp_path / "operator.json"
    stdin = io.StringIO("wiggle\njoint 9 0.1\njoint 1 -0.25\nstep 0.1\n")
    stdout = io.StringIO()
    op = TerminalOperator(stdin=stdin, stdout=stdout, log=log)
    live = plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS, policy=CooperationPolicy([op]))
    text = stdout.getvalue()
    assert "local minimum" in text and "not understood" in text and "q3" in text
    entries = json.loads(log.read_text())["decisions"]
    assert [e["decision"] for e in entries][:1] == ["joint 1 -0.25"]
    assert entries[0]["step"] == STUCK_AT
    replay = plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS, policy=CooperationPolicy([ReplayOperator(log)]))
    assert np.array_equal(live.path, replay.path) and live.status is replay.status
    assert [e.agent for e in replay.interventions] == [e.agent for e in live.interventions]


def test_a_posture_decision_moves_there_in_steps_and_replays_bitwise(tmp_path):
    goal = STUCK_Q.copy()
    goal[[0, 2]] += np.array([0.1, -0.3]) / 3          # values whose decimal form is long
    text = posture_decision(goal, STUCK_Q, ROBOT.tree.names)
    assert text.startswith("posture q1=") and "q2" not in text and float(text.split("q3=")[1]) == goal[2]
    with pytest.raises(InputError, match="change at least one joint"):
        posture_decision(STUCK_Q, STUCK_Q, ROBOT.tree.names)
    log = tmp_path / "posture.json"
    live = run(Operator(lambda v: text if v.step == STUCK_AT else "auto", log=log), StepEscalation())
    k = len(interpolate(STUCK_Q, goal, SETTINGS.step))
    assert np.array_equal(live.path[STUCK_AT + k], goal) and live.interventions[0].agent == "operator"
    assert np.abs(np.diff(live.path[STUCK_AT:STUCK_AT + k + 1], axis=0)).max() <= SETTINGS.step + 1e-12
    replay = run(ReplayOperator(log), StepEscalation())
    assert np.array_equal(live.path, replay.path) and live.status is replay.status


def test_terminal_operator_end_of_input_aborts():
    op = TerminalOperator(stdin=io.StringIO(""), stdout=io.StringIO())
    r = plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS, policy=CooperationPolicy([op]))
    assert r.status is PlanStatus.ABORTED


def test_replay_errors(tmp_path):
    with pytest.raises(InputError, match="replay log"):
        ReplayOperator(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="replay log"):
        ReplayOperator(bad)
    diverged = tmp_path / "diverged.json"
    diverged.write_text(json.dumps({"decisions": [{"step": 3, "distance": 0.1, "decision": "step 0.1"}]}))
    with pytest.raises(InputError, match="diverged"):
        plan(ROBOT, CHECKER, START, TERMS, settings=SETTINGS, policy=CooperationPolicy([ReplayOperator(diverged)]))


def test_parse_decision():
    names = ("q1", "q2", "q3")
    assert parse_decision("step 0.1", names) == ("step", 0.1)
    assert parse_decision("joint 3 +0.2", names) == ("joint", 2, 0.2)
    assert parse_decision("joint q2 -0.1", names) == ("joint", 1, -0.1)
    assert parse_decision("mocap arm.bvh", names) == ("mocap", "arm.bvh")
    assert parse_decision(" AUTO ", names) == ("auto",)
    assert parse_decision("abort", names) == (Command.ABORT,) and parse_decision("step 0.1", names)[0] is Command.STEP
    assert parse_decision("posture q3=0.5 1=-0.25", names) == ("posture", ((0, -0.25), (2, 0.5)))
    for bad in ("", "step", "step -1", "step nan", "joint 4 0.1", "joint 1 x", "fly away", "abort now",
                "posture", "posture q1", "posture q4=0.1", "posture q1=inf", "posture q1=0.1=2"):
        with pytest.raises(InputError):
            parse_decision(bad, names)


def test_interpolate_never_exceeds_the_step():
    q0, q1 = np.zeros(3), np.array([0.25, -0.1, 0.0])
    seg = interpolate(q0, q1, 0.08)
    assert np.allclose(seg[-1], q1) and len(seg) == 4
    assert np.abs(np.diff(np.vstack([q0, seg]), axis=0)).max() <= 0.08


def test_each_state_holds_the_path_so_far_and_a_write_to_it_stays_there():
    """The planner keeps the path's array between states (only its new rows are stacked on):
    each state must still get the whole path, its own copy, and the result the whole path."""
    seen = []

    class Scribble:
        name, attempts = "scribble", 1

        def propose(self, state):
            seen.append((state.path.copy(), np.array(state._search.path)))
            state.path[:] = np.nan                # an agent writing to its copy changes nothing
            return None

    r = run(Scribble(), PosturePerturbation(), Backtrack(k=2), seed=3)
    assert len({len(p) for p, _ in seen}) >= 2          # asked at two minima, the path grown between
    assert all(np.array_equal(p, want) for p, want in seen)
    assert np.array_equal(r.path[:len(seen[-1][0])], seen[-1][0]) and np.isfinite(r.path).all()
