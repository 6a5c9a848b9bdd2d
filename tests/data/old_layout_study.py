"""A study script as 0.1 wrote it, before the sub-packages of kinematics and the rooms of moo:
every import below is an old path. ``tests/test_public_api.py`` runs it in a subprocess and
asserts that it works with only DeprecationWarnings, each naming the new import. It is data
for that test, not a fixture: nothing imports it."""

import numpy as np

from ergo.evaluate import EvaluationSettings
from kinematics.anthropometry import Population
from kinematics.collision import CollisionChecker
from kinematics.human import mannequin
from kinematics.interventions import StepEscalation, default_policy
from kinematics.mdh import KinematicTree, MDHJoint
from kinematics.planning import Checker, PlannerSettings, PlanStatus
from kinematics.robots import planar_robot
from kinematics.scene import KINDS, Scene
from moo.archive import ARCHIVE
from moo.plots import select_designs
from moo.results import StudyResult
from moo.run import run_study
from moo.space import DesignSpace, Variable
from moo.study import Study, Task, evaluate_design


def part_scene(design: dict) -> Scene:
    s = Scene("part placement")
    s.add_prism("post", [[0.02, 0.12], [0.06, 0.12], [0.06, 0.40], [0.02, 0.40]], z=(-0.05, 0.05))
    s.add_target("part", (design["part_x"], design["part_y"], 0.0))
    return s


STUDY = Study(
    name="old_layout_part",
    description="One RRR robot: where to put the part (written for 0.1)",
    space=DesignSpace([Variable("part_x", -0.45, 0.45, unit="m"), Variable("part_y", 0.05, 0.55, unit="m")]),
    build_scene=part_scene,
    population=[planar_robot((0.2, 0.2, 0.25))],
    tasks=[Task("pick", effector="tip", target="part", hold_s=20.0)],
    objectives=("accessibility", "fatigue"),
    planner=PlannerSettings(step=0.08, eps=0.02, max_steps=300, max_interventions=10),
    evaluation=EvaluationSettings(),
    pop_size=4, n_gen=1,
)


if __name__ == "__main__":
    assert all(isinstance(c, type) for c in (Population, CollisionChecker, StepEscalation, KinematicTree, MDHJoint,
                                             Checker, StudyResult))
    assert "box" in KINDS and ARCHIVE == "evaluations.sqlite" and mannequin is not None
    assert default_policy() is not None and PlanStatus.REACHED is not None
    one = evaluate_design(STUDY, {"part_x": 0.3, "part_y": 0.3}, seed=1)
    assert np.isfinite(one.F).all() and len(one.evaluation.cases) == 1
    result = run_study(STUDY, seed=1, pop_size=4, n_gen=1, n_jobs=1)
    assert "knee" in select_designs(result)
    print("old layout: ok")
