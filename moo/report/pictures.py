"""Pictures of designs: ``design_<label>.png``, one design re-planned and drawn, one person per panel.

:func:`plot_design` re-plans a design (``moo.study.plan_design``, the study seed: the run's own
trajectories) and draws each (person, task) case in a panel of its own, so that no two people
overlap: a planar robot in its plane (postures along the way, the tip trace, the interventions),
a mannequin twice, in 3-D and from the side (orthographic, looking along +y), with its final
posture, its hand trace and the target. Each panel's title is short and wrapped to its width;
the figure's title names the design by its number (the archive's id) and gives its values
rounded to what a designer can build (``moo.report.display``). At most :data:`MAX_CASES` cases are
drawn, the ones that did not reach first; the title says how many are left out.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ergo.evaluate import Case
from kinematics import draw
from kinematics.errors import fail
from kinematics.scene import Scene

from ..search.results import StudyResult
from ..study import Study, plan_design
from .display import design_text, objectives_text
from .style import COLOURS, DPI, design_label, save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes

MAX_CASES = 8           # panels (people x tasks) in one picture
TITLE_WIDTH = 48        # characters per line of a panel's title
SIDE = (0.0, -90.0)     # (elevation, azimuth) of the side view: looking along +y at the x-z plane
VIEW = (18.0, -60.0)    # of the 3-D view


def _archived(result: StudyResult, index: int) -> dict:
    cases = result.breakdowns[index] if index < len(result.breakdowns) else []
    return {(c.get("label"), c.get("task")): c for c in cases or []}


def case_title(case: Case, archived: dict) -> str:
    """"F5 / type: reached, 41 steps" (with how far short, the interventions, and a word when
    the re-plan differs from the archive), wrapped to :data:`TITLE_WIDTH`."""
    r = case.result
    text = f"{case.label} / {case.task}: {r.status.value.replace('_', ' ')}, {r.n_steps} steps"
    if not r.reached:
        text += f", {r.distance:.3f} m short"
    if r.interventions:
        text += f", {len(r.interventions)} interventions ({sum(e.helped for e in r.interventions)} helped)"
    stored = archived.get((case.label, case.task))
    if stored is not None and (stored.get("status"), stored.get("n_steps")) != (r.status.value, r.n_steps):
        text += f" [archive: {stored.get('status')}, {stored.get('n_steps')} steps]"
    return textwrap.fill(text, TITLE_WIDTH)


def _frames(n: int, count: int) -> list:
    if n <= 1:
        return [0]
    return sorted(set(np.round(np.linspace(0, n - 1, count)).astype(int).tolist()))


def _draw_planar(ax: Axes, result: StudyResult, scene: Scene, case, colour: str) -> None:
    path = case.result.path
    frames = _frames(len(path), 4)
    draw.draw_plan(ax, case.model, path[-1], scene=scene,
                   ghosts=[(path[f], 0.08 + 0.12 * rank) for rank, f in enumerate(frames[:-1])],
                   colour=colour, alpha=0.85, trace=case.result.effector_path, trace_colour=colour,
                   trace_width=1.6, ends=True, interventions=case.result.interventions, targets=case.target)
    eye = result.study.evaluation.rrr_eye
    if eye is not None:
        ax.plot(eye[0], eye[1], marker="$\u25c9$", ms=13, color="#333333", ls="none", zorder=7)
        ax.plot([eye[0], case.target[0]], [eye[1], case.target[1]], ":", color="#333333", lw=1)
    ax.autoscale_view()
    ax.margins(0.05)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]", fontsize=7)
    ax.set_ylabel("y [m]", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.grid(alpha=0.25)


def _limits(scene: Scene, case) -> tuple[np.ndarray, np.ndarray]:
    """The box a mannequin's panel shows: the person, the trace, the targets, and the scene up
    to a metre beyond them."""
    model, path = case.model, case.result.path
    points = [model.fk(path[-1])[0, :, :3, 3], case.result.effector_path, case.target[None, :]]
    if case.gaze_target is not None:
        points.append(case.gaze_target[None, :])
    P = np.vstack([p for p in points if len(p)])
    lo, hi = P.min(axis=0) - 0.15, P.max(axis=0) + 0.15
    meshes = [mesh.vertices for _, mesh in scene.meshes()]
    if meshes:
        V = np.vstack(meshes)
        lo = np.maximum(np.minimum(lo, V.min(axis=0)), lo - 1.0)
        hi = np.minimum(np.maximum(hi, V.max(axis=0)), hi + 1.0)
    lo[2] = min(lo[2], 0.0)
    return lo, hi


def _draw_3d(ax: Axes, scene: Scene, case, colour: str, view: tuple[float, float], side: bool) -> None:
    from matplotlib.ticker import MaxNLocator

    draw.draw_plan(ax, case.model, case.result.path[-1], scene=scene, alpha=0.85, effectors=False,
                   trace=case.result.effector_path, trace_colour=colour, trace_width=2.2, ends=True,
                   targets=case.target, gaze=case.gaze_target)
    lo, hi = _limits(scene, case)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))
    ax.view_init(elev=view[0], azim=view[1])
    if side:
        ax.set_proj_type("ortho")
    for name, axis in (("x", ax.xaxis), ("y", ax.yaxis), ("z", ax.zaxis)):
        axis.set_major_locator(MaxNLocator(4))
        if not (side and name == "y"):
            axis.set_label_text(f"{name} [m]", fontsize=7)
    ax.tick_params(labelsize=6)


def _shown(cases: list) -> list:
    """At most MAX_CASES cases, those that did not reach first, in the study's order."""
    order = sorted(range(len(cases)), key=lambda k: (cases[k].result.reached, k))[:MAX_CASES]
    return [cases[k] for k in sorted(order)]


