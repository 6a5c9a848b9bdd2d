"""The posture perturbation's compiled tries against the plain reference's tries.

At every local minimum of seeded plans (the RRR trap of the paper's Figs. 11-12, a mannequin
among boxes and cylinders) the agent's tries run both ways from the same state: one try at a
time in Python (``plain_reference.perturbation``: numpy's walk, ``reachable_prefix``,
``visited``) and in one compiled loop (``propose``). The proposals must agree within PATH_TOL,
the collision checks counted and the Generator's state afterwards must be equal.
"""


import numpy as np
import pytest

from kinematics import planar_robot
from kinematics.errors import InputError
from kinematics.model import PAPER_LENGTHS, Anthropometry, mannequin
from kinematics.planning import CooperationPolicy, PlannerSettings, PosturePerturbation, Reach, plan
from kinematics.planning.walk_kernels import walk
from kinematics.scene import CollisionChecker, Scene, collision
from tests.kinematics.plain_reference import PATH_TOL, perturbation
from tests.kinematics.plain_reference import walk as plain_walk

RRR = planar_robot(PAPER_LENGTHS[2])
MAN = mannequin(Anthropometry(1.755, 84.6, "male"))
SLAB = (-0.05, 0.05)
# agents of several reaches: long walks leave the limits and run into the obstacles
AGENTS = [PosturePerturbation(0.3), PosturePerturbation(1.0, tries=3), PosturePerturbation(3.0, tries=2)]


def rrr_checker() -> CollisionChecker:
    s = Scene("paper figs. 11-12")
    s.add_prism("triangle_1", [[-0.395, 0.393], [-0.407, 0.262], [-0.287, 0.317]], z=SLAB)
    s.add_prism("triangle_2", [[-0.317, 0.348], [-0.263, 0.305], [-0.252, 0.373]], z=SLAB)
    s.add_prism("block", [[-0.498, 0.320], [-0.374, 0.320], [-0.374, 0.418], [-0.498, 0.418]], z=SLAB)
    return CollisionChecker(s, RRR.body)


def man_checker() -> CollisionChecker:
    s = Scene("panel in front")
    s.add_box("panel", [0.01, 0.6, 0.5], np.array([[1, 0, 0, 0.42], [0, 1, 0, -0.25], [0, 0, 1, 1.2],
                                                    [0, 0, 0, 1.0]]))
    s.add_cylinder("post", 0.04, 0.8, np.array([[1, 0, 0, 0.3], [0, 1, 0, -0.45], [0, 0, 1, 1.1],
                                                 [0, 0, 0, 1.0]]))
    s.add_sphere("ball", 0.08, [0.32, -0.05, 1.45])
    return CollisionChecker(s, MAN.body)


class Twin:
    """An agent that, at each minimum, runs every agent of AGENTS both ways and compares them."""

    name = "twin"
    attempts = 8

    def __init__(self, checker: CollisionChecker) -> None:
        self.checker, self.compared, self.found, self.fcl = checker, 0, 0, 0

    def propose(self, state):
        search, rng = state._search, state.rng
        first = None
        for agent in AGENTS:
            stream, checks = rng.bit_generator.state, search.n_checks
            plain = perturbation(agent, state)
            after = (search.n_checks, rng.bit_generator.state)
            rng.bit_generator.state, search.n_checks = stream, checks
            asked = self._fcl_calls()
            compiled = agent.propose(state)
            self.fcl += self._fcl_calls() - asked
            assert (search.n_checks, rng.bit_generator.state) == after
            assert (plain is None) == (compiled is None)
            if plain is not None:
                assert plain.postures.shape == compiled.postures.shape
                assert np.abs(plain.postures - compiled.postures).max() <= PATH_TOL
                assert plain.detail == compiled.detail
                self.found += 1
            self.compared += 1
            first = compiled if first is None else first
        return first

    def _fcl_calls(self) -> int:
        return getattr(self.checker, "fcl_calls", 0)


def counting(checker: CollisionChecker) -> CollisionChecker:
    """The checker, counting the times its FCL is asked about rows the screening left."""
    ask = checker.fcl_rows_collide
    checker.fcl_calls = 0

    def fcl_rows_collide(n):
        checker.fcl_calls += 1
        return ask(n)

    checker.fcl_rows_collide = fcl_rows_collide
    return checker


def test_a_generator_draws_a_block_of_normals_as_one_row_after_the_other():
    a, b = np.random.default_rng(42), np.random.default_rng(42)
    block = a.normal(size=(20, 7))
    rows = np.array([b.normal(size=7) for _ in range(20)])
    assert block.tobytes() == rows.tobytes()
    assert a.bit_generator.state == b.bit_generator.state


