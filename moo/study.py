"""A study: the design space, the scene it builds, the people, their tasks, and how one design
is evaluated. The pure core of the optimiser: no pymoo and no joblib here.

``evaluate_design(study, x, seed)`` builds the scene of design x, plans every (mannequin, task)
with the study's planner and policy, and scores the plans with ``ergo.evaluate``. Its random
numbers come from ``SeedSequence((stream, seed, mannequin index, task index))`` (the same for
every design: :func:`case_entropy`), so a result depends on nothing but (study, x, seed): not on
the number of workers, the backend or the order of evaluation.
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
import pickle
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ergo import objectives as registry
from ergo.evaluate import (
    OBJECTIVES,
    TABLE_COLUMNS,
    Case,
    CaseScore,
    Evaluation,
    EvaluationSettings,
    accommodated,
    aggregate,
    effector_side,
    score_case,
)
from ergo.held_posture import predict_held_posture, rerouted
from ergo.sight import SIGHT_SPECS, SightTarget
from ergo.solutions import path_clearance, probe_checker
from kinematics.errors import (
    check_choice,
    check_finite_array,
    check_finite_number,
    check_items,
    fail,
    is_int,
)
from kinematics.model import ArticulatedModel, Mannequin
from kinematics.planning import Gaze, PlannerSettings, PlanStatus, Reach, default_policy, plan
from kinematics.planning.motion import shortcut
from kinematics.planning.objective import Objective
from kinematics.scene import CollisionChecker, Scene

from .algorithm_names import ALGORITHMS, DEFAULT_ALGORITHM
from .attempts import count_solutions
from .design_scene import approach_point, build_scene, reach_point, scene_point
from .folder import write_file
from .space import DesignSpace
from .starts import case_start, check_start, check_start_joints, held_joints

POSTURES = ("standing", "seated")
# Study.reach_constraint: "everyone" makes "every (person, task) case reached" a constraint
# (G = the number of cases that did not reach, feasible at 0); a share s in (0, 1] makes "at
# least s of the people accommodated" one (G = the people short of ceil(s * people)); "none"
# leaves reach to the objectives alone.
REACH_CONSTRAINTS = ("everyone", "none")
EVERYONE_REACHES = "everyone_reaches"       # the constraint's name in reports and G's last column
SHARE_ACCOMMODATED = "share_accommodated"   # the same, for a share


def check_reach_constraint(value: object) -> str | float:
    """A ``Study.reach_constraint``: "everyone", "none", or a share of people in (0, 1] (a float)."""
    if isinstance(value, str):
        return check_choice("reach_constraint", value, REACH_CONSTRAINTS)
    allowed = "allowed: 'everyone', 'none', or a share of people to accommodate in (0, 1], e.g. 0.9"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise fail("reach_constraint", value, allowed)
    share = float(value)
    if not (math.isfinite(share) and 0.0 < share <= 1.0):
        raise fail("reach_constraint", value, allowed)
    return share


@dataclass(frozen=True)
class Task:
    """What each person must do in the scene.

    Parameters
    ----------
    name : str
    effector : the effector that reaches ("right_hand", "left_hand", or "tip" for a robot); for
        a task of looking only, "eyes" with ``target=None``
    target : the scene target to reach (its name), or a point (3,) [m]; None for a task of
        looking only (then ``gaze`` is required)
    gaze : a scene target (name) or point the eyes aim at (and must see, when ``sight`` is
        None), or None
    load_kg : the load in the hand [kg] >= 0
    hold_s : how long the final posture is held [s] >= 0
    active : joint groups (e.g. ("spine", "neck", "right_arm")) or joint indices; None: all
    posture : "standing" or "seated" (mannequins only)
    gaze_weight : weight of the gaze term in the planner's objective [m/rad]
    sight : the object the eyes must see, built in each design's scene: an
        ``ergo.sight.ScreenFace`` (a display: a box obstacle's face) or ``ergo.sight.Surface``
        (an obstacle's surface); None: the gaze point. With no ``gaze``, the eyes aim at its centre.
    start : {joint name: angle [rad]} set on the rest posture to start from (``moo.starts``), or
        None: the study's ``start``, else the rest posture (seated: hands on the thighs)
    """

    name: str
    effector: str
    target: object
    gaze: object = None
    load_kg: float = 0.0
    hold_s: float = 0.0
    active: tuple | None = None
    posture: str = "standing"
    gaze_weight: float = 0.05
    sight: object = None
    start: object = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise fail("task name", self.name, "expected a non-empty string")
        object.__setattr__(self, "load_kg", check_finite_number(f"task {self.name!r}.load_kg", self.load_kg, low=0.0))
        object.__setattr__(self, "hold_s", check_finite_number(f"task {self.name!r}.hold_s", self.hold_s, low=0.0))
        check_choice(f"task {self.name!r}.posture", self.posture, POSTURES)
        object.__setattr__(self, "gaze_weight", check_finite_number(
            f"task {self.name!r}.gaze_weight", self.gaze_weight, low=0.0, low_open=True))
        if not isinstance(self.effector, str) or not self.effector:
            raise fail(f"task {self.name!r}.effector", self.effector,
                       "expected an effector name such as 'right_hand', 'tip' or 'eyes'")
        for key in ("target", "gaze"):
            object.__setattr__(self, key, _check_ref(f"task {self.name!r}.{key}", getattr(self, key)))
        if self.active is not None:
            object.__setattr__(self, "active", _check_active(f"task {self.name!r}.active", self.active))
        if self.sight is not None and not isinstance(self.sight, SIGHT_SPECS):
            raise fail(f"task {self.name!r}.sight", self.sight,
                       "expected ergo.sight.ScreenFace(obstacle), ergo.sight.Surface(obstacle) or None")
        if self.target is None and self.gaze is None and self.sight is None:
            raise fail(f"task {self.name!r}.target", None, "give a target to reach, or a gaze target to look at")
        object.__setattr__(self, "start", check_start(f"task {self.name!r}.start", self.start))


def _check_ref(field_name: str, ref: Any) -> Any:
    """A task's target or gaze: None, a scene target's name, or a finite point (3,) [m] (a tuple)."""
    if ref is None or (isinstance(ref, str) and ref):
        return ref
    if isinstance(ref, (str, bytes)):
        raise fail(field_name, ref, "expected a scene target's name, a point (x, y, z) [m] or None")
    return tuple(check_finite_array(field_name, ref, (3,)).tolist())


def _check_active(field_name: str, active: Any) -> tuple:
    """Joint groups (names) or joint indices (integers >= 0), at least one, each once."""
    allowed = "expected joint groups such as ('spine', 'right_arm') or joint indices >= 0, each once"
    if isinstance(active, (str, bytes)):
        raise fail(field_name, active, allowed)
    try:
        items = tuple(active)
    except TypeError:
        raise fail(field_name, active, allowed) from None
    names = all(isinstance(a, str) and a for a in items)
    indices = all(is_int(a) and a >= 0 for a in items)
    if not items or not (names or indices) or len(set(items)) != len(items):
        raise fail(field_name, items, allowed)
    return items if names else tuple(int(a) for a in items)


@dataclass(frozen=True)
class Study:
    """A design question: run it with ``moo.search.run.run_study``.

    Parameters
    ----------
    name : str
    space : DesignSpace
    build_scene : design dict -> Scene; a top-level function, so that it pickles to workers
    population : the people (a ``kinematics.model.population.Population``) or robots, iterable
        over ArticulatedModels with a ``label``
    tasks : sequence of Task
    objectives : subset of ("accessibility", "accommodation", "visibility", "rula", "fatigue"),
        kept in that order; default the four without "accommodation"
        (``ergo.objectives.DEFAULT_OBJECTIVES``)
    planner : PlannerSettings
    policy : "default" (the automatic co-operation policy), None (plain SOO), or a callable
        returning a fresh policy
    evaluation : EvaluationSettings
    constraints : callables ``(design dict, Evaluation) -> float``, feasible when <= 0
    reach_constraint : "everyone" (default): a design is feasible only if every (person, task)
        case reached, a constraint after the study's own (``EVERYONE_REACHES``, G = the number
        of cases that did not reach); NSGA-II prefers any feasible design to an infeasible one
        and ranks infeasible ones by how many cases missed, and the front holds feasible
        designs whenever one exists. "none": no such constraint; reach counts only through the
        accessibility objective (RULA and fatigue are over the reached cases either way,
        ``ergo.evaluate``). A share s in (0, 1], e.g. 0.9: feasible when at least s of the
        people are accommodated (every task of theirs reached), a constraint named
        ``SHARE_ACCOMMODATED``, G = the people short of ceil(s * people); for a sampled
        population, where one person of 30 missing one task would make "everyone" infeasible.
        ``1.0`` is "everyone" counted in people rather than cases
    description : one line for reports
    pop_size, n_gen : the search settings a plain run uses (designs a generation, generations)
    quick : (pop_size, n_gen) of a ``--quick`` run (a smoke test)
    algorithm : the search algorithm, one of ``ALGORITHMS`` (``moo.search.algorithms``)
    start : {joint name: angle [rad]} set on every person's rest posture to start the tasks
        without a ``start`` of their own from (``moo.starts``); None: the rest posture
    """

    name: str
    space: DesignSpace
    build_scene: Callable
    population: object
    tasks: tuple
    objectives: tuple = registry.DEFAULT_OBJECTIVES
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    policy: object = "default"
    evaluation: EvaluationSettings = field(default_factory=EvaluationSettings)
    constraints: tuple = ()
    reach_constraint: str | float = "everyone"
    description: str = ""
    pop_size: int = 20
    n_gen: int = 10
    quick: tuple = (6, 2)
    algorithm: str = DEFAULT_ALGORITHM
    start: object = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise fail("study name", self.name, "expected a non-empty string")
        if not isinstance(self.space, DesignSpace):
            raise fail("space", self.space, "expected a moo.space.DesignSpace")
        if not callable(self.build_scene):
            raise fail("build_scene", self.build_scene, "expected a function design -> Scene")
        tasks = check_items("tasks", self.tasks, "expected a sequence of Task")
        if not tasks or not all(isinstance(t, Task) for t in tasks):
            raise fail("tasks", tasks, "expected at least one Task")
        names = [t.name for t in tasks]
        if len(set(names)) != len(names):
            raise fail("task names", names, "every task name must be unique")
        object.__setattr__(self, "tasks", tasks)
        objectives = check_items("objectives", self.objectives, "choose at least one of " + ", ".join(OBJECTIVES))
        if not objectives:
            raise fail("objectives", objectives, "choose at least one of " + ", ".join(OBJECTIVES))
        for o in objectives:
            check_choice("objective", o, OBJECTIVES)
        if len(set(objectives)) != len(objectives):
            raise fail("objectives", objectives, "every objective at most once")
        object.__setattr__(self, "objectives", tuple(o for o in OBJECTIVES if o in objectives))
        try:
            members = list(self.population)
        except TypeError:
            raise fail("population", self.population, "expected an iterable of mannequins or robots") from None
        if not members or not all(isinstance(m, ArticulatedModel) for m in members):
            raise fail("population", self.population, "expected at least one mannequin or robot")
        if not isinstance(self.planner, PlannerSettings):
            raise fail("planner", self.planner, "expected kinematics.planning.PlannerSettings")
        if not isinstance(self.evaluation, EvaluationSettings):
            raise fail("evaluation", self.evaluation, "expected ergo.evaluate.EvaluationSettings")
        if not (self.policy is None or (isinstance(self.policy, str) and self.policy == "default")
                or callable(self.policy)):
            raise fail("policy", self.policy, "expected 'default', None, or a callable returning a policy")
        if not isinstance(self.description, str):
            raise fail("description", self.description, "expected a string (one line for reports)")
        object.__setattr__(self, "constraints", check_items(
            "constraints", self.constraints, "expected callables (design, evaluation) -> float, feasible <= 0"))
        quick = check_items("quick", self.quick, "expected (pop_size, n_gen)")
        for name, value in (("pop_size", self.pop_size), ("n_gen", self.n_gen)) + tuple(
                zip(("quick pop_size", "quick n_gen"), quick, strict=False)):  # its length is checked next
            if not is_int(value) or value < (2 if "pop" in name else 1):
                raise fail(name, value, "expected an integer >= 2 (population) or >= 1 (generations)")
        if len(quick) != 2:
            raise fail("quick", self.quick, "expected (pop_size, n_gen)")
        for c in self.constraints:
            if not callable(c):
                raise fail("constraints", c, "expected callables (design, evaluation) -> float, feasible <= 0")
        object.__setattr__(self, "reach_constraint", check_reach_constraint(self.reach_constraint))
        check_choice("algorithm", self.algorithm, ALGORITHMS)
        object.__setattr__(self, "start", check_start("start", self.start))
        check_start_joints("start", self.start, members)
        for t in tasks:
            check_start_joints(f"task {t.name!r}.start", t.start, members)
        if "visibility" in self.objectives and not _something_to_see(tasks, members, self.evaluation):
            # Found here, not at the first design: the objective would be undefined for every design.
            raise fail("objectives", self.objectives,
                       "visibility needs something to see: give a task a gaze target (Task(gaze=...)) for the "
                       "mannequins, or EvaluationSettings(rrr_eye=...) for robots; or leave 'visibility' out")

    @property
    def members(self) -> list:
        return list(self.population)

    @property
    def constraint_names(self) -> tuple:
        """The names of G's columns: the study's constraint functions, then ``EVERYONE_REACHES``
        with ``reach_constraint="everyone"`` or ``SHARE_ACCOMMODATED`` with a share."""
        return constraint_names([getattr(c, "__name__", type(c).__name__) for c in self.constraints],
                                self.reach_constraint)

    def make_policy(self) -> Any:
        """A fresh policy for one plan: None (plain SOO), the default co-operation policy, or the study's own."""
        if self.policy is None:
            return None
        if self.policy == "default":
            return default_policy()
        return self.policy()


@dataclass(frozen=True)
class DesignResult:
    """One evaluated design.

    x : (n_var,) canonical design vector; design : the decoded values by name
    evaluation : ergo.evaluate.Evaluation (objectives in their natural sense, the breakdown)
    F : (n_obj,) the objectives as minimised (maximised ones negated), study order
    G : (n_constr,) constraint values, feasible when <= 0, named by ``Study.constraint_names``
    seconds : wall time of the evaluation
    """

    x: np.ndarray
    design: dict
    evaluation: Evaluation
    F: np.ndarray
    G: np.ndarray
    seconds: float

    @property
    def objectives(self) -> dict:
        return self.evaluation.objectives()

    def table(self) -> list[dict]:
        """The breakdown as rows, one per (person, task) case (``ergo.evaluate.TABLE_COLUMNS``),
        each after the design's values by name: what :meth:`to_csv` writes."""
        return [{**self.design, **row} for row in self.evaluation.table()]

    def to_csv(self, path: str | Path) -> Path:
        """Write :meth:`table` as CSV (through ``moo.folder``: no link followed, a temporary
        file renamed into place); return the path."""
        path = Path(path)
        rows = self.table()
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=list(rows[0]) if rows else list(TABLE_COLUMNS),
                                lineterminator="\n")
        writer.writeheader()
        writer.writerows({k: ("" if v is None else v) for k, v in r.items()} for r in rows)
        return write_file(path.parent, path.name, buffer.getvalue())

    def __str__(self) -> str:
        """The design, its objectives and constraints, then the breakdown as a text table:
        ``print(result)`` in a few lines, not the dataclass's fields."""
        values = ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in self.design.items())
        constraints = ", ".join(f"{float(g):g}" for g in np.asarray(self.G).ravel())
        return (f"design: {values}\n" + str(self.evaluation)
                + (f"\nconstraints (feasible <= 0): {constraints}" if constraints else "")
                + f"\nevaluated in {self.seconds:.2f} s")


