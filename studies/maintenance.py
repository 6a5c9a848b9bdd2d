"""Where should the access opening of a maintenance bay go, how large should it be, and where
should the pipe and the bracket behind it run, so that 5th-percentile women to 95th-percentile
men, standing in front of the bay, can reach the filter inside it, see it, in good postures and
without tiring?

The bay: a front panel 0.45 m ahead of the person's mid-hip, from the floor to 1.9 m, with a
rectangular opening and a latch knob beside it; behind it a filter canister on its manifold, a
pump low in the bay, a vertical pipe that bends back into the bay and an L-bracket on the
bay's right wall. The pipe and the bracket are mesh files shipped with the study
(``studies/meshes/``: the bracket an STL in millimetres, the pipe an OBJ in metres), loaded as
a user's CAD export would be; ``write_meshes()`` made them.

Population: ANSUR II F5, F50, M50, M95, standing, the 28-DOF mannequin. Tasks: reach the
filter's grip with the right hand (spine, neck and right arm, eyes on the filter, 1.5 kg held
30 s) and turn the panel's latch with the left hand (spine, neck and left arm, eyes on it).
Design: the opening's centre height, lateral position, width and height, the bracket's height,
the pipe's lateral position and the filter's depth behind the panel. Constraints: the opening
at most 0.13 m^2 (a larger cut-out would need a stiffened panel), its sill at least 1.12 m up
(the pump's housing fills the bay below). Objectives: accessibility, visibility, RULA, fatigue.

The hand rises from beside the thigh and meets the panel below the opening's sill, and the pipe
can stand between the opening and the filter, so the greedy planner meets local minima. The
default co-operation policy gets it out of many of them; each case's breakdown names the
agents that acted and whether they helped (plain SOO would have stopped at the first).

Run: python -m studies.maintenance --seed 1 [--quick] [--n-jobs 2] [--out DIR]
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import trimesh

from ergo.sight import Surface
from kinematics.model import Population
from kinematics.planning import PlannerSettings
from kinematics.scene import Scene
from moo.space import DesignSpace, Variable
from moo.study import Study, Task

MESH_DIR = Path(__file__).resolve().parent / "meshes"
BRACKET_FILE = MESH_DIR / "bracket.stl"       # millimetres, as CAD exports usually are
PIPE_FILE = MESH_DIR / "pipe.obj"             # metres

PANEL_X = 0.45          # front face of the panel, ahead of the mid-hip [m]
PANEL_T = 0.02          # panel thickness [m]
PANEL_HALF_WIDTH = 0.60
PANEL_TOP = 1.90
BAY_DEPTH = 0.50        # panel front to the back wall [m]
WALL_Y = -0.36          # the bay's right wall (the person's right is -y)
FILTER_Y = -0.12        # the filter's axis, a little to the person's right [m]
FILTER_Z = 1.20
FILTER_R = 0.045        # canister radius and length [m]
FILTER_L = 0.14
# The hand reaches the filter and the latch with its fingertips (contacts, Scene.add_contact):
# each person's grip centre stands off the part by their own hand (kinematics.model.hand).
LATCH_DEPTH = 0.025     # the latch knob stands this far proud of the panel [m]
PIPE_R = 0.022
PIPE_GAP = 0.06         # the pipe's axis behind the panel's back face [m]
MAX_OPENING_AREA = 0.13  # a larger cut-out would need a stiffened panel [m^2]
PUMP_TOP = 1.02         # the pump in the bay's lower part [m]
MIN_SILL = 1.12         # the opening's lower edge stays above the pump's housing [m]


# --------------------------------------------------------------------------- the shipped meshes
def _box(lo, hi) -> trimesh.Trimesh:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return trimesh.creation.box(extents=hi - lo,
                                transform=trimesh.transformations.translation_matrix((lo + hi) / 2))


def bracket_mesh() -> trimesh.Trimesh:
    """An L-bracket in millimetres: a 120 x 190 x 6 shelf plate, a 120 x 6 x 80 wall plate and
    a gusset. Frame: the wall plate on y = 0 (the wall), the shelf along +y, its top at z = 0."""
    parts = [_box((0, 0, -6), (120, 190, 0)),          # shelf: x into the bay, y off the wall
             _box((0, 0, -80), (120, 6, 0)),           # wall plate
             _box((57, 6, -74), (63, 74, -6))]         # gusset
    return trimesh.util.concatenate(parts)


def _tube(points: np.ndarray, radius: float, sides: int = 10) -> trimesh.Trimesh:
    """A closed tube of ``radius`` [m] swept along a polyline (P, 3) [m], its rings carried
    along without twist, both ends capped."""
    P = np.asarray(points, float)
    tangents = np.gradient(P, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    u = np.cross(tangents[0], [0.0, 1.0, 0.0] if abs(tangents[0][1]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    phi = np.linspace(0, 2 * math.pi, sides, endpoint=False)
    rings = []
    for t in tangents:
        u = u - t * (u @ t)
        u /= np.linalg.norm(u)
        v = np.cross(t, u)
        rings.append(P[len(rings)] + radius * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v))
    V = np.vstack(rings + [P[:1], P[-1:]])
    faces = []
    for i in range(len(P) - 1):
        for k in range(sides):
            a, b = i * sides + k, i * sides + (k + 1) % sides
            faces += [(a, b, b + sides), (a, b + sides, a + sides)]
    c0, c1 = len(V) - 2, len(V) - 1
    last = (len(P) - 1) * sides
    for k in range(sides):
        faces += [(c0, (k + 1) % sides, k), (c1, last + k, last + (k + 1) % sides)]
    return trimesh.Trimesh(V, np.array(faces), process=False)


def pipe_mesh() -> trimesh.Trimesh:
    """A pipe in metres: up from the floor to 1.55 m, a 90 deg bend of radius 0.10 m, then
    0.30 m back into the bay (+x), with a flange at each joint. Frame: the vertical run's axis
    on x = y = 0, the floor at z = 0."""
    r_bend, top = 0.10, 1.55
    angles = np.linspace(0.0, math.pi / 2, 7)
    bend = np.column_stack([r_bend * (1 - np.cos(angles)), np.zeros(7), top + r_bend * np.sin(angles)])
    path = np.vstack([[0.0, 0.0, 0.0], [0.0, 0.0, top - 0.4], bend,
                      [r_bend + 0.30, 0.0, top + r_bend]])
    flange = trimesh.creation.cylinder(radius=PIPE_R + 0.018, height=0.02, sections=12)
    lower = flange.copy()
    lower.apply_translation([0.0, 0.0, top - 0.4])
    end = flange.copy()
    end.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [0, 1, 0]))
    end.apply_translation([r_bend + 0.12, 0.0, top + r_bend])
    return trimesh.util.concatenate([_tube(path, PIPE_R), lower, end])


def write_meshes(folder: Path = MESH_DIR, overwrite: bool = False) -> list[Path]:
    """Write the bracket (STL, mm) and the pipe (OBJ, m) into ``folder``, each unless it exists.

    The files ship with the study; this makes them again (``overwrite=True``) after a change
    of the geometry. Each file is written whole to a temporary name and then renamed, so a
    worker never reads half a file.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, make in ((BRACKET_FILE.name, bracket_mesh), (PIPE_FILE.name, pipe_mesh)):
        path = folder / name
        if overwrite or not path.exists():
            data = make().export(file_type=path.suffix[1:])
            tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
            tmp.write_bytes(data if isinstance(data, bytes) else data.encode())
            os.replace(tmp, path)
            written.append(path)
    return written


