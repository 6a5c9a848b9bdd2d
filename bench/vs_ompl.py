"""Benchmark: the modified SOO (automatic policy) against OMPL's RRT-Connect on random RRR scenes.

Run from the repository root:  python -m bench.vs_ompl [--seeds 1 2 3 4 5] [--n-scenes 60]
Needs the benchmark extra:      pip install -e ".[bench]"   (OMPL's Python bindings, ``ompl`` on PyPI)

The scenes. Scene i of seed s (seeded from ``SeedSequence([s, i])``) has a planar robot with the
paper's link lengths, cycling through (0.2, 0.1, 0.2), (0.2, 0.2, 0.25), (0.2, 0.2, 0.4) m, a random
start posture, 2-3 random prisms (triangles and rotated blocks, 4-18 cm) placed in the reach disc
so that the start posture is free, and a destination drawn uniformly in the reach disc, outside
every obstacle, at least 15 cm from the start's tip, and *reachable*: some collision-free posture
of a bank of 40,000 uniform random postures puts the tip within eps of it. That check uses
neither planner's machinery (no IK, no planning), so the goal set favours neither. It does not
prove the goal is in the start's connected component of the free space: scenes that neither
planner solves are given to a long RRT-Connect run afterwards (``--oracle-s``) to tell hard from
impossible. Seeds 1 to 5 with 60 scenes each are the issue's benchmark (300 scenes).

The planners, on the same ``CollisionChecker`` (no self-collision, as in the paper's study):

* SOO: ``plan(robot, checker, q0, [Reach("tip", goal)], settings=PlannerSettings(step=0.08,
  eps=0.02, max_seconds=1.0), policy=default_policy(), rng=default_rng(scene seed))``: whatever
  the default policy and the default settings are (the motion between postures is checked at
  ``motion_resolution``), with the benchmark's time limit as its budget, so a failing plan stops
  there instead of running on.
* RRT-Connect (OMPL 2.x, ``bench/ompl_common.py``): a RealVectorStateSpace of dimension 3 with
  the robot's joint limits [-pi, pi] as bounds. The limits are full circles, but the SOO treats
  them as limits (it never wraps through +-pi), so SO(2) joints would give RRT-Connect a
  different, better connected C-space; the box keeps the two problems identical. The validity
  checker calls ``CollisionChecker.check`` on one posture. The motion resolution is set to
  0.08 rad (the SOO's base step; OMPL's default would be 1 % of the extent, 0.109 rad), coarser
  than the SOO's own motion checks (0.02 rad), which favours RRT-Connect. The range is OMPL's
  default. RRT-Connect needs goal *states*: an analytic planar IK (the tip's orientation phi on
  a 5 deg grid x both elbow branches, angles wrapped into the limits) gives up to 144 exact
  solutions of the destination; when fewer than 4 of them are collision-free (a destination
  close to an obstacle), the IK of 16 points within eps of it is added, since the SOO too
  succeeds anywhere within eps. The collision-free ones (at most 32, evenly spread) go into one
  ``GoalStates``. The IK and the OMPL set-up are inside RRT-Connect's measured time and its
  budget: ``solve`` gets the 1 s minus what they took.

Success: a collision-free path whose last tip is within eps = 0.02 m of the destination, found
within 1 s of wall time (``time.perf_counter``). For each scene both planners run, one after the
other, the order alternating between scenes. Every success is validated independently, with
python-fcl alone (``kinematics.scene.collision.reference_in_collision``), not the checker the
planners used (``ompl_common.validate_path``):

* SOO: every posture free and within the joint limits, every motion free when densified to the
  planner's ``motion_resolution`` (infinity norm), final tip within eps;
* RRT-Connect: every path state free, and again after ``PathGeometric.interpolate()`` (the
  state space's resolution), within bounds, final tip within eps.

A stricter check, asked of neither planner, is reported too (column ``fine``: segments of the
path that collide somewhere when densified to 0.01 rad, infinity norm). OMPL checks each motion
at its resolution (0.08 rad, L2 norm), which can miss a corner.

Targets (issue 22; issue 10 asked for a ratio of at most 2): on every seed the SOO solves at
least as many scenes as RRT-Connect, and its pooled median time on the scenes both solved is at
most RRT-Connect's: the ratio (SOO median / RRT-Connect median on the scenes both solved) is
at most RATIO_TARGET = 1.0. Prints one row per scene and a summary per seed with its ratio, a
table per seed and pooled, the ratio per seed and pooled against the target, then exactly one
JSON line (per seed, pooled, the targets as booleans). The machine's load moves the ratio:
compare two trees side by side, in runs at the same time.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from bench.ompl_common import comparison, comparison_table, densify, import_ompl, median, rrt_connect, validate_path
from kinematics.model import PAPER_LENGTHS, PlanarRobot, planar_robot
from kinematics.planning import PlannerSettings, PlanStatus, Reach, default_policy, plan
from kinematics.scene import CollisionChecker, Scene

EPS = 0.02                  # success: the tip within 2 cm of the destination [m]
STEP = 0.08                 # the SOO's joint step [rad]
TIME_LIMIT = 1.0            # per planner per scene [s]
SLAB = (-0.05, 0.05)        # prisms through the robot's plane [m]
OMPL_RESOLUTION = STEP      # RRT-Connect's longest unchecked motion segment (L2) [rad]
IK_GRID = 72                # tip orientations phi for the analytic IK (5 deg)
MAX_GOAL_STATES = 32
MIN_GOAL_STATES = 4
BANK = 40_000               # random postures for the reachability check of a destination
FINE = 0.01                 # the stricter, informational densification [rad]
RATIO_TARGET = 1.0          # the SOO's pooled median on the scenes both solved / RRT-Connect's, at most


# --------------------------------------------------------------------------- scenes
@dataclass(frozen=True, eq=False)
class Case:
    index: int
    seed: int
    lengths: tuple
    q0: np.ndarray
    goal: np.ndarray
    polygons: tuple
    kinds: tuple

    def scene(self) -> Scene:
        s = Scene(f"random RRR scene {self.index}")
        for k, (kind, P) in enumerate(zip(self.kinds, self.polygons, strict=True)):
            s.add_prism(f"{kind}_{k}", P, z=SLAB)
        s.add_target("destination", self.goal)
        return s


def _inside_polygon(p: np.ndarray, P: np.ndarray) -> bool:
    """Whether point p (2,) lies inside the simple polygon P (K, 2) (ray casting)."""
    x, y = p
    inside = False
    for (x1, y1), (x2, y2) in zip(P, np.roll(P, -1, axis=0), strict=True):
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def _random_prism(rng: np.random.Generator, centre: np.ndarray) -> tuple[str, np.ndarray]:
    """A triangle (circumradius 5-12 cm, no slivers) or a rotated block (4-16 cm sides) at centre."""
    if rng.random() < 0.5:
        size = rng.uniform(0.05, 0.12)
        angles = np.sort(rng.uniform(0, 2 * math.pi, 3))
        while np.min(np.diff(np.r_[angles, angles[0] + 2 * math.pi])) < 0.6:
            angles = np.sort(rng.uniform(0, 2 * math.pi, 3))
        radii = size * rng.uniform(0.6, 1.0, 3)
        return "triangle", centre + np.c_[radii * np.cos(angles), radii * np.sin(angles)]
    hx, hy = rng.uniform(0.02, 0.08, 2)
    t = rng.uniform(-math.pi, math.pi)
    R = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return "block", centre + corners @ R.T


def make_case(index: int, seed: int) -> Case:
    """Scene ``index`` of the benchmark with base seed ``seed``; deterministic.

    The obstacles are put where they matter: each is centred near the straight line from the
    start's tip to the destination (60 %) or around the destination (40 %), as in the paper's
    scenes, and must leave the start posture free and the destination outside.
    """
    ss = np.random.SeedSequence([seed, index])
    rng = np.random.default_rng(ss)
    scene_seed = int(ss.generate_state(1)[0])
    lengths = PAPER_LENGTHS[index % len(PAPER_LENGTHS)]
    robot = planar_robot(lengths)
    tree, tip = robot.tree, robot.effector("tip")
    lo, hi = tree.qlim[:, 0], tree.qlim[:, 1]
    reach = float(sum(lengths))
    while True:
        q0 = rng.uniform(lo, hi)
        start_tip = tip.position(tree.fk(q0))[0, :2]
        r, a = reach * math.sqrt(rng.uniform(0.0, 1.0)), rng.uniform(-math.pi, math.pi)
        goal = r * np.array([math.cos(a), math.sin(a)])
        if np.linalg.norm(goal - start_tip) < 0.15:
            continue
        polygons, kinds = [], []
        for _ in range(int(rng.integers(2, 4))):
            for _attempt in range(100):
                if rng.random() < 0.6:
                    centre = start_tip + rng.uniform(0.25, 0.85) * (goal - start_tip) + rng.normal(0, 0.04, 2)
                else:
                    b = rng.uniform(-math.pi, math.pi)
                    centre = goal + rng.uniform(0.06, 0.12) * np.array([math.cos(b), math.sin(b)])
                kind, P = _random_prism(rng, centre)
                if _inside_polygon(goal, P):
                    continue
                probe = Scene().add_prism("probe", P, z=SLAB)
                if not CollisionChecker(probe, robot.body).check(tree.fk(q0)).in_collision[0]:
                    polygons.append(P)
                    kinds.append(kind)
                    break
        if len(polygons) < 2:
            continue
        case = Case(index, scene_seed, lengths, q0, np.array([goal[0], goal[1], 0.0]), tuple(polygons), tuple(kinds))
        # reachable: some collision-free random posture puts the tip within eps of the goal
        bank = rng.uniform(lo, hi, size=(BANK, 3))
        near = bank[np.linalg.norm(tip.position(tree.fk(bank))[:, :2] - goal, axis=1) <= EPS]
        if len(near) and not CollisionChecker(case.scene(), robot.body).check(tree.fk(near)).in_collision.all():
            return case


# --------------------------------------------------------------------------- analytic IK
def planar_ik(lengths: Sequence[float], goal: np.ndarray, n_phi: int = IK_GRID) -> np.ndarray:
    """Every (phi on a grid, elbow up/down) IK solution of a planar 3R with its base at the origin.

    Returns (K, 3) joint angles wrapped into [-pi, pi) [rad], each putting the tip exactly on goal.
    """
    L1, L2, L3 = lengths
    phi = np.linspace(-math.pi, math.pi, n_phi, endpoint=False)
    wx, wy = goal[0] - L3 * np.cos(phi), goal[1] - L3 * np.sin(phi)
    c2 = (wx**2 + wy**2 - L1**2 - L2**2) / (2 * L1 * L2)
    ok = np.abs(c2) <= 1.0
    phi, wx, wy, c2 = phi[ok], wx[ok], wy[ok], c2[ok]
    out = []
    for sign in (1.0, -1.0):
        q2 = sign * np.arccos(c2)
        q1 = np.arctan2(wy, wx) - np.arctan2(L2 * np.sin(q2), L1 + L2 * np.cos(q2))
        q3 = phi - q1 - q2
        out.append(np.c_[q1, q2, q3])
    Q = np.concatenate(out) if out else np.zeros((0, 3))
    return (Q + math.pi) % (2 * math.pi) - math.pi


def goal_states(robot: PlanarRobot, checker: CollisionChecker, case: Case) -> np.ndarray:
    """Collision-free goal states for RRT-Connect, (K, 3) with K <= MAX_GOAL_STATES [rad].

    First the exact IK of the destination; when fewer than MIN_GOAL_STATES of those are free
    (the destination close to an obstacle), also the IK of 16 points within eps of it (rings of
    radius 0.5 eps and 0.9 eps), since the SOO too succeeds anywhere within eps.
    """
    tree = robot.tree
    Q = planar_ik(case.lengths, case.goal)
    Q = Q[~checker.check(tree.fk(Q)).in_collision] if len(Q) else Q
    if len(Q) < MIN_GOAL_STATES:
        a = np.linspace(0, 2 * math.pi, 8, endpoint=False)
        ring = np.c_[np.cos(a), np.sin(a), np.zeros(8)]
        points = case.goal + np.concatenate([0.5 * EPS * ring, 0.9 * EPS * ring])
        R = np.concatenate([planar_ik(case.lengths, p) for p in points])
        if len(R):
            Q = np.concatenate([Q, R[~checker.check(tree.fk(R)).in_collision]])
    if len(Q) > MAX_GOAL_STATES:
        Q = Q[np.linspace(0, len(Q) - 1, MAX_GOAL_STATES).round().astype(int)]
    return Q


# --------------------------------------------------------------------------- the planners
def tip_error(robot: PlanarRobot, q: np.ndarray, goal: np.ndarray) -> float:
    return float(np.linalg.norm(robot.effector("tip").position(robot.tree.fk(q))[0] - goal))


def fine_collisions(robot: PlanarRobot, checker: CollisionChecker, path: np.ndarray) -> int:
    """Segments of the path that collide somewhere when densified to FINE rad."""
    bad = 0
    for a, b in zip(path[:-1], path[1:], strict=True):
        seg = densify(np.array([a, b]), FINE)
        bad += bool(checker.check(robot.tree.fk(seg)).in_collision.any())
    return bad


@dataclass
class Outcome:
    solved: bool           # a valid path within the time limit
    seconds: float
    status: str
    path: np.ndarray | None = None
    note: str = ""
    setup: float = math.nan     # RRT-Connect: IK + OMPL set-up, inside ``seconds`` [s]
    interventions: dict | None = None


# the table's short names of the agents, with the number of times each acted
AGENT_CODE = {"step_escalation": "S", "posture_perturbation": "P", "backtrack": "B", "sampling_escape": "R",
              "mocap_guidance": "M", "operator": "O"}


def soo_settings() -> PlannerSettings:
    """The SOO's settings: the paper's step, eps, and the benchmark's time limit as its budget
    (so a failing plan stops there instead of running on); everything else the defaults."""
    return PlannerSettings(step=STEP, eps=EPS, max_seconds=TIME_LIMIT)


def run_soo(robot: PlanarRobot, checker: CollisionChecker, scene: Scene, case: Case) -> Outcome:
    settings = soo_settings()
    t0 = time.perf_counter()
    r = plan(robot, checker, case.q0, [Reach("tip", case.goal)], settings=settings,
             policy=default_policy(), rng=np.random.default_rng(case.seed))
    seconds = time.perf_counter() - t0
    agents: dict[str, int] = {}
    for e in r.interventions:
        agents[e.agent] = agents.get(e.agent, 0) + 1
    note = "".join(f"{AGENT_CODE.get(a, a[:2])}{n}" for a, n in agents.items())
    status = r.status.value
    if r.status is not PlanStatus.REACHED:
        return Outcome(False, seconds, status, r.path, f"D={r.distance:.3f} {note}", interventions=agents)
    ok, why = validate_path(scene, robot.body, robot.tree, r.path, resolution=settings.motion_resolution,
                            effector_error=tip_error(robot, r.path[-1], case.goal), eps=EPS)
    if not ok:
        return Outcome(False, seconds, "invalid", r.path, why, interventions=agents)
    if seconds > TIME_LIMIT:
        return Outcome(False, seconds, "over_time", r.path, note, interventions=agents)
    return Outcome(True, seconds, status, r.path, note, interventions=agents)


def run_rrt(ob: ModuleType, og: ModuleType, robot: PlanarRobot, checker: CollisionChecker, scene: Scene, case: Case,
            budget: float = TIME_LIMIT) -> Outcome:
    t0 = time.perf_counter()
    Q = goal_states(robot, checker, case)
    ik = time.perf_counter() - t0
    if len(Q) == 0:
        return Outcome(False, ik, "no_goal_state", None, "IK: no free solution")
    run = rrt_connect(ob, og, robot.tree, checker, case.q0, range(3), Q, resolution=OMPL_RESOLUTION,
                      budget=budget - ik)
    seconds, note = ik + run.seconds, f"{len(Q)} goal states"
    if not run.exact:
        return Outcome(False, seconds, run.status, None, note, ik + run.setup)
    ok, why = validate_path(scene, robot.body, robot.tree, run.path, resolution=None, interpolated=run.interpolated,
                            effector_error=tip_error(robot, run.path[-1], case.goal), eps=EPS)
    if not ok:
        return Outcome(False, seconds, "invalid", run.path, why, ik + run.setup)
    if seconds > budget:
        return Outcome(False, seconds, "over_time", run.path, note, ik + run.setup)
    return Outcome(True, seconds, "exact", run.path, note, ik + run.setup)


# --------------------------------------------------------------------------- the run
def run_seed(ob: ModuleType, og: ModuleType, seed: int, n_scenes: int, oracle_s: float) -> dict:
    """Every scene of one seed: print a row each and a summary; return the seed's figures."""
    print(f"\n=== seed {seed}: {n_scenes} scenes")
    t_gen = time.perf_counter()
    cases = [make_case(i, seed) for i in range(n_scenes)]
    print(f"scenes generated in {time.perf_counter() - t_gen:.1f} s")
    header = (f"{'#':>3} {'robot':13} {'obs':>3} {'soo':>13} {'t_soo':>7} {'soo note':24} "
              f"{'rrt':>15} {'t_rrt':>7} {'rrt note':16} fine(soo/rrt)")
    print(header)
    print("-" * len(header))
    rows = []
    for case in cases:
        robot = planar_robot(case.lengths)
        scene = case.scene()
        checker = CollisionChecker(scene, robot.body)
        checker.check(robot.tree.fk(case.q0))          # build the FCL state outside the timing
        if case.index % 2 == 0:
            soo = run_soo(robot, checker, scene, case)
            rrt = run_rrt(ob, og, robot, checker, scene, case)
        else:
            rrt = run_rrt(ob, og, robot, checker, scene, case)
            soo = run_soo(robot, checker, scene, case)
        fine_soo = fine_collisions(robot, checker, soo.path) if soo.solved else None
        fine_rrt = fine_collisions(robot, checker, rrt.path) if rrt.solved else None
        rows.append((case, soo, rrt, fine_soo, fine_rrt))
        fine = f"{'-' if fine_soo is None else fine_soo}/{'-' if fine_rrt is None else fine_rrt}"
        print(f"{case.index:3d} {robot.label:13} {len(case.polygons):3d} "
              f"{('OK ' if soo.solved else '') + soo.status:>13} {soo.seconds:7.3f} {soo.note[:24]:24} "
              f"{('OK ' if rrt.solved else '') + rrt.status[:12]:>15} {rrt.seconds:7.3f} {rrt.note[:16]:16} {fine}")

    figures = comparison([(s.solved, s.seconds) for _, s, _, _, _ in rows],
                         [(r.solved, r.seconds) for _, _, r, _, _ in rows])
    neither = [c for c, s, r, _, _ in rows if not s.solved and not r.solved]
    oracle_solved = None
    if oracle_s > 0 and neither:
        oracle_solved = 0
        for case in neither:
            robot = planar_robot(case.lengths)
            scene = case.scene()
            o = run_rrt(ob, og, robot, CollisionChecker(scene, robot.body), scene, case, budget=oracle_s)
            oracle_solved += o.solved
    soo_fail: dict[str, int] = {}
    rrt_fail: dict[str, int] = {}
    for _, s, r, _, _ in rows:
        if not s.solved:
            soo_fail[s.status] = soo_fail.get(s.status, 0) + 1
        if not r.solved:
            rrt_fail[r.status] = rrt_fail.get(r.status, 0) + 1
    n = len(rows)
    soo_t = [s.seconds for _, s, _, _, _ in rows if s.solved]
    rrt_t = [r.seconds for _, _, r, _, _ in rows if r.solved]
    setups = [r.setup for _, _, r, _, _ in rows if not math.isnan(r.setup)]
    figures.update({
        "seed": seed,
        "soo_median_own_s": median(soo_t),
        "rrt_median_own_s": median(rrt_t),
        "neither_solved_by_oracle": oracle_solved,
        "soo_failures": soo_fail,
        "rrt_failures": rrt_fail,
        "fine_corner_cuts_soo": sum(1 for *_, fs, _ in rows if fs),
        "fine_corner_cuts_rrt": sum(1 for *_, fr in rows if fr),
        "soo_success_strict": round(sum(1 for *_, fs, _ in rows if fs == 0) / n, 4),
        "rrt_success_strict": round(sum(1 for *_, fr in rows if fr == 0) / n, 4),
        "rrt_setup_median_s": median(setups),
    })
    print(f"\nseed {seed}: SOO solved {figures['soo_solved']}, RRT-Connect {figures['rrt_solved']} of {n}; "
          f"only SOO {figures['only_soo']}, only RRT-Connect {figures['only_rrt']}; medians on the "
          f"{figures['both_solved']} both solved: {figures['soo_median_both_s']} s vs "
          f"{figures['rrt_median_both_s']} s, ratio {_ratio(figures['ratio_of_medians'])}")
    print(f"failures  SOO: {soo_fail}   RRT-Connect: {rrt_fail}")
    if oracle_solved is not None:
        print(f"neither solved: {len(neither)}; RRT-Connect with {oracle_s:g} s solved {oracle_solved} of them")
    for c, s, r, _, _ in rows:
        if not s.solved:
            print(f"  SOO failed #{c.index:<3d} {s.status:14s} {s.note:34s} {s.seconds:6.3f} s   "
                  f"RRT-Connect: {r.status}")
    return {"figures": figures, "soo": [(s.solved, s.seconds) for _, s, _, _, _ in rows],
            "rrt": [(r.solved, r.seconds) for _, _, r, _, _ in rows]}