def constraint_names(functions: Sequence[str], reach_constraint: str | float) -> tuple:
    """G's column names from the constraint functions' names and the reach constraint setting."""
    if reach_constraint == "none":
        return tuple(functions)
    return tuple(functions) + ((EVERYONE_REACHES,) if reach_constraint == "everyone" else (SHARE_ACCOMMODATED,))


def unreached(evaluation: Evaluation) -> float:
    """The everyone-reaches constraint's value: the number of cases that did not reach (<= 0 feasible)."""
    return float(sum(not c.reached for c in evaluation.cases))


def short_of_share(evaluation: Evaluation, share: float) -> float:
    """The share constraint's value: how many people short of ceil(share * people) the design
    accommodates (<= 0 feasible)."""
    fitted, people = accommodated(evaluation.cases)
    return float(math.ceil(share * people - 1e-9) - fitted)


def reach_values(evaluation: Evaluation, reach_constraint: str | float) -> list[float]:
    """The reach constraint's G entries for a design: none, the cases missed, or the people short."""
    if reach_constraint == "none":
        return []
    if reach_constraint == "everyone":
        return [unreached(evaluation)]
    return [short_of_share(evaluation, float(reach_constraint))]


def design_entropy(x: np.ndarray) -> list[int]:
    """Integers that identify a canonical design exactly (its float64 bytes)."""
    return np.ascontiguousarray(x, dtype=np.float64).view(np.uint32).tolist()


