"""The held posture: the most comfortable posture that does the task, collision-free.

The greedy planner answers whether a person can get to the target, and how; where it stops is
an accident of its steps and its seed. The posture a person holds is predicted instead, as
Jack, Santos and IPS IMMA do it: by optimisation (Marler, Rahmatalla, Shanahan & Abdel-Malek
2005, SAE 2005-01-2680; Yang, Marler, Kim, Arora & Abdel-Malek 2004, "Multi-objective
optimization for upper body posture prediction"). Over the task's active joints q (and any
group the free start moved) within their limits it minimises the discomfort

    f(q) = sum_a ((q_a - qN_a) / (hi_a - lo_a))^2  +  sum_c (|M_c(q)| / S_c)^2

- joint displacement from a neutral posture qN, as a share of each joint's range (Marler et
  al.'s term; the trunk's and neck's side-bend and twist over ``TWIST_SPAN_DEG``); the neutral
  posture is RULA's best band for every joint (:data:`NEUTRAL_DEG`);
- the static moment |M_c| of gravity and the held load at the shoulders, elbows, trunk and
  neck over that joint's strength S_c (``ergo.statics``: the same moments and strengths as the
  fatigue model), so a posture that holds the arm far out costs what it costs the muscles;

subject to

- the task done: the planner's objective D (reach and gaze terms, ``kinematics.planning``) at
  most ``REACH_SHARE`` of its threshold eps, so the predicted posture reaches as the plan did;
  where the task looks is the gaze term's part of D;
- no collision: each body shape moved by the active joints is held apart from each obstacle
  part near it (the nearest 8, or 16: ``SLOT_SIZES``) by a separating plane that is itself a
  variable of the problem, so the optimiser chooses it (``ergo.separation``; a mesh's piece
  nearest the body is held apart as if it were convex). The parts near the start and those
  round each reach target (held apart from the arm that goes there) come first; the pairs are
  found again at the answer, and the problem re-solved (``ROUNDS``) until they stay the same.

The problem is a casadi ``nlpsol`` (IPOPT) built once per process for each mannequin and task
shape (which terms, which joints, which hand). It is solved from the neutral posture (joints the
task does not use, e.g. an arm the free start moved, from where the start put them), first with
the wrists held straight, so the answer does not depend on where the plan happened to stop; from
the planner's end only when those solves fail. The answer must verify: numpy's kinematics give
D <= eps, FCL finds it collision-free. The way there starts where the plan starts: a straight
joint-space move to the held posture, in steps no larger than the planner's (the idle joints
moving first or last, if need be), else RRT-Connect (``kinematics.planning.connect.
connect_postures``) on a Generator that no planner seed or design moves, so the motion scored
is the planner's in nothing; only when both fail does it leave the plan's own path at a later
posture, or its end. Its detours are then cut. When no verified posture is more comfortable
than the planner's end, or no way to it is found, the planner's end is kept and the breakdown
says why: the prediction is never worse. A plan that stopped short of the task (a local minimum,
a spent budget) is given the same prediction, from the neutral posture only: when a verified
posture and a way to it are found, the case reaches along that way.
"""

from __future__ import annotations

import hashlib
import math
import pickle
from collections.abc import Sequence
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from ergo.separation import SUPPORT_POINTS, Pairs, near_pairs
from ergo.statics import STATIC_JOINTS, G, carried_segments, joint_strength
from kinematics.errors import fail, frozen_array
from kinematics.model import Mannequin
from kinematics.model.ik import symbolic_fk
from kinematics.planning import Gaze, PlanResult, PlanStatus, Reach
from kinematics.planning.connect import connect_postures
from kinematics.planning.motion import segment, shortcut
from kinematics.planning.objective import Objective
from kinematics.scene.collision import CollisionChecker

__all__ = ["NEUTRAL_DEG", "HeldPosture", "discomfort", "neutral_posture", "predict_held_posture", "rerouted"]

