"""How high should the desk be, and where should the screen and the mouse go, so that a small
and a tall woman can both take the mouse, touch the screen and see it? (The paper's Fig. 14.)

Population: the 5th- and 95th-percentile women of ANSUR II, seated on a chair set to each one's
popliteal height. Design: desk height, screen distance, height and tilt, mouse position; the
keyboard is an obstacle in front of the screen. Objectives: accessibility, visibility of the
screen, RULA, fatigue. Run: python -m studies.office --seed 1 [--quick]
"""

from __future__ import annotations

import math

import numpy as np

from ergo.sight import ScreenFace
from kinematics.model import Population
from kinematics.planning import PlannerSettings
from kinematics.scene import Scene
from moo.space import DesignSpace, Variable
from moo.study import Study, Task

DESK_FRONT = 0.45         # the desk's front edge ahead of the sitter's hips [m]
DESK_DEPTH = 0.80
DESK_WIDTH = 1.40
TOP = 0.03                # desk top thickness [m]
SCREEN = (0.02, 0.55, 0.33)   # screen depth, width, height [m]
TOUCH_ABOVE = 0.06        # the touched point above the screen's centre, along its face [m]
# What the eyes must see: the screen's face (its -x side faces the sitter), its text 3.5 mm high
# (a study setting: 12-13 px capitals at a 0.28 mm pixel pitch), read best 0.50-0.75 m away
# (characters of 24 to 16 arcmin; ergo.visual_field).
SCREEN_FACE = ScreenFace("screen", face="-x", character_height=0.0035)


def pose(x=0.0, y=0.0, z=0.0, pitch=0.0) -> np.ndarray:
    """A pose at (x, y, z) tilted by ``pitch`` about y [rad]."""
    c, s = math.cos(pitch), math.sin(pitch)
    return np.array([[c, 0, s, x], [0, 1, 0, y], [-s, 0, c, z], [0, 0, 0, 1.0]])


def workstation(design: dict) -> Scene:
    """A desk with a keyboard, a mouse and a screen, in front of a seated person at the origin."""
    s = Scene("office workstation")
    h = design["desk_height"]
    s.add_box("desk_top", (DESK_DEPTH, DESK_WIDTH, TOP), pose(DESK_FRONT + DESK_DEPTH / 2, -0.1, h - TOP / 2))
    s.add_box("modesty_panel", (0.02, DESK_WIDTH, 0.35), pose(DESK_FRONT + DESK_DEPTH - 0.05, -0.1, h - TOP - 0.175))
    s.add_box("keyboard", (0.16, 0.45, 0.03), pose(DESK_FRONT + 0.17, -0.05, h + 0.015))
    mx, my = design["mouse_x"], design["mouse_y"]
    s.add_box("mouse", (0.10, 0.06, 0.035), pose(DESK_FRONT + mx, my, h + 0.0175))
    s.add_contact("mouse", (DESK_FRONT + mx, my, h + 0.035))                # the palm on the mouse
    tilt = math.radians(design["screen_tilt"])
    centre = np.array([DESK_FRONT + design["screen_distance"], -0.05, h + design["screen_height"]])
    s.add_box("screen", SCREEN, pose(*centre, pitch=tilt))                   # its top tilted away
    normal = np.array([-math.cos(tilt), 0.0, math.sin(tilt)])               # toward the sitter
    s.add_box("screen_stand", (0.20, 0.25, design["screen_height"] - SCREEN[2] / 2),
              pose(centre[0] + 0.05, -0.05, h + (design["screen_height"] - SCREEN[2] / 2) / 2))
    face = centre + normal * SCREEN[0] / 2
    s.add_target("screen_centre", face)
    up = np.array([math.sin(tilt), 0.0, math.cos(tilt)])                    # up the tilted face
    s.add_contact("screen_touch", face + TOUCH_ABOVE * up, normal, touch="fingertip")
    return s


STUDY = Study(
    name="office",
    description="An office workstation for the 5th- and 95th-percentile women, seated (paper Fig. 14)",
    space=DesignSpace([
        Variable("desk_height", 0.62, 0.80, unit="m"),
        Variable("screen_distance", 0.15, 0.55, unit="m"),     # from the desk's front edge
        Variable("screen_height", 0.20, 0.45, unit="m"),       # screen centre above the desk
        Variable("screen_tilt", 0.0, 25.0, unit="deg"),
        Variable("mouse_x", 0.05, 0.35, unit="m"),             # from the desk's front edge
        Variable("mouse_y", -0.45, -0.15, unit="m"),           # to the right of the sitter
    ]),
    build_scene=workstation,
    population=Population.ansur_percentiles(["F5", "F95"], posture="seated"),
    tasks=[
        Task("take_mouse", effector="right_hand", target="mouse", active=("spine", "right_arm"),
             posture="seated", load_kg=0.1, hold_s=120.0),
        Task("touch_screen", effector="right_hand", target="screen_touch", active=("spine", "neck", "right_arm"),
             gaze="screen_centre", sight=SCREEN_FACE, posture="seated", hold_s=3.0),
        Task("see_screen", effector="eyes", target=None, gaze="screen_centre", sight=SCREEN_FACE,
             active=("spine", "neck"), posture="seated", hold_s=600.0, gaze_weight=0.1),
    ],
    planner=PlannerSettings(step=0.04, eps=0.02, max_steps=400, max_interventions=20),
    pop_size=24, n_gen=12, quick=(4, 2),
)


if __name__ == "__main__":
    from moo.cli import study_main

    raise SystemExit(study_main(STUDY))