def case_entropy(seed: int, x: np.ndarray, mannequin: int, task: int) -> list[int]:
    """The SeedSequence entropy of one (mannequin, task)'s plan under a seed, the same for every
    design ``x`` (common random numbers: two designs differ in their scores because they differ,
    and a design moved by 1 mm is planned with the same draws; docs/guide.md)."""
    return [PLAN_STREAM, int(seed), mannequin, task]


# Every stream of a case is (stream, seed, mannequin, task[, attempt]), the stream first, so no
# two share one (numpy pads a short entropy with zeros: one must not be another's prefix). The
# plan's; the held posture's way from the plan's end (seeded) and from its start (seed 0: no seed
# or design moves it); the extra plans of accessibility's N (moo.attempts, seed 0: N counts the
# design's ways in, not a seed's draws, and a design moved by 1 mm is searched with the same samples).
PLAN_STREAM, HELD_WAY_STREAM, HELD_START_STREAM, ATTEMPT_STREAM = 0, 1, 2, 3
# A plan that ends so may still reach by the predicted posture and a way to it (ergo.held_posture):
# the greedy planner stopped at a local minimum or ran out of budget, not at the person's reach.
SHORT_OF_TASK = (PlanStatus.NO_PATH, PlanStatus.BUDGET_SPENT)


