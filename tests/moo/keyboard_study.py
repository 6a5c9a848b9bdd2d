"""A keyboard where the ergonomics guidelines put it, for the free-start tests: its keys at the
person's seated elbow height, within forearm reach (ANSI/HFES 100-2007, ISO 9241-5), on a desk
whose front edge stands just ahead of the torso. One person per study, seated; one task, typing
with the right hand. ``guideline(label)`` gives the design (by variable name) for that person;
``through_the_desk(label)`` the same desk lowered into the thighs, where the person does not fit.
"""

import functools

import numpy as np

from kinematics.model import Population
from kinematics.planning import PlannerSettings
from kinematics.scene import Scene
from moo.space import DesignSpace, Variable
from moo.study import Study, Task

TOP = 0.03                 # desk top thickness [m]
KEYBOARD = (0.16, 0.45, 0.03)


def _pose(x: float, y: float, z: float) -> np.ndarray:
    P = np.eye(4)
    P[:3, 3] = x, y, z
    return P


def keyboard_desk(design: dict) -> Scene:
    """The desk (top face at ``keys_z`` less the keyboard), the keyboard, and the target
    ``keys``, where the palm rests on the right hand's keys."""
    s = Scene("guideline keyboard")
    top = design["keys_z"] - KEYBOARD[2]
    edge = design["desk_edge"]
    s.add_box("desk_top", (0.8, 1.4, TOP), _pose(edge + 0.4, 0.0, top - TOP / 2))
    s.add_box("keyboard", KEYBOARD, _pose(design["keyboard_x"], -0.05, top + KEYBOARD[2] / 2))
    s.add_contact("keys", (design["keyboard_x"], design["keys_y"], design["keys_z"]))
    return s


@functools.cache
def person(label: str):
    return next(iter(Population.ansur_percentiles([label], posture="seated")))


def guideline(label: str) -> dict:
    """The guideline layout for one person: the keys' top at their seated elbow height, the
    keyboard's centre within forearm reach of the elbow, the desk's edge 5 cm ahead of the torso."""
    m = person(label)
    a = m.anthropometry
    elbow = m.fk(m.q_home[None])[0, m.tree.index("right_elbow_flexion") + 1, :3, 3]   # the upper arm hangs
    edge = elbow[0] + a.radius("torso") + 0.05
    return {"keys_z": float(elbow[2]), "desk_edge": float(edge), "keyboard_x": float(edge + KEYBOARD[0] / 2 + 0.02),
            "keys_y": float(elbow[1])}


def through_the_desk(label: str) -> dict:
    """The guideline desk pushed down until its top lies in the thighs (the hip joints' height)."""
    m = person(label)
    return {**guideline(label), "keys_z": float(m.tree.base[2, 3]) + KEYBOARD[2]}


def study(label: str, **task) -> Study:
    """The typing study of one seated person; ``task`` adds to the Task's fields (e.g. start)."""
    return Study(
        name=f"keyboard_{label}",
        space=DesignSpace([Variable("keys_z", 0.4, 1.0), Variable("desk_edge", 0.0, 0.5),
                           Variable("keyboard_x", 0.0, 0.8), Variable("keys_y", -0.4, 0.0)]),
        build_scene=keyboard_desk,
        population=Population.ansur_percentiles([label], posture="seated"),
        tasks=[Task("type", effector="right_hand", target="keys", active=("spine", "right_arm"), hold_s=600.0,
                    posture="seated", **task)],
        objectives=("accessibility", "rula", "fatigue"),
        planner=PlannerSettings(step=0.04, eps=0.02, max_steps=400, max_interventions=20),
    )
