"""bench/front_quality.py run as its users run it (tests never import bench/): a tiny budget on
rrr_layout, its JSON line's fields, the hypervolumes' range and the equal budgets."""

from __future__ import annotations

import json
import math
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bench.front_quality", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def test_tiny_budget_on_rrr_layout():
    # seed 1 twice: the same seed must give the same figures (NSGA-II and random search alike)
    done = _run("--studies", "rrr_layout", "--seeds", "1", "1", "--evaluations", "8", "--n-jobs", "1")
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.strip().splitlines()
    assert sum(line.startswith("{") for line in lines) == 1 and lines[-1].startswith("{")
    doc = json.loads(lines[-1])
    assert doc["seeds"] == [1, 1] and doc["evaluations_cap"] == 8
    assert set(doc["studies"]) == {"rrr_layout"}
    res = doc["studies"]["rrr_layout"]
    assert res["pop_size"] * res["n_gen"] == 8
    # the same budget for both methods, and the budget asked for
    assert res["evaluations_nsga2"] == res["evaluations_random"] == [8, 8]
    for method in ("nsga2", "random"):
        hv = res[f"hv_{method}"]
        assert len(hv) == 2 and all(math.isfinite(h) and 0.0 <= h <= 1.0 for h in hv)
        assert hv[0] == hv[1]
        assert math.isclose(res[f"median_hv_{method}"], statistics.median(hv), abs_tol=1e-6)
    assert res["hv_nsga2"][0] > 0 and res["hv_random"][0] > 0     # the RRR study has feasible designs
    assert res["nsga2_beats_random"] == (res["median_hv_nsga2"] > res["median_hv_random"])
    assert doc["target_nsga2_beats_random_on_every_study"] == res["nsga2_beats_random"]
    assert "study rrr_layout" in done.stdout and "HV NSGA-II" in done.stdout


def test_a_budget_of_one_is_refused():
    done = _run("--studies", "rrr_layout", "--evaluations", "1")
    assert done.returncode == 2 and "--evaluations" in done.stderr and "allowed" in done.stderr


def test_an_unknown_study_is_refused_before_any_search():
    done = _run("--studies", "no_such_study")
    assert done.returncode == 2 and "--studies" in done.stderr and "no_such_study" in done.stderr
