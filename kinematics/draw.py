"""Pictures of the models, scenes and plans, as PNG.

:func:`draw_plan` is the one routine that draws a model at a posture with its trajectory, its
targets and its scene: planar robots in their plane (a 2-D axis), anything else in 3-D.
Built on it: :func:`plan_picture` (one plan), :func:`plan_state_picture` (the planner at a
local minimum, for an operator) and, in ``moo.report.plots``, the pictures of designs.
:func:`show` draws the mannequins (standing and seated) and the paper's RRR robots.

Figures are ``matplotlib.figure.Figure`` objects saved with ``savefig``: no pyplot, no global
state, and the matplotlib backend is left to the user.

Run ``python -m kinematics.draw --out DIR`` (or ``cedo show``).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from kinematics import draw_options
from kinematics.errors import InputError, fail
from kinematics.model import PAPER_LENGTHS, ArticulatedModel, Box, Capsule, PlanarRobot, Population, planar_robot
from kinematics.planning import PlannerState, PlanResult
from kinematics.scene import CollisionChecker, Scene

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

PART_COLOURS = {"head": "#c98c6b", "torso": "#4f7cac", "upper_arm": "#7fa7d1", "lower_arm": "#c98c6b",
                "thigh": "#3b5b7d", "shank": "#5f84a8"}
MODEL_COLOUR = "#4f7cac"      # a planar robot's links
TRACE_COLOUR = "crimson"      # the effector's trace
TARGET_COLOUR = "green"
GAZE_COLOUR = "purple"
SCENE_COLOUR = "#b0b0b0"


def _colour(part: str) -> str:
    for key, colour in PART_COLOURS.items():
        if part.endswith(key):
            return colour
    return "#888888"


def part_colour(part: str) -> str:
    """A body part's colour in every picture (``PART_COLOURS`` by the part's ending, else grey)."""
    return _colour(part)


def figure(width: float, height: float, dpi: float = 100) -> Figure:
    """A matplotlib Figure of ``width`` x ``height`` inches, made without pyplot."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=dpi)


def save(fig: Figure, path: str | Path, dpi: float) -> Path:
    """Write a figure as PNG (its folder made if missing); return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def is_planar(model: ArticulatedModel) -> bool:
    """Whether a model is drawn in its plane (a planar robot) rather than in 3-D."""
    return isinstance(model, PlanarRobot)


def plan_axes(fig: Figure, model: ArticulatedModel, *position: int) -> Axes:
    """A subplot of ``fig`` to draw ``model`` on: 2-D for a planar robot, 3-D otherwise.
    ``position`` as for ``Figure.add_subplot`` (default the whole figure)."""
    position = position or (1, 1, 1)
    if is_planar(model):
        return fig.add_subplot(*position)
    return fig.add_subplot(*position, projection="3d")


# --------------------------------------------------------------------------- the pieces
def _capsule_surfaces(p0: np.ndarray, p1: np.ndarray, r: float, n: int = 14):
    """Surface grids (X, Y, Z) of a capsule: a cylinder and two hemispheres."""
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    w = axis / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
    u = np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    phi = np.linspace(0, 2 * math.pi, n)
    ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v          # (n, 3)
    out = []
    t = np.array([0.0, length])
    cyl = p0 + t[None, :, None] * w + r * ring[:, None, :]               # (n, 2, 3)
    out.append(cyl)
    for centre, sign in ((p0, -1.0), (p1, 1.0)):
        theta = np.linspace(0, math.pi / 2, n // 2)
        cap = (centre + r * (np.cos(theta)[None, :, None] * ring[:, None, :]
                             + sign * np.sin(theta)[None, :, None] * w))
        out.append(cap)
    return [(s[..., 0], s[..., 1], s[..., 2]) for s in out]


def draw_model_3d(ax: Axes, model: ArticulatedModel, q: np.ndarray, *, alpha: float = 0.9,
                  effectors: bool = True) -> None:
    """Draw a model's shapes on a 3-D axis at posture q (n,) [rad]; its effectors marked."""
    T = model.fk(q)
    for shape in model.body.shapes:
        if isinstance(shape, Capsule):
            p0, p1 = (p[0] for p in shape.world_segment(T))
            for X, Y, Z in _capsule_surfaces(p0, p1, shape.radius):
                ax.plot_surface(X, Y, Z, color=_colour(shape.part), alpha=alpha, linewidth=0, shade=True)
        elif isinstance(shape, Box):
            pose = shape.world_pose(T)[0]
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            pts = (pose[:3, :3] @ (corners * shape.half_extents).T).T + pose[:3, 3]
            ax.scatter(*pts.T, s=2, color=_colour(shape.part))
    if effectors:
        for eff in model.effectors.values():
            p = eff.position(T)[0]
            ax.scatter(*p, s=18, color=TRACE_COLOUR, depthshade=False)
            if eff.direction is not None:
                d = eff.world_direction(T)[0] * 0.35
                ax.plot(*np.stack([p, p + d]).T, color=TRACE_COLOUR, lw=1)


