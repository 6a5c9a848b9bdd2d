"""Planning one (person, task) case from K start postures, for accessibility as the number N
of distinct solutions (``ergo.solutions``).

Attempt 0 is the trajectory the case is scored on (``moo.study.plan_case``: the way to the
predicted held posture, or the plan itself), so ``EvaluationSettings.accessibility_attempts = 1``
is exactly the count of cases reached. Only when it reached are attempts 1..K-1 made: each
starts from the case's start posture with the task's active joints perturbed, each by a uniform
draw in +-``start_spread_rad``, clipped to its limits; a start in collision is drawn again, at
most :data:`START_DRAWS` times, and an attempt with no free start counts as not successful. A
case not reached has N = 0: who reaches is decided by one plan per case whatever K, and the
extra plans go where there is a way in to count (they also cost least there: a plan that fails
spends its whole budget). Attempt a's Generator is ``SeedSequence((entropy..., a))``; the caller
gives an entropy that no planner seed or design moves (``moo.study.ATTEMPT_STREAM``, 0, person,
task), so N counts the design's ways in, not a seed's draws, never depending on the workers.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ergo.solutions import distinct_solutions
from kinematics.model import ArticulatedModel
from kinematics.planning import PlanResult, PlanStatus
from kinematics.scene import CollisionChecker

START_DRAWS = 10     # start postures drawn per attempt before it counts as not successful


def attempt_rng(entropy: Sequence[int], attempt: int) -> np.random.Generator:
    """The Generator of attempt >= 1 of the case whose SeedSequence entropy is ``entropy``."""
    return np.random.default_rng(np.random.SeedSequence([*entropy, int(attempt)]))


def seeded_start(model: ArticulatedModel, checker: CollisionChecker, active: Sequence[int], spread: float,
                 rng: np.random.Generator, home: np.ndarray | None = None) -> np.ndarray | None:
    """A collision-free start: ``home`` (default the model's rest posture; the case's own start
    in :func:`count_solutions`), its active joints perturbed uniformly in +-spread [rad] and
    clipped to the joint limits; the first free of ``START_DRAWS`` draws (all drawn at once, so
    the Generator's state after does not depend on which was free), or None."""
    idx = np.asarray(active, dtype=int)
    home = model.q_home if home is None else home
    Q = np.repeat(np.asarray(home, dtype=float)[None], START_DRAWS, axis=0)
    Q[:, idx] += rng.uniform(-spread, spread, size=(START_DRAWS, len(idx)))
    Q = np.clip(Q, model.tree.qlim[:, 0], model.tree.qlim[:, 1])
    k, _ = checker.first_free(model.tree.fk(Q), np.arange(START_DRAWS, dtype=np.int64))
    return None if k < 0 else Q[k]


def count_solutions(first: PlanResult, plan_from: Callable[[np.ndarray, np.random.Generator], PlanResult],
                    model: ArticulatedModel, checker: CollisionChecker, probe: CollisionChecker,
                    active: Sequence[int], entropy: Sequence[int], attempts: int, spread: float) -> int:
    """N over K attempts: ``first`` is attempt 0 (the trajectory scored); attempts 1..K-1 are
    made only when it reached (module docstring). ``plan_from(q_start, rng)`` plans the case from a
    start posture with a Generator; ``probe`` is the scene's ``ergo.solutions.probe_checker``."""
    if first.status is not PlanStatus.REACHED:
        return 0
    paths = [first.effector_path]
    for a in range(1, attempts):
        rng = attempt_rng(entropy, a)
        q0 = seeded_start(model, checker, active, spread, rng, home=first.path[0])
        result = None if q0 is None else plan_from(q0, rng)
        if result is not None and result.status is PlanStatus.REACHED:
            paths.append(result.effector_path)
    return max(distinct_solutions(paths, probe)) + 1