def case_rng(seed: int, x: np.ndarray, mannequin: int, task: int) -> np.random.Generator:
    """The Generator of one (mannequin, task) of design ``x`` under a seed (:func:`case_entropy`:
    the same for every design): independent of workers and order."""
    return np.random.default_rng(np.random.SeedSequence(case_entropy(seed, x, mannequin, task)))


def _model_for(member: ArticulatedModel, task: Task) -> ArticulatedModel:
    if isinstance(member, Mannequin) and member.posture != task.posture:
        return member.with_posture(task.posture)
    return member


def _active(model: ArticulatedModel, task: Task) -> tuple:
    if task.active is None:
        return tuple(range(model.tree.n))
    if all(isinstance(a, str) for a in task.active):
        return model.joints(list(task.active))
    return tuple(int(a) for a in task.active)


def _something_to_see(tasks: tuple, members: list, evaluation: EvaluationSettings) -> bool:
    """Whether any (member, task) case has a visibility to score (``ergo.evaluate.score_case``):
    a mannequin with a task that has a gaze target, or a robot watched by a fixed eye."""
    mannequins = any(isinstance(m, Mannequin) for m in members)
    robots = any(not isinstance(m, Mannequin) for m in members)
    return ((mannequins and any(t.gaze is not None or t.sight is not None for t in tasks))
            or (robots and evaluation.rrr_eye is not None))


