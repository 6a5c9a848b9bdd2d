"""The batched sampling escape: reproducible, finds the way out of the paper's trap, its paths
validate independently, and it checks postures in batches, not one at a time."""

import math
import re

import numpy as np

from kinematics.planning import CooperationPolicy, PlannerSettings, PlanStatus, Reach, SamplingEscape, plan
from kinematics.planning.motion import interpolate
from kinematics.scene import CollisionChecker, reference_in_collision
from tests.kinematics.test_interventions import GOAL, ROBOT, START, trap_scene

SCENE = trap_scene()
SETTINGS = PlannerSettings(step=0.08, eps=0.02)


class CountingChecker(CollisionChecker):
    """The real checker, counting its calls and the postures they check."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.calls = self.postures = 0

    def check(self, T, *, distance=False):
        self.calls += 1
        self.postures += len(T)
        return super().check(T, distance=distance)

    def first_free(self, T, order):
        self.calls += 1
        index, checked = super().first_free(T, order)
        self.postures += checked
        return index, checked


class Watched:
    """A SamplingEscape that records the checker calls each of its proposals made."""

    name = "sampling_escape"

    def __init__(self, checker: CountingChecker, **kwargs) -> None:
        self.inner, self.checker, self.seen = SamplingEscape(**kwargs), checker, []
        self.attempts = self.inner.attempts

    def begin(self) -> None:
        self.inner.begin()

    def propose(self, state):
        calls, postures = self.checker.calls, self.checker.postures
        proposal = self.inner.propose(state)
        rounds = None if proposal is None else int(re.search(r"in (\d+) batches", proposal.detail).group(1))
        self.seen.append((rounds, self.checker.calls - calls, self.checker.postures - postures))
        return proposal


def run(seed, checker=None, **kwargs):
    checker = checker or CollisionChecker(SCENE, ROBOT.body)
    return plan(ROBOT, checker, START, [Reach("tip", GOAL)], settings=SETTINGS,
                policy=CooperationPolicy([SamplingEscape(**kwargs)]), rng=np.random.default_rng(seed))


def test_same_seed_same_path_other_seed_other_tree():
    a, b = run(5, max_nodes=400), run(5, max_nodes=400)
    assert np.array_equal(a.path, b.path) and a.interventions == b.interventions
    others = [run(s, max_nodes=400) for s in (6, 7, 8)]
    assert any(not np.array_equal(a.path, o.path) for o in others)


def test_it_gets_out_of_the_trap_for_every_seed():
    # The trap stops plain SOO short of the target; the one-node-at-a-time RRT this replaces got
    # out on all of seeds 0..29 with 400 nodes.
    for seed in range(10):
        r = run(seed, max_nodes=400)
        assert r.status is PlanStatus.REACHED, seed
        assert r.interventions[0].agent == "sampling_escape" and r.interventions[0].helped


def test_paths_validate_with_the_plain_fcl_loop():
    res = SETTINGS.motion_resolution
    for seed in (0, 1, 2):
        path = run(seed, max_nodes=400).path
        assert ROBOT.tree.within_limits(path).all()
        assert np.abs(np.diff(path, axis=0)).max() <= SETTINGS.step + 1e-12
        between = np.vstack([interpolate(a, b, res) for a, b in zip(path[:-1], path[1:], strict=True)])
        assert np.abs(np.diff(np.vstack([path[:1], between]), axis=0)).max() <= res + 1e-12
        assert not reference_in_collision(SCENE, ROBOT.body, ROBOT.fk(np.vstack([path, between]))).any()


def test_postures_are_checked_in_batches_not_one_at_a_time():
    checker = CountingChecker(SCENE, ROBOT.body)
    agent = Watched(checker, max_nodes=400)
    for seed in range(4):
        r = plan(ROBOT, checker, START, [Reach("tip", GOAL)], settings=SETTINGS,
                 policy=CooperationPolicy([agent]), rng=np.random.default_rng(seed))
        assert r.status is PlanStatus.REACHED
    assert agent.seen and all(rounds is not None for rounds, _, _ in agent.seen)
    for rounds, calls, postures in agent.seen:
        # one call per round, plus one for the goal postures' check
        assert calls <= rounds + 1, (rounds, calls, postures)
    total_calls = sum(c for _, c, _ in agent.seen)
    total_postures = sum(p for _, _, p in agent.seen)
    assert total_postures >= 5 * total_calls


def test_work_is_bounded_by_counts():
    # Without goal postures every sample is one edge of at most extend * dq: a proposal checks
    # at most max_samples such edges, whatever the clock; the same seed does the same work.
    checker = CountingChecker(SCENE, ROBOT.body)
    edge = math.ceil(4.0 * SETTINGS.step / SETTINGS.motion_resolution - 1e-9)
    work = []
    for _ in range(2):
        agent = Watched(checker, max_nodes=1000, max_samples=20, n_goals=0, attempts=5)
        plan(ROBOT, checker, START, [Reach("tip", GOAL)], settings=SETTINGS,
             policy=CooperationPolicy([agent]), rng=np.random.default_rng(3))
        assert agent.seen
        assert all(postures <= 20 * edge for _, _, postures in agent.seen), agent.seen
        work.append(agent.seen)
    assert work[0] == work[1]