# --------------------------------------------------------------------------- the scene
def _pose(x=0.0, y=0.0, z=0.0, R=None) -> np.ndarray:
    M = np.eye(4)
    if R is not None:
        M[:3, :3] = R
    M[:3, 3] = (x, y, z)
    return M


def _slab(scene: Scene, name: str, x: tuple, y: tuple, z: tuple) -> None:
    """A box from x[0] to x[1], y[0] to y[1], z[0] to z[1] [m]; none where it would be empty
    (an opening at the panel's edge)."""
    lo, hi = np.array([x[0], y[0], z[0]]), np.array([x[1], y[1], z[1]])
    if np.all(hi - lo > 1e-6):
        scene.add_box(name, hi - lo, _pose(*(lo + hi) / 2))


def maintenance_bay(design: dict) -> Scene:
    """The bay of one design: the front panel around its opening, the walls, the pump, the
    filter, the latch, the pipe and the bracket (mesh files), and the targets ``filter`` and
    ``latch`` (where the grip centre goes), ``filter_face`` and ``latch_face`` (what the eyes
    look at)."""
    s = Scene("maintenance bay")
    yc, zc = design["opening_y"], design["opening_z"]
    w, h = design["opening_width"], design["opening_height"]
    y0, y1, z0, z1 = yc - w / 2, yc + w / 2, zc - h / 2, zc + h / 2
    front, back, rear = PANEL_X, PANEL_X + PANEL_T, PANEL_X + BAY_DEPTH
    W = PANEL_HALF_WIDTH
    panel = (front, back)
    _slab(s, "panel_left", panel, (y1, W), (0.0, PANEL_TOP))
    _slab(s, "panel_right", panel, (-W, y0), (0.0, PANEL_TOP))
    _slab(s, "panel_top", panel, (y0, y1), (z1, PANEL_TOP))
    _slab(s, "panel_bottom", panel, (y0, y1), (0.0, z0))
    _slab(s, "back_wall", (rear, rear + 0.02), (-W, W), (0.0, PANEL_TOP))
    _slab(s, "right_wall", (back, rear), (WALL_Y - 0.02, WALL_Y), (0.0, PANEL_TOP))
    _slab(s, "pump", (back + PIPE_GAP + 0.05, rear), (WALL_Y, W), (0.0, PUMP_TOP))

    face = back + design["filter_depth"]                        # the canister's front face
    axis_x = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # cylinder z -> world x
    s.add_cylinder("filter", FILTER_R, FILTER_L, _pose(face + FILTER_L / 2, FILTER_Y, FILTER_Z, axis_x))
    head = face + FILTER_L
    s.add_box("filter_head", (rear - head, 0.16, 0.14), _pose((head + rear) / 2, FILTER_Y, FILTER_Z + 0.02))
    # The panel's quarter-turn latch, on its front face beside the opening.
    latch = (front - LATCH_DEPTH / 2, min(y1 + 0.06, W - 0.03), zc)
    s.add_box("latch", (LATCH_DEPTH, 0.04, 0.04), _pose(*latch))

    if not (PIPE_FILE.exists() and BRACKET_FILE.exists()):
        write_meshes()
    s.add_mesh_file("pipe", PIPE_FILE, _pose(back + PIPE_GAP, design["pipe_y"], 0.0))
    # The bracket is bolted to the right wall, its shelf pointing into the bay (+y).
    s.add_mesh_file("bracket", BRACKET_FILE, _pose(back + 0.04, WALL_Y, design["bracket_z"]), scale=0.001)

    s.add_contact("filter", (face, FILTER_Y, FILTER_Z), (-1.0, 0.0, 0.0), touch="fingertip")
    s.add_target("filter_face", (face, FILTER_Y, FILTER_Z))           # what the eyes must see
    s.add_contact("latch", (front - LATCH_DEPTH, latch[1], latch[2]), (-1.0, 0.0, 0.0), touch="fingertip")
    s.add_target("latch_face", (front - LATCH_DEPTH, latch[1], latch[2]))
    return s


