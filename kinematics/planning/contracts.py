"""The planner's contracts: what it is asked (PlanningProblem, the Reach and Gaze terms, the
settings), what it answers (PlanStatus, PlanResult, InterventionEvent), what an intervention
sees and returns (PlannerState, Proposal), and the protocols of the collision checker, the
intervention agents and the co-operation policy.

The planner never builds a scene or touches FCL: it asks a :class:`Checker`.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from kinematics.errors import check_finite_array, check_finite_number, check_int, fail
from kinematics.model import ArticulatedModel, KinematicTree
from kinematics.planning.greedy_kernels import int_key
from kinematics.scene.collision_kernels import SceneArrays


class PlanStatus(enum.Enum):
    """How a plan ended: reached, or what a designer should look at.

    OUT_OF_REACH is decided by two tests (``kinematics.planning.reach``): before planning, the
    target lies outside the envelope bounded by the active links' lengths; after a failed plan,
    inverse kinematics ignoring every obstacle, from the start and seeded random starts, does
    not bring the effector within eps of the target either.
    """

    REACHED = "reached"                # D <= eps
    OUT_OF_REACH = "out_of_reach"      # the target lies outside the reach envelope
    INVALID_START = "invalid_start"    # the person does not fit: the start collides or is outside the limits
    BUDGET_SPENT = "budget_spent"      # a budget ran out (PlanResult.budget names the setting)
    NO_PATH = "no_path"                # within reach, but no agent found a way (plain SOO: a local minimum)
    ABORTED = "aborted"                # an operator said abort


BUDGETS = ("max_steps", "max_interventions", "max_nodes", "max_seconds")
"""The PlannerSettings fields a plan can run out of (``PlanResult.budget``)."""

MIN_STEPS = 2000
"""The floor of the scaled step budget (the fixed default before budgets scaled)."""

STEPS_PER_BOUND = 20
"""Scaled step budget: this many times the fewest greedy steps that could close the distance."""

MIN_NODES = 2000
"""The floor of the scaled node budget of the complete agent (``ConnectEscape``)."""

NODES_PER_JOINT = 300
"""Scaled node budget: tree extensions per active joint (the space to explore grows with them)."""


@dataclass(frozen=True, eq=False)
class Reach:
    """Bring an effector's point to a target: e = ||p - target|| [m]."""

    effector: str
    target: np.ndarray
    weight: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", check_finite_array("target", self.target, (3,)))
        object.__setattr__(self, "weight", check_finite_number("weight", self.weight, low=0.0, low_open=True))


@dataclass(frozen=True, eq=False)
class Gaze:
    """Turn an effector's direction (the eyes' line of sight) to a target: e = angle [rad].

    ``weight`` is in metres per radian: 0.1 makes 10 deg off the line of sight weigh 1.7 cm.
    """

    target: np.ndarray
    effector: str = "eyes"
    weight: float = 0.1

    def __post_init__(self) -> None:
        object.__setattr__(self, "target", check_finite_array("gaze target", self.target, (3,)))
        object.__setattr__(self, "weight", check_finite_number("gaze weight", self.weight, low=0.0, low_open=True))