# The neutral posture [deg] where it is not 0 (0: upright trunk and neck, arms hanging, wrists
# straight: the centre of RULA's best band for each). Lower arm: RULA's best band is 60-100 deg
# of elbow flexion (McAtamney & Corlett 1993, Applied Ergonomics 24(2):91-99), centre 80.
# Neck: RULA's best band is 0-10 deg of flexion, centre 5 (its extension scores 4).
NEUTRAL_DEG = {"right_elbow_flexion": 80.0, "left_elbow_flexion": 80.0, "neck_flexion": 5.0}
STRAIGHT_WRIST = ("wrist_flexion", "wrist_deviation")   # held straight when the task allows
TWIST_JOINTS = ("spine_lateral_bend", "spine_rotation", "neck_lateral_bend", "neck_rotation")
TWIST_SPAN_DEG = 20.0    # their displacement unit: twice RULA's 10 deg flag (cedo's choice)
REACH_SHARE = 0.9        # solve to 0.9 eps: numpy's D of the answer stays within eps
PLANE_RANGE_M = 0.15     # obstacle parts nearer a moving shape than this are held apart from it
PLANE_CLEARANCE_M = 0.002  # by at least this much
CLOSE_M = 0.004          # an answer this close to a part it was not held apart from is solved again
SLOT_SIZES = (8, 16)     # the nearest parts, each with its own plane variables: a problem of
                         # 8 slots, or of 16 when more parts are near (a cramped bay)
POINT_SIZES = (8, SUPPORT_POINTS)  # support points per slot: 8 holds a box's corners, 16
                         # a mesh piece or a cylinder's prism; IPOPT's time grows with the rows,
                         # and a box padded to 16 doubled them for nothing (0.64 -> 0.36 s per
                         # workstation design)
KEPT_PROBLEMS = 128      # problems kept per process (a study has a few per person and task, ~6 MB each)
_PROBLEMS: dict = {}     # by the mannequin's content and the task's shape, oldest first
_OFFSET_BOUND = 100.0    # |c| [m]: keeps an unused plane's offset bounded
ROUNDS = 4               # solves at most, each with the parts near the previous answer
WAY_TRIES = 12           # path postures tried as the place to leave the plan for the held one
# |e| and the gaze angle have a kink at 0, where an answer that gives the whole of eps to one
# term lies, and IPOPT crawls there: they are rounded off, sqrt(|e|^2 + r^2) and the angle of
# the sine sqrt(sin^2 + s^2), which only overstates D (by at most r and s).
ROUND_REACH_M = 0.002
ROUND_GAZE_RAD = 0.02
# The monotone barrier from mu 1e-2: the adaptive one (kinematics.model.ik's) crawled on reach
# and gaze together (20 of 34 maintenance solves converged in 150 iterations; monotone 33 of 34).
_IPOPT = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 150,
          "ipopt.tol": 1e-6, "ipopt.mu_strategy": "monotone", "ipopt.mu_init": 1e-2,
          "ipopt.bound_push": 1e-2, "ipopt.bound_frac": 1e-2}


@dataclass(frozen=True, eq=False)
class HeldPosture:
    """The held posture of a case and how it was found.

    q : (n,) float, the posture scored [rad]
    discomfort : f at q
    planner_discomfort : f at the planner's end (+inf when the planner stopped short of the task)
    why : "predicted", or why the planner's end was kept: "no better posture" (no solve gave a
        verified posture of lower discomfort), "way blocked" (no way to it was found)
    planner_reached : whether the planner's own plan reached where it was sent (False: it
        stopped short, and the case reaches only by the predicted posture and the way found to
        it); a plan sent to a palm contact's approach (``moo.design_scene.approach_point``)
        reaches without doing the task, so its ``planner_discomfort`` is +inf
    """

    q: np.ndarray
    discomfort: float
    planner_discomfort: float
    why: str
    planner_reached: bool = True

    @property
    def predicted(self) -> bool:
        """Whether q is the prediction (False: the planner's end, kept)."""
        return self.why == "predicted"


