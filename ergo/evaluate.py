"""From a design's plans to its objectives, and the breakdown a designer reads.

Each (mannequin, task) plan is a :class:`Case`. :func:`score_case` reads its trajectory as an
ergonomist would: RULA of the final (held) posture and of the worst frame, the body part that
drove the final score, the fatigue of each joint after the motion and the hold, how much of
the object to see is seen (along the motion and in the held posture), the reach margin and the
plan's status and interventions.
:func:`evaluate` aggregates the cases into the objectives of :data:`ergo.objectives.OBJECTIVES`
(their sense, range, unit and wording are there), in their natural sense:

* accessibility: the sum over the cases of N, the number of distinct successful trajectories
  among the case's ``EvaluationSettings.accessibility_attempts`` plans (``ergo.solutions``);
  with one attempt (the default), the number of cases whose plan reached its target;
* accommodation: the share of people accommodated, a person (a case label) being accommodated
  when every one of their tasks reached (the ergonomist's "does it fit 90 % of our users?");
* visibility: the mean, over the reached cases with something to see, of each case's graded
  visibility (:func:`case_visibility`): the weighted share of the object's surface the eyes see
  (``ergo.visibility.object_visibility``), over the task's time: the motion's frames and the
  held posture, each second counting alike;
* rula: the RULA grand score of the final posture, averaged over the cases that reached (or
  the worst of them);
* fatigue: the fatigue index 1 - min residual capacity, averaged over the cases that reached
  (or the worst of them).

Posture, fatigue and sight mean something only where the task was done: an unreached case
ends in whatever posture the planner gave up in, after a way that depends on its seed, so it is
scored and shown in its breakdown but left out of the design's visibility, RULA and fatigue. A
design where no case reached has no posture to score: its visibility, RULA and fatigue are the
worst ends of their natural ranges (:data:`UNREACHED`: visibility 0, RULA 7, fatigue 1, as
``ergo.objectives`` gives them), the values a failed design gets, so it can never
be best on posture and no NaN reaches a plot or a hypervolume. (The optimiser also makes
"everyone reaches" a constraint by default: ``moo.study.Study.reach_constraint``.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from kinematics.errors import check_choice, check_finite_array, check_finite_number, check_int, fail
from kinematics.frozen import FrozenMap
from kinematics.model import ArticulatedModel, Mannequin, PlanarRobot, Side
from kinematics.planning import PlanResult, PlanStatus, StartFit
from kinematics.scene import CollisionChecker, Scene

from . import rula
from .accessibility import reach_margin
from .fatigue import MA_2009_K_PER_S, fatigue_over_trajectory, planar_fatigue_over_trajectory
from .held_posture import HeldPosture
from .objectives import NAMES as OBJECTIVES
from .objectives import spec
from .posture import Posture, mannequin_posture, planar_arm_posture
from .sight import SightTarget, point_target
from .solutions import path_clearance
from .visibility import DEFAULT_HALF_ANGLE, DEFAULT_OPTIMUM_ANGLE, eyes_visibility, fixed_eye_visibility
from .visual_field import eye_rotation_weight

AGGREGATES = ("mean", "worst")
# The objectives computed over the reached cases only, and what they are when no case reached:
# the worst end of each one's natural range (ergo.objectives). Visibility too: what the eyes
# saw on a way that did not get there is the planner's wandering, not the design's.
POSTURE_OBJECTIVES = ("rula", "fatigue")
REACHED_OBJECTIVES = ("visibility", *POSTURE_OBJECTIVES)
UNREACHED = FrozenMap({n: spec(n).low if spec(n).maximised else spec(n).high for n in REACHED_OBJECTIVES})


@dataclass(frozen=True)
class EvaluationSettings:
    """How trajectories are read.

    half_angle : view cone half-angle [rad]: the largest eye rotation, where a sample's weight
        reaches 0 (default from ``ergo.visibility``, 35 deg)
    optimum_angle : up to this eye rotation [rad] a sample counts whole (15 deg)
    self_occlusion : the person's own body (arms, hands) hides what lies behind it
    step_time_s : duration of one planner step along the trajectory [s]
    static_after_s : a posture held longer than this is static muscle use in RULA (60 s, the
        worksheet's "held for longer than 1 minute"), and its load "static" rather than
        "intermittent"
    flag_threshold_deg : RULA's "twisted", "side-bent", "deviated" adjustments count above this
        angle [deg]; the worksheet sets no threshold, 10 deg is cedo's choice (the width of
        RULA's first neck band)
    abducted_threshold_deg : the upper arm counts as abducted above this angle out of the
        sagittal plane [deg]; cedo's choice, the width of RULA's neutral upper-arm band (20 deg)
    seated_trunk_supported : seated mannequins have their trunk well supported (RULA trunk 1)
    recovery_R : fatigue recovery rate [1/s] (0: none; see ``ergo.fatigue``)
    aggregate : "mean" over the reached cases, or the "worst" of them, for the rula and fatigue
        objectives
    rrr_link_mass_kg, rrr_strength_nm : mass of each RRR link and strength of each joint, for
        the robot's fatigue (the paper gives none; these are study settings)
    rrr_k_per_s : the robot joints' fatigue rate [1/s]; by default ``ergo.fatigue.MA_2009_K_PER_S``,
        Ma et al.'s (2009) k = 1 min^-1 (a mannequin's joints use the per-joint fit instead)
    rrr_eye : (3,) fixed eye point watching a robot's tip [m], None if robots are not watched
    accessibility_attempts : K >= 1, the plans per case (``moo.attempts``): attempt 0 is the
        ordinary plan from the home posture, the one scored; when it reached, attempts 1..K-1
        start from seeded perturbations of it, and the case's N is the number of distinct
        successful trajectories among them: distinct ways in, which no collision-free
        deformation joins (``ergo.solutions``). 1 (default): the single plan, N = 1 if it
        reached, else 0
    start_spread_rad : [rad] > 0, each active joint of a seeded start is the home posture's
        plus a uniform draw in +-this, clipped to its limits (0.3 rad, about 17 deg)
    predict_posture : score each reached mannequin case in its held posture, the most
        comfortable collision-free posture that does the task (``ergo.held_posture``), reached
        from the plan's path; False scores the posture where the planner stopped
    clearance : measure each case's clearance, the least FCL distance from the scene over its
        path (``ergo.solutions.path_clearance``), into its breakdown. Off by default: FCL's
        distance queries against mesh obstacles cost as much as the planning (a maintenance
        design: 0.25 s to 0.48 s); it changes no objective, so it is not in the fingerprint
    """

    half_angle: float = DEFAULT_HALF_ANGLE
    optimum_angle: float = DEFAULT_OPTIMUM_ANGLE
    self_occlusion: bool = True
    step_time_s: float = 0.1
    static_after_s: float = 60.0
    flag_threshold_deg: float = 10.0
    abducted_threshold_deg: float = 20.0
    seated_trunk_supported: bool = True
    recovery_R: float = 0.0
    aggregate: str = "mean"
    rrr_link_mass_kg: float = 1.0
    rrr_strength_nm: float = 20.0
    rrr_k_per_s: float = MA_2009_K_PER_S
    rrr_eye: tuple | None = None
    accessibility_attempts: int = 1
    start_spread_rad: float = 0.3
    clearance: bool = False
    predict_posture: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "accessibility_attempts",
                           check_int("accessibility_attempts", self.accessibility_attempts, low=1))
        object.__setattr__(self, "start_spread_rad",
                           check_finite_number("start_spread_rad", self.start_spread_rad, low=0.0, low_open=True))
        for name, low in (("half_angle", 0.0), ("step_time_s", 0.0), ("rrr_link_mass_kg", 0.0),
                          ("rrr_strength_nm", 0.0), ("rrr_k_per_s", 0.0)):
            object.__setattr__(self, name, check_finite_number(name, getattr(self, name), low=low, low_open=True))
        for name in ("optimum_angle", "static_after_s", "flag_threshold_deg", "abducted_threshold_deg",
                     "recovery_R"):
            object.__setattr__(self, name, check_finite_number(name, getattr(self, name), low=0.0))
        check_choice("aggregate", self.aggregate, AGGREGATES)
        if not isinstance(self.seated_trunk_supported, (bool, np.bool_)):
            raise fail("seated_trunk_supported", self.seated_trunk_supported, "expected True or False")
        object.__setattr__(self, "seated_trunk_supported", bool(self.seated_trunk_supported))
        for name in ("self_occlusion", "clearance", "predict_posture"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise fail(name, getattr(self, name), "expected True or False")
            object.__setattr__(self, name, bool(getattr(self, name)))
        if self.rrr_eye is not None:
            object.__setattr__(self, "rrr_eye", tuple(check_finite_array("rrr_eye", self.rrr_eye, (3,)).tolist()))


@dataclass(frozen=True, eq=False)
class Case:
    """One planned (mannequin, task).

    label, task : names; model : the mannequin or robot; result : its PlanResult
    effector, target (3,) : what had to reach where; active : the joints that moved
    gaze_target : (3,) or None, where the eyes aim (the planner's gaze point)
    sight : SightTarget or None, the object the eyes must see; None: the gaze target as a point
    load_kg, hold_s : the load in the hand and how long the final posture is held
    n_solutions : N, the distinct successful trajectories of the case's attempts
        (``moo.attempts``); None: the single plan (N = 1 if it reached, else 0)
    clearance_m : the trajectory's clearance from the scene [m]
        (``ergo.solutions.path_clearance``); None: measured by ``score_case`` if it has a scene
    start : the StartFit the plan started from (``kinematics.planning.start``): whether the
        requested start was moved out of a collision, how far, and from which pair; None: the
        plan's first posture, as requested
    held : the HeldPosture of a reached mannequin case (``ergo.held_posture``): the posture
        scored, the plan's path leading to it; None: not predicted, the planner's end
    """

    label: str
    task: str
    model: ArticulatedModel
    result: PlanResult
    effector: str
    target: np.ndarray
    active: tuple
    gaze_target: np.ndarray | None = None
    load_kg: float = 0.0
    hold_s: float = 0.0
    sight: SightTarget | None = None
    n_solutions: int | None = None
    clearance_m: float | None = None
    start: StartFit | None = None
    held: HeldPosture | None = None

    def __post_init__(self) -> None:
        if self.held is not None and not isinstance(self.held, HeldPosture):
            raise fail("held", type(self.held).__name__, "expected an ergo.held_posture.HeldPosture or None")
        if self.start is not None and not isinstance(self.start, StartFit):
            raise fail("start", type(self.start).__name__, "expected a kinematics.planning.StartFit or None")
        if not isinstance(self.result, PlanResult):
            raise fail("result", self.result, "expected a PlanResult")
        object.__setattr__(self, "target", check_finite_array("target", self.target, (3,)))
        if self.gaze_target is not None:
            object.__setattr__(self, "gaze_target", check_finite_array("gaze_target", self.gaze_target, (3,)))
        if self.sight is not None and not isinstance(self.sight, SightTarget):
            raise fail("sight", type(self.sight).__name__, "expected an ergo.sight.SightTarget or None")
        object.__setattr__(self, "load_kg", check_finite_number("load_kg", self.load_kg, low=0.0))
        object.__setattr__(self, "hold_s", check_finite_number("hold_s", self.hold_s, low=0.0))


@dataclass(frozen=True)
class CaseScore:
    """The breakdown of one case: why it scored what it scored."""

    label: str
    task: str
    status: str
    reached: bool
    distance: float
    n_steps: int
    interventions: tuple          # (agent, helped) in order
    reach_margin: float           # [m], negative: beyond reach
    rula: int                     # final posture
    rula_worst: int               # worst frame of the trajectory
    rula_action_level: int
    rula_arm: str
    rula_driver: str              # the body part to change first
    rula_load_driven: bool        # the task's load, not a posture, is the first thing to change
    fatigue: float                # fatigue index
    fatigue_joint: str            # the joint that fatigued most
    exhausted: tuple              # joints whose endurance time was exceeded
    visible: bool | None          # some of the object seen in the final posture (None: nothing to see)
    visible_fraction: float | None  # the share of frames where some of it is seen
    gaze_angle_deg: float | None  # the object's centre off the line of sight in the final posture
    budget: str | None = None     # with status budget_spent: the PlannerSettings field that ran out
    short_m: float | None = None  # [m] the effector's distance to the target where the plan ended
    visibility: float | None = None         # the case's graded visibility (case_visibility)
    visibility_held: float | None = None    # the weighted share seen in the held (final) posture
    visibility_motion: float | None = None  # the weighted share seen, averaged over the motion's frames
    n_solutions: int | None = None  # N: distinct successful trajectories of the case's attempts (0..K)
    clearance_m: float | None = None  # [m] the trajectory's least FCL distance from the scene
    start_moved_deg: float | None = None  # [deg] largest joint change moving the start out of collision
    start_moved_joint: str | None = None  # the joint that moved most
    start_collision: tuple | None = None  # (body part, obstacle) the requested start collided with
    blocked_by: tuple | None = None  # (body part, obstacle): invalid_start's or no_path's (PlanResult.collision)
    held_posture: str | None = None  # "predicted", or why the planner's end was kept (HeldPosture.why)
    discomfort: float | None = None  # discomfort of the posture scored (ergo.held_posture)
    planner_discomfort: float | None = None  # and of the planner's end (None: it stopped short)
    planner_reached: bool | None = None  # the planner's own plan reached (False: the held posture's way did)

    def as_dict(self) -> dict:
        """The breakdown as JSON-ready builtins."""
        d = asdict(self)
        d["interventions"] = [{"agent": a, "helped": h} for a, h in self.interventions]
        d["exhausted"] = list(self.exhausted)
        return d


@dataclass(frozen=True)
class Evaluation:
    """The objectives of one design (natural sense) and the breakdown per case."""

    accessibility: float
    accommodation: float          # share of people (case labels) all of whose cases reached
    visibility: float
    rula: float
    fatigue: float
    cases: tuple = field(default=())

    def objectives(self, names: Sequence[str] = OBJECTIVES) -> dict:
        """{name: value} of the objectives ``names``, in their natural sense."""
        return {n: float(getattr(self, n)) for n in names}

    @property
    def mean_solutions(self) -> float:
        """The mean N (distinct successful trajectories) over the cases; NaN with no case."""
        return mean_solutions(self.cases)

    def as_dict(self) -> dict:
        """The objectives and the breakdown per case, as JSON-ready builtins."""
        return {"objectives": self.objectives(), "mean_solutions": self.mean_solutions,
                "cases": [c.as_dict() for c in self.cases]}

    def table(self) -> list[dict]:
        """The breakdown as rows, one per (person, task) case, with the columns of
        :data:`TABLE_COLUMNS` (plain values: str, bool, int, float or None), e.g. for a CSV."""
        return [case_row(c) for c in self.cases]

    def __str__(self) -> str:
        """The objectives on one line, then the breakdown as a text table (``print(evaluation)``)."""
        head = ", ".join(f"{n} {_short(v)}" for n, v in self.objectives().items() if math.isfinite(v))
        return f"objectives: {head}\n" + text_table(self.table())


TABLE_COLUMNS = ("person", "task", "status", "reached", "short_m", "rula", "rula_driver", "fatigue",
                 "fatigue_joint", "visibility", "held_posture", "interventions")


def case_row(c: CaseScore) -> dict:
    """One case of a breakdown as a row of :data:`TABLE_COLUMNS`."""
    return {"person": c.label, "task": c.task, "status": c.status, "reached": c.reached,
            "short_m": None if c.reached else c.short_m, "rula": c.rula, "rula_driver": c.rula_driver,
            "fatigue": c.fatigue, "fatigue_joint": c.fatigue_joint, "visibility": c.visibility,
            "held_posture": c.held_posture, "interventions": len(c.interventions)}


def _short(v: object) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "-" if not math.isfinite(v) else (str(int(v)) if v == round(v) and abs(v) < 1e6 else f"{v:.3g}")
    return str(v)


def text_table(rows: Sequence[dict]) -> str:
    """Rows of dicts as a plain text table, columns aligned, values short (3 significant digits)."""
    if not rows:
        return "(no case)"
    columns = list(rows[0])
    cells = [columns] + [[_short(r.get(k)) for k in columns] for r in rows]
    widths = [max(len(row[j]) for row in cells) for j in range(len(columns))]
    return "\n".join("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip() for row in cells)


def _rula_input(p: Posture, s: EvaluationSettings, side: Side, load_kg: float, hold_s: float) -> rula.RulaInput:
    thr = math.radians(s.flag_threshold_deg)
    static = hold_s > s.static_after_s
    F = p.n_frames
    load = np.zeros((2, F))
    load[rula.side_index(side)] = load_kg
    muscle = np.zeros((2, F), dtype=bool)
    muscle[rula.side_index(side)] = static
    # Built from a Posture (checked arrays of the right shapes): RulaInput's own checks skipped.
    return rula.RulaInput.unchecked(
        upper_arm_flexion_deg=np.degrees(p.upper_arm_flexion),
        lower_arm_flexion_deg=np.degrees(p.lower_arm_flexion),
        wrist_flexion_deg=np.degrees(p.wrist_flexion),
        neck_flexion_deg=np.degrees(p.neck_flexion),
        trunk_flexion_deg=np.degrees(p.trunk_flexion),
        shoulder_raised=p.shoulder_raised,
        upper_arm_abducted=p.upper_arm_abduction > math.radians(s.abducted_threshold_deg),
        arm_across_midline=p.arm_across_midline, arm_out_to_side=p.arm_out_to_side,
        wrist_deviated=np.abs(p.wrist_deviation) > thr, wrist_twist_near_end=p.wrist_twist_near_end,
        neck_twisted=np.abs(p.neck_twist) > thr, neck_side_bent=np.abs(p.neck_side_bend) > thr,
        trunk_twisted=np.abs(p.trunk_twist) > thr, trunk_side_bent=np.abs(p.trunk_side_bend) > thr,
        trunk_supported_seated=np.full(F, p.seated and s.seated_trunk_supported),
        legs_supported=p.legs_supported, arm_muscle_use=muscle, arm_load_kg=load,
        arm_load_mode="static" if static else "intermittent",
    )


def effector_side(effector: str) -> Side:
    """The body side an effector name belongs to ("left_..." the left, any other the right)."""
    return Side.LEFT if effector.startswith("left") else Side.RIGHT


def score_case(case: Case, scene: Scene | None,
               settings: EvaluationSettings = EvaluationSettings()) -> CaseScore:
    """Read one case's trajectory: RULA, fatigue, visibility, reach margin, status."""
    model, path, result = case.model, case.result.path, case.result
    side = effector_side(case.effector)
    dt = settings.step_time_s
    # The trajectory's forward kinematics, once: posture, statics, sight and the end point read it.
    T = model.fk(path)
    if isinstance(model, Mannequin):
        posture = mannequin_posture(model, path, frames=T)
        fat = fatigue_over_trajectory(model, path, dt, case.hold_s, case.load_kg, hand=side, R=settings.recovery_R,
                                      frames=T)
        sight = case.sight if case.sight is not None or case.gaze_target is None \
            else point_target(case.gaze_target, "gaze")
        vis = None
        if sight is not None:
            ov = eyes_visibility(model, T, sight, scene, settings.half_angle, settings.optimum_angle,
                                  settings.self_occlusion)
            vis = (ov.per_frame, ov.angle[-1])
    elif isinstance(model, PlanarRobot):
        posture = planar_arm_posture(path, arm=side)
        fat = planar_fatigue_over_trajectory(model, path, dt, case.hold_s, link_mass_kg=settings.rrr_link_mass_kg,
                                             strength_nm=settings.rrr_strength_nm, k=settings.rrr_k_per_s,
                                             payload_kg=case.load_kg, R=settings.recovery_R)
        vis = None
        if settings.rrr_eye is not None:     # the tip, a point, weighted by the eye's rotation to it
            r = fixed_eye_visibility(settings.rrr_eye, result.effector_path, scene, look_at=case.target,
                                     half_angle=settings.half_angle)
            weight = eye_rotation_weight(r.angle, optimum=settings.optimum_angle, maximum=settings.half_angle)
            vis = (np.where(r.visible, weight, 0.0), r.angle[-1])
    else:
        raise fail("model", type(model).__name__, "expected a Mannequin or a PlanarRobot")
    scores = rula.score_fields(_rula_input(posture, settings, side, case.load_kg, case.hold_s))
    final = _last_scores(scores)      # RULA reads each frame alone: the final frame's own scores
    worst = rula.worst_frame(final)
    grand = scores["grand"]
    margin = reach_margin(model, case.effector, case.active, path[0], case.target)
    effector = model.effector(case.effector)
    looking = effector.direction is not None and case.gaze_target is not None \
        and np.array_equal(case.target, case.gaze_target)        # a task of looking: nothing to reach
    short = None if looking else float(np.linalg.norm(
        effector.position(T[-1:])[0] - case.target))   # from the END posture
    return CaseScore(
        label=case.label, task=case.task, status=result.status.value, reached=result.status is PlanStatus.REACHED,
        distance=float(result.distance), n_steps=int(result.n_steps),
        interventions=tuple((e.agent, bool(e.helped)) for e in result.interventions),
        reach_margin=margin, rula=int(grand[-1]), rula_worst=int(grand.max()),
        rula_action_level=int(scores["action_level"][-1]), rula_arm=str(worst.side), rula_driver=worst.driver,
        rula_load_driven=bool(worst.load_reduction > worst.reduction),
        fatigue=float(fat.fatigue_index), fatigue_joint=fat.most_fatigued,
        exhausted=tuple(j for j, e in zip(fat.joints, fat.exhausted, strict=True) if e),
        visible=None if vis is None else bool(vis[0][-1] > 0),
        visible_fraction=None if vis is None else float(np.mean(vis[0] > 0)),
        gaze_angle_deg=None if vis is None else float(np.degrees(vis[1])),
        budget=result.budget, short_m=short,
        visibility=None if vis is None else case_visibility(vis[0], dt, case.hold_s),
        visibility_held=None if vis is None else float(vis[0][-1]),
        visibility_motion=None if vis is None else float(np.mean(vis[0])),
        n_solutions=int(result.status is PlanStatus.REACHED) if case.n_solutions is None else int(case.n_solutions),
        clearance_m=_clearance(case, scene, settings),
        **_start_fields(case), **_held_fields(case),
    )


def _held_fields(case: Case) -> dict:
    """The breakdown's held-posture fields of a case (none when it was not predicted)."""
    h = case.held
    if h is None:
        return {}
    before = float(h.planner_discomfort)
    return {"held_posture": h.why, "discomfort": float(h.discomfort),
            "planner_discomfort": before if math.isfinite(before) else None, "planner_reached": bool(h.planner_reached)}


def _start_fields(case: Case) -> dict:
    """The breakdown's start and blocking fields of a case."""
    fit, pair = case.start, case.result.collision
    out: dict = {"blocked_by": None if pair is None else tuple(pair)}
    if fit is not None and fit.collision:
        out["start_collision"] = tuple(fit.collision[0])
        if not fit.fits:          # the pair that keeps the person from fitting, not the planner's first
            out["blocked_by"] = tuple(fit.collision[0])
        if fit.moved:
            out["start_moved_deg"] = math.degrees(fit.displacement)
            out["start_moved_joint"] = fit.moved_joint(case.model)
    return out


def _clearance(case: Case, scene: Scene | None, settings: EvaluationSettings) -> float | None:
    """The case's clearance as planned, else measured in the scene (a fresh checker) when the
    settings ask for it, else None."""
    if case.clearance_m is not None:
        return float(case.clearance_m)
    if scene is None or not settings.clearance:
        return None
    return path_clearance(case.model, CollisionChecker(scene, case.model.body), case.result.path)


def case_visibility(per_frame: np.ndarray, step_time_s: float, hold_s: float) -> float:
    """A case's visibility: the share seen over the task's time, each second alike.

    The motion's F frames are ``step_time_s`` apart (F - 1 steps), then the final posture is
    held ``hold_s``: (motion time x mean over the frames + hold_s x the final frame's share) /
    (motion time + hold_s); the final frame's share when both are 0. Why: what matters is how
    long the person sees the object, so a long hold (watching a screen) is read in the held
    posture and a quick touch mostly along its motion.
    """
    v = np.asarray(per_frame, dtype=float)
    motion = (len(v) - 1) * step_time_s
    if motion + hold_s <= 0:
        return float(v[-1])
    return float((motion * v.mean() + hold_s * v[-1]) / (motion + hold_s))


def _last_scores(fields: dict) -> rula.RulaResult:
    """The final frame of RULA's fields over a trajectory ({name: (..., F) int64}, from
    ``rula.score_fields``), as a one-frame result (every field ends in the frame axis): views,
    read and dropped by ``score_case``, with no read-only copy of every frame's scores."""
    return rula.RulaResult(**{k: v[..., -1:] for k, v in fields.items()})


def _last(p: Posture) -> Posture:
    """The final frame of a posture sequence, as a one-frame Posture."""
    out = {}
    for name in p.__dataclass_fields__:
        v = getattr(p, name)
        out[name] = v[..., -1:] if isinstance(v, np.ndarray) else v
    return Posture(**out)


def accommodated(scores: Sequence[CaseScore]) -> tuple[int, int]:
    """(people accommodated, people): people are the cases' labels; one is accommodated when
    every one of their cases reached."""
    every: dict[str, bool] = {}
    for c in scores:
        every[c.label] = every.get(c.label, True) and bool(c.reached)
    return sum(every.values()), len(every)


def solutions(score: CaseScore) -> int:
    """A case's N: its ``n_solutions``, or 1 if it reached and 0 if not (a single plan)."""
    return int(score.reached) if score.n_solutions is None else int(score.n_solutions)


def mean_solutions(scores: Sequence[CaseScore]) -> float:
    """The mean N over the cases (NaN with none)."""
    return float(np.mean([solutions(c) for c in scores])) if len(scores) else float("nan")


def aggregate(scores: Sequence[CaseScore], how: str = "mean") -> Evaluation:
    """The objectives from case scores: accessibility is the sum of the cases' N, the distinct
    successful trajectories (with one attempt per case, the number of reached cases), accommodation is
    the share of people (labels) all of whose cases reached, visibility over the reached cases
    with something to see, RULA and fatigue over the reached cases (:data:`UNREACHED` when none
    reached; visibility NaN when no case has anything to see); every case stays in ``cases``."""
    check_choice("aggregate", how, AGGREGATES)
    scores = tuple(scores)
    if not scores:
        raise fail("cases", scores, "a design needs at least one (mannequin, task) case")
    reached = [c for c in scores if c.reached]
    seen = [c.visibility for c in reached if c.visibility is not None]
    to_see = any(c.visibility is not None for c in scores)

    def pick(name: str) -> float:
        if not reached:
            return float(UNREACHED[name])
        values = [getattr(c, name) for c in reached]
        if how == "mean":
            return float(np.mean(values))
        worst = np.min if spec(name).maximised else np.max
        return float(worst(values))

    fitted, people = accommodated(scores)
    return Evaluation(
        accessibility=float(sum(solutions(c) for c in scores)),
        accommodation=fitted / people,
        visibility=float(np.mean(seen)) if seen else float(UNREACHED["visibility"]) if to_see else float("nan"),
        rula=pick("rula"),
        fatigue=pick("fatigue"),
        cases=scores,
    )


def evaluate(cases: Sequence[Case], scene: Scene | None,
             settings: EvaluationSettings = EvaluationSettings()) -> Evaluation:
    """Score every case of a design and aggregate the objectives.

    ``visibility`` is NaN when no case has anything to see (no gaze target, no watching eye).
    """
    return aggregate([score_case(c, scene, settings) for c in cases], settings.aggregate)