@dataclass(frozen=True)
class PlannerSettings:
    """Settings of the greedy planner.

    step : dq, the joint step [rad] (paper Figs. 11-12: 0.08 and 0.1), > 0
    eps : the stopping threshold on D [m], > 0
    max_steps : the most greedy steps (one joint moved by ``step``) a plan may take; None scales
        it with the task (:meth:`step_budget`). The postures an agent hands back (a sampled
        escape, RRT-Connect's path) are the agent's work, bounded by its own budget
        (``max_nodes``, ``max_interventions``): a path found is never cut short by this one
    max_interventions : the most interventions one plan may use
    max_nodes : the most tree extensions the complete agent (``ConnectEscape``) may try in one
        intervention; None scales it with the task (:meth:`node_budget`)
    motion_resolution : the motion between two postures is checked at postures no more than
        this far apart [rad] (infinity norm); None checks the postures only, as the paper does
        (a long step may then jump through a thin obstacle)
    max_seconds : wall-time budget of one plan [s] (None: no limit); past it the plan ends with
        BUDGET_SPENT, so a result may depend on the machine's speed: leave it None where results
        must be reproducible
    escape : how much D must drop below its best at a local minimum for the planner to count
        the minimum as escaped and start the next one with a fresh escalation [m]; None means
        eps / 2, so creeping a millimetre does not reset the policy
    """

    step: float = 0.05
    eps: float = 0.01
    max_steps: int | None = None
    max_interventions: int = 50
    max_nodes: int | None = None
    motion_resolution: float | None = 0.02
    escape: float | None = None
    max_seconds: float | None = None

    @property
    def escape_distance(self) -> float:
        """The escape threshold in force [m]: ``escape``, or eps / 2 when it is None."""
        return self.eps / 2 if self.escape is None else self.escape

    def __post_init__(self) -> None:
        object.__setattr__(self, "step", check_finite_number("step", self.step, low=0.0, low_open=True))
        object.__setattr__(self, "eps", check_finite_number("eps", self.eps, low=0.0, low_open=True))
        # Validated only: the caller's integer (a numpy one too) is kept as given.
        if self.max_steps is not None:
            check_int("max_steps", self.max_steps, low=0)
        check_int("max_interventions", self.max_interventions, low=0)
        if self.max_nodes is not None:
            check_int("max_nodes", self.max_nodes, low=1)
        if self.max_seconds is not None:
            object.__setattr__(self, "max_seconds", check_finite_number(
                "max_seconds", self.max_seconds, low=0.0, low_open=True))
        if self.escape is not None:
            object.__setattr__(self, "escape", check_finite_number("escape", self.escape, low=0.0))
        if self.motion_resolution is not None:
            object.__setattr__(self, "motion_resolution", check_finite_number(
                "motion_resolution", self.motion_resolution, low=0.0, low_open=True))


    def step_budget(self, distance: float, rate: float) -> int:
        """``max_steps``, or when None the budget scaled with the task.

        One greedy step moves one joint by ``step``, so D drops by at most ``rate * step`` per
        step (``rate`` [m/rad]: for a reach, the active links' length, the effector's largest
        lever arm; for a gaze, its weight). Closing the distance D0 takes at least
        D0 / (rate * step) steps; the budget is STEPS_PER_BOUND times that, and never below
        MIN_STEPS.
        """
        if self.max_steps is not None:
            return int(self.max_steps)
        if not (rate > 0 and math.isfinite(distance)):
            return MIN_STEPS
        return max(MIN_STEPS, math.ceil(STEPS_PER_BOUND * distance / (rate * self.step)))

    def node_budget(self, n_active: int) -> int:
        """``max_nodes``, or when None NODES_PER_JOINT per active joint, never below MIN_NODES."""
        if self.max_nodes is not None:
            return int(self.max_nodes)
        return max(MIN_NODES, NODES_PER_JOINT * int(n_active))


DEFAULT_SETTINGS = PlannerSettings()
"""The settings a planner gets when given none (one shared, frozen instance)."""


@dataclass(frozen=True)
class InterventionEvent:
    """One intervention: who acted at which step, and whether the planner got past the minimum.

    distance_before : the best D before the intervention [m]
    distance_after : the best D from the intervention until the next local minimum or the end
    helped : whether distance_after < distance_before
    """

    agent: str
    step: int
    distance_before: float
    distance_after: float
    helped: bool
    detail: str = ""


@dataclass(frozen=True, eq=False)
class PlanResult:
    """A planning run.

    status : PlanStatus
    path : (M, n) float, the postures of the trajectory, the start first [rad]
    effector_path : (M, 3) float, the first reach effector along the path [m]
    distances : (M,) float, D along the path
    distance : float, D at the end
    n_steps : int, M - 1
    n_collision_checks : int, postures collision-checked
    interventions : tuple of InterventionEvent
    seconds : float, wall time
    budget : with BUDGET_SPENT, the PlannerSettings field that ran out (one of BUDGETS)
    collision : (body shape, obstacle) names, or None: with INVALID_START the pair the start
        collides with; with NO_PATH the pair that blocked the closest posture the plan found
        (``kinematics.planning.blocking``; None when no step toward the target collides there)
    """

    status: PlanStatus
    path: np.ndarray
    effector_path: np.ndarray
    distances: np.ndarray
    distance: float
    n_steps: int
    n_collision_checks: int
    interventions: tuple
    seconds: float
    budget: str | None = None
    collision: tuple[str, str] | None = None

    @property
    def reached(self) -> bool:
        return self.status is PlanStatus.REACHED


@dataclass(frozen=True)
class Proposal:
    """What an intervention asks the planner to do; every field is optional.

    step : a new joint step dq [rad]
    restore_step : go back to the base step once past the local minimum
    postures : (k, n) float, postures to move through, each within dq of the previous one; the
        planner keeps the longest valid (in limits, collision-free) prefix
    tabu : (k, n) float, postures the greedy step may never select again
    abort : stop the plan (status ABORTED)
    detail : a note for the event record
    """

    step: float | None = None
    restore_step: bool = False
    postures: np.ndarray | None = None
    tabu: np.ndarray | None = None
    abort: bool = False
    detail: str = ""