def covered_shapes(shapes: Sequence) -> frozenset[int]:
    """Indices of the capsules that lie in the convex hull of two others: the same frame and
    radius, each end the midpoint of theirs (the flat hand's middle capsule,
    ``kinematics.model.hand``). A plane that holds both others off an obstacle holds it off
    too (its ends are their ends' averages, and the plane's distance is linear), so the
    posture problem needs no plane of its own for it; FCL still checks it."""
    out = set()
    capsules = [(k, s) for k, s in enumerate(shapes) if hasattr(s, "p0")]
    for k, s in capsules:
        for i, a in capsules:
            for j, b in capsules:
                if i < j and k not in (i, j) and a.frame == b.frame == s.frame and a.radius == b.radius == s.radius \
                        and np.allclose((a.p0 + b.p0) / 2, s.p0, atol=1e-12) \
                        and np.allclose((a.p1 + b.p1) / 2, s.p1, atol=1e-12):
                    out.add(k)
    return frozenset(out)


def displacement_spans(model: Mannequin) -> np.ndarray:
    """(n,) [rad]: what one unit of each joint's displacement is, its range (Marler et al.),
    but :data:`TWIST_SPAN_DEG` for the trunk's and neck's side-bend and twist, which RULA counts
    from 10 deg on (``EvaluationSettings.flag_threshold_deg``): over their wide ranges, a person
    who twists 20 deg to save a few newton-metres would otherwise be the comfortable one."""
    span = np.diff(model.tree.qlim, axis=1)[:, 0].copy()
    for name in TWIST_JOINTS:
        span[model.tree.index(name)] = math.radians(TWIST_SPAN_DEG)
    return span


def neutral_posture(model: Mannequin) -> np.ndarray:
    """qN (n,): :data:`NEUTRAL_DEG`, else 0, within the joint limits; the legs at the rest posture."""
    q = np.zeros(model.tree.n)
    legs = [j for g in ("right_leg", "left_leg") if g in model.groups for j in model.groups[g]]
    q[legs] = np.asarray(model.q_home)[legs]
    for name, deg in NEUTRAL_DEG.items():
        q[model.tree.index(name)] = math.radians(deg)
    lim = model.tree.qlim
    return np.clip(q, lim[:, 0], lim[:, 1])


