"""The breakdown of one design per (person, task) on the report's page: who did not reach and
why, RULA and the body part that drove it, the joint that fatigued most, whether the target was
seen, which interventions fired. Every value from a results folder is HTML-escaped (``esc``)."""

from __future__ import annotations

import math
from collections import Counter

from ergo.rula import ACTION_LEVEL_TEXT
from kinematics.planning.contracts import BUDGETS as BUDGET_FIELDS

from .page import esc, table

STATUS_TEXT = {
    "reached": "reached",
    "out_of_reach": "the target is outside the reach envelope",
    "invalid_start": "the person does not fit: no move of the upper body's joints frees the start posture",
    "budget_spent": "the planner's budget ran out",
    "no_path": "no path found, though the target is within reach",
    "aborted": "aborted by the operator",
}


def _interventions_text(events) -> str:
    if not events:
        return "none"
    counts, helped = Counter(), Counter()
    for e in events:
        counts[e.get("agent", "?")] += 1
        helped[e.get("agent", "?")] += bool(e.get("helped"))
    parts = [f"{agent} \u00d7{n} ({helped[agent]} helped)" for agent, n in counts.items()]
    return f"{len(events)}: " + ", ".join(parts)


def _pair(pair) -> str | None:
    """A (body part, obstacle) pair as words, None when there is none (or it is malformed)."""
    if not isinstance(pair, (list, tuple)) or len(pair) != 2:
        return None
    return f"{pair[0]} against {pair[1]}"


def _finite(v: object) -> bool:
    """Whether a value read from a received breakdown is a finite number (not a bool)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _start_text(c: dict) -> str:
    """'; start moved ...' when the requested start collided and was moved, else ''."""
    deg = c.get("start_moved_deg")
    if not _finite(deg):
        return ""
    text = f"; start moved {deg:.0f}\u00b0"
    if c.get("start_moved_joint"):
        text += f" (most: {c['start_moved_joint']})"
    pair = _pair(c.get("start_collision"))
    return text + (f" out of a collision, {pair}" if pair else " out of a collision")


HELD_TEXT = {"no better posture": "no more comfortable posture verified",
             "way blocked": "no way to a more comfortable one found"}


def _held_text(c: dict) -> str:
    """'; held posture predicted (discomfort a -> b)' or why the planner's end was scored, from
    the breakdown's held fields (checked: a received folder may hold anything); '' without them."""
    why, after, before = c.get("held_posture"), c.get("discomfort"), c.get("planner_discomfort")
    numbers = _finite(after) and _finite(before)
    if why == "predicted" and c.get("planner_reached") is False and _finite(after):
        return f"; the planner stopped short, reached by the way to the predicted held posture (discomfort {after:.3g})"
    if why == "predicted" and numbers:
        return f"; held posture predicted (discomfort {before:.3g} \u2192 {after:.3g})"
    if why == "predicted" and c.get("planner_reached") is True and _finite(after):
        return (f"; the planner reached the approach to the contact, the held posture lays the palm on it "
                f"(discomfort {after:.3g})")
    if why in HELD_TEXT:
        return f"; scored where the planner stopped: {HELD_TEXT[why]}"
    return ""


def _blocked_text(c: dict) -> str:
    """'; ... against ...' naming the pair of an invalid_start or a no_path, else ''."""
    pair = _pair(c.get("blocked_by"))
    if pair is None:
        return ""
    return f"; it collides: {pair}" if c.get("status") == "invalid_start" else f"; blocked by {pair}"


def _reach_cell(c: dict) -> tuple[str, str]:
    status = c.get("status", "?")
    steps = c.get("n_steps")
    if c.get("reached"):
        text = "\u2714 reached" + (f" in {steps} steps" if steps is not None else "")
        n = c.get("n_solutions")
        if n is not None and n != 1:      # several attempts per case (K > 1) found more ways in
            text += f"; {n} distinct solutions"
        if _finite(c.get("clearance_m")):
            text += f"; clearance {c['clearance_m']:.3f} m"
        return "good", esc(text + _start_text(c) + _held_text(c))
    why = STATUS_TEXT.get(status, status)
    if c.get("budget"):
        why += f" ({c['budget']})"
    text = f"\u2718 not reached: {why}" + _blocked_text(c) + _start_text(c)
    short = _short(c)
    if short is not None:
        text += f"; {short:.3f} m short where the plan ended"
    margin = c.get("reach_margin")
    if _finite(margin):
        text += (f"; target beyond the reach envelope by {-margin:.3f} m" if margin < 0
                 else f"; target within the reach envelope (margin {margin:.3f} m)")
    return "bad", esc(text)


def _rula_cell(c: dict) -> tuple[str, str]:
    score = c.get("rula")
    if score is None:
        return "", "\u2014"
    level = c.get("rula_action_level")
    text = f"{score}"
    if c.get("rula_worst") is not None and c["rula_worst"] != score:
        text += f" (worst frame {c['rula_worst']})"
    if level is not None:
        text += f"; action level {level}: {ACTION_LEVEL_TEXT.get(level, '')}"
    driver = c.get("rula_driver")
    if driver:
        text += f"; driven by the {driver.replace('_', ' ')}"
        if c.get("rula_arm"):
            text += f" ({c['rula_arm']} side)"
    if c.get("rula_load_driven"):
        text += "; the load, more than the posture, is the first thing to change"
    cls = "bad" if (level or 0) >= 3 else ("warn" if (level or 0) == 2 else "good")
    return cls, esc(text)


