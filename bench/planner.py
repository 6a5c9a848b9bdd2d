"""Benchmark: the fast SOO planner against the plain reference (kinematics.planning.reference).

Run from the repository root:  python -m bench.planner [--repeats 5]

Three cases, each measured for both planners in one run, interleaved (so drift hits both), as
medians over the repeats; steps per second = n_steps / seconds of one plan:

* ``human``: the 28-DOF mannequin (1.755 m, 84.6 kg, male) with spine + neck + right arm
  active (13 joints) in a 10-obstacle bay (boxes, cylinders, a sphere, a torus and an icosphere
  mesh), reaching under a shelf past a pipe with a small step, bounded by max_steps;
* ``human28``: the same with all 28 joints active;
* ``rrr``: the paper's RRR (20, 20, 25 cm) among three prisms (triangles and a block).

Both planners must give the same trajectory: the same status and postures within PATH_TOL
(1e-9 rad: two implementations agree to a tolerance, not bit for bit; each planner run twice
must repeat itself exactly). Single-threaded BLAS, one core. Prints a table, then exactly one JSON line.
"""

from __future__ import annotations

import os

# Steps per second per core: BLAS and numba read their thread counts when they are imported, so
# these come before the imports below (ruff's E402 allows os.environ changes between imports).
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse
import json
import math
import statistics
import time

import numpy as np
import trimesh

from kinematics import planar_robot
from kinematics.model import Anthropometry, mannequin
from kinematics.planning import PlannerSettings, PlanResult, Reach, plan
from kinematics.planning.reference import ReferenceResult, reference_plan
from kinematics.scene import CollisionChecker, Scene, reference_in_collision

PATH_TOL = 1e-9        # [rad]: the fast planner's postures against the reference's
TARGET_STEPS_PER_S = 2500.0      # every mannequin case
TARGET_RATIO = 10.0               # mannequin cases against the reference
# issue 10: the 28-DOF mannequin and the RRR, fast planner alone
TARGET_HUMAN28_STEPS_PER_S = 15000.0
TARGET_RRR_STEPS_PER_S = 30000.0


def pose(x: float, y: float, z: float, *, about: str = "z", angle: float = 0.0) -> np.ndarray:
    """A rigid pose at (x, y, z) [m], turned by ``angle`` [rad] about the world ``about`` axis."""
    c, s = math.cos(angle), math.sin(angle)
    R = {"x": [[1, 0, 0], [0, c, -s], [0, s, c]],
         "y": [[c, 0, s], [0, 1, 0], [-s, 0, c]],
         "z": [[c, -s, 0], [s, c, 0], [0, 0, 1]]}[about]
    P = np.eye(4)
    P[:3, :3], P[:3, 3] = R, (x, y, z)
    return P


def bay() -> Scene:
    """Ten obstacles in front of a mannequin standing at the origin (x forward, y left, z up)."""
    s = Scene("bay")
    s.add_box("table", (0.6, 1.2, 0.04), pose(0.6, -0.1, 0.80))
    s.add_box("shelf", (0.35, 0.7, 0.03), pose(0.55, -0.2, 1.35))
    s.add_box("panel", (0.03, 0.5, 0.5), pose(0.85, -0.25, 1.1))
    s.add_box("bin", (0.15, 0.15, 0.12), pose(0.45, 0.15, 0.88))
    s.add_cylinder("pipe", 0.03, 0.8, pose(0.45, -0.3, 1.05, about="x", angle=math.pi / 2))
    s.add_cylinder("post", 0.04, 0.6, pose(0.7, 0.2, 1.1))
    s.add_cylinder("rail", 0.02, 0.6, pose(0.35, -0.6, 1.25, about="y", angle=math.pi / 2))
    s.add_sphere("knob", 0.05, (0.4, 0.05, 1.2))
    s.add_mesh("ring", trimesh.creation.torus(0.12, 0.025), pose(0.55, -0.45, 1.1, about="y", angle=math.pi / 2))
    s.add_mesh("ball", trimesh.creation.icosphere(subdivisions=2, radius=0.06), pose(0.3, -0.15, 1.5))
    return s


def prisms() -> Scene:
    """Three prisms around the RRR: two triangles and a block."""
    s = Scene("three prisms")
    s.add_prism("triangle", [[0.25, -0.30], [0.40, -0.30], [0.32, -0.15]], z=(-0.05, 0.05))
    s.add_prism("block", [[-0.095, 0.163], [-0.015, 0.163], [-0.015, 0.223], [-0.095, 0.223]], z=(-0.05, 0.05))
    s.add_prism("wedge", [[0.05, 0.40], [0.20, 0.30], [0.16, 0.45]], z=(-0.05, 0.05))
    return s