def posture_key(q: np.ndarray) -> bytes:
    """A posture's identity on the trajectory: q rounded to 1e-9 rad, so q + dq - dq == q.

    The bytes of :func:`kinematics.planning.greedy_kernels.int_key`, the (n,) int64 rows of the
    planner's visited and tabu keys.
    """
    return int_key(np.ascontiguousarray(q, dtype=float)).tobytes()


class CheckReport(Protocol):
    """What a collision check answers: ``in_collision`` (N,) bool, one per posture."""

    in_collision: np.ndarray


class Checker(Protocol):
    """A collision checker for one body in one scene (``kinematics.scene.CollisionChecker``)."""

    def check(self, T: np.ndarray, *, distance: bool = False) -> CheckReport:
        """Check postures given by their frames T (N, n+1, 4, 4)."""
        ...

    def first_free(self, T: np.ndarray, order: np.ndarray) -> tuple[int, int]:
        """The first free posture of T in ``order`` (or -1) and how many postures were checked."""
        ...


@runtime_checkable
class ScreeningChecker(Checker, Protocol):
    """A checker the planner can screen with in its compiled loops
    (``kinematics.scene.CollisionChecker``): the SOO planner takes only these
    (:func:`check_screening`, once, when it is built).

    ``screen_arrays``: the kernels' view of its shapes, the scene's parts, its thresholds and its
    buffers; a posture the screening leaves undecided has its pairs in those buffers, and
    ``fcl_rows_collide(n)`` judges them. ``check_moved`` and ``check_over`` check postures that
    differ from one collision-free posture only in some frames (``frames`` (n+1,) bool), the
    first given their frames, the second their joint values over that posture's frames T0.
    """

    screen_arrays: SceneArrays

    def fcl_rows_collide(self, n: int) -> bool:
        """Whether any of the n pairs the last screening left in its buffers collides."""
        ...

    def check_moved(self, T: np.ndarray, frames: np.ndarray) -> CheckReport:
        """:meth:`check` of postures whose frames outside ``frames`` are a free posture's."""
        ...

    def check_over(self, tree: KinematicTree, T0: np.ndarray, Q: np.ndarray, frames: np.ndarray) -> CheckReport:
        """:meth:`check_moved` of postures Q built over the free posture's frames T0."""
        ...

    def colliding_pairs(self, T: np.ndarray) -> tuple[tuple[str, str], ...]:
        """The (body shape, obstacle) pairs in collision in one posture's frames: what a failed
        plan names."""
        ...


def check_screening(checker: object) -> ScreeningChecker:
    """``checker`` if it is a :class:`ScreeningChecker` (with a :class:`SceneArrays`), else
    InputError naming what it lacks."""
    if not isinstance(checker, ScreeningChecker) or not isinstance(checker.screen_arrays, SceneArrays):
        offered = set(dir(checker))
        missing = [name for name in ("check", "first_free", "screen_arrays", "fcl_rows_collide", "check_moved",
                                     "check_over", "colliding_pairs") if name not in offered]
        raise fail("checker", type(checker).__name__,
                   "expected a kinematics.planning.contracts.ScreeningChecker (e.g. kinematics.scene.CollisionChecker)"
                   + (f"; it lacks {', '.join(missing)}" if missing else "; its screen_arrays is not a SceneArrays"))
    return checker


class _Objective(Protocol):
    """D on batches of frames (``kinematics.planning.soo.Objective``)."""

    def distances(self, T: np.ndarray) -> np.ndarray:
        """D of each frame set; T (K, n+1, 4, 4) -> (K,)."""
        ...


class _Services(Protocol):
    """What a PlannerState asks of the planning run behind it (``soo._Search``)."""

    checker: ScreeningChecker
    tree: KinematicTree
    objective: _Objective
    deadline: float | None
    max_nodes: int
    n_checks: int

    def free(self, Q: np.ndarray) -> np.ndarray: ...

    def is_visited(self, q: np.ndarray) -> bool: ...

    def goal_postures(self) -> np.ndarray: ...

    def spend(self, budget: str) -> None: ...

    def free_motion_prefix(self, Q: np.ndarray, start: np.ndarray | None = None) -> int: ...

    def first_free_walk(self, U: np.ndarray, q: np.ndarray, act: np.ndarray, magnitude: float,
                        dq: float) -> tuple[int, np.ndarray | None]: ...


