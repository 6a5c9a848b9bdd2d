"""The complete agent (RRT-Connect to the IK goal postures), the statuses that say what went
wrong, and the budgets that scale with the task."""

import math

import numpy as np
import pytest

from ergo.evaluate import Case, score_case
from kinematics import planar_robot
from kinematics.errors import InputError
from kinematics.planning import (
    Backtrack,
    ConnectEscape,
    CooperationPolicy,
    PlannerSettings,
    PlanStatus,
    PosturePerturbation,
    Reach,
    SamplingEscape,
    StepEscalation,
    default_policy,
    plan,
)
from kinematics.planning.contracts import MIN_NODES, MIN_STEPS, NODES_PER_JOINT, STEPS_PER_BOUND
from kinematics.scene import CollisionChecker, Scene
from kinematics.scene.collision import reference_in_collision
from moo.report import breakdown_html, budget_warning

SLAB = (-0.05, 0.05)
EPS = 0.02

# A scene of bench/vs_ompl.py's generator (seed 1, scene 3), copied here: a block and a triangle
# around the destination; the (20, 10, 20) cm robot starts folded on the far side.
LENGTHS = (0.2, 0.1, 0.2)
Q0 = np.array([-0.4500505801321819, -2.2370460238348695, -2.91631069076812])
GOAL = np.array([0.38811790821510234, 0.2271991426306757, 0.0])
POLYGONS = ([[0.4596, 0.1356], [0.3546, 0.2220], [0.2748, 0.1250], [0.3798, 0.0386]],
            [[0.3609, 0.2684], [0.4454, 0.2211], [0.4892, 0.2659]])
SETTINGS = PlannerSettings(step=0.05, eps=EPS)
ROBOT = planar_robot(LENGTHS)


def passage_scene() -> Scene:
    s = Scene("narrow passage")
    for k, P in enumerate(POLYGONS):
        s.add_prism(f"obstacle_{k}", P, z=SLAB)
    return s


SCENE = passage_scene()
CHECKER = CollisionChecker(SCENE, ROBOT.body)


def paper_agents():
    return CooperationPolicy([StepEscalation(), PosturePerturbation(), Backtrack(), SamplingEscape()], rounds=2)


def run(policy, seed=0, settings=SETTINGS, q0=Q0, goal=GOAL, checker=CHECKER):
    return plan(ROBOT, checker, q0, [Reach("tip", goal)], settings=settings, policy=policy,
                rng=np.random.default_rng(seed))


