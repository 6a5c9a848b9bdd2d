"""Planning one (person, task) case from K start postures, for accessibility as the number N
of distinct solutions (``ergo.solutions``).

Attempt 0 is the case's ordinary plan: from the home posture with the case's own Generator, so
``EvaluationSettings.accessibility_attempts = 1`` is exactly the single plan. Attempt a >= 1
starts from the home posture with the task's active joints perturbed, each by a uniform draw in
+-``start_spread_rad``, clipped to its limits; a start in collision is drawn again, at most
:data:`START_DRAWS` times, and an attempt with no free start counts as not successful. Its
Generator is ``SeedSequence((case entropy..., a))``: the starts and the plans depend only on
(seed, design, person, task, attempt), never on the workers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ergo.solutions import distinct_solutions
from kinematics.model import ArticulatedModel
from kinematics.planning import PlanResult, PlanStatus
from kinematics.scene import CollisionChecker

START_DRAWS = 10     # start postures drawn per attempt before it counts as not successful


@dataclass(frozen=True)
class Attempts:
    """The outcome of K attempts: the plan scored (attempt 0's when it reached, else the first
    successful one's, else attempt 0's), its index, N and the number of successful attempts."""

    result: PlanResult
    scored: int
    n_solutions: int
    n_reached: int


def attempt_rng(entropy: Sequence[int], attempt: int) -> np.random.Generator:
    """The Generator of attempt >= 1 of the case whose SeedSequence entropy is ``entropy``."""
    return np.random.default_rng(np.random.SeedSequence([*entropy, int(attempt)]))


def seeded_start(model: ArticulatedModel, checker: CollisionChecker, active: Sequence[int], spread: float,
                 rng: np.random.Generator) -> np.ndarray | None:
    """A collision-free start: the home posture, its active joints perturbed uniformly in
    +-spread [rad] and clipped to the joint limits; the first free of ``START_DRAWS`` draws
    (all drawn at once, so the Generator's state after does not depend on which was free), or
    None."""
    idx = np.asarray(active, dtype=int)
    Q = np.repeat(np.asarray(model.q_home, dtype=float)[None], START_DRAWS, axis=0)
    Q[:, idx] += rng.uniform(-spread, spread, size=(START_DRAWS, len(idx)))
    Q = np.clip(Q, model.tree.qlim[:, 0], model.tree.qlim[:, 1])
    k, _ = checker.first_free(model.tree.fk(Q), np.arange(START_DRAWS, dtype=np.int64))
    return None if k < 0 else Q[k]


def plan_attempts(first: PlanResult, plan_from: Callable[[np.ndarray, np.random.Generator], PlanResult],
                  model: ArticulatedModel, checker: CollisionChecker, active: Sequence[int], entropy: Sequence[int],
                  attempts: int, spread: float, tolerance: float) -> Attempts:
    """Attempts 1..K-1 after ``first`` (attempt 0, already planned), and N over all K.

    ``plan_from(q_start, rng)`` plans the case from a start posture with a Generator.
    """
    results: list[PlanResult | None] = [first]
    for a in range(1, attempts):
        rng = attempt_rng(entropy, a)
        q0 = seeded_start(model, checker, active, spread, rng)
        results.append(None if q0 is None else plan_from(q0, rng))
    ok = [i for i, r in enumerate(results) if r is not None and r.status is PlanStatus.REACHED]
    groups = distinct_solutions([results[i].effector_path for i in ok], tolerance)
    scored = ok[0] if ok else 0
    return Attempts(result=results[scored], scored=scored, n_solutions=max(groups, default=-1) + 1,
                    n_reached=len(ok))
