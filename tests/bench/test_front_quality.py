"""bench/front_quality.py run as its users run it (tests never import bench/): a tiny budget on
rrr_layout, its JSON line's fields, the hypervolumes' range, the equal budgets and the reference."""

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
    # seed 1 twice: the same seed must give the same figures (every method alike)
    done = _run("--studies", "rrr_layout", "--seeds", "1", "1", "--evaluations", "8", "--n-jobs", "1",
                "--algorithms", "nsga2", "smsemoa", "random", "--factor", "3")
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.strip().splitlines()
    assert sum(line.startswith("{") for line in lines) == 1 and lines[-1].startswith("{")
    doc = json.loads(lines[-1])
    assert doc["seeds"] == [1, 1] and doc["evaluations_cap"] == 8
    assert doc["targets"] == {"of_reference": 0.9, "of_random": 1.2}
    assert set(doc["studies"]) == {"rrr_layout"}
    res = doc["studies"]["rrr_layout"]
    assert res["pop_size"] * res["n_gen"] == 8 and res["factor"] == 3 and res["algorithm"] == "nsga2"
    methods = res["methods"]
    assert set(methods) == {"reference", "nsga2", "smsemoa", "random"}
    # the same budget for every method, the budget asked for; the reference three times it
    for method in ("nsga2", "smsemoa", "random"):
        assert methods[method]["evaluations"] == [8, 8], method
    assert methods["reference"]["evaluations"] == [24, 24]
    for method, m in methods.items():
        hv = m["hv"]
        assert len(hv) == 2 and all(math.isfinite(h) and 0.0 <= h <= 1.0 for h in hv) and hv[0] == hv[1]
        assert math.isclose(m["median_hv"], statistics.median(hv), abs_tol=1e-6)
        for key, of in (("of_reference", "reference"), ("of_random", "random")):
            assert all(math.isclose(q, h / b, rel_tol=1e-4) for q, h, b in zip(m[key], hv, methods[of]["hv"],
                                                                               strict=True)), (method, key)
    assert methods["random"]["hv"][0] > 0     # the RRR study has feasible designs
    # the reference's first generations are the study's algorithm at the budget, and it only gains
    after = methods["reference"]["after"][0]
    assert len(after) == 3 and after[0] == methods["nsga2"]["hv"][0] and after[-1] == methods["reference"]["hv"][0]
    assert after == sorted(after)
    own = methods["nsga2"]
    assert res["targets_met"] == (min(own["of_reference"]) >= 0.9 and min(own["of_random"]) >= 1.2)
    assert "study rrr_layout" in done.stdout and "SMS-EMOA" in done.stdout and "HV/ref" in done.stdout


def test_bad_settings_are_refused():
    for args, field in ((("--evaluations", "1"), "--evaluations"), (("--algorithms", "cmaes"), "--algorithms"),
                        (("--factor", "0"), "--factor")):
        done = _run("--studies", "rrr_layout", *args)
        assert done.returncode == 2 and field in done.stderr and "allowed" in done.stderr, args


def test_an_unknown_study_is_refused_before_any_search():
    done = _run("--studies", "no_such_study")
    assert done.returncode == 2 and "--studies" in done.stderr and "no_such_study" in done.stderr