def draw_planar(ax: Axes, model: ArticulatedModel, q: np.ndarray, *, colour: str = MODEL_COLOUR,
                alpha: float = 1.0, label: str | None = None) -> None:
    """Draw a planar model (boxes in x-y) on a 2-D axis at posture q (n,) [rad]."""
    from matplotlib.patches import Polygon

    T = model.fk(q)
    for k, shape in enumerate(model.body.shapes):
        pose = shape.world_pose(T)[0]
        hx, hy = shape.half_extents[:2]
        corners = np.array([[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0]])
        pts = (pose[:3, :3] @ corners.T).T + pose[:3, 3]
        ax.add_patch(Polygon(pts[:, :2], closed=True, facecolor=colour, edgecolor="black", lw=0.6,
                             alpha=alpha, label=label if k == 0 else None))
    joints = T[0, 1:, :2, 3]
    ax.plot(joints[:, 0], joints[:, 1], "o", color="black", ms=3)
    tip = model.effector("tip").position(T)[0]
    ax.plot(*tip[:2], "o", color=TRACE_COLOUR, ms=4)


def draw_scene_2d(ax: Axes, scene: Scene, *, colour: str = SCENE_COLOUR) -> None:
    """Fill the x-y footprint of every obstacle of a scene (the plane of the planar robots)."""
    from matplotlib.collections import PolyCollection

    for _, mesh in scene.meshes():
        tris = mesh.vertices[mesh.faces][:, :, :2]
        ax.add_collection(PolyCollection(tris, facecolor=colour, edgecolor=colour, lw=0.3))
    for _, target in scene.targets.items():
        ax.plot(*target.position[:2], "x", color=TARGET_COLOUR, ms=8)
    ax.autoscale_view()


def draw_scene_3d(ax: Axes, scene: Scene, *, colour: str = SCENE_COLOUR, alpha: float = 0.35) -> None:
    """Draw every obstacle of a scene as a translucent surface, and its targets."""
    for _, mesh in scene.meshes():
        ax.plot_trisurf(mesh.vertices[:, 0], mesh.vertices[:, 1], mesh.vertices[:, 2],
                        triangles=mesh.faces, color=colour, alpha=alpha, linewidth=0)
    for _, target in scene.targets.items():
        ax.scatter(*target.position, color=TARGET_COLOUR, marker="x", s=40)


# --------------------------------------------------------------------------- a model and its plan
def draw_plan(ax: Axes, model: ArticulatedModel, q: np.ndarray, *, scene: Scene | None = None,
              ghosts: Sequence[tuple[np.ndarray, float]] = (), colour: str = MODEL_COLOUR, alpha: float = 1.0,
              effectors: bool = True, trace: np.ndarray | None = None, trace_colour: str = TRACE_COLOUR,
              trace_width: float = 1.2, trace_label: str | None = None, ends: bool = False,
              interventions: Sequence[Any] = (), targets: np.ndarray | None = None,
              gaze: np.ndarray | None = None) -> None:
    """Draw a model at a posture with its trajectory, its targets and its scene.

    A planar robot is drawn in its plane on a 2-D axis, any other model in 3-D on a 3-D axis
    (:func:`plan_axes` makes the right one).

    Parameters
    ----------
    ax : the matplotlib axis
    model : ArticulatedModel
    q : (n,) the posture to draw [rad]
    scene : drawn first (obstacles and named targets), if given
    ghosts : earlier postures ((n,) [rad], alpha) drawn before q, usually fainter
    colour : a planar robot's links (mannequins have a colour per body part); alpha : of q
    effectors : mark a 3-D model's effectors at q
    trace : (M, 3) the effector's positions along the trajectory [m]
    trace_colour, trace_width, trace_label : how the trace is drawn and named in a legend
    ends : mark the trace's start (open circle) and end (filled circle)
    interventions : ``InterventionEvent`` (``.step``, ``.helped``, ``.agent``) starred on the
        trace where they fired: gold when they helped, grey when not
    targets : (K, 3) or (3,) points to reach [m], marked with a green cross
    gaze : (3,) the point the eyes must see [m], or None
    """
    planar = is_planar(model)
    if scene is not None:
        (draw_scene_2d if planar else draw_scene_3d)(ax, scene)
    for g, a in ghosts:
        if planar:
            draw_planar(ax, model, g, colour=colour, alpha=a)
        else:
            draw_model_3d(ax, model, g, alpha=a, effectors=False)
    if planar:
        draw_planar(ax, model, q, colour=colour, alpha=alpha)
    else:
        draw_model_3d(ax, model, q, alpha=alpha, effectors=effectors)
    if trace is not None:
        trace = np.asarray(trace, dtype=float)
        dims = 2 if planar else 3
        ax.plot(*trace[:, :dims].T, "-", color=trace_colour, lw=trace_width, zorder=4 if planar else 10,
                label=trace_label)
        if ends and planar:
            ax.plot(*trace[0, :2], "o", mfc="white", mec=trace_colour, ms=5, zorder=5)
            ax.plot(*trace[-1, :2], "o", color=trace_colour, mec="black", ms=6, zorder=5)
        elif ends:
            ax.scatter(*trace[0], s=22, facecolor="white", edgecolor=trace_colour, depthshade=False)
            ax.scatter(*trace[-1], s=30, color=trace_colour, edgecolor="black", depthshade=False)
        for e in interventions:
            p = trace[min(e.step, len(trace) - 1)]
            style = dict(marker="*", mfc="gold" if e.helped else "lightgrey", mec=trace_colour, mew=1.0,
                         ls="none", zorder=6, label=f"{e.agent}{'' if e.helped else ' (no help)'}")
            ax.plot(*p[:dims], ms=10, **style)
    if targets is not None:
        P = np.atleast_2d(np.asarray(targets, dtype=float))
        if planar:
            ax.plot(P[:, 0], P[:, 1], "X", ms=11, color=TARGET_COLOUR, mec="black", zorder=7, ls="none",
                    label="target")
        else:
            ax.scatter(*P.T, marker="X", s=70, color=TARGET_COLOUR, edgecolor="black", depthshade=False,
                       label="target")
    if gaze is not None:
        g = np.asarray(gaze, dtype=float)
        if planar:
            ax.plot(*g[:2], "o", color=GAZE_COLOUR, ms=6, ls="none", label="gaze target")
        else:
            ax.scatter(*g, color=GAZE_COLOUR, marker="o", s=30, label="gaze target")


