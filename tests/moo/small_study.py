"""Small real studies for the optimiser's tests.

``STUDY``: where to put a part for one RRR robot. Two design variables (the part's position in
the robot's plane), a real planner and real RULA and fatigue; cheap enough to evaluate a whole
grid. ``LAYOUT``: the paper's three RRR robots among two triangles and a block, watched from a
fixed eye, with all four objectives (the structure of ``studies/rrr_layout.py``, which tests
outside ``tests/studies`` do not import). ``BROKEN``: a scene builder that raises. ``KINDS``:
the part placement with a variable of each kind (real, integer, choice).
"""

import dataclasses

import numpy as np

from ergo.evaluate import EvaluationSettings
from kinematics.model import PAPER_LENGTHS, planar_robot
from kinematics.planning import PlannerSettings
from kinematics.scene import Scene
from moo.space import DesignSpace, Variable
from moo.study import Study, Task


def part_scene(design: dict) -> Scene:
    s = Scene("part placement")
    s.add_prism("post", [[0.02, 0.12], [0.06, 0.12], [0.06, 0.40], [0.02, 0.40]], z=(-0.05, 0.05))
    s.add_target("part", (design["part_x"], design["part_y"], 0.0))
    return s


STUDY = Study(
    name="small_part",
    description="One RRR robot: where to put the part",
    space=DesignSpace([Variable("part_x", -0.45, 0.45, unit="m"), Variable("part_y", 0.05, 0.55, unit="m")]),
    build_scene=part_scene,
    population=[planar_robot((0.2, 0.2, 0.25))],
    tasks=[Task("pick", effector="tip", target="part", hold_s=20.0)],
    objectives=("accessibility", "fatigue"),
    planner=PlannerSettings(step=0.08, eps=0.02, max_steps=300, max_interventions=10),
    evaluation=EvaluationSettings(),
    pop_size=8, n_gen=4, quick=(4, 2),
)

# The part always behind the post as the arm sees it from its rest posture (along +x): plain
# SOO meets a local minimum at the post for every design of this space, so a test that needs a
# plan with a minimum (an operator to ask) finds one on any front, whatever the planner's agents
# then make of it.
BEHIND_POST = dataclasses.replace(
    STUDY, name="small_part_behind_post", description="One RRR robot: the part behind the post",
    space=DesignSpace([Variable("part_x", -0.45, -0.05, unit="m"), Variable("part_y", 0.15, 0.40, unit="m")]))


def broken_scene(design: dict) -> Scene:
    raise RuntimeError("the CAD export is missing")


BROKEN = Study(
    name="broken", space=DesignSpace([Variable("a", 0.0, 1.0)]), build_scene=broken_scene,
    population=[planar_robot((0.2, 0.2, 0.25))], tasks=[Task("pick", effector="tip", target=(0.3, 0.2, 0.0))],
    objectives=("accessibility", "rula"),
)


def _triangle(cx: float, cy: float, size: float = 0.07) -> list:
    a = np.radians([90.0, 210.0, 330.0])
    return np.column_stack([cx + size * np.cos(a), cy + size * np.sin(a)]).tolist()


def layout_scene(design: dict) -> Scene:
    s = Scene("rrr layout")
    s.add_prism("triangle_1", _triangle(design["triangle_1_x"], 0.42), z=(-0.05, 0.05))
    s.add_prism("triangle_2", _triangle(design["triangle_2_x"], 0.16), z=(-0.05, 0.05))
    y = design["block_y"]
    s.add_prism("block", [[0.18, y], [0.30, y], [0.30, y + 0.06], [0.18, y + 0.06]], z=(-0.05, 0.05))
    s.add_target("destination", (-0.25, 0.30, 0.0))
    return s


LAYOUT = Study(
    name="rrr_layout_test",
    description="The paper's RRR robots: place two triangles and a block",
    space=DesignSpace([
        Variable("triangle_1_x", -0.45, 0.45, unit="m"),
        Variable("triangle_2_x", -0.40, 0.40, unit="m"),
        Variable("block_y", -0.20, 0.45, unit="m"),
    ]),
    build_scene=layout_scene,
    population=[planar_robot(lengths) for lengths in PAPER_LENGTHS],
    tasks=[Task("reach_destination", effector="tip", target="destination", hold_s=10.0)],
    planner=PlannerSettings(step=0.08, eps=0.02, max_steps=400, max_interventions=20),
    evaluation=EvaluationSettings(rrr_eye=(0.10, -0.45, 0.0)),
)


def kinds_scene(design: dict) -> Scene:
    s = Scene("posts")
    x0 = 0.02 if design["side"] == "right" else -0.10
    for k in range(design["posts"]):
        y = 0.12 + 0.10 * k
        s.add_prism(f"post_{k}", [[x0, y], [x0 + 0.04, y], [x0 + 0.04, y + 0.05], [x0, y + 0.05]], z=(-0.05, 0.05))
    s.add_target("part", (design["part_x"], 0.30, 0.0))
    return s


KINDS = Study(
    name="small_kinds",
    description="One RRR robot: where to put the part, how many posts, on which side",
    space=DesignSpace([Variable("part_x", -0.45, 0.45, unit="m"), Variable("posts", 1, 3, kind="integer"),
                       Variable("side", kind="choice", choices=("left", "right"))]),
    build_scene=kinds_scene,
    population=[planar_robot((0.2, 0.2, 0.25))],
    tasks=[Task("pick", effector="tip", target="part", hold_s=20.0)],
    objectives=("accessibility", "fatigue"),
    planner=PlannerSettings(step=0.08, eps=0.02, max_steps=300, max_interventions=10),
    pop_size=4, n_gen=2, quick=(4, 2),
)
