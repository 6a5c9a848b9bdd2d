"""Accessibility N and the reach margin."""

import numpy as np
import pytest

from ergo.accessibility import accessibility, reach_margin
from kinematics import InputError, planar_robot
from kinematics.model import Anthropometry, mannequin
from kinematics.planning import PlannerSettings, Reach, plan
from kinematics.scene import CollisionChecker, Scene

ROBOT = planar_robot((0.2, 0.1, 0.2))


def test_counts_reached_plans_and_statuses():
    checker = CollisionChecker(Scene(), ROBOT.body)
    q0 = np.radians([10, 20, 20])
    runs = [plan(ROBOT, checker, q0, [Reach("tip", t)], settings=PlannerSettings(step=0.08, eps=0.02))
            for t in ([-0.25, 0.3, 0], [0.1, 0.35, 0], [0.0, 0.9, 0])]
    a = accessibility(runs)
    assert (a.reached, a.total) == (2, 3) and a.fraction == pytest.approx(2 / 3)
    assert a.statuses == {"reached": 2, "out_of_reach": 1}
    assert accessibility([]).total == 0
    with pytest.raises(InputError, match="results"):
        accessibility(["reached"])


def test_reach_margin_of_the_rrr_and_the_mannequin():
    assert reach_margin(ROBOT, "tip", (0, 1, 2), np.zeros(3), [0.3, 0.0, 0.0]) == pytest.approx(0.2)
    assert reach_margin(ROBOT, "tip", (0, 1, 2), np.zeros(3), [0.0, 0.6, 0.0]) == pytest.approx(-0.1)
    m = mannequin(Anthropometry(1.755, 84.6, "male"))
    arm = m.joints("right_arm")
    T = m.fk(m.q_home)
    shoulder = T[0, arm[0] + 1, :3, 3]
    L = m.anthropometry.length
    reach = L("upper_arm") + L("forearm") + 0.4 * L("hand")
    target = shoulder + [0.5, 0.0, 0.0]
    assert reach_margin(m, "right_hand", arm, m.q_home, target) == pytest.approx(reach - 0.5)