def cases() -> dict[str, tuple]:
    man = mannequin(Anthropometry(1.755, 84.6, "male"))
    scene = bay()
    if reference_in_collision(scene, man.body, man.fk(man.q_home))[0]:
        raise SystemExit("the bay touches the mannequin's rest posture")
    reach = [Reach("right_hand", [0.6, -0.35, 0.95])]
    human = PlannerSettings(step=0.01, eps=0.005, max_steps=300)
    robot = planar_robot((0.2, 0.2, 0.25))
    return {
        "human": (man, scene, man.q_home, reach, man.joints(["spine", "neck", "right_arm"]), human),
        "human28": (man, scene, man.q_home, reach, None, human),
        "rrr": (robot, prisms(), np.radians([10.0, 20.0, 20.0]), [Reach("tip", [-0.30, 0.35, 0.0])], None,
                PlannerSettings(step=0.005, eps=0.002, max_steps=400)),
    }


def measure(case: tuple, repeats: int, fast_runs: int) -> tuple[float, float, PlanResult, ReferenceResult]:
    """Median seconds per plan of the fast planner and of the reference, and the two results."""
    model, scene, q0, terms, active, settings = case
    checker = CollisionChecker(scene, model.body)        # built once, as a worker would
    fast = plan(model, checker, q0, terms, active=active, settings=settings)   # warm-up (JIT, FCL)
    ref = reference_plan(model, scene, q0, terms, active=active, settings=settings)
    fast_s, ref_s = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(fast_runs):
            again = plan(model, checker, q0, terms, active=active, settings=settings)
        fast_s.append((time.perf_counter() - t0) / fast_runs)
        t0 = time.perf_counter()
        ref_again = reference_plan(model, scene, q0, terms, active=active, settings=settings)
        ref_s.append(time.perf_counter() - t0)
        if not (np.array_equal(again.path, fast.path) and np.array_equal(ref_again.path, ref.path)):
            raise SystemExit("a planner is not deterministic")
    return statistics.median(fast_s), statistics.median(ref_s), fast, ref


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--fast-runs", type=int, default=10, help="fast plans per repeat")
    args = parser.parse_args()

    rows, out, agree = [], {}, True
    for name, case in cases().items():
        fast_t, ref_t, fast, ref = measure(case, args.repeats, args.fast_runs)
        same = (fast.status is ref.status and fast.path.shape == ref.path.shape
                and np.allclose(fast.path, ref.path, rtol=0.0, atol=PATH_TOL))
        agree &= same
        n_active = case[0].tree.n if case[4] is None else len(case[4])
        fast_sps, ref_sps = fast.n_steps / fast_t, ref.n_steps / ref_t
        rows.append((name, n_active, len(case[1].obstacles), fast.n_steps, fast.status.value, ref.n_deflected,
                     fast.n_collision_checks, ref.n_candidates, fast_sps, ref_sps, same))
        key = f"{name}_steps_per_s"
        out[key] = round(fast_sps, 1)
        out[f"reference_{key}"] = round(ref_sps, 1)
        out[f"{name}_ratio"] = round(fast_sps / ref_sps, 2)

    head = ("case", "active", "obst", "steps", "status", "deflected", "checks", "ref checks",
            "fast steps/s", "ref steps/s", "ratio", "same path")
    print(f"{head[0]:>8} {head[1]:>6} {head[2]:>4} {head[3]:>5} {head[4]:>13} {head[5]:>9} {head[6]:>7} "
          f"{head[7]:>10} {head[8]:>12} {head[9]:>11} {head[10]:>6} {head[11]:>9}")
    for (name, n_active, n_obst, steps, status, deflected, checks, ref_checks, fsps, rsps, same) in rows:
        print(f"{name:>8} {n_active:6d} {n_obst:4d} {steps:5d} {status:>13} {deflected:9d} {checks:7d} "
              f"{ref_checks:10d} {fsps:12.0f} {rsps:11.1f} {fsps / rsps:6.1f} {str(same):>9}")
    print(f"medians over {args.repeats} interleaved repeats ({args.fast_runs} fast plans each); one core. "
          f"'deflected': steps where the nearest candidate collided; 'checks': postures collision-checked. "
          f"Targets: mannequin >= {TARGET_STEPS_PER_S:.0f} steps/s and >= {TARGET_RATIO:.0f}x the reference; "
          f"human28 >= {TARGET_HUMAN28_STEPS_PER_S:.0f} and rrr >= {TARGET_RRR_STEPS_PER_S:.0f} steps/s.")
    ok = all(out[f"{c}_steps_per_s"] >= TARGET_STEPS_PER_S and out[f"{c}_ratio"] >= TARGET_RATIO
             for c in ("human", "human28"))
    ok = (ok and out["human28_steps_per_s"] >= TARGET_HUMAN28_STEPS_PER_S
          and out["rrr_steps_per_s"] >= TARGET_RRR_STEPS_PER_S)
    print("targets met" if ok else "TARGETS MISSED")
    out["same_paths"] = bool(agree)
    out["targets_met"] = bool(ok)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
