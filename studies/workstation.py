"""One desk shared by everyone from the 5th-percentile woman to the 95th-percentile man: how
high should it be, and where should the keyboard, the mouse and the screen go? (cedo's main
job: ``cedo run``.)

The question: a fixed-height desk in a hot-desking office, each user's chair set to their own
popliteal height. A small user wants a low desk, the keyboard and the mouse close and the
screen low; a tall one sits higher, reaches farther and looks from higher up, so the same
layout cannot be best for both, and the front shows what each choice costs whom.

Population: ANSUR II F5, F50, M50 and M95, seated (thighs level on a chair at popliteal height,
feet on the floor, hands resting on the thighs: the tops of their hands 0.59 to 0.74 m above the
floor and at most 0.47 m ahead of the hips, their eyes 1.05 to 1.29 m). Scene: a desk whose
front edge is 0.55 m ahead of the sitter's hip joints (the largest resting hands clear it), a
keyboard, a mouse and a screen on a stand, as in ``studies.office`` (no touch task: a desk
screen is looked at, not touched). Design: the desk's height, the keyboard's and the mouse's
places, the screen's distance, height and tilt. Tasks: put the right hand on the keyboard's home
row (held 10 min), take the mouse (held 2 min, 0.1 kg) and watch the screen (10 min).
Objectives: accessibility (the cases reached, of 12), visibility of the screen, RULA, fatigue.
Constraint: at least three of the four people fit (every task of theirs reached,
``reach_constraint=0.75``), so the front shows both the layouts that fit everyone and what a
layout that leaves one person out would gain.

Run: python -m studies.workstation --seed 1 [--quick]
"""

from __future__ import annotations

import math

import numpy as np

from ergo.evaluate import EvaluationSettings
from kinematics.model import Population
from kinematics.planning import PlannerSettings
from kinematics.scene import Scene
from moo.space import DesignSpace, Variable
from moo.study import Study, Task
from studies.office import SCREEN, SCREEN_FACE, TOP, pose

DESK_FRONT = 0.55          # the desk's front edge ahead of the sitter's hip joints [m]
DESK_DEPTH = 0.80
DESK_WIDTH = 1.40
KEYBOARD = (0.16, 0.45, 0.03)   # depth, width, height [m]
HOME_ROW_Y = -0.12         # the right hand's home row, right of the keyboard's centre line [m]


def shared_desk(design: dict) -> Scene:
    """The desk, the keyboard, the mouse and the screen of one design, in front of a seated
    person at the origin; targets ``keys`` and ``mouse`` (where the palm rests) and ``screen_centre``
    (what the eyes look at)."""
    s = Scene("shared workstation")
    h = design["desk_height"]
    s.add_box("desk_top", (DESK_DEPTH, DESK_WIDTH, TOP), pose(DESK_FRONT + DESK_DEPTH / 2, -0.1, h - TOP / 2))
    s.add_box("modesty_panel", (0.02, DESK_WIDTH, 0.35), pose(DESK_FRONT + DESK_DEPTH - 0.05, -0.1, h - TOP - 0.175))
    kx = DESK_FRONT + design["keyboard_x"]
    s.add_box("keyboard", KEYBOARD, pose(kx, -0.05, h + KEYBOARD[2] / 2))
    s.add_contact("keys", (kx, HOME_ROW_Y, h + KEYBOARD[2]))          # the palm on the home row
    mx, my = design["mouse_x"], design["mouse_y"]
    s.add_box("mouse", (0.10, 0.06, 0.035), pose(DESK_FRONT + mx, my, h + 0.0175))
    s.add_contact("mouse", (DESK_FRONT + mx, my, h + 0.035))          # the palm on the mouse
    tilt = math.radians(design["screen_tilt"])
    stand = design["screen_height"] - SCREEN[2] / 2
    centre = np.array([DESK_FRONT + design["screen_distance"], -0.05, h + design["screen_height"]])
    s.add_box("screen", SCREEN, pose(*centre, pitch=tilt))                   # its top tilted away
    s.add_box("screen_stand", (0.20, 0.25, stand), pose(centre[0] + 0.05, -0.05, h + stand / 2))
    normal = np.array([-math.cos(tilt), 0.0, math.sin(tilt)])               # toward the sitter
    face = centre + normal * SCREEN[0] / 2
    s.add_target("screen_centre", face)
    return s


SEATED = dict(posture="seated")
STUDY = Study(
    name="workstation",
    description="One desk shared by F5 to M95, seated: desk height, keyboard, mouse and screen",
    space=DesignSpace([
        Variable("desk_height", 0.60, 0.85, unit="m"),
        Variable("keyboard_x", 0.08, 0.35, unit="m"),         # its centre, from the desk's front edge
        Variable("mouse_x", 0.05, 0.40, unit="m"),            # from the desk's front edge
        Variable("mouse_y", -0.50, -0.15, unit="m"),          # to the right of the sitter
        Variable("screen_distance", 0.25, 0.60, unit="m"),    # from the desk's front edge
        Variable("screen_height", 0.18, 0.45, unit="m"),      # screen centre above the desk
        Variable("screen_tilt", 0.0, 25.0, unit="deg"),
    ]),
    build_scene=shared_desk,
    population=Population.ansur_percentiles(["F5", "F50", "M50", "M95"], posture="seated"),
    tasks=[
        Task("type", effector="right_hand", target="keys", active=("spine", "right_arm"),
             load_kg=0.0, hold_s=600.0, **SEATED),
        Task("take_mouse", effector="right_hand", target="mouse", active=("spine", "right_arm"),
             load_kg=0.1, hold_s=120.0, **SEATED),
        Task("see_screen", effector="eyes", target=None, gaze="screen_centre", sight=SCREEN_FACE,
             active=("spine", "neck"), hold_s=600.0, gaze_weight=0.1, **SEATED),
    ],
    objectives=("accessibility", "visibility", "rula", "fatigue"),
    # Three of the four people must fit (every task reached); whether the fourth should too, at
    # what cost in posture and sight, is the trade-off the front shows.
    reach_constraint=0.75,
    planner=PlannerSettings(step=0.04, eps=0.02, max_steps=400, max_interventions=20),
    # The paper's accessibility: N ways in per case, from the trajectory scored and one seeded
    # start (docs/models.md, "Accessibility as the number of solutions N"). With the attempts'
    # detours cut, this desk has one way in per task almost everywhere, so N is mostly the count
    # of cases reached, and on seed 1 everyone reaches on every front design (accessibility is
    # constant there; the report says so)
    evaluation=EvaluationSettings(accessibility_attempts=2),
    # NSGA-II (the default): at 24 x 10 SMS-EMOA was ahead on 3 seeds of 5 and behind on 2, a
    # tie (bench.front_quality, docs/benchmarks.md). 12 generations: the run still ends well
    # within 3 minutes on 2 cores now that a design evaluates in half the time, and more of the
    # budget converges: a search after 2 x the budget of 10 had 0.87-0.96 of its hypervolume
    # after 5 x, NSGA-II after 1 x 0.75-0.92 (bench.front_quality, before the held posture)
    pop_size=24, n_gen=12, quick=(4, 2),
)


if __name__ == "__main__":
    from moo.cli import study_main

    raise SystemExit(study_main(STUDY))