def task_sight(scene: Scene, task: Task, sights: dict | None = None) -> SightTarget | None:
    """The object the task's eyes must see in this design's scene (built once, kept in ``sights``)."""
    if task.sight is None:
        return None
    if sights is not None and task.name in sights:
        return sights[task.name]
    names = [o.name for o in scene.obstacles]
    if task.sight.obstacle not in names:
        raise fail(f"task {task.name!r}.sight.obstacle", task.sight.obstacle,
                   "allowed: " + (", ".join(names) or "(the scene has no obstacles)"))
    target = task.sight.build(scene)
    if sights is not None:
        sights[task.name] = target
    return target


def _kept(checkers: dict | None, key: Any, build: Callable[[], CollisionChecker]) -> CollisionChecker:
    """The design's checker under ``key``, built on first use (always built without a dict)."""
    if checkers is None:
        return build()
    if key not in checkers:
        checkers[key] = build()
    return checkers[key]


def plan_case(study: Study, scene: Scene, member: ArticulatedModel, mi: int, task: Task, ti: int,
              x: np.ndarray, seed: int, checkers: dict | None = None, policy: Any = None,
              sights: dict | None = None) -> Case:
    """Plan one (mannequin, task) in a built scene; returns the ergo Case. ``checkers`` and
    ``sights`` keep the collision checkers and the objects to see of a design across its cases.

    The plan starts from the task's (else the study's) start, else the rest posture, moved out
    of collision when the layout overlaps it (``moo.starts``). With
    ``EvaluationSettings.predict_posture`` a mannequin case the planner reached, or stopped
    short on (:data:`SHORT_OF_TASK`), ends in its predicted held posture (``ergo.held_posture``):
    the Case's result is the plan rerouted there (reached), its ``held`` how the posture was
    found. With ``study.evaluation.accessibility_attempts`` K > 1 the Case carries N
    (``moo.attempts``): attempt 0 is the trajectory scored; when it reached, K - 1 more plans
    from seeded starts on :data:`ATTEMPT_STREAM`, each with a fresh policy of the study's. With
    ``EvaluationSettings.clearance`` its clearance is measured on the trajectory scored."""
    model = _model_for(member, task)
    sight = task_sight(scene, task, sights)
    gaze = None if task.gaze is None else scene_point(scene, task.gaze, f"task {task.name!r}.gaze")
    if gaze is None and sight is not None:
        gaze = sight.centre
    if task.target is None:           # a task of looking: the eyes' line of sight is the objective
        target, terms = gaze, [Gaze(gaze, effector=task.effector, weight=task.gaze_weight)]
        plan_terms = terms
    else:
        target = reach_point(scene, task.target, model, f"task {task.name!r}.target")
        # the planner goes to the approach (a palm contact's, where any roll of the hand fits);
        # the held posture and the scores to the target itself
        approach = approach_point(scene, task.target, model, f"task {task.name!r}.target")
        looking = [] if gaze is None else [Gaze(gaze, weight=task.gaze_weight)]
        terms, plan_terms = [Reach(task.effector, target), *looking], [Reach(task.effector, approach), *looking]
    key = (mi, model.posture if isinstance(model, Mannequin) else "")
    checker = _kept(checkers, key, lambda: CollisionChecker(scene, model.body))
    active = _active(model, task)

    def plan_from(q0: np.ndarray, rng: np.random.Generator, policy: Any = None) -> Any:
        return plan(model, checker, q0, plan_terms, active=active, settings=study.planner,
                    policy=study.make_policy() if policy is None else policy, rng=rng)

    start = case_start(model, checker, task.start if task.start is not None else study.start, active)
    planned = plan_from(start.q, case_rng(seed, x, mi, ti), policy)
    ev = study.evaluation
    result, held = planned, None
    if ev.predict_posture and (planned.reached or planned.status in SHORT_OF_TASK) and isinstance(model, Mannequin):
        hand = f"{effector_side(task.effector).value}_hand"
        joints = held_joints(model, active, start)
        way_rng = np.random.default_rng([HELD_WAY_STREAM, int(seed), mi, ti])
        held, way = predict_held_posture(model, checker, terms, joints, planned.path, eps=study.planner.eps,
                                         step=study.planner.step, load_kg=task.load_kg, hand=hand,
                                         idle=[j for j in joints if j not in active],
                                         resolution=study.planner.motion_resolution,
                                         start_rng=np.random.default_rng([HELD_START_STREAM, 0, mi, ti]), rng=way_rng,
                                         reached=planned.reached)
        if held.predicted or planned.reached:
            result = rerouted(planned, model, Objective(model, terms), way)
        else:                 # the planner stopped short, and no posture or way was found either
            held = None

    def attempt_from(q0: np.ndarray, rng: np.random.Generator) -> Any:
        # an attempt's way is compared as the one scored is taken, its detours cut: two plans
        # of one way in then differ by the way, not by where the greedy planner wandered
        tried = plan_from(q0, rng)
        if not (ev.predict_posture and isinstance(model, Mannequin) and tried.reached):
            return tried
        direct = shortcut(model, checker, tried.path, study.planner.step)
        return rerouted(tried, model, Objective(model, plan_terms), direct)

    n_solutions = None
    if ev.accessibility_attempts > 1:
        probe = _kept(checkers, "probe", lambda: probe_checker(scene))
        n_solutions = count_solutions(result, attempt_from, model, checker, probe, active, [ATTEMPT_STREAM, 0, mi, ti],
                                      ev.accessibility_attempts, ev.start_spread_rad)
    return Case(label=model.label, task=task.name, model=model, result=result, effector=task.effector,
                target=target, active=active, gaze_target=gaze, load_kg=task.load_kg, hold_s=task.hold_s,
                sight=sight, n_solutions=n_solutions, start=start, held=held,
                clearance_m=path_clearance(model, checker, result.path) if ev.clearance else None)