def plot_design(result: StudyResult, index: int, path: str | Path, *, labels: Sequence[str] = (),
                members: Sequence[str] | None = None, tasks: Sequence[str] | None = None) -> Path:
    """One design (row ``index`` of ``result.X``) re-planned and drawn, one person per panel
    (module docstring). ``members`` / ``tasks`` restrict the cases drawn (labels / names)."""
    study = result.study
    if not isinstance(study, Study):
        raise fail("study", study.name, "re-planning a design's picture needs the study's code: give the Study "
                                        "(cedo report --study FILE_OR_NAME)")
    index = int(index)
    if not 0 <= index < len(result.X):
        raise fail("design index", index, f"expected 0 .. {len(result.X) - 1}")
    scene, cases = plan_design(study, result.X[index], result.seed, members=members, tasks=tasks)
    archived = _archived(result, index)
    shown = _shown(cases)
    planar = all(draw.is_planar(c.model) for c in shown)
    cols = 2 if planar and len(shown) > 1 else (1 if planar else 2)
    rows = -(-len(shown) // cols) if planar else len(shown)
    width = 10.5
    fig = draw.figure(width, (4.2 if planar else 3.6) * rows + 1.3, DPI)
    colours = {label: COLOURS[k % len(COLOURS)] for k, label in enumerate(dict.fromkeys(c.label for c in cases))}
    for k, case in enumerate(shown):
        colour = colours[case.label]
        title = case_title(case, archived)
        if draw.is_planar(case.model):
            ax = draw.plan_axes(fig, case.model, rows, cols, k + 1)
            _draw_planar(ax, result, scene, case, colour)
            ax.set_title(title, fontsize=8)
            continue
        for j, (view, side) in enumerate(((VIEW, False), (SIDE, True))):
            ax = fig.add_subplot(rows, 2, 2 * k + j + 1, projection="3d")
            _draw_3d(ax, scene, case, colour, view, side)
            ax.set_title(title if not side else "from the side", fontsize=8)
    head = f"{study.name}: design #{result.number(index)}"
    if labels:
        head += " \u2014 " + ", ".join(design_label(n) for n in labels)
    wrap = int(width * 13)
    text = "\n".join([head, textwrap.fill(design_text(study.space, result.designs[index]), wrap),
                      textwrap.fill(objectives_text(study.objectives, result.F[index]), wrap)])
    if len(shown) < len(cases):
        text += f"\n{len(shown)} of {len(cases)} (person, task) cases drawn, those that did not reach first"
    differ = [c for c in cases if (c.label, c.task) in archived and
              (archived[(c.label, c.task)].get("status"), archived[(c.label, c.task)].get("n_steps"))
              != (c.result.status.value, c.result.n_steps)]
    if differ:
        text += (f"\nre-planned: {len(differ)} of {len(cases)} plans differ from the archived evaluation "
                 "(has the code changed since the run?)")
    fig.suptitle(text, fontsize=9, color="black")
    top = 1 - (0.25 + 0.17 * text.count("\n")) / fig.get_figheight()
    fig.tight_layout(rect=(0, 0, 1, top))
    return save_figure(fig, path)