class _Problem:
    """The posture-prediction NLP of one mannequin and task shape, built once.

    Variables: the active joints, then per convex slot a plane (n (3), c). Parameters: the
    fixed joints' values, per term its target (3) and weight, eps, the load [kg], per convex
    slot (shape one-hot (S), on, support points (3 x n_points), rounding). A slot that is off
    holds for any posture."""

    def __init__(self, model: Mannequin, kinds: tuple, active: tuple, hand: str, n_slots: int,
                 n_points: int) -> None:
        tree = model.tree
        self.n_slots, self.n_points = n_slots, n_points
        self.active = active
        self.fixed = tuple(j for j in range(tree.n) if j not in active)
        qa = ca.SX.sym("q", len(active))
        q_fixed = ca.SX.sym("q_fixed", len(self.fixed))
        targets = ca.SX.sym("targets", 3, len(kinds))
        weights = ca.SX.sym("weights", len(kinds))
        eps = ca.SX.sym("eps")
        load = ca.SX.sym("load_kg")
        q = [None] * tree.n
        for i, j in enumerate(active):
            q[j] = qa[i]
        for i, j in enumerate(self.fixed):
            q[j] = q_fixed[i]
        T = symbolic_fk(tree, q)

        def point(frame, offset):
            return ca.mtimes(T[frame][:3, :3], ca.DM(offset)) + T[frame][:3, 3]

        D = 0
        for i, (kind, name) in enumerate(kinds):
            e = model.effector(name)
            p = point(e.frame, e.offset)
            if kind == "reach":
                D += weights[i] * ca.sqrt(ca.sumsqr(p - targets[:, i]) + ROUND_REACH_M ** 2)
            else:       # gaze: the angle between the line of sight and the target's direction
                d = ca.mtimes(T[e.frame][:3, :3], ca.DM(e.direction))
                v = targets[:, i] - p
                sine = ca.sumsqr(ca.cross(d, v)) + ROUND_GAZE_RAD ** 2 * ca.sumsqr(v)
                D += weights[i] * ca.atan2(ca.sqrt(sine), ca.dot(d, v))
        f = self._discomfort(model, T, point, qa, load, hand)
        # every shape the active joints move, as its axis ends (2 x 3) and radius; a shape in the
        # hull of two others (the flat hand's middle capsule) is held apart with them
        moving = tree.ancestors[:, list(active)].any(axis=1)
        covered = covered_shapes(model.body.shapes)
        self.shapes = tuple(s for s, sh in enumerate(model.body.shapes) if moving[sh.frame] and s not in covered)
        S = len(self.shapes)
        ends = [(point(model.body.shapes[s].frame, model.body.shapes[s].p0),
                 point(model.body.shapes[s].frame, model.body.shapes[s].p1), model.body.shapes[s].radius)
                for s in self.shapes]
        g, lbg = [D - REACH_SHARE * eps], [-np.inf]
        x, lbx, ubx = [qa], list(tree.qlim[list(active), 0]), list(tree.qlim[list(active), 1])
        convex = ca.SX.sym("convex", S + 2 + 3 * n_points, n_slots)

        def selected(one_hot):
            a = sum((one_hot[k] * e[0] for k, e in enumerate(ends)), ca.DM.zeros(3))
            b = sum((one_hot[k] * e[1] for k, e in enumerate(ends)), ca.DM.zeros(3))
            return a, b, sum(one_hot[k] * e[2] for k, e in enumerate(ends))

        for slot in range(n_slots):
            col = convex[:, slot]
            a, b, r = selected(col[:S])
            on, V, rho = col[S], ca.reshape(col[S + 1:S + 1 + 3 * n_points], 3, n_points), col[-1]
            n, c = ca.SX.sym(f"n{slot}", 3), ca.SX.sym(f"c{slot}")
            x += [n, c]
            lbx += [-1.0] * 3 + [-_OFFSET_BOUND]
            ubx += [1.0] * 3 + [_OFFSET_BOUND]
            g += [on * (ca.dot(n, a) + r - c), on * (ca.dot(n, b) + r - c)]
            g += [on * (c + PLANE_CLEARANCE_M + rho - ca.dot(n, V[:, i])) for i in range(n_points)]
            g.append(ca.sumsqr(n) - 1.0)
            lbg += [-np.inf] * (3 + n_points)
        p = ca.vertcat(q_fixed, ca.vec(targets), weights, eps, load, ca.vec(convex))
        self.solver = ca.nlpsol("held_posture", "ipopt",
                                {"x": ca.vertcat(*x), "p": p, "f": f, "g": ca.vertcat(*g)}, _IPOPT)
        self.f = ca.Function("discomfort", [qa, q_fixed, load], [f])
        self.lbx, self.ubx, self.lbg = np.array(lbx), np.array(ubx), np.array(lbg)

    def _discomfort(self, model, T, point, qa, load, hand):
        tree = model.tree
        neutral = neutral_posture(model)[list(self.active)]
        span = displacement_spans(model)[list(self.active)]
        f = ca.sumsqr((qa - ca.DM(neutral)) / ca.DM(span))
        frames, com, masses, joints = carried_segments(model)
        eff = model.effector(hand)
        down = ca.DM([0.0, 0.0, -G])
        weights = [(int(fr), point(int(fr), c), float(m)) for fr, c, m in zip(frames, com, masses, strict=True)]
        for name, jf in zip(STATIC_JOINTS, joints, strict=True):
            centre, z = T[int(jf)][:3, 3], T[int(jf)][:3, 2]
            M = ca.DM.zeros(3)
            for fr, at, m in weights:
                if tree.ancestors[fr, int(jf) - 1]:
                    M = M + ca.cross(at - centre, m * down)
            if tree.ancestors[eff.frame, int(jf) - 1]:
                M = M + ca.cross(point(eff.frame, eff.offset) - centre, load * down)
            s = joint_strength(name, model.anthropometry)
            strength = ca.if_else(ca.dot(M, z) >= 0, s.resist_flexing_nm, s.resist_extending_nm)
            f += ca.sumsqr(M) / strength ** 2
        return f

    def slots(self, pairs: Pairs) -> tuple[np.ndarray, np.ndarray]:
        """The slot parameters of ``pairs`` (rows, n_slots) and the planes' warm start
        (4 * n_slots,): the nearest pairs fill the slots, the rest are off."""
        S = len(self.shapes)
        k = self.n_points
        convex = np.zeros((S + 2 + 3 * k, self.n_slots))
        planes = np.tile([0.0, 0.0, 1.0, 0.0], self.n_slots)
        for slot, (s, _, n, mid, V, rho) in enumerate(pairs.items[:self.n_slots]):
            if len(V) > k:
                raise ValueError(f"{len(V)} support points for a problem of {k}")  # pragma: no cover
            V = np.vstack([V, np.repeat(V[:1], k - len(V), axis=0)])     # a repeat adds nothing
            convex[self.shapes.index(s), slot] = 1.0
            convex[S, slot] = 1.0
            convex[S + 1:S + 1 + 3 * k, slot] = V.T.ravel(order="F")
            convex[-1, slot] = rho
            planes[4 * slot:4 * slot + 4] = [*n, float(n @ mid)]
        return convex, planes

    def parameters(self, q_ref: np.ndarray, terms: Sequence, eps: float, load_kg: float,
                   convex: np.ndarray) -> np.ndarray:
        targets = np.array([t.target for t in terms], dtype=float).T
        weights = np.array([t.weight for t in terms], dtype=float)
        return np.concatenate([q_ref[list(self.fixed)], targets.ravel(order="F"), weights, [eps, load_kg],
                               convex.ravel(order="F")])

    def discomfort(self, q: np.ndarray, load_kg: float) -> float:
        return float(self.f(q[list(self.active)], q[list(self.fixed)], load_kg))

    def solve(self, start: np.ndarray, planes: np.ndarray, p: np.ndarray) -> np.ndarray | None:
        """The active joints' solution from posture ``start`` (n,) and planes ``planes``, or
        None when IPOPT failed."""
        k = len(self.active)
        x0 = np.concatenate([np.clip(start[list(self.active)], self.lbx[:k], self.ubx[:k]), planes])
        sol = self.solver(x0=x0, p=p, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=0.0)
        if self.solver.stats()["return_status"] not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
            return None
        return np.asarray(sol["x"], dtype=float).ravel()[:k]