@dataclass(frozen=True, eq=False)
class PlannerState:
    """What an intervention sees at a local minimum. Read-only; services go through methods.

    step : index of the current posture in the path
    q : (n,) the current posture; path : (M, n) the trajectory so far; distances : (M,) D on it
    distance : D now; best_distance : the smallest D so far
    dq, base_dq : the current and the base joint step [rad]
    active : joint indices the planner moves; model : the ArticulatedModel
    terms : the objective terms; eps : the stopping threshold; rng : the plan's Generator
    motion_resolution : how finely the planner checks motions [rad] (None: postures only)
    interventions_left : how many more interventions the plan may use, this one included
        (``PlannerSettings.max_interventions`` minus those used; None: not counted)
    """

    step: int
    q: np.ndarray
    path: np.ndarray
    distances: np.ndarray
    distance: float
    best_distance: float
    dq: float
    base_dq: float
    active: tuple
    model: ArticulatedModel
    terms: tuple
    eps: float
    rng: np.random.Generator
    motion_resolution: float | None
    _search: _Services = field(repr=False)
    interventions_left: int | None = None

    @property
    def checker(self) -> Checker:
        """The plan's collision checker (its ``scene``, when it has one, is what a picture draws)."""
        return self._search.checker

    def free(self, Q: np.ndarray) -> np.ndarray:
        """Whether each posture (N, n) is within the joint limits and collision-free; (N,)."""
        return self._search.free(np.atleast_2d(np.asarray(Q, dtype=float)))

    def count_checks(self, n: int) -> None:
        """Count n postures an agent collision-checked itself (compiled screening, the
        checker's FCL for what it leaves) in the plan's ``n_collision_checks``."""
        self._search.n_checks += int(n)

    def out_of_time(self) -> bool:
        """Whether the plan's wall-time budget (``PlannerSettings.max_seconds``) is spent."""
        deadline = self._search.deadline
        return deadline is not None and time.perf_counter() > deadline

    @property
    def max_nodes(self) -> int:
        """The node budget of one complete-agent search (``PlannerSettings.node_budget``)."""
        return self._search.max_nodes

    def goal_postures(self) -> np.ndarray:
        """(k, n) collision-free postures that bring the first reach term's effector to its
        target: inverse kinematics from seeded starts, computed once per plan (k may be 0)."""
        return self._search.goal_postures()

    def spend(self, budget: str) -> None:
        """Tell the planner an agent declined because ``budget`` (one of BUDGETS) ran out: if
        no other agent helps, the plan ends with BUDGET_SPENT naming it."""
        if budget not in BUDGETS:
            raise fail("budget", budget, f"expected one of {', '.join(BUDGETS)}")
        self._search.spend(budget)

    def reachable_prefix(self, Q: np.ndarray, start: np.ndarray | None = None) -> int:
        """How many postures of the segment Q (N, n), moving on from ``start`` (default q), stay
        free, the motions between them included (at the planner's motion resolution)."""
        return self._search.free_motion_prefix(np.atleast_2d(np.asarray(Q, dtype=float)),
                                               None if start is None else np.asarray(start, dtype=float))

    def first_free_walk(self, U: np.ndarray, magnitude: float) -> tuple[int, np.ndarray | None]:
        """The posture perturbation's tries compiled: the first row of U (tries, len(active)),
        drawn directions of the active joints, whose walk of ``magnitude`` (infinity norm, steps
        of dq) is reachable and ends off the trajectory, and that walk ((-1, None) if none), the
        checks counted. The walk, proposed as it is, is not checked again."""
        return self._search.first_free_walk(np.ascontiguousarray(U, dtype=float),
                                            np.ascontiguousarray(self.q, dtype=float),
                                            np.asarray(self.active, dtype=np.int64), float(magnitude), float(self.dq))

    def objective(self, Q: np.ndarray) -> np.ndarray:
        """D of each posture (N, n); (N,)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        return self._search.objective.distances(self._search.tree.fk(Q))

    def visited(self, q: np.ndarray) -> bool:
        """Whether posture q (n,) already lies on the trajectory."""
        return self._search.is_visited(np.asarray(q, dtype=float))


class Intervention(Protocol):
    """An agent that gets the planner out of a local minimum.

    ``attempts`` (how often it may act in one episode) is read when present, else 1; an
    optional ``begin()`` is called at the start of each plan.
    """

    name: str

    def propose(self, state: PlannerState) -> Proposal | None: ...


class Policy(Protocol):
    """Chooses which intervention acts at a local minimum (paper Fig. 4c)."""

    def begin(self) -> None: ...

    def choose(self, state: PlannerState, episode: Sequence[str]) -> tuple[str, Proposal] | None: ...


@dataclass(frozen=True)
class PlanningProblem:
    """What to plan: a model from a start posture toward an objective, moving some joints.

    model : ArticulatedModel; q_start : (n,) [rad]; terms : Reach and Gaze terms;
    active : joint indices to move (default: all)
    """

    model: ArticulatedModel
    q_start: np.ndarray
    terms: tuple
    active: tuple | None = None
