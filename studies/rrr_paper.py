"""The paper's RRR demonstration (Ma, Ma, Chablat & Bennis, Figs. 8-12), reproduced.

One plane with two triangles and a block, one destination. Three RRR robots with the paper's
link lengths reach it by different paths (Figs. 8-10). In a second arrangement the greedy
planner with step 0.08 is trapped in a local minimum (Fig. 11) and step 0.1 passes (Fig. 12);
the same trap is then resolved at step 0.08 by the default co-operation policy and by
motion-capture guidance from a real capture.

The geometry is the project's own. The paper shows its scenes as pictures only and gives no
coordinates for the obstacles, the start or the destination. Here the start (10, 20, 20) deg,
the destination (-0.25, 0.30) m and eps 0.02 m are common to every case; the prisms were placed
by hand until the plain SOO gave what each figure shows: in ``paper_scene`` the three robots
pass the obstacles by three different paths (Figs. 8-10); in ``trap_scene`` the (20, 20, 40) cm
robot is stopped by a local minimum at step 0.08 and passes at step 0.1 (Figs. 11-12). The
step counts and path lengths are therefore the project's, not the paper's: the tests pin them
(tests/studies/test_rrr_paper.py) so that a change of the planner that moves them shows.

The motion-capture case follows a real recording, never one written for the task: the BVH
files in ``../shared/data/mocap/`` beside the checkout (read only, never shipped; ``--mocap``
points elsewhere). The segment is chosen by a rule blind to the trap (:func:`liveliest_segment`):
the one-second window in which the right arm, read as the RRR in the sagittal plane
(``kinematics.mocap.retarget_planar``), moves most in joint space, over every file. That
capture never reaches the destination (the robot's tip stays more than a metre from it): what
gets the arm out of the trap is that following the segment carries it out of the trap's basin,
and the greedy steps then reach the destination from another side. ``mocap.json`` names the
file, the frames and the rule, and how many of all the one-second windows (one every half
second) get out when each is used alone. Without a capture the mocap case is skipped and
``mocap.json`` says so.

Run: python -m studies.rrr_paper --out DIR [--mocap FOLDER]   (writes fig08.png ... fig12.png,
the resolved cases, summary.csv with columns case, lengths, step, policy, status, n_steps,
path_length, interventions, and mocap.json).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kinematics import InputError, planar_robot
from kinematics.draw import plan_picture
from kinematics.mocap import Demonstration, read_bvh, retarget_planar
from kinematics.model import PAPER_LENGTHS, ArticulatedModel
from kinematics.planning import (
    CooperationPolicy,
    MotionCaptureGuidance,
    PlannerSettings,
    PlanResult,
    PlanStatus,
    Reach,
    default_policy,
    plan,
)
from kinematics.scene import CollisionChecker, Scene

START = np.radians([10.0, 20.0, 20.0])      # the robots' common start posture [rad]
GOAL = np.array([-0.25, 0.30, 0.0])         # the destination [m]
EPS = 0.02                                  # reached when the tip is within 2 cm
SLAB = (-0.05, 0.05)                        # the obstacles are prisms through the robot's plane


def paper_scene() -> Scene:
    """Figs. 8-10: two triangles and a block between the start and the destination."""
    s = Scene("paper figs. 8-10")
    s.add_prism("triangle_1", [[-0.446, 0.342], [-0.336, 0.310], [-0.363, 0.421]], z=SLAB)
    s.add_prism("triangle_2", [[-0.146, 0.174], [-0.039, 0.092], [-0.021, 0.226]], z=SLAB)
    s.add_prism("block", [[-0.098, 0.080], [-0.028, 0.080], [-0.028, 0.124], [-0.098, 0.124]], z=SLAB)
    s.add_target("destination", GOAL)
    return s


def trap_scene() -> Scene:
    """Figs. 11-12: an arrangement around the destination that traps step 0.08."""
    s = Scene("paper figs. 11-12")
    s.add_prism("triangle_1", [[-0.395, 0.393], [-0.407, 0.262], [-0.287, 0.317]], z=SLAB)
    s.add_prism("triangle_2", [[-0.317, 0.348], [-0.263, 0.305], [-0.252, 0.373]], z=SLAB)
    s.add_prism("block", [[-0.498, 0.320], [-0.374, 0.320], [-0.374, 0.418], [-0.498, 0.418]], z=SLAB)
    s.add_target("destination", GOAL)
    return s


TRAP_LENGTHS = PAPER_LENGTHS[2]               # the (20, 20, 40) cm robot is the one trapped


@dataclass(frozen=True)
class Case:
    name: str
    lengths: tuple
    step: float
    policy: str
    scene: str


CASES = (
    Case("fig08", PAPER_LENGTHS[0], 0.08, "none", "paper"),
    Case("fig09", PAPER_LENGTHS[1], 0.08, "none", "paper"),
    Case("fig10", PAPER_LENGTHS[2], 0.08, "none", "paper"),
    Case("fig11", TRAP_LENGTHS, 0.08, "none", "trap"),
    Case("fig12", TRAP_LENGTHS, 0.10, "none", "trap"),
    Case("fig12_policy", TRAP_LENGTHS, 0.08, "default", "trap"),
    Case("fig12_mocap", TRAP_LENGTHS, 0.08, "mocap", "trap"),
)


# --------------------------------------------------------------------------- the demonstration
# Real captures beside the checkout (../shared/data/mocap/, see its README): read, never shipped.
MOCAP_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "mocap"
SIDE = "right"              # the arm read as the robot (sagittal plane: forward +x, up +y)
WINDOW_S = 1.0              # a demonstration segment lasts one second of capture
SCAN_HOP_S = 0.5            # the scan of every segment starts one every half second


@dataclass(frozen=True)
class Segment:
    """A stretch of a capture used as the demonstration: frames ``first`` to ``stop - 1``."""

    file: Path
    first: int
    stop: int
    rate: float
    motion: float           # the retargeted arm's joint-space path length over the segment [rad]


def capture_files(folder: Path) -> list[Path]:
    """The BVH files of ``folder``, sorted by name; [] when the folder does not exist."""
    folder = Path(folder)
    return sorted(folder.glob("*.bvh")) if folder.is_dir() else []


def window_motion(q: np.ndarray, n: int) -> np.ndarray:
    """Joint-space path length (sum of the L2 steps) [rad] of every window of ``n`` frames of
    ``q`` (F, k): entry s covers frames s to s + n - 1; (F - n + 1,)."""
    c = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))]
    return c[n - 1:] - c[: len(c) - n + 1]


def liveliest_segment(folder: Path, robot: ArticulatedModel) -> Segment | None:
    """The rule that picks the demonstration, blind to the trap: over every capture in
    ``folder``, the one-second window in which the right arm, retargeted to ``robot``, moves
    most in joint space (the first of equals). None when there is no capture."""
    best = None
    for path in capture_files(folder):
        motion = read_bvh(path)
        n = max(2, int(round(WINDOW_S * motion.rate)))
        if motion.n_frames < n:
            continue
        m = window_motion(retarget_planar(motion, robot, SIDE).q, n)
        s = int(np.argmax(m))
        if best is None or m[s] > best.motion:
            best = Segment(path, s, s + n, motion.rate, float(m[s]))
    return best


def segment_demonstration(segment: Segment, robot: ArticulatedModel) -> Demonstration:
    """The segment retargeted to ``robot`` (``kinematics.mocap.retarget_planar``)."""
    return retarget_planar(read_bvh(segment.file), robot, SIDE, frames=slice(segment.first, segment.stop),
                           label=f"{segment.file.name} frames {segment.first}-{segment.stop - 1}")


def mocap_policy(demo: Demonstration) -> CooperationPolicy:
    """Motion-capture guidance alone, so what gets the arm out is the capture."""
    return CooperationPolicy([MotionCaptureGuidance(demo)])


def scan_segments(folder: Path, robot: ArticulatedModel, checker: CollisionChecker) -> tuple[int, int]:
    """How many one-second windows of the captures (one starting every half second, every file)
    get the trapped arm to the destination, each used alone as the demonstration; (out, tried)."""
    out = tried = 0
    for path in capture_files(folder):
        motion = read_bvh(path)
        n = max(2, int(round(WINDOW_S * motion.rate)))
        hop = max(1, int(round(SCAN_HOP_S * motion.rate)))
        for first in range(0, motion.n_frames - n + 1, hop):
            seg = Segment(path, first, first + n, motion.rate, math.nan)
            result = _plan_trap(robot, checker, mocap_policy(segment_demonstration(seg, robot)))
            tried += 1
            out += result.status is PlanStatus.REACHED
    return out, tried


# --------------------------------------------------------------------------- running the cases
def _plan_trap(robot: ArticulatedModel, checker: CollisionChecker, policy: CooperationPolicy) -> PlanResult:
    return plan(robot, checker, START, [Reach("tip", GOAL)], settings=PlannerSettings(step=0.08, eps=EPS),
                policy=policy, rng=np.random.default_rng(1))


def run_case(case: Case, demo: Demonstration | None = None) -> tuple[PlanResult, ArticulatedModel, Scene]:
    """Plan one case from ``START``; ``demo`` is the capture the "mocap" policy follows."""
    robot = planar_robot(case.lengths)
    scene = paper_scene() if case.scene == "paper" else trap_scene()
    checker = CollisionChecker(scene, robot.body)
    policy = None
    if case.policy == "default":
        policy = default_policy()
    elif case.policy == "mocap":
        if demo is None:
            raise InputError(f"case {case.name!r}: the mocap policy needs a demonstration")
        policy = mocap_policy(demo)
    result = plan(robot, checker, START, [Reach("tip", scene.target("destination").position)],
                  settings=PlannerSettings(step=case.step, eps=EPS), policy=policy,
                  rng=np.random.default_rng(1))
    return result, robot, scene


def path_length(result: PlanResult) -> float:
    """Length of the tip's trace [m]."""
    return float(np.linalg.norm(np.diff(result.effector_path, axis=0), axis=1).sum())