def opening_area(design: dict, evaluation) -> float:
    """The opening's size: feasible (<= 0) up to MAX_OPENING_AREA [m^2]."""
    return design["opening_width"] * design["opening_height"] - MAX_OPENING_AREA


def opening_sill(design: dict, evaluation) -> float:
    """The opening's lower edge: feasible (<= 0) from MIN_SILL up [m]."""
    return MIN_SILL - (design["opening_z"] - design["opening_height"] / 2)


STUDY = Study(
    name="maintenance",
    description="A filter in a bay: place the access opening, the pipe and the bracket",
    space=DesignSpace([
        Variable("opening_z", 1.15, 1.50, unit="m"),        # centre height above the floor
        Variable("opening_y", -0.30, 0.10, unit="m"),       # centre, left of the mid-hip (+y)
        Variable("opening_width", 0.25, 0.50, unit="m"),
        Variable("opening_height", 0.22, 0.45, unit="m"),
        Variable("bracket_z", 0.95, 1.65, unit="m"),        # top of the bracket's shelf
        Variable("pipe_y", -0.35, 0.25, unit="m"),
        Variable("filter_depth", 0.12, 0.28, unit="m"),     # panel back to the canister's face
    ]),
    build_scene=maintenance_bay,
    population=Population.ansur_percentiles(["F5", "F50", "M50", "M95"]),
    tasks=[
        # The eyes must see the canister's and the latch's surfaces (samples drawn by area).
        Task("reach_filter", effector="right_hand", target="filter", gaze="filter_face", sight=Surface("filter"),
             active=("spine", "neck", "right_arm"), load_kg=1.5, hold_s=30.0),
        Task("turn_latch", effector="left_hand", target="latch", gaze="latch_face", sight=Surface("latch"),
             active=("spine", "neck", "left_arm"), load_kg=0.0, hold_s=3.0),
    ],
    objectives=("accessibility", "visibility", "rula", "fatigue"),
    constraints=(opening_area, opening_sill),
    # 0.2-1 s a design on one core (8 plans). No wall-time budget: results do not depend on
    # the machine's speed.
    planner=PlannerSettings(step=0.05, eps=0.03, max_steps=300, max_interventions=15, max_seconds=None),
    pop_size=32,
    n_gen=16,
    quick=(4, 2),
)


if __name__ == "__main__":
    from moo.cli import study_main

    raise SystemExit(study_main(STUDY))