def plan_design(study: Study, x: np.ndarray | Sequence[float], seed: int, *, members: Sequence[str] | None = None,
                tasks: Sequence[str] | None = None, policy: Any = None) -> tuple[Scene, list[Case]]:
    """Build a design's scene and plan its (mannequin, task) cases, for evaluation or pictures.

    ``members`` / ``tasks`` (labels / names) restrict the cases; ``policy`` replaces the
    study's (e.g. with an operator). Returns (scene, list of ergo Case).
    """
    x = study.space.canonical(x)
    scene = build_scene(study, study.space.decode(x))
    checkers: dict = {}
    sights: dict = {}
    cases = []
    all_members = study.members
    labels = [m.label for m in all_members]
    for name in members or ():
        check_choice("mannequin", name, labels)
    for name in tasks or ():
        check_choice("task", name, [t.name for t in study.tasks])
    for mi, member in enumerate(all_members):
        if members and member.label not in members:
            continue
        for ti, task in enumerate(study.tasks):
            if tasks and task.name not in tasks:
                continue
            cases.append(plan_case(study, scene, member, mi, task, ti, x, seed, checkers, policy=policy,
                                   sights=sights))
    return scene, cases


def case_indices(study: Study) -> list[tuple[int, int]]:
    """The (member index, task index) of every case of a design, in the study's order (member,
    then task): the order ``design_result`` aggregates in."""
    return [(mi, ti) for mi in range(len(study.members)) for ti in range(len(study.tasks))]


