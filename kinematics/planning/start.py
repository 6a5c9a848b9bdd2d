"""Where a plan starts: a requested start posture, moved out of collision when it must be.

A person's start (the rest posture, or one a study or task gives) may collide with a layout:
a keyboard tray over the resting hands, a desk edge at the fingertips. That is no reason to
fail the case: :func:`free_start` moves the start to the nearest collision-free posture it
finds, moving only the joints the caller allows that carry a colliding shape; a pair that no
such joint moves (a thigh through a desk top) cannot be freed, and the person does not fit.

The search is fixed, so the same inputs give the same start on any machine and with any number
of workers. Displacements are measured joint by joint as shares of each joint's range (a
degree of wrist deviation weighs more than a degree of shoulder flexion). Candidate directions
in the movable joints' space: each joint alone (+ and -), each pair of joints (the four
diagonals), and ``START_DIRECTIONS`` unit directions drawn once from a Generator with the fixed
seed ``START_SEED``. Along each, ``START_LEVELS`` displacements up to ``START_MAX`` of the
ranges; the postures are clipped to the joint limits and checked level by level, in order of
their (clipped) displacement, the first free one kept. That start is then pulled back toward
the requested one along the straight line between them, to the nearest free posture of
``REFINE`` evenly spaced ones. When no candidate is free the person does not fit
(``StartFit.fits`` False): the case is ``invalid_start``, naming the pair its start collides with.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kinematics.errors import fail, frozen_array
from kinematics.model import ArticulatedModel
from kinematics.planning.contracts import ScreeningChecker, check_screening

START_LEVELS = 24          # displacement levels along each direction
START_MAX = 0.5            # the largest displacement: half of each joint's range
START_DIRECTIONS = 256     # seeded directions besides the joints alone and in pairs
START_SEED = 20231         # their Generator's seed: one fixed search everywhere
REFINE = 8                 # postures on the way back toward the requested start


@dataclass(frozen=True, eq=False)
class StartFit:
    """The start a plan uses, and why.

    q : (n,) float, the posture to plan from [rad]
    requested : (n,) float, the start asked for (the rest posture, or a study's or task's)
    collision : the (body shape, obstacle) pairs the requested start collides with; () when free.
        When the person does not fit, the pairs no allowed joint can free come first
    fits : whether q is collision-free (the requested start, or one moved out of collision);
        False: no free start within the search, q is the requested start
    """

    q: np.ndarray
    requested: np.ndarray
    collision: tuple = ()
    fits: bool = True

    @property
    def moved(self) -> bool:
        """Whether the start was moved out of a collision."""
        return self.fits and bool(self.collision)

    @property
    def displacement(self) -> float:
        """The largest joint change from the requested start [rad] (0 when not moved)."""
        return float(np.max(np.abs(self.q - self.requested), initial=0.0))

    def moved_joint(self, model: ArticulatedModel) -> str | None:
        """The name of the joint that moved most, None when the start was not moved."""
        if not self.moved:
            return None
        return model.tree.names[int(np.argmax(np.abs(self.q - self.requested)))]


def _directions(k: int) -> np.ndarray:
    """(m, k) unit directions: each axis + and -, each pair's four diagonals, then the seeded ones."""
    eye = np.eye(k)
    rows = [eye, -eye]
    if k > 1:
        i, j = np.triu_indices(k, 1)
        for si, sj in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            P = np.zeros((len(i), k))
            P[np.arange(len(i)), i] = si
            P[np.arange(len(i)), j] = sj
            rows.append(P / np.sqrt(2.0))
    R = np.random.default_rng(START_SEED).standard_normal((START_DIRECTIONS, k))
    rows.append(R / np.linalg.norm(R, axis=1, keepdims=True))
    return np.concatenate(rows)