def _digest(model: Mannequin) -> str:
    """What the problem reads of a mannequin (its kinematics, shapes, segments, person), as a
    digest kept by the mannequin: equal for the copies a worker receives."""
    def build() -> str:
        shapes = [(sh.name, sh.frame, sh.p0.tobytes(), sh.p1.tobytes(), sh.radius) for sh in model.body.shapes]
        content = (model.label, model.tree, model.effectors, model.groups, model.q_home.tobytes(),
                   model.segments, model.anthropometry, model.posture, shapes)
        # protocol 4: protocol 5 pickles an array by its write flag, which a copy does not keep
        return hashlib.sha256(pickle.dumps(content, protocol=4)).hexdigest()
    return model.derived("ergo.held_posture.digest", build)


def _fewest(sizes: tuple, n: int) -> int:
    """The smallest of ``sizes`` that holds n, else the largest."""
    return next((k for k in sizes if k >= n), sizes[-1])


def _problem(model: Mannequin, terms: Sequence, active: tuple, hand: str, pairs: Pairs | None = None) -> _Problem:
    """The problem of a mannequin and task shape, built once per process: a worker receives a
    fresh copy of the study's people with every design, and a build costs ~0.1 s. Sized for
    ``pairs``: the fewest of SLOT_SIZES that hold them (the most there are, if none does), and
    of POINT_SIZES that hold the support points of those that fill the slots."""
    kinds = tuple(("gaze" if isinstance(t, Gaze) else "reach", t.effector) for t in terms)
    items = () if pairs is None else pairs.items
    n_slots = _fewest(SLOT_SIZES, len(items))
    n_points = _fewest(POINT_SIZES, max((len(item[4]) for item in items[:n_slots]), default=0))
    key = (_digest(model), kinds, active, hand, n_slots, n_points)
    got = _PROBLEMS.get(key)
    if got is None:
        while len(_PROBLEMS) >= KEPT_PROBLEMS:
            _PROBLEMS.pop(next(iter(_PROBLEMS)))
        got = _PROBLEMS[key] = _Problem(model, kinds, active, hand, n_slots, n_points)
    return got


