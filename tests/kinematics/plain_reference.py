"""Plain Python references of the compiled planner's algorithms, one per algorithm: the greedy
step (:func:`greedy_step`; ``kinematics.planning.reference`` is the whole plain SOO planner),
the posture perturbation's tries, the free prefix of an agent's postures with its motions, and
RRT-Connect's search.

Each is written with numpy from the rule and checks through the planner state's own services
(``PlannerState.free``, ``visited``), never through the kernels. Tests compare them with the
kernels at a stated tolerance, not bitwise: the same statuses, answers and counts of checks, and
postures within ``PATH_TOL``. The kernels are then free to use numpy's own sums and sorts.
"""

from __future__ import annotations

import math

import numpy as np

from kinematics.planning import PosturePerturbation, Proposal
from kinematics.planning.connect_kernels import FIRST_CHUNK, check_order
from kinematics.planning.contracts import PlannerState
from kinematics.planning.motion import interpolate

PATH_TOL = 1e-9     # [rad]: postures of a kernel and of its reference agree within this


def same_path(a: np.ndarray, b: np.ndarray, tol: float = PATH_TOL) -> bool:
    """Whether two paths have the same length and agree within tol at every joint."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= tol))


# --------------------------------------------------------------------------- greedy step
def motion_free(search, joint: int, delta: float) -> bool:
    """Whether moving one joint by delta from the search's posture stays free at the motion
    resolution: the k - 1 postures on the way (k = ceil(|delta| / res)) checked, and counted."""
    res = search.settings.motion_resolution
    if res is None or abs(delta) <= res:
        return True
    k = math.ceil(abs(delta) / res - 1e-9)
    between = delta * np.arange(1, k) / k
    Tm = search.tree.fk_candidates(search.T, search.q, np.full(k - 1, joint), between)
    search.n_checks += k - 1
    return not search.checker.check(Tm).in_collision.any()


def greedy_step(search):
    """The greedy step of ``soo._Search`` (paper Fig. 1): the candidates q +- dq of each active
    joint within the limits, their D from the full FK, in order of D (stable), those whose key
    is tabu dropped, then the first that is collision-free (each checked in turn, counted) and
    whose motion is free. (q, frames, D), or None when no candidate is free."""
    joints, deltas = search._candidates()
    q, lo, hi = search.q, search.lo, search.hi
    moved = q[joints] + deltas
    inside = np.flatnonzero((moved >= lo[joints]) & (moved <= hi[joints]))
    Tc = search.tree.fk_candidates(search.T, q, joints[inside], deltas[inside])
    D = search.objective.distances(Tc)
    pos = np.argsort(D, kind="stable")
    order, D, Tc = inside[pos], D[pos], Tc[pos]
    tabu = search.ss.tabu
    if len(tabu) and len(order):
        keys = np.tile(np.round(q * 1e9).astype(np.int64), (len(order), 1))
        keys[np.arange(len(order)), joints[order]] = np.round((q[joints[order]] + deltas[order]) * 1e9).astype(np.int64)
        off = ~(keys[:, None, :] == tabu[None, :, :]).all(axis=2).any(axis=1)
        order, D, Tc = order[off], D[off], Tc[off]
    for i, k in enumerate(order):
        search.n_checks += 1
        if search.checker.check(Tc[i:i + 1]).in_collision[0]:
            continue
        if motion_free(search, joints[k], deltas[k]):
            qn = q.copy()
            qn[joints[k]] += deltas[k]
            return qn, Tc[i], float(D[i])
    return None


# --------------------------------------------------------------------------- posture perturbation
def walk(state: PlannerState, u: np.ndarray, magnitude: float) -> np.ndarray:
    """The walk of one try, u (m,) the drawn direction of the active joints: u over its largest
    magnitude (at least 1e-12), the goal q + magnitude u clipped to the limits, the walk to it in
    steps of at most dq."""
    act = np.asarray(state.active)
    lo, hi = state.model.tree.qlim[act, 0], state.model.tree.qlim[act, 1]
    u = u / max(np.abs(u).max(), 1e-12)
    goal = state.q.copy()
    goal[act] = np.clip(state.q[act] + magnitude * u, lo, hi)
    return interpolate(state.q, goal, state.dq)


def perturbation(agent: PosturePerturbation, state: PlannerState) -> Proposal | None:
    """:meth:`PosturePerturbation.propose` one try at a time: a direction drawn per try, the
    first walk reachable to its end and ending off the trajectory."""
    for _ in range(agent.tries):
        W = walk(state, state.rng.normal(size=len(state.active)), agent.magnitude)
        if state.reachable_prefix(W) == len(W) and not state.visited(W[-1]):
            return Proposal(postures=W, detail=f"walk of {agent.magnitude:g} rad in {len(W)} steps")
    return None


# --------------------------------------------------------------------------- motion prefix
def free_motion_prefix(search, Q: np.ndarray, start: np.ndarray) -> int:
    """``soo._Search.free_motion_prefix`` with the checker's ``check``: every posture within the
    limits checked (and counted), then every motion up to the first posture that is not free,
    its postures interpolated at the motion resolution."""
    ok = search.free(Q)
    bad = np.flatnonzero(~ok)
    n = len(Q) if not len(bad) else int(bad[0])
    res = search.settings.motion_resolution
    if res is None or n == 0:
        return n
    prev = np.vstack([start, Q[: n - 1]])
    span = np.abs(Q[:n] - prev).max(axis=1)
    k = np.maximum(1, np.ceil(span / res - 1e-9).astype(int))
    if k.max() <= 1:
        return n
    pair = np.repeat(np.arange(n), k - 1)
    first = np.cumsum(k - 1) - (k - 1)
    frac = (np.arange(len(pair)) - first[pair] + 1) / k[pair]     # 1/k .. (k-1)/k per motion
    between = prev[pair] + frac[:, None] * (Q[:n][pair] - prev[pair])
    hit = search.checker.check(search.tree.fk(between)).in_collision
    search.n_checks += len(between)
    if hit.any():
        n = int(pair[np.flatnonzero(hit)[0]])
    return n


# --------------------------------------------------------------------------- RRT-Connect
def nearest(tree, x: np.ndarray) -> int:
    """The tree's node nearest x (squared distances, numpy's sum; the first of equal ones)."""
    return int(np.argmin(((tree.q[:tree.n] - x) ** 2).sum(axis=1)))


def add(tree, q: np.ndarray, parent: int) -> int:
    """Add node q under ``parent`` to the agent's tree (``connect._Tree``: q, parent, n, reserve)."""
    tree.reserve(1)
    tree.q[tree.n], tree.parent[tree.n] = q, parent
    tree.n += 1
    return tree.n - 1


