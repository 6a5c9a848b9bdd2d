"""The paper's RRR claims (Figs. 8-12), checked from the study's own summary.csv and mocap.json.

The scenes are the project's own (the paper gives no coordinates), so the outcomes are pinned
here: a change of the planner that moves them fails ``test_pinned_outcomes`` by name.
"""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from kinematics import planar_robot
from kinematics.mocap import read_bvh, sagittal_arm
from studies import rrr_paper

# Real captures beside the checkout (see ../shared/data/README.md); read, never shipped.
MOCAP = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "mocap"
needs_mocap = pytest.mark.skipif(not sorted(MOCAP.glob("*.bvh")),
                                 reason=f"no BVH capture in {MOCAP} (the shared data folder beside the checkout)")

# (status, n_steps) of every case on the planner of this commit. The issue 10 planner work
# (a final RRT-Connect agent, batched sampling) is expected to move fig12_policy at least:
# update these with the commit that changes them, saying why.
PINNED = {
    "fig08": ("reached", 27),
    "fig09": ("reached", 38),
    "fig10": ("reached", 45),
    "fig11": ("no_path", 41),
    "fig12": ("reached", 29),
    "fig12_policy": ("reached", 46),
    "fig12_mocap": ("reached", 93),
}
# Of the one-second windows of the captures (one every half second), how many get the arm out
# of the trap when each is the demonstration alone; and the window the rule picks.
PINNED_SCAN = (22, 32)
PINNED_SEGMENT = ("mocapbank_sample.bvh", 113, 142)


def _read(out: Path) -> tuple[dict, dict]:
    with open(out / "summary.csv", newline="") as fh:
        rows = {row["case"]: row for row in csv.DictReader(fh)}
    return rows, json.loads((out / "mocap.json").read_text())


@pytest.fixture(scope="module")
def summary(tmp_path_factory):
    out = tmp_path_factory.mktemp("rrr_paper")
    assert rrr_paper.main(["--out", str(out)]) == 0
    rows, record = _read(out)
    return out, rows, record