def _ratio(r: float | None) -> str:
    return "-" if r is None else f"{r:.2f}"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.vs_ompl", description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5], help="scene generator seeds")
    parser.add_argument("--n-scenes", type=int, default=60, help="scenes per seed")
    parser.add_argument("--oracle-s", type=float, default=5.0,
                        help="RRT-Connect budget for scenes neither planner solved (0: skip)")
    args = parser.parse_args(argv)
    if args.n_scenes < 1:
        parser.error("--n-scenes must be >= 1")
    if len(set(args.seeds)) != len(args.seeds):
        parser.error("--seeds must be distinct")
    ompl = import_ompl("bench/vs_ompl.py", args.seeds[0])
    if ompl is None:
        return 2
    ob, og = ompl
    t_run = time.perf_counter()
    print(f"SOO (modified, default_policy, step {STEP}, eps {EPS}) vs OMPL RRT-Connect, seeds {args.seeds}, "
          f"{args.n_scenes} scenes each, limit {TIME_LIMIT:g} s each")

    # warm-up (numba compilation, FCL objects), outside every measurement
    warm = make_case(0, args.seeds[0])
    robot = planar_robot(warm.lengths)
    chk = CollisionChecker(warm.scene(), robot.body)
    run_soo(robot, chk, warm.scene(), warm)
    run_rrt(ob, og, robot, chk, warm.scene(), warm)
    for i in range(args.n_scenes):         # and a plan where the complete agent acts (its own kernels)
        case = make_case(i, args.seeds[0])
        robot = planar_robot(case.lengths)
        if "rrt_connect" in (run_soo(robot, CollisionChecker(case.scene(), robot.body), case.scene(),
                                     case).interventions or {}):
            break

    per_seed = [run_seed(ob, og, seed, args.n_scenes, args.oracle_s) for seed in args.seeds]
    pooled = comparison([x for r in per_seed for x in r["soo"]], [x for r in per_seed for x in r["rrt"]])
    table = [(f"seed {r['figures']['seed']}", r["figures"]) for r in per_seed] + [("pooled", pooled)]
    print("\nmedians on the scenes both solved; ratio = SOO median / RRT-Connect median")
    print(comparison_table(table))
    every_seed = all(r["figures"]["soo_solved"] >= r["figures"]["rrt_solved"] for r in per_seed)
    ratio = pooled["ratio_of_medians"]
    print("ratio (SOO median / RRT-Connect median, scenes both solved): "
          + ", ".join(f"seed {r['figures']['seed']} {_ratio(r['figures']['ratio_of_medians'])}" for r in per_seed)
          + f"; pooled {_ratio(ratio)}")
    fast = ratio is not None and ratio <= RATIO_TARGET
    print(f"target: pooled ratio <= {RATIO_TARGET:g}: {'met' if fast else 'NOT met'} ({_ratio(ratio)}); "
          f"SOO solves >= RRT-Connect on every seed: {'met' if every_seed else 'NOT met'}")
    targets = {"soo_solves_at_least_rrt_every_seed": every_seed,
               "pooled_median_both_at_most_rrt": fast}
    print(f"targets: {targets}   ({time.perf_counter() - t_run:.0f} s)")
    keep = ("n", "soo_solved", "rrt_solved", "both_solved", "only_soo", "only_rrt", "neither",
            "soo_median_both_s", "rrt_median_both_s", "ratio_of_medians", "median_ratio",
            "neither_solved_by_oracle", "soo_failures", "rrt_failures", "fine_corner_cuts_soo",
            "fine_corner_cuts_rrt")
    summary = {
        "benchmark": "vs_ompl",
        "seeds": {str(r["figures"]["seed"]): {k: r["figures"][k] for k in keep} for r in per_seed},
        "pooled": pooled,
        "targets": targets,
        "n_scenes_per_seed": args.n_scenes,
        "time_limit_s": TIME_LIMIT,
        "seconds": round(time.perf_counter() - t_run, 1),
    }
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