MOCAP_RULE = (f"the {WINDOW_S:g} s window of the {SIDE} arm, retargeted to the robot, with the largest "
              "joint-space path length, over every BVH file of the folder")


def mocap_record(folder: Path, robot: ArticulatedModel, scene: Scene) -> tuple[dict, Demonstration | None]:
    """Choose the demonstration by :func:`liveliest_segment` and describe it (``mocap.json``); the
    demonstration, or None (and the reason) when the folder holds no capture."""
    segment = liveliest_segment(folder, robot)
    if segment is None:
        return {"capture": None, "reason": f"no BVH capture in {folder}: the mocap figure is skipped"}, None
    demo = segment_demonstration(segment, robot)
    tip = robot.effector("tip").position(robot.tree.fk(demo.q))
    out, tried = scan_segments(folder, robot, CollisionChecker(scene, robot.body))
    return {"capture": segment.file.name, "side": SIDE, "first_frame": segment.first,
            "last_frame": segment.stop - 1, "from_s": round(segment.first / segment.rate, 3),
            "to_s": round((segment.stop - 1) / segment.rate, 3), "motion_rad": round(segment.motion, 4),
            "rule": MOCAP_RULE,
            "closest_tip_to_destination_m": round(float(np.linalg.norm(tip - GOAL, axis=1).min()), 4),
            "windows_tried": tried, "windows_reaching": out}, demo