class PlainConnect:
    """RRT-Connect's extensions and segment checks of one search in Python, each segment's
    postures checked with ``PlannerState.free`` in chunks of doubling size: the reference of
    ``connect._Search`` (``connect_kernels.connect_run``)."""

    def __init__(self, state: PlannerState, res: float) -> None:
        self.state, self.res = state, res
        self.act = np.asarray(state.active)

    def free_run(self, a: np.ndarray, b: np.ndarray, whole: bool = True) -> tuple[np.ndarray, int]:
        """The segment's postures from a (excluded) to b, and how many lead free from a; not
        ``whole`` (only whether all are free matters), they are checked coarse to fine
        (:func:`check_order`) and the count is of the free ones first in that order."""
        seg = interpolate(a, b, self.res)
        Q = np.repeat(self.state.q[None], len(seg), axis=0)
        Q[:, self.act] = seg
        if not whole:
            Q = Q[check_order(len(seg))]
        done, size = 0, FIRST_CHUNK
        while done < len(seg):        # in doubling chunks: most runs are blocked early
            ok = self.state.free(Q[done:done + size])
            if not ok.all():
                return seg, done + int(np.argmin(ok))
            done, size = done + size, 2 * size
        return seg, len(seg)

    def leads_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        seg, k = self.free_run(a, b, whole=False)
        return k == len(seg)

    def grow(self, tree, x: np.ndarray, whole: bool, step: float) -> tuple[int, bool, int]:
        """Extend toward x (one edge, or, ``whole``, all the way while free): the last node,
        whether it is x, and how many nodes were added."""
        near = nearest(tree, x)
        span = np.abs(x - tree.q[near]).max()
        if span < 1e-12:
            return near, True, 0
        target = x if whole or span <= step else tree.q[near] + (x - tree.q[near]) * (step / span)
        seg, k = self.free_run(tree.q[near], target, whole)
        if not whole and k < len(seg):
            return -1, False, 0                      # trapped (Kuffner & LaValle)
        every = max(1, int(step / self.res))         # one node per edge length along the run
        marks = list(range(every - 1, k, every))
        if k and (not marks or marks[-1] != k - 1):
            marks.append(k - 1)
        last = near
        for i in marks:
            last = add(tree, seg[i], last)
        hit = k == len(seg) and np.abs(target - x).max() < 1e-12
        return (last if marks else -1), hit, len(marks)

    def connect(self, start, goal, lo: np.ndarray, hi: np.ndarray, step: float,
                budget: int) -> tuple[tuple[int, int] | None, bool]:
        """Grow the trees until they join or ``budget`` nodes are added: ((start node, goal node)
        or None, whether the plan's time ran out)."""
        a, b = start, goal
        work = 0
        while work < budget:
            if self.state.out_of_time():
                return None, True
            new, _, added = self.grow(a, self.state.rng.uniform(lo, hi), False, step)
            work += max(1, added)
            if new < 0:
                a, b = b, a
                continue
            other, hit, added = self.grow(b, a.q[new], True, step)
            work += added
            if hit:
                return ((new, other) if a is start else (other, new)), False
            a, b = b, a
        return None, False


