"""The sampling escape: a short RRT out of a local minimum, grown in batches.

Each round draws a batch of samples, finds every sample's nearest tree node with one vectorised
distance over the tree array, steers, and checks the interpolated postures of all the round's
new edges in one batched collision call; the free edges join the tree. There is no Python loop
over single postures, and the work (nodes, samples, postures checked) is bounded by counts.
"""

from __future__ import annotations

import numba
import numpy as np

from kinematics.errors import check_finite_number, check_int
from kinematics.planning.contracts import PlannerState, Proposal
from kinematics.planning.motion import interpolate

FIRST_BATCH = 1                   # samples in a proposal's first round; each round doubles it


@numba.njit(cache=True, nogil=True)
def nearest(nodes: np.ndarray, samples: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """Index of each sample's nearest node (infinity norm, the first of equals); (B,)."""
    out = np.empty(samples.shape[0], dtype=np.intp)
    for s in range(samples.shape[0]):
        best, arg = np.inf, 0
        for i in range(nodes.shape[0]):
            d = 0.0
            for j in range(nodes.shape[1]):
                d = max(d, abs(nodes[i, j] - samples[s, j]))
                if d >= best:
                    break
            if d < best:
                best, arg = d, i
        out[s] = arg
    return out


class SamplingEscape:
    """A short RRT from the stuck posture toward any posture nearer the target than the best.

    The tree grows from the stuck posture; a node whose D is below the best distance so far
    ends the search, and the path to it is handed back to the greedy step. Samples are drawn
    uniformly within the joint limits, around the node nearest the target, or (goal bias) at
    goal postures: collision-free inverse-kinematics solutions for the first reach term, the
    plan's ``PlannerState.goal_postures`` (one set per plan, shared with the complete agent),
    toward which the tree extends repeatedly while it can (the "connect" step of RRT-Connect,
    Kuffner & LaValle 2000). Once there are goal postures, only a node within eps of the
    target ends the search early; the best node past the minimum is the fallback when the
    budget runs out.

    The tree grows in rounds of samples, one in the first and doubling up to ``batch``: all of
    a round's samples extend from the tree as it was when the round began, and all their edges
    (a connect sample's whole line of edges up to its goal posture) are collision-checked in
    one batched call. An edge joins the tree when every posture on it is free; a connect line
    keeps its free edges up to the first blocked one. Everything is drawn from the plan's
    generator, so a seed gives one tree.

    Parameters
    ----------
    max_nodes : tree size before giving up
    extend : the longest edge, in units of the planner's step (infinity norm)
    bias : probability of sampling around the node nearest the target
    goal_bias : probability of steering at a goal posture (when there are any)
    n_goals : how many of the plan's goal postures to steer at (0: no goal bias)
    attempts : how often it may act per episode
    batch : the most samples in one round (one collision call per round)
    max_samples : samples drawn before giving up (default 4 * max_nodes): blocked edges add no
        node, so this bounds the work when the tree cannot grow
    """

    name = "sampling_escape"

    def __init__(self, max_nodes: int = 1000, extend: float = 4.0, bias: float = 0.2, goal_bias: float = 0.3,
                 n_goals: int = 6, attempts: int = 2, batch: int = 64, max_samples: int | None = None) -> None:
        self.max_nodes = check_int("max_nodes", max_nodes, low=1)
        self.extend = check_finite_number("extend", extend, low=0.0, low_open=True)
        self.bias = check_finite_number("bias", bias, low=0.0, high=1.0)
        self.goal_bias = check_finite_number("goal_bias", goal_bias, low=0.0, high=1.0)
        self.n_goals = check_int("n_goals", n_goals, low=0)
        self.attempts = check_int("attempts", attempts, low=1)
        self.batch = check_int("batch", batch, low=1)
        self.max_samples = 4 * self.max_nodes if max_samples is None else check_int("max_samples", max_samples,
                                                                                   low=1)
        self._goals: np.ndarray | None = None      # goal postures of the current plan

    def begin(self) -> None:
        self._goals = None

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_goals"] = None
        return state

    def _goal_postures(self, state: PlannerState) -> np.ndarray:
        """Up to n_goals of the plan's goal postures (``PlannerState.goal_postures``, computed
        once per plan and shared with the complete agent), evenly spread; (k, n)."""
        goals = state.goal_postures() if self.n_goals else np.zeros((0, len(state.q)))
        if len(goals) > self.n_goals:
            goals = goals[np.linspace(0, len(goals) - 1, self.n_goals).round().astype(int)]
        return goals

    def propose(self, state: PlannerState) -> Proposal | None:
        rng, act = state.rng, np.asarray(state.active)
        tree = state.model.tree
        lo, hi = tree.qlim[act, 0], tree.qlim[act, 1]
        reach = self.extend * state.dq
        # Edges are checked densely enough for the planner's posture and motion checks.
        res = min(state.dq, state.motion_resolution or state.dq)
        goals: np.ndarray | None = None             # found on the first goal-biased sample
        nodes = np.empty((self.max_nodes, len(state.q)))
        nodes[0] = state.q
        parents = np.full(self.max_nodes, -1)
        dist = np.full(self.max_nodes, np.inf)
        dist[0] = state.distance
        count, drawn, rounds = 1, 0, 0
        goal = state.best_distance - 1e-9
        end = -1
        while count < self.max_nodes and drawn < self.max_samples and end < 0 and not state.out_of_time():
            # Rounds double from FIRST_BATCH up to ``batch``: an easy escape wastes little, a
            # long search pays the per-round cost rarely.
            b = min(FIRST_BATCH << min(rounds, 30), self.batch, self.max_samples - drawn)
            drawn += b
            rounds += 1
            u = rng.random(b)
            connect = u < self.goal_bias
            if connect.any() and goals is None:
                if self._goals is None:      # one set per plan: the target and scene do not change
                    self._goals = self._goal_postures(state)
                goals = self._goals
            if goals is None or not len(goals):
                connect[:] = False
            samples = self._samples(rng, u, connect, goals, nodes[int(np.argmin(dist[:count]))][act],
                                    reach, lo, hi, act)
            tree_a = np.ascontiguousarray(nodes[:count][:, act])
            near = nearest(tree_a, samples)
            new, parent = self._steer(tree_a, samples, near, connect, reach)
            if not len(new):
                continue
            full = np.tile(state.q, (len(new), 1))             # the other joints never move
            full[:, act] = new
            # A connect line's later edges start at the previous new node (parent < 0: -index - 1).
            chained = parent < 0
            start = nodes[np.maximum(parent, 0)]
            start[chained] = full[-parent[chained] - 1]
            # Lines are runs of edges (a tree parent, then chained ones): each keeps its free
            # edges up to the first blocked one.
            bad = (~self._free_edges(state, start, full, res)).astype(int)
            blocked = np.cumsum(bad)
            starts = np.flatnonzero(~chained)
            line = np.cumsum(~chained) - 1
            keep = blocked == (blocked[starts] - bad[starts])[line]
            idx = np.flatnonzero(keep)[: self.max_nodes - count]
            if not len(idx):
                continue
            slot = np.full(len(new), -1)
            slot[idx] = count + np.arange(len(idx))
            nodes[slot[idx]] = full[idx]
            parents[slot[idx]] = np.where(parent[idx] >= 0, parent[idx], slot[np.maximum(-parent[idx] - 1, 0)])
            dist[slot[idx]] = state.objective(full[idx])
            count += len(idx)
            d = dist[slot[idx]]
            # With goal postures the tree aims at them; without, any node past the minimum.
            stop = (d <= state.eps) | ((goals is None or not len(goals)) & (d < goal))
            if stop.any():
                end = int(slot[idx][np.flatnonzero(stop)[0]])
        if end < 0 and dist[:count].min() < goal:
            end = int(np.argmin(dist[:count]))     # no goal posture joined: the best node past the minimum
        if end < 0:
            return None
        chain, i = [], end
        while i > 0:
            chain.append(i)
            i = parents[i]
        out, q = [], state.q
        for i in reversed(chain):
            out.extend(interpolate(q, nodes[i], state.dq))
            q = nodes[i]
        return Proposal(postures=np.array(out),
                        detail=f"RRT of {count} nodes in {rounds} batches, "
                               f"{0 if goals is None else len(goals)} goal postures")

    def _samples(self, rng: np.random.Generator, u: np.ndarray, connect: np.ndarray, goals: np.ndarray | None,
                 centre: np.ndarray, reach: float, lo: np.ndarray, hi: np.ndarray, act: np.ndarray) -> np.ndarray:
        """The round's samples in the active joints: at goal postures (connect), around the best
        node (u below goal_bias + bias), or uniform in the limits."""
        out = np.empty((len(u), len(act)))
        around = ~connect & (u < self.goal_bias + self.bias)
        uniform = ~connect & ~around
        if connect.any():
            out[connect] = goals[rng.integers(len(goals), size=int(connect.sum()))][:, act]
        if around.any():
            out[around] = np.clip(centre + rng.normal(scale=reach, size=(int(around.sum()), len(act))), lo, hi)
        if uniform.any():
            out[uniform] = rng.uniform(lo, hi, size=(int(uniform.sum()), len(act)))
        return out

    @staticmethod
    def _steer(tree_a: np.ndarray, samples: np.ndarray, near: np.ndarray, connect: np.ndarray,
               reach: float) -> tuple[np.ndarray, np.ndarray]:
        """New nodes (active joints) and their parents: one edge of at most ``reach`` toward each
        sample, a line of such edges all the way to a connect sample. A parent >= 0 is a tree
        node; -i - 1 is the i-th new node (the previous edge of the same line)."""
        base = tree_a[near]
        step = samples - base
        span = np.abs(step).max(axis=1)
        moving = span >= 1e-12
        base, step, span = base[moving], step[moving], span[moving]
        k = np.where(connect[moving], np.maximum(1, np.ceil(span / reach - 1e-9).astype(int)), 1)
        edge = np.repeat(np.arange(len(k)), k)               # the sample each new node steers to
        first = np.cumsum(k) - k
        j = np.arange(len(edge)) - first[edge] + 1           # 1..k along the sample's line
        frac = np.minimum(j * (reach / span[edge]), 1.0)
        new = base[edge] + frac[:, None] * step[edge]
        # the first node of a line hangs on the tree, the others on the node before
        parent = np.where(j == 1, near[moving][edge], -(np.arange(len(edge)) - 1) - 1)
        return new, parent.astype(np.intp)

    @staticmethod
    def _free_edges(state: PlannerState, start: np.ndarray, end: np.ndarray, res: float) -> np.ndarray:
        """Whether each edge start[i] -> end[i] is free at resolution ``res``, in one batched check."""
        span = np.abs(end - start).max(axis=1)
        k = np.maximum(1, np.ceil(span / res - 1e-9).astype(int))
        edge = np.repeat(np.arange(len(end)), k)
        first = np.cumsum(k) - k
        frac = (np.arange(len(edge)) - first[edge] + 1) / k[edge]
        postures = start[edge] + frac[:, None] * (end[edge] - start[edge])
        free = state.free(postures)
        return np.logical_and.reduceat(free, first)
