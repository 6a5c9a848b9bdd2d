"""The noise band of a design (``moo.report.noise``): the knee evaluated again with other
planner seeds and 1 mm away, shown beside the front in the report and on the command line."""

import numpy as np
import pytest

from moo.report.decision import select_designs
from moo.report.designs import knee_lines
from moo.report.noise import NUDGES, OTHER_SEEDS, NoiseBand, noise_band, nudged
from moo.report.report import write_report
from moo.search.run import run_study
from moo.study import evaluate_design
from tests.moo.small_study import KINDS, STUDY


@pytest.fixture(scope="module")
def result():
    return run_study(STUDY, seed=4, pop_size=8, n_gen=2, n_jobs=1, out=None)


def test_the_band_holds_the_design_and_its_re_evaluations(result):
    knee = select_designs(result)["knee"]
    band = noise_band(STUDY, result, knee, n_jobs=1)
    assert band.number == result.number(knee) and band.seeds == (4, 5, 6)
    own = np.asarray(result.F[knee], dtype=float)
    assert np.all(np.array(band.low) <= own) and np.all(own <= np.array(band.high))
    # the band is exactly the extremes of what it says it evaluated
    again = [evaluate_design(STUDY, result.X[knee], s).objectives for s in (5, 6)]
    for j, o in enumerate(STUDY.objectives):
        assert band.low[j] <= min(a[o] for a in again) and band.high[j] >= max(a[o] for a in again)
    front = np.asarray(result.F)[np.asarray(result.front)]
    assert band.front_low == tuple(front.min(axis=0)) and band.front_high == tuple(front.max(axis=0))
    # deterministic: the same band again, and on two workers
    assert noise_band(STUDY, result, knee, n_jobs=1) == band
    assert noise_band(STUDY, result, knee, n_jobs=2) == band


def test_a_nudge_moves_each_real_variable_by_one_buildable_step_within_its_bounds():
    rng = np.random.default_rng(0)
    x = np.array([0.1234, 0.3])
    for _ in range(20):
        y = nudged(STUDY, x, rng)
        assert np.allclose(np.abs(y - x), 0.001)
    at_bound = np.array([0.45, 0.05])
    moved = [nudged(STUDY, at_bound, rng) for _ in range(20)]
    assert all(STUDY.space.xl[i] <= y[i] <= STUDY.space.xu[i] for y in moved for i in range(2))
    # integer and choice variables stay as they are
    k = KINDS.space.centre()
    y = nudged(KINDS, k, rng)
    for i, v in enumerate(KINDS.space.variables):
        if v.kind.value != "real":
            assert y[i] == k[i]


def _band(low, high, front_low, front_high):
    return NoiseBand(number=7, objectives=("rula", "fatigue"), low=low, high=high, front_low=front_low,
                     front_high=front_high, seeds=(1, 2, 3))


def test_an_objective_that_varies_on_the_front_less_than_the_band_is_named():
    band = _band((3.0, 0.40), (3.5, 0.42), (2.9, 0.30), (3.3, 0.60))
    assert band.within_noise == ["rula"]
    text = band.text()
    assert "design #7" in text and "planner seeds 1, 2, 3" in text and f"in {NUDGES} copies" in text
    assert "rula 3\u20133.5" in text and "on the front, rula varies no more than that" in text
    wide = _band((3.0, 0.40), (3.1, 0.42), (2.0, 0.30), (5.0, 0.60))
    assert wide.within_noise == [] and "smaller than its band is noise, not a choice" in wide.text()


def test_the_report_and_the_command_line_show_the_knee_band(result, tmp_path):
    knee = select_designs(result)["knee"]
    page = write_report(result, tmp_path / "report.html").read_text(encoding="utf-8")
    assert '<p class="noise">Noise band of design #' in page
    assert f"planner seeds {result.seed}, {result.seed + 1}, {result.seed + OTHER_SEEDS}" in page
    band = noise_band(STUDY, result, knee, n_jobs=1)
    lines = knee_lines(result, None, band)
    assert any(line.strip().startswith(f"noise band of design #{result.number(knee)}") for line in lines)


def test_a_design_evaluated_again_is_kept_for_the_next_display(result):
    import dataclasses

    from moo.report.again import objectives_again

    job = (result.X[0], result.seed + 7)
    (first,) = objectives_again(STUDY, [job], n_jobs=1)
    direct = evaluate_design(STUDY, result.X[0], result.seed + 7).objectives
    assert first == tuple(float(direct[o]) for o in STUDY.objectives)
    (again,) = objectives_again(STUDY, [job], n_jobs=2)
    assert again is first                                   # read back, not planned again
    other = dataclasses.replace(STUDY)                      # an equal study, another object: evaluated anew
    (anew,) = objectives_again(other, [job], n_jobs=1)
    assert anew == first and anew is not first