def test_the_compiled_walk_is_the_plain_walk():
    rng = np.random.default_rng(3)
    act = np.asarray(MAN.joints(["spine", "neck", "right_arm"]), dtype=np.int64)
    lo, hi = MAN.tree.qlim[act, 0], MAN.tree.qlim[act, 1]
    for magnitude, dq in [(0.3, 0.1), (1.0, 0.04), (3.0, 0.07), (1e-3, 0.1)]:
        for _ in range(50):
            q = MAN.q_home.copy()
            q[act] = rng.uniform(lo, hi)
            u = rng.normal(size=len(act)) * rng.choice([1e-14, 1.0, 1e3])   # tiny ones: the 1e-12 floor

            class State:
                pass
            state = State()
            state.active, state.model, state.q, state.dq = tuple(act), MAN, q, dq
            got, want = walk(u, q, act, lo, hi, magnitude, dq), plain_walk(state, u, magnitude)
            assert got.shape == want.shape and np.abs(got - want).max() <= PATH_TOL


@pytest.mark.parametrize("motion_resolution", [0.02, None])
def test_the_compiled_tries_equal_the_python_tries_on_the_rrr_trap(motion_resolution):
    twin = Twin(counting(rrr_checker()))
    settings = PlannerSettings(step=0.08, eps=0.02, motion_resolution=motion_resolution, max_interventions=40)
    for seed in range(12):
        plan(RRR, twin.checker, np.radians([10.0, 20.0, 20.0]), [Reach("tip", [-0.25, 0.30, 0.0])],
             settings=settings, policy=CooperationPolicy([twin], rounds=5), rng=np.random.default_rng(seed))
    assert twin.compared >= 30 and 0 < twin.found < twin.compared


def test_the_compiled_tries_equal_the_python_tries_for_a_mannequin(monkeypatch):
    # a 1 mm band (the checker's is 10 um) sends many near pairs to FCL: the hand-backs run
    monkeypatch.setattr(collision, "PREFILTER_BAND", 1e-3)
    twin = Twin(counting(man_checker()))
    settings = PlannerSettings(step=0.04, eps=0.02, motion_resolution=0.02, max_interventions=12, max_steps=150)
    active = MAN.joints(["spine", "neck", "right_arm"])
    for seed in range(2):
        plan(MAN, twin.checker, MAN.q_home, [Reach("right_hand", [0.55, -0.25, 1.2])], active=active,
             settings=settings, policy=CooperationPolicy([twin], rounds=3), rng=np.random.default_rng(seed))
    assert twin.compared >= 12 and 0 < twin.found < twin.compared
    assert twin.fcl > 0                  # the compiled loop came back for FCL and went on


def test_a_checker_without_screening_is_refused():
    class Plain:                         # check and first_free only: no compiled screening
        def __init__(self, inner):
            self.inner = inner

        def check(self, T, *, distance=False):
            return self.inner.check(T, distance=distance)

        def first_free(self, T, order):
            return self.inner.first_free(T, order)

    with pytest.raises(InputError, match="ScreeningChecker.*screen_arrays"):
        plan(RRR, Plain(rrr_checker()), np.radians([10.0, 20.0, 20.0]), [Reach("tip", [-0.25, 0.30, 0.0])])


class PythonTries(PosturePerturbation):
    """The agent trying with the plain reference (its proposals are checked again by the planner)."""

    def propose(self, state):
        return perturbation(self, state)


@pytest.mark.parametrize("body", ["rrr", "mannequin"])
def test_whole_plans_with_the_compiled_tries_equal_those_with_the_python_tries(body):
    if body == "rrr":
        checker, args = rrr_checker(), (RRR, np.radians([10.0, 20.0, 20.0]), [Reach("tip", [-0.25, 0.30, 0.0])])
        settings, active, seeds = PlannerSettings(step=0.08, eps=0.02, max_interventions=30), None, range(6)
    else:
        checker, args = man_checker(), (MAN, MAN.q_home, [Reach("right_hand", [0.55, -0.25, 1.2])])
        settings = PlannerSettings(step=0.04, eps=0.02, motion_resolution=0.02, max_interventions=12, max_steps=150)
        active, seeds = MAN.joints(["spine", "neck", "right_arm"]), range(2)
    moved = 0
    for seed in seeds:
        model, q0, terms = args
        a, b = (plan(model, checker, q0, terms, active=active, settings=settings,
                     policy=CooperationPolicy([agent], rounds=4), rng=np.random.default_rng(seed))
                for agent in (PosturePerturbation(), PythonTries()))
        assert a.path.shape == b.path.shape and np.abs(a.path - b.path).max() <= PATH_TOL and a.status is b.status
        assert a.n_collision_checks == b.n_collision_checks
        assert a.interventions == b.interventions
        moved += sum(e.detail.startswith("walk") for e in a.interventions)
    assert moved >= 4