def _fatigue_cell(c: dict) -> tuple[str, str]:
    value = c.get("fatigue")
    if value is None:
        return "", "\u2014"
    text = f"{value:.3f}"
    if c.get("fatigue_joint"):
        text += f"; most fatigued joint: {c['fatigue_joint']}"
    exhausted = c.get("exhausted") or []
    if exhausted:
        text += "; endurance exceeded: " + ", ".join(map(str, exhausted))
    return ("bad" if exhausted else ""), esc(text)


def _visible_cell(c: dict) -> tuple[str, str]:
    visible = c.get("visible")
    if visible is None:
        return "", "\u2014 (nothing to see)"
    angle, fraction = c.get("gaze_angle_deg"), c.get("visible_fraction")
    graded, held, motion = c.get("visibility"), c.get("visibility_held"), c.get("visibility_motion")
    detail = []
    if held is not None and motion is not None:      # graded (archives before it have only seen / not seen)
        detail.append(f"{100 * held:.0f}% seen when held, {100 * motion:.0f}% along the motion")
    if angle is not None:
        detail.append(f"{angle:.1f}\u00b0 off the line of sight")
    if fraction is not None:
        detail.append(f"something seen in {100 * fraction:.0f}% of the frames")
    head = "\u2714 seen" if visible else "\u2718 not seen"
    if graded is not None:
        head = f"{100 * graded:.0f}% seen" if visible else "\u2718 not seen"
    text = head + (f" ({'; '.join(detail)})" if detail else "")
    return ("good" if visible and (graded is None or graded >= 0.5) else "warn"), esc(text)


def _breakdown_summary(cases: list) -> str:
    """A few lines a designer reads first: who failed, who could not see, worst RULA, fatigue."""
    items = []
    reached = [c for c in cases if c.get("reached")]
    items.append(f"{len(reached)} of {len(cases)} (mannequin, task) cases reached their target.")
    every: dict = {}
    for c in cases:
        every[c.get("label")] = every.get(c.get("label"), True) and bool(c.get("reached"))
    ns = [c["n_solutions"] if c.get("n_solutions") is not None else int(bool(c.get("reached"))) for c in cases]
    items.append(f"People who reach every task of theirs: {sum(every.values())} of {len(every)} "
                 f"({sum(every.values()) / len(every):.0%}); mean N (distinct solutions) over the cases: "
                 f"{sum(ns) / len(ns):.2f}.")
    for c in cases:
        if not c.get("reached"):
            short = _short(c)
            items.append(f"{c.get('label')} / {c.get('task')} did not reach: "
                         f"{STATUS_TEXT.get(c.get('status'), c.get('status'))}"
                         + (f" ({c['budget']})" if c.get("budget") else "") + _blocked_text(c)
                         + (f", {short:.3f} m short." if short is not None else "."))
    moved = [c for c in cases if _start_text(c)]
    if moved:
        items.append("Starts moved out of a collision with the layout: "
                     + ", ".join(f"{c.get('label')} / {c.get('task')}" for c in moved) + ".")
    unseen = [c for c in cases if c.get("visible") is False]
    if unseen:
        items.append("Target not seen by: " + ", ".join(f"{c.get('label')} / {c.get('task')}" for c in unseen) + ".")
    scored = [c for c in cases if c.get("rula") is not None]
    if scored:
        worst = max(scored, key=lambda c: c["rula"])
        items.append(f"Highest RULA: {worst['rula']} ({worst.get('label')} / {worst.get('task')}), driven by the "
                     f"{str(worst.get('rula_driver', '?')).replace('_', ' ')}.")
    tired = [c for c in cases if c.get("fatigue") is not None]
    if tired:
        worst = max(tired, key=lambda c: c["fatigue"])
        items.append(f"Most fatigued: {worst.get('label')} / {worst.get('task')}, {worst.get('fatigue_joint')} "
                     f"(fatigue index {worst['fatigue']:.3f}).")
    return '<ul class="why">' + "".join(f"<li>{esc(i)}</li>" for i in items) + "</ul>"


def _short(c: dict) -> float | None:
    """How far the effector ended from the target [m] (older archives: D at the end)."""
    short = c.get("short_m", c.get("distance"))
    return float(short) if _finite(short) else None


def budget_warning(cases: list) -> str:
    """A warning when more than a third of a design's cases ran out of a planner budget, naming
    the PlannerSettings fields to raise; "" otherwise."""
    spent = Counter(c.get("budget") or "a budget" for c in cases if c.get("status") == "budget_spent")
    n = sum(spent.values())
    if not cases or 3 * n <= len(cases):
        return ""
    which = ", ".join(f"{name} ({k})" for name, k in spent.most_common())
    fields = " and ".join(f"PlannerSettings.{name}" for name in spent if name in BUDGET_FIELDS)
    return (f'<p class="warning">\u26a0 {n} of {len(cases)} cases ran out of a planner budget: {esc(which)}. '
            f"Raise {esc(fields or 'the planner budgets')} (the study's planner settings; None scales a budget "
            "with the task) before reading their accessibility.</p>")


def breakdown_html(cases: list) -> str:
    """The breakdown of one design per (mannequin, task), as an HTML fragment."""
    if not cases:
        return '<p class="note">No breakdown stored for this design (a run without a results folder keeps none).</p>'
    rows, classes = [], []
    for c in cases:
        cells = [esc(c.get("label", "?")), esc(c.get("task", "?"))]
        for fn in (_reach_cell, _rula_cell, _fatigue_cell, _visible_cell):
            cls, text = fn(c)
            cells.append(f'<td class="{cls}">{text}</td>')
        cells.append(esc(_interventions_text(c.get("interventions") or [])))
        rows.append(cells)
        classes.append("")
    cases_table = table(["who", "task", "reach", "RULA (final posture)", "fatigue (index 0-1)", "target seen",
                          "interventions"], rows, row_classes=classes)
    return budget_warning(cases) + _breakdown_summary(cases) + cases_table