def validate(robot, scene, result, goal, step, resolution):
    """Independently: every posture and every motion between postures free by plain FCL, within
    the joint limits, steps of at most ``step``, the tip within eps at the end."""
    path = result.path
    assert robot.tree.within_limits(path).all()
    assert np.abs(np.diff(path, axis=0)).max() <= step + 1e-9
    dense = [path[:1]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        k = max(1, math.ceil(np.abs(b - a).max() / resolution - 1e-9))
        dense.append(a + np.arange(1, k + 1)[:, None] / k * (b - a))
    dense = np.vstack(dense)
    assert np.abs(np.diff(dense, axis=0)).max() <= resolution + 1e-9
    assert not reference_in_collision(scene, robot.body, robot.fk(dense)).any()
    assert np.linalg.norm(robot.effector("tip").position(robot.fk(path[-1]))[0] - goal) <= EPS


def bug_trap() -> Scene:
    """A closed box around the target with one slot (6 cm, for links 2 cm wide) in the wall
    facing the robot: the tip must thread it with the last link nearly horizontal. Greedy
    descent presses against the walls; the paper's agents (short walks, backtracking, a short
    RRT from outside toward the goal postures) do not find the slot; RRT-Connect's goal tree,
    grown from the goal postures inside, leaves through it (a "bug trap", the case that
    motivates growing two trees, Kuffner & LaValle 2000)."""
    s = Scene("bug trap")
    for name, (cx, cy), (sx, sy) in (("top", (0.33, 0.10), (0.22, 0.02)), ("bottom", (0.33, 0.0), (0.22, 0.02)),
                                     ("back", (0.45, 0.05), (0.02, 0.12)), ("front_up", (0.23, 0.095), (0.02, 0.03)),
                                     ("front_down", (0.23, 0.005), (0.02, 0.03))):
        s.add_box(name, (sx, sy, 0.1), pose=np.array([[1, 0, 0, cx], [0, 1, 0, cy], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    return s


TRAP = bug_trap()
TRAP_GOAL = np.array([0.34, 0.05, 0.0])
TRAP_Q0 = np.array([math.pi / 2, 0.0, 0.0])       # the arm straight up, outside the box


def test_default_policy_solves_a_bug_trap_the_paper_agents_do_not_on_every_seed():
    checker = CollisionChecker(TRAP, ROBOT.body)
    assert run(None, q0=TRAP_Q0, goal=TRAP_GOAL, checker=checker).status is PlanStatus.NO_PATH
    for seed in range(5):
        paper = run(paper_agents(), seed=seed, q0=TRAP_Q0, goal=TRAP_GOAL, checker=checker)
        assert not paper.reached, seed
        assert paper.interventions and all(e.agent != "rrt_connect" for e in paper.interventions)
        full = run(default_policy(), seed=seed, q0=TRAP_Q0, goal=TRAP_GOAL, checker=checker)
        assert full.status is PlanStatus.REACHED, (seed, full.status, full.budget)
        assert any(e.agent == "rrt_connect" and e.helped for e in full.interventions)
        assert full.interventions[0].agent != "rrt_connect"      # the paper's agents act first
        validate(ROBOT, TRAP, full, TRAP_GOAL, 2 * SETTINGS.step, SETTINGS.motion_resolution)


def test_connect_alone_solves_the_passage_scene():
    assert run(None).status is PlanStatus.NO_PATH
    for seed in (0, 1, 2):
        r = run(CooperationPolicy([ConnectEscape()]), seed=seed)
        assert r.status is PlanStatus.REACHED, (seed, r.status, r.budget)
        assert r.interventions[0].agent == "rrt_connect" and r.interventions[0].helped
        validate(ROBOT, SCENE, r, GOAL, SETTINGS.step, SETTINGS.motion_resolution)


def test_connect_is_reproducible_and_hands_over_before_the_target():
    a, b = run(CooperationPolicy([ConnectEscape()]), seed=4), run(CooperationPolicy([ConnectEscape()]), seed=4)
    assert np.array_equal(a.path, b.path) and a.interventions == b.interventions
    e = a.interventions[0]
    # the greedy planner makes the final approach: the path handed back stops at D <= handover,
    # and the greedy steps after it move one joint at a time, up to the next minimum (near this
    # walled-in target the greedy descent may meet another, where the agent acts again)
    handed_end = int(np.flatnonzero(a.distances <= 0.05)[0])
    until = a.interventions[1].step if len(a.interventions) > 1 else a.n_steps
    assert e.step < handed_end < until
    moved = np.count_nonzero(np.abs(np.diff(a.path[handed_end:until + 1], axis=0)) > 1e-12, axis=1)
    assert np.all(moved == 1)


def test_connect_spends_its_node_budget_and_says_so():
    r = run(CooperationPolicy([ConnectEscape(max_nodes=2)]), seed=0)
    assert r.status is PlanStatus.BUDGET_SPENT and r.budget == "max_nodes"


# --------------------------------------------------------------------------- statuses
def test_each_status_from_a_constructed_case():
    free = CollisionChecker(Scene(), ROBOT.body)
    # beyond the chain's length (the cheap, sound bound)
    r = run(default_policy(), goal=np.array([0.0, 0.6, 0.0]), checker=free, q0=np.zeros(3))
    assert r.status is PlanStatus.OUT_OF_REACH and r.n_steps == 0
    # within the chain's length but not within the joint limits: the IK test decides
    limited = planar_robot(LENGTHS, qlim=(-0.3, 0.3))
    behind = np.array([-0.4, 0.0, 0.0])            # 0.4 m from the base, the chain is 0.5 m long
    r = plan(limited, CollisionChecker(Scene(), limited.body), np.zeros(3), [Reach("tip", behind)],
             settings=SETTINGS, policy=default_policy())
    assert r.status is PlanStatus.OUT_OF_REACH and r.budget is None
    # the person does not fit: the start collides
    box = Scene().add_box("slab", (0.2, 0.2, 0.2), pose=np.array(
        [[1, 0, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    r = run(default_policy(), q0=np.zeros(3), checker=CollisionChecker(box, ROBOT.body))
    assert r.status is PlanStatus.INVALID_START
    # a budget ran out: steps, then interventions
    r = run(default_policy(), settings=PlannerSettings(step=0.05, eps=EPS, max_steps=5))
    assert r.status is PlanStatus.BUDGET_SPENT and r.budget == "max_steps" and r.n_steps == 5
    r = run(default_policy(), settings=PlannerSettings(step=0.05, eps=EPS, max_interventions=0))
    assert r.status is PlanStatus.BUDGET_SPENT and r.budget == "max_interventions"
    # within reach, but walled off: the target inside a closed box no posture can enter
    target = np.array([0.3, 0.2, 0.0])
    walled = Scene()
    for name, size, centre in (("left", (0.02, 0.14, 0.1), (0.24, 0.2)), ("right", (0.02, 0.14, 0.1), (0.36, 0.2)),
                               ("top", (0.14, 0.02, 0.1), (0.3, 0.26)), ("bottom", (0.14, 0.02, 0.1), (0.3, 0.14))):
        walled.add_box(name, size, pose=np.array([[1, 0, 0, centre[0]], [0, 1, 0, centre[1]], [0, 0, 1, 0],
                                                  [0, 0, 0, 1.0]]))
    r = run(default_policy(), q0=np.zeros(3), goal=target, checker=CollisionChecker(walled, ROBOT.body))
    assert r.status is PlanStatus.NO_PATH and r.budget is None
    assert r.distance > EPS


# --------------------------------------------------------------------------- budgets
def test_budgets_scale_with_the_task_and_explicit_settings_are_honoured():
    s = PlannerSettings(step=0.001, eps=EPS)
    assert s.max_steps is None and s.max_nodes is None
    # D0 = 0.5 m, rate 0.5 m/rad: at least 1000 steps of 0.001 rad; the budget is 20 times that
    assert s.step_budget(0.5, 0.5) == STEPS_PER_BOUND * 1000
    assert PlannerSettings(step=0.05).step_budget(0.5, 0.5) == MIN_STEPS          # the floor
    assert PlannerSettings(step=0.001, max_steps=7).step_budget(0.5, 0.5) == 7     # honoured
    assert s.node_budget(3) == MIN_NODES and s.node_budget(20) == 20 * NODES_PER_JOINT
    assert PlannerSettings(max_nodes=5).node_budget(20) == 5
    # the planner uses them: a tiny step that a fixed 2000 steps could not finish
    free = CollisionChecker(Scene(), ROBOT.body)
    goal = np.array([0.0, 0.35, 0.0])
    r = plan(ROBOT, free, np.zeros(3), [Reach("tip", goal)], settings=PlannerSettings(step=0.0005, eps=EPS))
    assert r.status is PlanStatus.REACHED and r.n_steps > MIN_STEPS
    r = plan(ROBOT, free, np.zeros(3), [Reach("tip", goal)],
             settings=PlannerSettings(step=0.0005, eps=EPS, max_steps=MIN_STEPS))
    assert r.status is PlanStatus.BUDGET_SPENT and r.budget == "max_steps" and r.n_steps == MIN_STEPS


def test_max_steps_bounds_the_greedy_steps_not_an_agents_path():
    # The passage scene: the greedy descent is caught, RRT-Connect hands back a path. max_steps
    # counts the greedy steps only: a budget one below the trajectory's length still reaches,
    # on the same trajectory (the handed-back postures are the agent's work, bounded by its
    # own max_nodes); it used to cut the path found and end with budget_spent.
    full = run(default_policy())
    assert full.status is PlanStatus.REACHED and "rrt_connect" in [e.agent for e in full.interventions]
    capped = run(default_policy(), settings=PlannerSettings(step=0.05, eps=EPS, max_steps=full.n_steps - 1))
    assert capped.status is PlanStatus.REACHED and capped.n_steps == full.n_steps > full.n_steps - 1
    np.testing.assert_array_equal(capped.path, full.path)


def test_budget_name_is_checked():
    with pytest.raises(Exception, match="max_nodes"):
        PlannerSettings(max_nodes=0)


# --------------------------------------------------------------------------- the breakdown
def test_m_short_is_measured_where_the_plan_ended_and_the_report_warns_on_budgets():
    r = run(None)                                   # plain SOO: moves, then stops short
    assert r.n_steps > 0 and not r.reached
    case = Case(label="rrr", task="reach", model=ROBOT, result=r, effector="tip", target=GOAL, active=(0, 1, 2))
    c = score_case(case, SCENE)
    tip = ROBOT.effector("tip").position(ROBOT.fk(r.path))
    assert c.short_m == pytest.approx(np.linalg.norm(tip[-1] - GOAL))
    assert c.short_m != pytest.approx(np.linalg.norm(tip[0] - GOAL))
    html = breakdown_html([c.as_dict()])
    assert f"{c.short_m:.3f} m short where the plan ended" in html and "no path found" in html
    # a tight budget: 2 of 3 cases end on max_steps, the report names the setting to raise
    tight = run(default_policy(), settings=PlannerSettings(step=0.05, eps=EPS, max_steps=5))
    spent = score_case(Case(label="rrr", task="reach", model=ROBOT, result=tight, effector="tip", target=GOAL,
                            active=(0, 1, 2)), SCENE).as_dict()
    assert spent["status"] == "budget_spent" and spent["budget"] == "max_steps"
    ok = {**c.as_dict(), "status": "reached", "reached": True}
    warning = budget_warning([spent, spent, ok])
    assert "2 of 3 cases ran out" in warning and "PlannerSettings.max_steps" in warning
    assert warning in breakdown_html([spent, spent, ok])
    assert budget_warning([spent, ok, ok]) == ""     # a third is not more than a third


# --------------------------------------------------------------------------- the policy's final agent
def cheap_then_connect(patience=None):
    return CooperationPolicy([StepEscalation(), PosturePerturbation(), Backtrack()], rounds=2,
                             final=ConnectEscape(), patience=patience)


def test_the_final_agent_is_asked_once_the_cheap_agents_stop_making_progress():
    # On the passage scene the cheap agents never halve the gap to eps (D stays near 0.15 m):
    # after `patience` of their interventions the complete agent acts, ahead of the escalation.
    for patience in (1, 2, 4):
        r = run(cheap_then_connect(patience), seed=0)
        agents = [e.agent for e in r.interventions]
        assert agents.index("rrt_connect") == patience, (patience, agents)
        assert r.reached
    default = cheap_then_connect()
    assert default.patience == 2 * 3 and default.agents[-1].name == "rrt_connect"
    with pytest.raises(InputError, match="patience"):
        cheap_then_connect(0)


def test_the_last_intervention_is_reserved_for_the_final_agent():
    for budget in (1, 2, 3):
        r = run(cheap_then_connect(patience=100), seed=0,
                settings=PlannerSettings(step=0.05, eps=EPS, max_interventions=budget))
        agents = [e.agent for e in r.interventions]
        assert len(agents) <= budget and agents[-1] == "rrt_connect", (budget, agents)
        assert agents.count("rrt_connect") == 1


@pytest.mark.parametrize("batch", [1, 8, 192])
def test_connect_pairs(batch, monkeypatch):
    """ShortcutPairs draws the shortcut's pairs as np.sort(rng.choice(n, 2, replace=False)) does, and
    leaves the Generator where numpy's draws leave it (a buffered 32-bit half included)."""
    from kinematics.planning.connect import ShortcutPairs
    monkeypatch.setattr(ShortcutPairs, "BATCH", batch)
    for trial in range(300):
        sizes = np.random.default_rng(trial).integers(3, 8 if trial % 3 == 0 else 5000, size=40)
        ours, theirs = np.random.default_rng(trial), np.random.default_rng(trial)
        if trial % 2:
            ours.integers(0, 5)             # a 32-bit draw: half a word left in the buffer
            theirs.integers(0, 5)
        pairs = ShortcutPairs(ours)
        got = [pairs.sorted_pair(int(n)) for n in sizes]
        pairs.close()
        want = [tuple(int(x) for x in np.sort(theirs.choice(int(n), 2, replace=False))) for n in sizes]
        assert got == want
        assert ours.bit_generator.state == theirs.bit_generator.state
