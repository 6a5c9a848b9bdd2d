"""Benchmark: the modified SOO (automatic policy) against OMPL's RRT-Connect on the 28-DOF mannequin.

Run from the repository root:  python -m bench.vs_ompl_human [--n-cases 48] [--seed 1]
Needs the benchmark extra:      pip install -e ".[bench]"   (OMPL's Python bindings)

The cases. Case i (seeded from ``SeedSequence([seed, i])``) alternates between the built-in
maintenance bay (``studies/maintenance.py``, standing) and office (``studies/office.py``,
seated); its person cycles through the ANSUR II percentile people F5, F50, F95, M5, M50, M95
(``Population.ansur_percentiles``, in the task's posture, as the studies build them); its
design is drawn uniformly from the study's design space and its task uniformly among the
study's reaching tasks (``see_screen``, a task of looking only, has no target to reach). The
start is the rest posture, as in the studies.

The planners work on the same problem: the task's active joints (the joints the SOO moves for
it), the same ``CollisionChecker(scene, body)`` (no self-collision, as the studies plan), the
task's target point and the study's eps.

* SOO: ``plan(person, checker, q_home, [Reach(effector, target)], active=..., settings=study's
  PlannerSettings with max_seconds=TIME_LIMIT, policy=default_policy(), rng=seeded)``: the
  study's planner with whatever the default policy is. The gaze term of the studies is left
  out, since RRT-Connect knows nothing of it; the status is the study's otherwise.
* RRT-Connect (``bench/ompl_common.py``): a RealVectorStateSpace over the active joints bounded
  by their limits, the other joints held at the rest posture; validity is the checker on one
  posture; motion resolution the study's base step (L2; the SOO checks its motions finer, at
  ``motion_resolution``, which favours RRT-Connect). Its goal states are collision-free IK
  solutions (``kinematics.model.IKSolver``, casadi/IPOPT), up to 8, from up to 48 seeded
  attempts: warm starts in turn uniform in the active joints' limits, drawn from free random
  postures, and around the rest posture (SD 0.3 rad); targets in turn the target point and a
  point within 0.7 eps of it (the SOO too succeeds anywhere within eps). The IK is given to
  RRT-Connect for free: its time is reported (``ik_s``) but is not in RRT-Connect's time, which
  is OMPL's set-up and solve.

A case whose start is in collision ("does not fit") cannot be started by either planner; a case
for which no attempt gave a collision-free IK solution is told apart as "no free IK goal"
(``out of reach`` when no attempt reached the target at all, ``only in collision`` when every
solution collided): RRT-Connect has no goal there, and such a target is, as far as 48 IK
attempts can tell, unreachable: IK sampling is not complete, and a case of this kind that the
SOO solves (listed after the table) shows a free solution the attempts missed. Both kinds are
counted in the totals and listed apart.

Success: a path within ``TIME_LIMIT`` s of wall time whose final effector lies within eps of the
target, validated independently by python-fcl alone (``reference_in_collision``, no
self-collision, as planned): every posture free and within the joint limits, the SOO's motions
densified to its motion resolution, RRT-Connect's path states and its ``interpolate()``-d
states. The order of the two planners alternates between cases.

Prints one row per case (``ik``: free goal postures / IK attempts that reached), a table (all
cases, the cases that fit, each study), then exactly one JSON line.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from bench.ompl_common import comparison, comparison_table, import_ompl, median, rrt_connect, validate_path
from kinematics.model import IKSolver, Mannequin, Population
from kinematics.planning import PlannerSettings, PlanStatus, Reach, default_policy, plan
from kinematics.scene import CollisionChecker, Scene
from moo.study import Study, Task
from studies import maintenance, office

STUDIES = (maintenance.STUDY, office.STUDY)
PEOPLE = ("F5", "F50", "F95", "M5", "M50", "M95")
TIME_LIMIT = 5.0        # per planner per case [s]
IK_ATTEMPTS = 48
MAX_GOALS = 8
EPS_POINT = 0.7         # a goal point this far within eps, as a fraction of eps
FREE_BANK = 2000        # random postures of the active joints, the free ones warm-start the IK
NEAR_REST = 0.3         # SD of the warm starts drawn around the rest posture [rad]


@dataclass(frozen=True, eq=False)
class Case:
    index: int
    seed: int
    study: Study
    task: Task
    person: Mannequin
    design: dict
    scene: Scene
    active: tuple
    target: np.ndarray

    @property
    def settings(self) -> PlannerSettings:
        return dataclasses.replace(self.study.planner, max_seconds=TIME_LIMIT)


def make_case(index: int, seed: int) -> Case:
    """Case ``index`` of the suite with base seed ``seed``; deterministic."""
    ss = np.random.SeedSequence([seed, index])
    rng = np.random.default_rng(ss)
    study = STUDIES[index % len(STUDIES)]
    code = PEOPLE[(index // len(STUDIES)) % len(PEOPLE)]
    tasks = [t for t in study.tasks if t.target is not None]
    task = tasks[int(rng.integers(len(tasks)))]
    x = study.space.canonical(rng.uniform(study.space.xl, study.space.xu))
    design = study.space.decode(x)
    scene = study.build_scene(design)
    person = Population.ansur_percentiles([code], posture=task.posture)[0]
    active = person.joints(list(task.active))
    target = scene.target(task.target).position if isinstance(task.target, str) else np.asarray(task.target)
    return Case(index, int(ss.generate_state(1)[0]), study, task, person, design, scene, tuple(active),
                np.asarray(target, dtype=float))


# --------------------------------------------------------------------------- goal postures
@dataclass
class Goals:
    q: np.ndarray           # (K, 28) collision-free IK solutions
    attempts: int
    reached: int            # attempts whose IK converged (collision or not)
    seconds: float


def ik_goals(case: Case, checker: CollisionChecker) -> Goals:
    """Collision-free goal postures for RRT-Connect (see the module docstring)."""
    t0 = time.perf_counter()
    m, act = case.person, list(case.active)
    tree = m.tree
    rng = np.random.default_rng([case.seed, 1])
    lo, hi = tree.qlim[act, 0], tree.qlim[act, 1]
    bank = np.repeat(m.q_home[None], FREE_BANK, axis=0)
    bank[:, act] = rng.uniform(lo, hi, (FREE_BANK, len(act)))
    bank = bank[~checker.check(tree.fk(bank)).in_collision]
    solver = IKSolver(tree, m.effector(case.task.effector), active=act)
    eps = case.settings.eps
    goals, reached, attempts = [], 0, 0
    for k in range(IK_ATTEMPTS):
        attempts += 1
        q0 = m.q_home.copy()
        if k % 3 == 0:
            q0[act] = rng.uniform(lo, hi)
        elif k % 3 == 1 and len(bank):
            q0 = bank[int(rng.integers(len(bank)))].copy()
        else:
            q0[act] = np.clip(q0[act] + rng.normal(0.0, NEAR_REST, len(act)), lo, hi)
        target = case.target
        if (k // 3) % 2:
            d = rng.normal(size=3)
            target = target + EPS_POINT * eps * d / np.linalg.norm(d)
        r = solver.solve(target, q0)
        if not r.success:
            continue
        reached += 1
        error = np.linalg.norm(m.effector(case.task.effector).position(tree.fk(r.q))[0] - case.target)
        if error <= eps and not checker.check(tree.fk(r.q)).in_collision[0]:
            goals.append(np.array(r.q))
            if len(goals) >= MAX_GOALS:
                break
    Q = np.array(goals) if goals else np.zeros((0, tree.n))
    return Goals(Q, attempts, reached, time.perf_counter() - t0)


# --------------------------------------------------------------------------- the planners
@dataclass
class Outcome:
    solved: bool
    seconds: float
    status: str
    note: str = ""


def effector_error(case: Case, q: np.ndarray) -> float:
    m = case.person
    return float(np.linalg.norm(m.effector(case.task.effector).position(m.tree.fk(q))[0] - case.target))


def run_soo(case: Case, checker: CollisionChecker) -> Outcome:
    settings = case.settings
    m = case.person
    t0 = time.perf_counter()
    r = plan(m, checker, m.q_home, [Reach(case.task.effector, case.target)], active=case.active,
             settings=settings, policy=default_policy(), rng=np.random.default_rng(case.seed))
    seconds = time.perf_counter() - t0
    agents: dict[str, int] = {}
    for e in r.interventions:
        agents[e.agent] = agents.get(e.agent, 0) + 1
    note = f"{r.n_steps} st " + " ".join(f"{a[:4]}{n}" for a, n in agents.items())
    if r.status is not PlanStatus.REACHED:
        return Outcome(False, seconds, r.status.value, f"D={r.distance:.3f} " + note)
    ok, why = validate_path(case.scene, m.body, m.tree, r.path, resolution=settings.motion_resolution,
                            effector_error=effector_error(case, r.path[-1]), eps=settings.eps)
    if not ok:
        return Outcome(False, seconds, "invalid", why)
    if seconds > TIME_LIMIT:
        return Outcome(False, seconds, "over_time", note)
    return Outcome(True, seconds, r.status.value, note)


def run_rrt(ob: ModuleType, og: ModuleType, case: Case, checker: CollisionChecker, goals: Goals) -> Outcome:
    m = case.person
    if len(goals.q) == 0:
        return Outcome(False, 0.0, "no_goal", f"IK {goals.reached}/{goals.attempts} reached, none free")
    run = rrt_connect(ob, og, m.tree, checker, m.q_home, case.active, goals.q, resolution=case.study.planner.step,
                      budget=TIME_LIMIT)
    note = f"{len(goals.q)} goals"
    if not run.exact:
        return Outcome(False, run.seconds, run.status, note)
    ok, why = validate_path(case.scene, m.body, m.tree, run.path, resolution=None, interpolated=run.interpolated,
                            effector_error=effector_error(case, run.path[-1]), eps=case.settings.eps)
    if not ok:
        return Outcome(False, run.seconds, "invalid", why)
    if run.seconds > TIME_LIMIT:
        return Outcome(False, run.seconds, "over_time", note)
    return Outcome(True, run.seconds, "exact", note)


# --------------------------------------------------------------------------- the run
def kind_of(start_free: bool, goals: Goals | None) -> str:
    """What the case is: ``fits`` (a free start and a free IK goal), ``does_not_fit`` (the start
    in collision), ``out_of_reach`` (no IK attempt reached) or ``only_in_collision`` (every IK
    solution collided)."""
    if not start_free:
        return "does_not_fit"
    if len(goals.q):
        return "fits"
    return "out_of_reach" if goals.reached == 0 else "only_in_collision"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.vs_ompl_human", description=__doc__.splitlines()[0])
    parser.add_argument("--n-cases", type=int, default=48)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    if args.n_cases < 1:
        parser.error("--n-cases must be >= 1")
    ompl = import_ompl("bench/vs_ompl_human.py", args.seed)
    if ompl is None:
        return 2
    ob, og = ompl
    t_run = time.perf_counter()
    print(f"SOO (modified, default_policy, each study's PlannerSettings) vs OMPL RRT-Connect on the 28-DOF "
          f"mannequin, {args.n_cases} cases, seed {args.seed}, limit {TIME_LIMIT:g} s each")
    warm = make_case(0, args.seed)                 # numba compilation, FCL objects: outside the timing
    chk = CollisionChecker(warm.scene, warm.person.body)
    run_soo(warm, chk)
    run_rrt(ob, og, warm, chk, Goals(warm.person.q_home[None], 1, 1, 0.0))

    header = (f"{'#':>3} {'study':11} {'who':4} {'task':13} {'act':>3} {'kind':17} {'ik':>5} {'ik_s':>5} "
              f"{'soo':>16} {'t_soo':>6} {'soo note':26} {'rrt':>16} {'t_rrt':>6} rrt note")
    print(header)
    print("-" * len(header))
    rows = []
    for i in range(args.n_cases):
        case = make_case(i, args.seed)
        m = case.person
        checker = CollisionChecker(case.scene, m.body)
        start_free = not checker.check(m.tree.fk(m.q_home)).in_collision[0]
        goals = ik_goals(case, checker) if start_free else None
        kind = kind_of(start_free, goals)
        if not start_free:
            rrt = Outcome(False, 0.0, "invalid_start", "start in collision")
            soo = run_soo(case, checker)           # the SOO says so itself, at no cost
        elif i % 2 == 0:
            soo = run_soo(case, checker)
            rrt = run_rrt(ob, og, case, checker, goals)
        else:
            rrt = run_rrt(ob, og, case, checker, goals)
            soo = run_soo(case, checker)
        rows.append((case, kind, goals, soo, rrt))
        ik = "-" if goals is None else f"{len(goals.q)}/{goals.reached}"
        print(f"{i:3d} {case.study.name:11} {m.label:4} {case.task.name:13} {len(case.active):3d} {kind:17} {ik:>5} "
              f"{0.0 if goals is None else goals.seconds:5.2f} {('OK ' if soo.solved else '') + soo.status:>16} "
              f"{soo.seconds:6.3f} {soo.note[:26]:26} {('OK ' if rrt.solved else '') + rrt.status[:13]:>16} "
              f"{rrt.seconds:6.3f} {rrt.note}", flush=True)

    def figures(sel) -> dict:
        return comparison([(s.solved, s.seconds) for _, _, _, s, _ in sel], [(r.solved, r.seconds) for *_, r in sel])

    kinds = {k: sum(1 for _, kk, *_ in rows if kk == k)
             for k in ("fits", "does_not_fit", "out_of_reach", "only_in_collision")}
    groups = [("all", rows), ("fits", [r for r in rows if r[1] == "fits"])]
    groups += [(s.name, [r for r in rows if r[0].study is s]) for s in STUDIES]
    table = [(name, figures(sel)) for name, sel in groups]
    print("\nmedians on the cases both solved; ratio = SOO median / RRT-Connect median")
    print(comparison_table(table))
    print(f"cases: {kinds}")
    soo_fail: dict[str, int] = {}
    rrt_fail: dict[str, int] = {}
    for _, kind, _, s, r in rows:
        if kind == "fits":
            if not s.solved:
                soo_fail[s.status] = soo_fail.get(s.status, 0) + 1
            if not r.solved:
                rrt_fail[r.status] = rrt_fail.get(r.status, 0) + 1
    print(f"failures where the case fits:  SOO {soo_fail}   RRT-Connect {rrt_fail}")
    soo_without_goal = [c.index for c, kind, _, s, _ in rows if s.solved and kind != "fits"]
    if soo_without_goal:
        print(f"SOO solved cases where IK found no free goal: {soo_without_goal}")
    ik_s = [g.seconds for _, _, g, _, _ in rows if g is not None]
    summary = {
        "benchmark": "vs_ompl_human",
        **table[0][1],
        "fits": table[1][1],
        "by_study": {name: fig for name, fig in table[2:]},
        "cases": kinds,
        "soo_failures_fits": soo_fail,
        "rrt_failures_fits": rrt_fail,
        "soo_solved_without_free_ik_goal": len(soo_without_goal),
        "ik_median_s": median(ik_s),
        "time_limit_s": TIME_LIMIT,
        "seed": args.seed,
        "seconds": round(time.perf_counter() - t_run, 1),
    }
    print(json.dumps({k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in summary.items()}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
