"""The paper's RRR claims (Figs. 8-12), checked from the study's own summary.csv."""

import csv
import subprocess
import sys

import pytest

from studies import rrr_paper


@pytest.fixture(scope="module")
def summary(tmp_path_factory):
    out = tmp_path_factory.mktemp("rrr_paper")
    assert rrr_paper.main(["--out", str(out)]) == 0
    with open(out / "summary.csv", newline="") as fh:
        rows = {row["case"]: row for row in csv.DictReader(fh)}
    return out, rows


def test_summary_columns_and_figures(summary):
    out, rows = summary
    assert list(next(iter(rows.values()))) == ["case", "lengths", "step", "policy", "status", "n_steps",
                                                "path_length", "interventions"]
    for name in ("fig08", "fig09", "fig10", "fig11", "fig12", "fig12_policy", "fig12_mocap"):
        png = (out / f"{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_figs_8_to_10_three_robots_reach_by_different_paths(summary):
    _, rows = summary
    cases = [rows[c] for c in ("fig08", "fig09", "fig10")]
    assert [r["lengths"] for r in cases] == ["20x10x20", "20x20x25", "20x20x40"]
    assert all(r["status"] == "reached" and r["policy"] == "none" and r["interventions"] == "" for r in cases)
    assert len({r["path_length"] for r in cases}) == 3 and len({r["n_steps"] for r in cases}) == 3


def test_fig_11_traps_step_008_and_fig_12_passes_with_01(summary):
    _, rows = summary
    assert rows["fig11"]["status"] == "no_path" and float(rows["fig11"]["step"]) == 0.08
    assert rows["fig12"]["status"] == "reached" and float(rows["fig12"]["step"]) == 0.1
    assert rows["fig11"]["lengths"] == rows["fig12"]["lengths"]


def test_the_trap_is_resolved_by_the_policy_and_by_motion_capture(summary):
    _, rows = summary
    policy, mocap = rows["fig12_policy"], rows["fig12_mocap"]
    assert float(policy["step"]) == float(mocap["step"]) == 0.08
    assert policy["status"] == "reached" and policy["interventions"]
    assert mocap["status"] == "reached" and mocap["interventions"].startswith("mocap_guidance")
    # both interventions fire where plain SOO got stuck, and helped
    stuck = rows["fig11"]["n_steps"]
    for row in (policy, mocap):
        first = row["interventions"].split(";")[0]
        assert first.endswith(f"@{stuck}+")


def test_command_line_errors(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    out = subprocess.run([sys.executable, "-m", "studies.rrr_paper", "--out", str(target)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and out.stderr.startswith("error: out=") and "Traceback" not in out.stderr