def _fading(path: np.ndarray, every: int | None = None) -> list[tuple[np.ndarray, float]]:
    """Postures of a path at intervals, darker later (0.15 .. 1), the last one excluded."""
    if every is None:
        every = max(1, len(path) // 8)
    shown = list(range(0, len(path), every))
    if shown[-1] != len(path) - 1:
        shown.append(len(path) - 1)
    return [(path[k], 0.15 + 0.85 * rank / max(1, len(shown) - 1)) for rank, k in enumerate(shown)][:-1]


def _legend(ax: Axes, loc: str) -> None:
    """A legend with one entry per label (the interventions of one agent share theirs)."""
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    ax.legend(unique.values(), unique.keys(), fontsize=7, loc=loc)


def _finish_3d(ax: Axes) -> None:
    ax.set_box_aspect([hi - lo for lo, hi in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def plan_picture(model: ArticulatedModel, result: PlanResult, path: str | Path, *, scene: Scene | None = None,
                 target: np.ndarray | None = None, gaze: np.ndarray | None = None, effector: str = "tip",
                 title: str = "", size: tuple[float, float] | None = None,
                 limits: tuple[tuple[float, float], tuple[float, float]] | None = None, dpi: float = 100) -> Path:
    """A PNG of one plan: a planar robot in its plane at intervals along the path (darker
    later), anything else in 3-D at its final posture; the effector's trace, the interventions,
    the target and the scene.

    Parameters
    ----------
    model : ArticulatedModel; result : its PlanResult; path : the PNG file
    scene : the scene it planned in; target, gaze : (3,) points [m] or None
    effector : the traced effector, for the legend
    title : the axis title; size : the figure's (width, height) [in]
    limits : ((x_lo, x_hi), (y_lo, y_hi)) of a planar picture [m]; default: the data's
    """
    planar = is_planar(model)
    fig = figure(*(size or ((6, 6) if planar else (7, 7))))
    ax = plan_axes(fig, model)
    q = result.path[-1]
    if planar:
        draw_plan(ax, model, q, scene=scene, ghosts=_fading(result.path), trace=result.effector_path,
                  trace_label=f"{effector} trace", interventions=result.interventions, targets=target, gaze=gaze)
        _legend(ax, "lower left")
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        if limits is not None:
            ax.set_xlim(*limits[0])
            ax.set_ylim(*limits[1])
    else:
        draw_plan(ax, model, q, scene=scene, alpha=0.7, trace=result.effector_path,
                  trace_label=f"{effector} trace", interventions=result.interventions, targets=target, gaze=gaze)
        _finish_3d(ax)
        _legend(ax, "upper left")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return save(fig, path, dpi)


def plan_state_picture(state: PlannerState, folder: str | Path) -> Path:
    """A PNG of the planner at a local minimum: the model at ``state.q``, the trace of the first
    term's effector along ``state.path``, the targets of ``state.terms`` and the scene of
    ``state.checker`` (a CollisionChecker's); ``folder/local_minimum_step{step:05d}.png``."""
    folder = Path(folder)
    model = state.model
    T = model.tree.fk(state.path)
    trace = model.effector(state.terms[0].effector).position(T)
    targets = np.array([t.target for t in state.terms])
    planar = is_planar(model)
    fig = figure(*((5, 5) if planar else (6, 6)))
    ax = plan_axes(fig, model)
    scene = state.checker.scene if isinstance(state.checker, CollisionChecker) else None
    draw_plan(ax, model, state.q, scene=scene, alpha=1.0 if planar else 0.6,
              trace=trace, trace_width=1.0, targets=targets)
    if planar:
        ax.set_aspect("equal")
    ax.set_title(f"step {state.step}, D = {state.distance:.3f}")
    return save(fig, folder / f"local_minimum_step{state.step:05d}.png", dpi=90)


# --------------------------------------------------------------------------- the models
def _frame_person(ax: Axes, stature: float, posture: str) -> None:
    """Axis limits on one scale around a person of ``stature`` [m] standing at the origin."""
    half = 0.32 * stature
    x_lo, x_hi = (-half, half) if posture == "standing" else (-0.6 * half, 1.4 * half)
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(-half, half)
    ax.set_zlim(0, 1.02 * stature)
    ax.set_box_aspect((x_hi - x_lo, 2 * half, 1.02 * stature))


def render_population(population: Population, path: Path) -> Path:
    """One picture of each member standing and seated, in its rest posture."""
    members = list(population)
    fig = figure(2.6 * len(members), 8.0)
    for row, posture in enumerate(("standing", "seated")):
        for col, person in enumerate(members):
            m = person.with_posture(posture)
            ax = fig.add_subplot(2, len(members), row * len(members) + col + 1, projection="3d")
            draw_model_3d(ax, m, m.q_home)
            _frame_person(ax, person.anthropometry.stature_m, posture)
            ax.view_init(elev=12, azim=-60)
            a = person.anthropometry
            ax.set_title(f"{person.label} {posture}\n{a.stature_m * 1000:.0f} mm, {a.mass_kg:.1f} kg",
                         fontsize=9)
            ax.set_xlabel("x [m]", fontsize=7)
            ax.set_ylabel("y [m]", fontsize=7)
            ax.set_zlabel("z [m]", fontsize=7)
            ax.tick_params(labelsize=6)
    fig.suptitle("cedo mannequins: 28 DOF, 10 body parts (ANSUR II percentiles)", fontsize=11)
    fig.tight_layout()
    return save(fig, path, dpi=110)


def render_rrr(path: Path) -> Path:
    """The paper's three RRR robots, each drawn at a few postures."""
    from matplotlib.patches import Circle

    fig = figure(12, 4.2)
    axes = fig.subplots(1, 3)
    postures = np.radians([[30, 40, 30], [60, -30, -45], [100, -60, -20]])
    for ax, lengths in zip(axes, PAPER_LENGTHS, strict=True):
        robot = planar_robot(lengths)
        for q, shade in zip(postures, (1.0, 0.6, 0.35), strict=True):
            draw_planar(ax, robot, q, alpha=shade)
        reach = sum(lengths)
        ax.add_patch(Circle((0, 0), reach, fill=False, ls="--", color="grey", lw=0.8))
        ax.set_xlim(-reach * 1.1, reach * 1.1)
        ax.set_ylim(-reach * 0.3, reach * 1.1)
        ax.set_aspect("equal")
        ax.set_title(f"{robot.label} cm", fontsize=10)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    fig.suptitle("The paper's planar RRR robots (dashed: reach envelope)", fontsize=11)
    fig.tight_layout()
    return save(fig, path, dpi=110)


def show(out: str | Path, codes: Sequence[str] = ("F5", "F50", "M50", "M95")) -> list[Path]:
    """Write ``mannequins.png`` and ``rrr.png`` into ``out``; return their paths."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise fail("out", str(out), "expected a directory (it exists and is a file)")
    population = Population.ansur_percentiles(list(codes))
    out.mkdir(parents=True, exist_ok=True)
    return [render_population(population, out / "mannequins.png"), render_rrr(out / "rrr.png")]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``cedo show`` / ``python -m kinematics.draw`` (``kinematics.draw_options``)."""
    draw_options.add_arguments(parser)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m kinematics.draw``: write the pictures of :func:`show`; 2 on bad input."""
    parser = argparse.ArgumentParser(prog="python -m kinematics.draw", description=__doc__.splitlines()[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        for path in show(args.out, args.mannequin):
            print(path)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