def evaluate_case(study: Study, x: np.ndarray, seed: int, mi: int, ti: int, scene: Scene | None = None,
                  checkers: dict | None = None, sights: dict | None = None) -> tuple[Case, CaseScore]:
    """Plan and score one (member mi, task ti) case of design x (canonical): the unit of
    :func:`evaluate_design`, which a caller may run on workers (``map_cases``). ``scene`` is the
    design's (built here when None); ``checkers`` and ``sights`` are kept across a design's
    cases as in :func:`plan_case`."""
    if scene is None:
        scene = build_scene(study, study.space.decode(x))
    case = plan_case(study, scene, study.members[mi], mi, study.tasks[ti], ti, x, seed, checkers, sights=sights)
    return case, score_case(case, scene, study.evaluation)


# A worker keeps what a design's jobs send it again and again (``CaseJob``): each study (unpickling
# one rebuilds its population's mannequins, 20-30 ms each) and, per thread, the last design's
# scene, collision checkers and objects to see, which its next case of that design reuses as
# plan_design does. Both depend on nothing but the study and x, so a case's result does not change.
KEPT_STUDIES = 4
_kept_studies: dict[str, Study] = {}
_kept_design = threading.local()


class CaseJob:
    """The cases of one design as a picklable job: ``job(mi, ti)`` is ``evaluate_case(study, x,
    seed, mi, ti)`` in the design's scene, which the process (a worker) builds once for the
    design's cases it plans. Pickled, the study travels as bytes that a worker unpickles once.

    Parameters
    ----------
    study : Study
    x : (n_var,) canonical design vector
    seed : the study seed
    """

    def __init__(self, study: Study, x: np.ndarray, seed: int) -> None:
        self.study, self.x, self.seed = study, x, seed
        self._payload: tuple[str, bytes] | None = None      # (digest, pickled study), made once

    def __call__(self, mi: int, ti: int) -> tuple[Case, CaseScore]:
        scene, checkers, sights = self._design()
        return evaluate_case(self.study, self.x, self.seed, mi, ti, scene, checkers, sights)

    def _design(self) -> tuple[Scene, dict, dict]:
        key = self.x.tobytes()
        kept = getattr(_kept_design, "entry", None)
        if kept is None or kept[0] is not self.study or kept[1] != key:
            kept = (self.study, key, build_scene(self.study, self.study.space.decode(self.x)), {}, {})
            _kept_design.entry = kept
        return kept[2:]

    def __reduce__(self) -> tuple:
        if self._payload is None:
            payload = pickle.dumps(self.study, protocol=pickle.HIGHEST_PROTOCOL)
            self._payload = (hashlib.sha256(payload).hexdigest(), payload)
        return _case_job, (*self._payload, self.x, self.seed)