def _straight(model, checker: CollisionChecker, a: np.ndarray, q: np.ndarray, step: float,
              idle: Sequence[int] = ()) -> np.ndarray | None:
    """A collision-free move from a to q (the postures after a), straight, or with ``idle``
    joints (those the task does not use) moving first and then the rest, or the other way
    round; None when none is free."""
    idle = list(idle)
    stops = [[q]]
    if idle:
        idle_first = a.copy()
        idle_first[idle] = q[idle]            # the idle joints move first, then the rest
        task_first = q.copy()
        task_first[idle] = a[idle]            # or the other way round
        stops += [[idle_first, q], [task_first, q]]
    for via in stops:
        seg = np.vstack([segment(p0, p1, step) for p0, p1 in zip([a, *via[:-1]], via, strict=True)])
        if not checker.check(model.fk(seg)).in_collision.any():
            return seg
    return None


def _way(model, checker: CollisionChecker, path: np.ndarray, q: np.ndarray, step: float, active: Sequence[int],
         idle: Sequence[int], resolution: float, start_rng: np.random.Generator | None,
         rng: np.random.Generator | None) -> tuple[int, np.ndarray] | None:
    """Where to leave the plan's path for q, and the move from there: (k, postures after
    path[k]), moving the ``active`` joints. From the plan's start first, so that the way owes
    nothing to the planner's seed: a straight move (:func:`_straight`), else RRT-Connect on
    ``start_rng`` (a stream of its own, the same for every seed and for a nudged design, so a
    search in a scene moved by 1 mm draws the same samples). Then from the earliest of WAY_TRIES evenly
    spaced path postures with a straight move, then RRT-Connect from the plan's end on ``rng``.
    None when none is found."""
    seg = _straight(model, checker, path[0], q, step, idle)
    if seg is not None:
        return 0, seg
    if start_rng is not None:
        joined = connect_postures(model, checker, active, path[0], q, step=step, resolution=resolution, rng=start_rng)
        if joined is not None:
            return 0, joined
    M = len(path)
    for k in np.unique(np.linspace(0, M - 1, min(M, WAY_TRIES)).round().astype(int))[1:]:
        seg = _straight(model, checker, path[k], q, step, idle)
        if seg is not None:
            return int(k), seg
    if rng is not None:
        joined = connect_postures(model, checker, active, path[-1], q, step=step, resolution=resolution, rng=rng)
        if joined is not None:
            return M - 1, joined
    return None


