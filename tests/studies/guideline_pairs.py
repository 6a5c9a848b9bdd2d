"""Pairs of layouts whose order the guidelines give, for the known-answer tests: one person per
study, each layout placed from that person's own body (its eyes, its shoulder), so the pair
means the same for F5 and M95.

- ``screen``: seated, watching a screen 0.65 m ahead of the eyes, its centre 15 deg below the
  line of sight (ISO 9241-5:1998, 4.3, and ANSI/HFES 100-2007, sec. 8: the top of the screen at
  or below eye height, the centre 15-20 deg down) against 25 cm above eye height.
- ``shelf``: standing, taking a 2 kg part off a shelf in front of the body at elbow height
  (the preferred zone of ISO 11226:2000 and EN 1005-4: upper arm below 20 deg of flexion)
  against one at arm's reach above the head (upper arm above 60 deg: "not acceptable" held).
- ``lift``: standing, holding a 10 kg load close to the body at knuckle height against the same
  load held with the arms reaching 25 cm farther forward (NIOSH 1991, Waters et al. 1993: the
  horizontal multiplier 25/H falls as the load moves away; the load moment grows with H).
"""

import functools
import math

import numpy as np

from kinematics.model import Population
from kinematics.model.hand import grip_standoff
from kinematics.planning import PlannerSettings
from kinematics.scene import Scene
from moo.space import DesignSpace, Variable
from moo.study import Study, Task
from studies.office import SCREEN, SCREEN_FACE, pose

SCREEN_DISTANCE = 0.65          # eyes to screen face [m]: ISO 9241-5's 0.5-0.75 m
BELOW_DEG = 15.0                # the centre below the horizontal line of sight [deg]
ABOVE_M = 0.25                  # the bad screen's centre above eye height [m]


@functools.cache
def person(label: str, posture: str):
    return next(iter(Population.ansur_percentiles([label], posture=posture)))


def _point(m, frame_name: str, effector: str | None = None) -> np.ndarray:
    T = m.fk(m.q_home[None])[0]
    if effector is not None:
        return m.effector(effector).position(T[None])[0]
    return T[m.tree.index(frame_name) + 1, :3, 3]


# --------------------------------------------------------------------------- the screen
def screen_scene(design: dict) -> Scene:
    s = Scene("guideline screen")
    centre = np.array([design["x"], 0.0, design["z"]])
    s.add_box("screen", SCREEN, pose(*centre))
    s.add_target("screen_centre", centre - np.array([SCREEN[0] / 2, 0.0, 0.0]))
    return s


def screen_design(label: str, good: bool) -> dict:
    eyes = _point(person(label, "seated"), "", "eyes")
    x = eyes[0] + SCREEN_DISTANCE + SCREEN[0] / 2
    z = eyes[2] - SCREEN_DISTANCE * math.tan(math.radians(BELOW_DEG)) if good else eyes[2] + ABOVE_M
    return {"x": float(x), "z": float(z)}


def screen_study(label: str) -> Study:
    return Study(
        name=f"screen_{label}", space=DesignSpace([Variable("x", 0.2, 1.5), Variable("z", 0.5, 2.0)]),
        build_scene=screen_scene, population=Population.ansur_percentiles([label], posture="seated"),
        tasks=[Task("see_screen", effector="eyes", target=None, gaze="screen_centre", sight=SCREEN_FACE,
                    active=("spine", "neck"), hold_s=600.0, gaze_weight=0.1, posture="seated")],
        objectives=("visibility", "rula", "fatigue"),
        planner=PlannerSettings(step=0.04, eps=0.02, max_steps=400, max_interventions=20))


# --------------------------------------------------------------------------- the shelf and the lift
def part_scene(design: dict) -> Scene:
    """A 10 x 10 x 10 cm part to hold at (x, y, z), on nothing: the shelf's height is the part's."""
    s = Scene("guideline part")
    s.add_box("part", (0.1, 0.1, 0.1), pose(design["x"], design["y"], design["z"]))
    s.add_contact("grip", (design["x"] - 0.05, design["y"], design["z"]), (-1.0, 0.0, 0.0))   # the palm on its side
    return s


def shelf_design(label: str, good: bool) -> dict:
    m = person(label, "standing")
    a = m.anthropometry
    shoulder = _point(m, "right_shoulder_flexion")
    elbow = _point(m, "right_elbow_flexion")
    if good:                        # the forearm level in front of the elbow: upper arm hanging
        x, z = elbow[0] + 0.8 * (a.length("forearm") + a.length("hand")), elbow[2]
    else:                           # overhead, at 0.8 of the arm's reach, 60 deg above horizontal
        reach = 0.8 * (a.length("upper_arm") + a.length("forearm") + a.length("hand"))
        x, z = shoulder[0] + reach * math.cos(math.radians(60)), shoulder[2] + reach * math.sin(math.radians(60))
    return {"x": float(x + 0.05 + grip_standoff(a, "palm")), "y": float(shoulder[1]), "z": float(z)}


def lift_design(label: str, good: bool) -> dict:
    m = person(label, "standing")
    a = m.anthropometry
    shoulder = _point(m, "right_shoulder_flexion")
    hand = _point(m, "", "right_hand")                # the hanging hand: knuckle height
    x = shoulder[0] + 0.35 * a.length("upper_arm") + (0.0 if good else 0.25)
    return {"x": float(x + 0.05 + grip_standoff(a, "palm")), "y": float(shoulder[1]), "z": float(hand[2] + 0.15)}


def part_study(label: str, load_kg: float, hold_s: float) -> Study:
    return Study(
        name=f"part_{label}", space=DesignSpace([Variable("x", -0.5, 1.5), Variable("y", -1.0, 1.0),
                                                 Variable("z", 0.0, 2.5)]),
        build_scene=part_scene, population=Population.ansur_percentiles([label], posture="standing"),
        tasks=[Task("hold", effector="right_hand", target="grip", active=("spine", "right_arm"),
                    load_kg=load_kg, hold_s=hold_s, posture="standing")],
        objectives=("rula", "fatigue"),
        planner=PlannerSettings(step=0.04, eps=0.02, max_steps=400, max_interventions=20))