def _case_job(digest: str, payload: bytes, x: np.ndarray, seed: int) -> CaseJob:
    """A CaseJob unpickled in a worker, on the study the worker kept under the same digest."""
    study = _kept_studies.get(digest)
    if study is None:
        study = pickle.loads(payload)
        while len(_kept_studies) >= KEPT_STUDIES:
            _kept_studies.pop(next(iter(_kept_studies)))
        _kept_studies[digest] = study
    return CaseJob(study, x, seed)


CaseMap = Callable[[Callable[..., tuple[Case, CaseScore]], list[tuple[int, int]]], Iterable[tuple[Case, CaseScore]]]


def evaluate_design(study: Study, x: np.ndarray | Sequence[float] | Mapping[str, Any], seed: int, *,
                    map_cases: CaseMap | None = None) -> DesignResult:
    """Evaluate one design: plan every (mannequin, task) and score the plans.

    Parameters
    ----------
    study : Study
    x : (n_var,) design vector, or the designer's values by variable name (every variable,
        no other name: ``{"desk_height": 0.72, ...}``), encoded by the study's design space
    seed : the study seed
    map_cases : how the cases run, ``map_cases(job, indices)`` giving ``job(mi, ti)`` (a
        :class:`CaseJob`: :func:`evaluate_case` of this design, picklable, that a worker
        process runs in one scene it keeps for the design) for each of ``case_indices(study)``,
        in that order: e.g. on a pool of workers (``cedo design``). None: here, one after the
        other in one scene, the collision checkers kept across cases. The result is the same
        either way: a case depends only on (study, x, seed, mi, ti).

    Returns
    -------
    DesignResult
    """
    start = time.perf_counter()
    if isinstance(x, Mapping):
        x = study.space.encode(x)
    x = study.space.canonical(x)
    if map_cases is None:
        scene, cases = plan_design(study, x, seed)
        scores = [score_case(case, scene, study.evaluation) for case in cases]
    else:
        scores = [score for _, score in map_cases(CaseJob(study, x, seed), case_indices(study))]
    return design_result(study, x, scores, time.perf_counter() - start)


def design_result(study: Study, x: np.ndarray, scores: list[CaseScore], seconds: float) -> DesignResult:
    """The DesignResult of design x (canonical) from its cases' scores in the study's order
    (member, then task): the aggregate, the objectives (minimised) and the constraints (the
    study's, then the reach constraint: ``Study.constraint_names``)."""
    design = study.space.decode(x)
    evaluation = aggregate(scores, study.evaluation.aggregate)
    values = evaluation.objectives(study.objectives)
    for name, v in values.items():
        if not math.isfinite(v):
            raise fail(f"objective {name}", v, "is not defined for this study (e.g. visibility needs a gaze "
                                               "target or an eye point); remove it from the objectives")
    F = registry.minimised(study.objectives, [values[o] for o in study.objectives])[0]
    G = np.array([float(c(design, evaluation)) for c in study.constraints]
                 + reach_values(evaluation, study.reach_constraint))
    return DesignResult(x=x, design=design, evaluation=evaluation, F=F, G=G, seconds=seconds)