def _target_shapes(model: Mannequin, problem: _Problem, terms: Sequence) -> list:
    """Per reach term, (its target, the problem's shapes on the chain to its effector: those no
    joint moves without moving the effector, e.g. the hand, forearm and upper arm, which are
    the ones that come near what is round the target)."""
    moves = model.tree.ancestors           # (frame, joint): the joint moves the frame
    out = []
    for t in terms:
        if isinstance(t, Reach):
            hand = moves[model.effector(t.effector).frame]
            chain = [s for s in problem.shapes if not (moves[model.body.shapes[s].frame] & ~hand).any()]
            out.append((t.target, chain))
    return out


def _solved(problem: _Problem, model, objective, checker, terms, start, eps, load_kg, hand) -> np.ndarray | None:
    """The verified solution from ``start`` (which also holds the joints the problem does not
    move), or None when a solve fails or an answer does not reach. The parts held apart are
    first those near the start (not the plan's end: an answer from the neutral posture then
    owes nothing to the plan's seed) and those round each reach target, held apart from the arm
    that goes there (:func:`_target_shapes`: else the first answer would meet the desk it
    reaches over, and be solved again); an answer that collides adds the parts near it, one that
    does not is solved again with the parts near it, up to ROUNDS solves, until every part close
    to the answer was held apart from it. Each solve takes the problem with enough slots."""
    active = list(problem.active)
    seen = [start]            # the postures whose near parts are held apart
    targets = _target_shapes(model, problem, terms)
    pairs = near_pairs(checker, model.fk(np.stack(seen)), problem.shapes, PLANE_RANGE_M, targets)
    q, got = start, None
    for _ in range(ROUNDS):
        sized = _problem(model, terms, problem.active, hand, pairs)
        convex, planes = sized.slots(pairs)
        x = sized.solve(q, planes, sized.parameters(start, terms, eps, load_kg, convex))
        if x is None:
            return got
        trial = start.copy()
        trial[active] = x
        T = model.fk(trial[None])
        if objective.distances(T)[0] > eps:
            return got
        if checker.check(T).in_collision[0]:        # held apart from a part it was not: add it
            seen.append(trial)
            pairs = near_pairs(checker, model.fk(np.stack(seen)), problem.shapes, PLANE_RANGE_M, targets)
            continue
        got = q = trial
        again = near_pairs(checker, T, problem.shapes, PLANE_RANGE_M)
        # done when every part the answer comes close to was held apart from it (the others'
        # planes could not have moved it: a KKT point of the problem with all of them)
        if again.within(CLOSE_M) <= pairs.pairs:
            break
        pairs = again
    return got