def test_summary_columns_and_figures(summary):
    out, rows, _ = summary
    assert list(next(iter(rows.values()))) == ["case", "lengths", "step", "policy", "status", "n_steps",
                                                "path_length", "interventions"]
    for name in rows:
        png = (out / f"{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert not list(out.glob("*.bvh")), "the results must not hold a copy of a capture (derived figures only)"


def test_pinned_outcomes(summary):
    _, rows, _ = summary
    got = {name: (row["status"], int(row["n_steps"])) for name, row in rows.items()}
    expected = {name: v for name, v in PINNED.items() if name in got}
    changed = {name: f"{expected[name]} -> {got[name]}" for name in expected if got[name] != expected[name]}
    assert not changed, (f"the planner's outcome on the paper's RRR scenes changed: {changed}. If the change is "
                         "meant, update PINNED in tests/studies/test_rrr_paper.py and say why in the commit message.")
    assert set(got) == set(PINNED) - ({"fig12_mocap"} if not sorted(MOCAP.glob("*.bvh")) else set())


def test_figs_8_to_10_three_robots_reach_by_different_paths(summary):
    _, rows, _ = summary
    cases = [rows[c] for c in ("fig08", "fig09", "fig10")]
    assert [r["lengths"] for r in cases] == ["20x10x20", "20x20x25", "20x20x40"]
    assert all(r["status"] == "reached" and r["policy"] == "none" and r["interventions"] == "" for r in cases)
    assert len({r["path_length"] for r in cases}) == 3 and len({r["n_steps"] for r in cases}) == 3


def test_fig_11_traps_step_008_and_fig_12_passes_with_01(summary):
    _, rows, _ = summary
    assert rows["fig11"]["status"] == "no_path" and float(rows["fig11"]["step"]) == 0.08
    assert rows["fig12"]["status"] == "reached" and float(rows["fig12"]["step"]) == 0.1
    assert rows["fig11"]["lengths"] == rows["fig12"]["lengths"]


def test_the_trap_is_resolved_by_the_policy(summary):
    _, rows, _ = summary
    policy = rows["fig12_policy"]
    assert float(policy["step"]) == 0.08 and policy["status"] == "reached" and policy["interventions"]
    # the intervention fires where plain SOO got stuck, and helped
    assert policy["interventions"].split(";")[0].endswith(f"@{rows['fig11']['n_steps']}+")


def _liveliest_window(folder: Path) -> tuple[str, int, int]:
    """The rule of the study, computed here from the sagittal angles with a plain loop."""
    best = (-1.0, "", 0, 0)
    for path in sorted(folder.glob("*.bvh")):
        motion = read_bvh(path)
        q = sagittal_arm(motion, "right")
        n = int(round(motion.rate))
        for s in range(motion.n_frames - n + 1):
            length = sum(float(np.linalg.norm(q[f + 1] - q[f])) for f in range(s, s + n - 1))
            if length > best[0] + 1e-12:
                best = (length, path.name, s, s + n - 1)
    return best[1:]


@needs_mocap
def test_the_trap_is_resolved_by_a_real_capture_chosen_by_a_blind_rule(summary):
    _, rows, record = summary
    mocap = rows["fig12_mocap"]
    # the demonstration is a real file's segment, chosen by the documented rule
    assert (record["capture"], record["first_frame"], record["last_frame"]) == _liveliest_window(MOCAP)
    assert (record["capture"], record["first_frame"], record["last_frame"]) == PINNED_SEGMENT
    assert (MOCAP / record["capture"]).is_file() and record["side"] == "right" and "largest" in record["rule"]
    # the capture does not hold the answer: its tip never comes near the destination
    assert record["closest_tip_to_destination_m"] > 0.5
    # guidance alone (no other agent), at step 0.08, fires where plain SOO got stuck, and helped
    assert float(mocap["step"]) == 0.08 and mocap["policy"] == "mocap"
    events = mocap["interventions"].split(";")
    assert all(e.startswith("mocap_guidance@") for e in events)
    assert events[0] == f"mocap_guidance@{rows['fig11']['n_steps']}+"
    assert (record["status"], record["n_steps"]) == (mocap["status"], int(mocap["n_steps"])) == PINNED["fig12_mocap"]
    assert (record["windows_reaching"], record["windows_tried"]) == PINNED_SCAN, (
        f"{record['windows_reaching']} of {record['windows_tried']} capture windows get out of the trap, pinned "
        f"{PINNED_SCAN}: update PINNED_SCAN if the planner change is meant")


def test_without_a_capture_the_mocap_case_is_skipped_and_says_so(tmp_path):
    empty = tmp_path / "no_captures"
    empty.mkdir()
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "studies.rrr_paper", "--out", str(out), "--mocap", str(empty)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    rows, record = _read(out)
    assert "fig12_mocap" not in rows and not (out / "fig12_mocap.png").exists()
    assert rows["fig12_policy"]["status"] == "reached"
    assert record["capture"] is None and "skipped" in record["reason"]
    assert "skipped" in done.stdout


def test_retargeting_reads_the_capture_as_the_trap_robot():
    robot = planar_robot(rrr_paper.TRAP_LENGTHS)
    if not sorted(MOCAP.glob("*.bvh")):
        pytest.skip(f"no BVH capture in {MOCAP}")
    segment = rrr_paper.liveliest_segment(MOCAP, robot)
    demo = rrr_paper.segment_demonstration(segment, robot)
    assert demo.n_steps == segment.stop - segment.first and demo.n_joints == 3
    assert list(demo.frames) == list(range(segment.first, segment.stop))


def test_command_line_errors(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    out = subprocess.run([sys.executable, "-m", "studies.rrr_paper", "--out", str(target)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and out.stderr.startswith("error: out=") and "Traceback" not in out.stderr
    out = subprocess.run([sys.executable, "-m", "studies.rrr_paper", "--out", str(tmp_path / "o"),
                          "--mocap", str(tmp_path / "missing")], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and out.stderr.startswith("error: mocap=") and "Traceback" not in out.stderr