def run(out: str | Path, mocap: str | Path | None = None) -> tuple[list[dict], dict]:
    """Run every case, write its picture, ``summary.csv`` and ``mocap.json`` into ``out``.

    ``mocap`` is the folder of real captures the guidance case draws its demonstration from
    (default: ``../shared/data/mocap`` beside the checkout); without a capture there, the
    ``fig12_mocap`` case is skipped and ``mocap.json`` says why. Returns (rows, mocap record).
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"out={str(out)!r}: expected a directory (it exists and is a file)")
    if mocap is not None and not Path(mocap).is_dir():
        raise InputError(f"mocap={str(mocap)!r}: expected a folder of BVH captures")
    out.mkdir(parents=True, exist_ok=True)
    folder = MOCAP_DIR if mocap is None else Path(mocap)
    record, demo = mocap_record(folder, planar_robot(TRAP_LENGTHS), trap_scene())
    rows = []
    for case in CASES:
        if case.policy == "mocap" and demo is None:
            continue
        result, robot, scene = run_case(case, demo)
        agents = ";".join(f"{e.agent}@{e.step}{'+' if e.helped else '-'}" for e in result.interventions)
        rows.append({"case": case.name, "lengths": "x".join(f"{L * 100:g}" for L in case.lengths),
                     "step": case.step, "policy": case.policy, "status": result.status.value,
                     "n_steps": result.n_steps, "path_length": round(path_length(result), 4),
                     "interventions": agents})
        if case.policy == "mocap":
            record.update(status=result.status.value, n_steps=result.n_steps)
        source = f"\ndemonstration: {demo.label} (real capture)" if case.policy == "mocap" else ""
        plan_picture(robot, result, out / f"{case.name}.png", scene=scene, size=(5.5, 5.0),
                     limits=((-0.55, 0.55), (-0.25, 0.75)), title=(
                         f"{case.name}: {robot.label} cm, step {case.step}, policy {case.policy}{source}\n"
                         f"{result.status.value} after {result.n_steps} steps, D = {result.distance:.3f} m"))
    with open(out / "summary.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / "mocap.json").write_text(json.dumps(record, indent=1) + "\n")
    return rows, record


def main(argv: list[str] | None = None) -> int:
    """``python -m studies.rrr_paper``: run the cases, print one line each; 2 on bad input."""
    parser = argparse.ArgumentParser(prog="python -m studies.rrr_paper", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/rrr_paper", help="folder for the figures and summary.csv")
    parser.add_argument("--mocap", default=None,
                        help="folder of real BVH captures for the guidance case (default ../shared/data/mocap "
                             "beside the checkout; skipped when it holds none)")
    args = parser.parse_args(argv)
    try:
        rows, record = run(args.out, args.mocap)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for row in rows:
        print(f"{row['case']:13s} {row['lengths']:9s} step {row['step']:<5} {row['policy']:8s} "
              f"{row['status']:14s} {row['n_steps']:4d} steps  {row['interventions']}")
    if record["capture"] is None:
        print(record["reason"])
    else:
        print(f"demonstration: {record['capture']} ({record['side']} arm) frames {record['first_frame']}-"
              f"{record['last_frame']}, chosen as {record['rule']}; {record['windows_reaching']} of "
              f"{record['windows_tried']} one-second windows get the arm out of the trap")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