def predict_held_posture(model: Mannequin, checker: CollisionChecker, terms: Sequence, active: Sequence[int],
                         path: np.ndarray, *, eps: float, step: float, load_kg: float = 0.0,
                         hand: str = "right_hand", idle: Sequence[int] = (), resolution: float | None = None,
                         start_rng: np.random.Generator | None = None,
                         rng: np.random.Generator | None = None,
                         reached: bool = True) -> tuple[HeldPosture, np.ndarray]:
    """The held posture of a case and the way to it.

    Parameters
    ----------
    model : Mannequin; checker : its CollisionChecker in the design's scene
    terms : the plan's Reach / Gaze terms; active : the joints to predict
    path : (M, n) the plan's path, every posture collision-free [rad]
    eps : the planner's threshold on D [m]; step : its joint step [rad]
    load_kg : the load in ``hand`` (an effector name) [kg]
    idle : those of ``active`` the task does not use (e.g. the other arm, moved by a free
        start): the way may move them apart from the others
    resolution : the planner's motion resolution [rad] (default ``step``)
    start_rng, rng : the Generators of the RRT-Connect searches (``kinematics.planning.connect.
        connect_postures``) from the plan's start (give it a stream that is not the planner
        seed's) and from its end, when no straight move does; None: no such search
    reached : whether the plan reached where it was sent (recorded as ``planner_reached``).
        When its end does not do the task (``terms`` not within eps there: the greedy planner
        stopped at a local minimum or ran out of budget, or reached a palm contact's approach),
        the planner's end is never kept: the case reaches only when a predicted posture and a
        way to it are found (``why`` "predicted"), which makes who reaches less a matter of the
        planner's seed

    Returns
    -------
    (HeldPosture, way): ``way`` (M', n) the trajectory to score, from the plan's start to the
    held posture, no joint moving more than ``step`` at once (the plan's own moves excepted),
    its detours cut (:func:`kinematics.planning.motion.shortcut`); ``path`` itself when the planner's end is kept.
    """
    if not isinstance(model, Mannequin):
        raise fail("model", type(model).__name__, "posture prediction needs a Mannequin")
    active = tuple(sorted(int(j) for j in active))
    path = np.asarray(path, dtype=float)
    q_end = path[-1]
    resolution = step if resolution is None else resolution
    full = _problem(model, terms, active, hand)
    objective = Objective(model, terms)
    does_task = reached and objective.distances(model.fk(q_end[None]))[0] <= eps
    before = full.discomfort(q_end, load_kg) if does_task else math.inf
    # From the neutral posture: where the answer comes from does not depend on the plan (the
    # idle joints from where the start put them, on the same side of the layout). First with
    # straight wrists (RULA scores a wrist 1 only when it is straight: who can do the task with
    # straight wrists does), then with every joint, then from the planner's end if it does the task.
    task = [j for j in active if j not in set(idle)]
    neutral = q_end.copy()
    neutral[task] = neutral_posture(model)[task]
    straight = tuple(j for j in active if not model.tree.names[j].endswith(STRAIGHT_WRIST))
    tries = [(_problem(model, terms, straight, hand), neutral)] if straight != active else []
    best = None
    # from the end of a plan that stopped short only a solve from a seed's accident would start
    # there: who reaches would again depend on the seed
    ends = [(full, q_end)] if does_task else []
    for problem, start in (*tries, (full, neutral), *ends):
        best = _solved(problem, model, objective, checker, terms, start, eps, load_kg, hand)
        if best is not None:
            break
    after = math.inf if best is None else full.discomfort(best, load_kg)
    if after >= before:                 # no solve found one (inf), or not a better one
        return HeldPosture(frozen_array(q_end), before, before, "no better posture", reached), path
    way = _way(model, checker, path, best, step, active, idle, resolution, start_rng, rng)
    if way is None:
        return HeldPosture(frozen_array(q_end), before, before, "way blocked", reached), path
    k, tail = way
    direct = shortcut(model, checker, np.vstack([path[:k + 1], tail]), step)
    return HeldPosture(frozen_array(best), after, before, "predicted", reached), direct


def rerouted(result: PlanResult, model: Mannequin, objective: Objective, path: np.ndarray) -> PlanResult:
    """The plan along ``path`` (the held posture's way, from the same start), reached: path,
    effector path (the one ``result.effector_path`` follows, the first reach term's effector), D
    and step count; the plan itself when ``path`` is its own. A plan that stopped short and
    reaches by the way keeps its steps' record (interventions, checks, seconds)."""
    if path is result.path or (path.shape == result.path.shape and np.array_equal(path, result.path)):
        return result
    terms = objective.terms
    first = next((t for t in terms if isinstance(t, Reach)), terms[0])
    T = model.fk(path)
    D = objective.distances(T)
    return replace(result, status=PlanStatus.REACHED, path=path, distances=D, distance=float(D[-1]),
                   effector_path=model.effector(first.effector).position(T), n_steps=len(path) - 1,
                   budget=None, collision=None)


def discomfort(model: Mannequin, q: np.ndarray, active: Sequence[int], *, load_kg: float = 0.0,
               hand: str = "right_hand") -> float:
    """The discomfort f of posture q (n,) over the joints ``active`` (see the module notes)."""
    active = tuple(sorted(int(j) for j in active))
    return _problem(model, (Reach(hand, np.zeros(3)),), active, hand).discomfort(np.asarray(q, float), load_kg)