def _movable(model: ArticulatedModel, pairs: Sequence[tuple[str, str]],
             allowed: Sequence[int]) -> tuple[np.ndarray, tuple]:
    """The allowed joints that carry a shape of a colliding pair (sorted), and the pairs that
    no such joint moves (a thigh through a desk top): no allowed move can free those."""
    names = {s.name: s for s in model.body.shapes}
    mask = np.zeros(model.tree.n, dtype=bool)
    mask[np.asarray(list(allowed), dtype=np.int64)] = True
    movable = np.zeros(model.tree.n, dtype=bool)
    stuck = []
    for pair in pairs:
        carry = np.zeros(model.tree.n, dtype=bool)
        for name in pair:
            if name in names:
                carry |= model.tree.ancestors[names[name].frame] & mask
        if not carry.any():
            stuck.append(pair)
        movable |= carry
    return np.flatnonzero(movable), tuple(stuck)


def free_start(model: ArticulatedModel, checker: ScreeningChecker, q: np.ndarray,
               allowed: Sequence[int]) -> StartFit:
    """The start to plan from: ``q`` (n,) if it is collision-free, else the nearest free
    posture the fixed search (module docstring) finds by moving the joints of ``allowed``
    (indices) that carry a colliding shape.

    ``q`` must lie within the joint limits (InputError otherwise). Checked with ``checker``
    (the plan's own, e.g. ``kinematics.scene.CollisionChecker``), which names the pairs
    (``colliding_pairs``).
    """
    checker = check_screening(checker)
    tree = model.tree
    q = tree.check_q(q, "q_start")[0].copy()
    lo, hi = tree.qlim[:, 0], tree.qlim[:, 1]
    if not tree.within_limits(q[None])[0]:
        outside = [tree.names[j] for j in np.flatnonzero((q < lo) | (q > hi))]
        raise fail("q_start", ", ".join(outside), "every joint within its limits (kinematics.model.joint_limits)")
    T0 = tree.fk(q[None])
    if not checker.check(T0).in_collision[0]:
        return StartFit(q=frozen_array(q), requested=frozen_array(q))
    pairs = checker.colliding_pairs(T0)
    joints, stuck = _movable(model, pairs, allowed)
    if stuck:          # named first: what makes the person not fit
        pairs = stuck + tuple(p for p in pairs if p not in stuck)
        return StartFit(q=frozen_array(q), requested=frozen_array(q), collision=pairs, fits=False)
    span = (hi - lo)[joints]
    U = _directions(len(joints)) * span              # radians per unit share of the ranges
    prev = 0.0
    for level in range(1, START_LEVELS + 1):
        share = START_MAX * level / START_LEVELS
        Q = np.repeat(q[None], len(U), axis=0)
        Q[:, joints] = np.clip(q[joints] + share * U, lo[joints], hi[joints])
        size = np.linalg.norm((Q[:, joints] - q[joints]) / span, axis=1)
        order = np.argsort(size, kind="stable").astype(np.int64)
        k, _ = checker.first_free(tree.fk(Q), order)
        if k >= 0:
            return StartFit(q=frozen_array(_pulled_back(tree, checker, q, Q[k], prev / share)),
                            requested=frozen_array(q), collision=pairs)
        prev = share
    return StartFit(q=frozen_array(q), requested=frozen_array(q), collision=pairs, fits=False)


def _pulled_back(tree, checker: ScreeningChecker, q: np.ndarray, found: np.ndarray, low: float) -> np.ndarray:
    """The free posture nearest q among ``REFINE`` evenly spaced on the line from q to ``found``
    (a free posture), from the share ``low`` of the way (the last level with none free) on."""
    t = low + (1.0 - low) * np.arange(1, REFINE + 1) / REFINE
    Q = q[None] + t[:, None] * (found - q)[None]
    Q[-1] = found                                   # bitwise the free one: t = 1
    k, _ = checker.first_free(tree.fk(Q), np.arange(REFINE, dtype=np.int64))
    return Q[k]
