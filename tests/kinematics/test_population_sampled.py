"""Populations sampled from ANSUR II (kinematics.model.ansur_sample, Population.sampled), checked
against the shipped survey figures and, when ../shared/data has them, the raw survey files."""

from __future__ import annotations

import csv
import pickle
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import norm

from kinematics.errors import InputError
from kinematics.model import ansur, ansur_derive, ansur_sample
from kinematics.model.population import KEY_MEASURES, Population

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "ansur2"
HAVE_DATA = all((DATA / name).is_file() for name in ansur_derive.FILES.values())

N = 5000            # a large draw: 2500 women and 2500 men
NAMES = list(KEY_MEASURES)
COLUMNS = [KEY_MEASURES[n].column for n in NAMES]
Z = 4.0             # tolerances are 4 standard errors of the statistic


@pytest.fixture(scope="module")
def table():
    return ansur.load_figures()


@pytest.fixture(scope="module")
def big():
    """{sex: (n_sex, k) drawn key measures} of Population.sampled(N, seed=11)."""
    pop = Population.sampled(N, seed=11)
    out = {}
    for sex in ("female", "male"):
        rows = [[pop.measures[label][n] for n in NAMES] for label, a in zip(pop.labels, pop.members, strict=True)
                if a.sex == sex]
        out[sex] = np.array(rows)
    return out


def _stats(table, sex, column):
    return table[sex]["measures"][column]


# ---- against the shipped figures -----------------------------------------------------------

@pytest.mark.parametrize("sex", ["female", "male"])
def test_means_and_sds_match_the_survey(table, big, sex):
    X = big[sex]
    n = len(X)
    assert n == N // 2
    for j, column in enumerate(COLUMNS):
        st = _stats(table, sex, column)
        # Standard errors: of a mean sd/sqrt(n); of an SD about sd/sqrt(2n) (normal), widened
        # by the survey's own kurtosis for mass (its SD's error is larger), here a factor 1.5.
        se_sd = st["sd"] / np.sqrt(2 * n) * (1.5 if column == "weightkg" else 1.0)
        assert abs(X[:, j].mean() - st["mean"]) <= Z * st["sd"] / np.sqrt(n), column
        assert abs(X[:, j].std(ddof=1) - st["sd"]) <= Z * se_sd, column


@pytest.mark.parametrize("sex", ["female", "male"])
@pytest.mark.parametrize("p", [5, 50, 95])
def test_percentiles_match_the_survey(table, big, sex, p):
    """The share of drawn people below the survey's p-th percentile is p %, within sampling error."""
    X = big[sex]
    n = len(X)
    for j, column in enumerate(COLUMNS):
        below = np.mean(X[:, j] < _stats(table, sex, column)["percentiles"][f"p{p}"])
        assert abs(below - p / 100) <= Z * np.sqrt(p / 100 * (1 - p / 100) / n), (column, below)


@pytest.mark.parametrize("sex", ["female", "male"])
def test_correlations_match_the_survey(table, big, sex):
    """Every pair of key measures, by Fisher's z (standard error 1/sqrt(n - 3))."""
    X = big[sex]
    _, _, corr = ansur.moments(sex, COLUMNS)
    drawn = np.corrcoef(X, rowvar=False)
    iu = np.triu_indices(len(COLUMNS), 1)
    gap = np.abs(np.arctanh(drawn[iu]) - np.arctanh(corr[iu]))
    assert gap.max() <= Z / np.sqrt(len(X) - 3), [(COLUMNS[a], COLUMNS[b]) for a, b in zip(*iu, strict=True)][
        int(np.argmax(gap))]
    # The draw is not independent measures: stature and mass, stature and acromial height correlate.
    assert drawn[0, 1] > 0.4 and drawn[0, NAMES.index("acromial_height")] > 0.9


@pytest.mark.parametrize("sex", ["female", "male"])
def test_mass_keeps_the_survey_skew(table, big, sex):
    """Mass is right-skewed in the survey (mean above the median by about 1 kg); a multivariate
    normal would put the median at the mean. The drawn mean - median matches the survey's."""
    x = big[sex][:, NAMES.index("mass")]
    st = _stats(table, sex, "weightkg")
    survey = st["mean"] - st["percentiles"]["p50"]
    assert survey > 0.9
    # Standard error of mean - median: sd sqrt(pi/2 - 1) / sqrt(n) (normal, the two correlated).
    se = st["sd"] * np.sqrt(np.pi / 2 - 1) / np.sqrt(len(x))
    assert abs((x.mean() - np.median(x)) - survey) <= Z * se


def test_copula_quantile_function_is_linear_for_a_normal_measure():
    """Knots on a normal's quantiles give back mean + sd z, past the end knots too."""
    zk = norm.ppf(np.array([1, 5, 10, 25, 50, 75, 90, 95, 99]) / 100)
    xk = np.vstack([1.7 + 0.07 * zk, 80 + 14 * zk])
    z = np.array([[-4.0, 3.0], [0.3, -0.2], [2.5, 4.5]])
    assert ansur_sample.to_measures(zk, xk, z) == pytest.approx(np.column_stack(
        [1.7 + 0.07 * z[:, 0], 80 + 14 * z[:, 1]]), abs=1e-12)


# ---- against the raw survey ----------------------------------------------------------------

@pytest.fixture(scope="module")
def raw():
    if not HAVE_DATA:
        pytest.skip(f"raw ANSUR II files not found in {DATA}")
    out = {}
    for sex, name in ansur_derive.FILES.items():
        with open(DATA / name, encoding="latin-1", newline="") as fh:
            rows = list(csv.DictReader(fh))
        # Units written out here: stature in mm, weightkg in tenths of a kg.
        out[sex] = (np.array([float(r["stature"]) for r in rows]) / 1000.0,
                    np.array([float(r["weightkg"]) for r in rows]) / 10.0)
    return out


@pytest.mark.needs_data
@pytest.mark.parametrize("sex", ["female", "male"])
def test_stature_mass_against_the_raw_survey(raw, big, sex):
    stature, mass = raw[sex]
    drawn = big[sex][:, [NAMES.index("stature"), NAMES.index("mass")]]
    n_raw, n = len(stature), len(drawn)
    r_raw = np.corrcoef(stature, mass)[0, 1]
    r_drawn = np.corrcoef(drawn, rowvar=False)[0, 1]
    assert abs(np.arctanh(r_drawn) - np.arctanh(r_raw)) <= Z * np.sqrt(1 / (n - 3) + 1 / (n_raw - 3))
    for j, values in enumerate((stature, mass)):
        for p in (5, 50, 95):
            q = np.percentile(values, p)          # the raw survey's percentile
            below = np.mean(drawn[:, j] < q)
            se = np.sqrt(p / 100 * (1 - p / 100) * (1 / n + 1 / n_raw))
            assert abs(below - p / 100) <= Z * se, (j, p, below)


# ---- the population ------------------------------------------------------------------------

def test_labels_sexes_and_measures_reach_the_mannequin():
    pop = Population.sampled(7, seed=3, share_female=0.5)
    assert pop.labels == ("F-001", "M-002", "F-003", "M-004", "F-005", "M-006", "F-007")
    for label, anth in zip(pop.labels, pop.members, strict=True):
        m = pop.measures[label]
        assert set(m) == set(NAMES)
        assert anth.sex == ("female" if label[0] == "F" else "male")
        assert anth.stature_m == m["stature"] and anth.mass_kg == m["mass"]
        for name in NAMES[2:]:
            assert anth.length(KEY_MEASURES[name].target) == m[name]
    man = pop["M-002"]
    arm = {s.name: s for s in man.segments}["right_upper_arm"]
    assert np.linalg.norm(arm.distal - arm.proximal) == pytest.approx(pop.measures["M-002"]["shoulder_elbow"])
    assert man.label == "M-002" and man.posture == "standing"
    assert Population.sampled(3, seed=3, posture="seated")[0].posture == "seated"


@pytest.mark.parametrize("share, women", [(0.0, 0), (1.0, 10), (0.3, 3), (0.25, 3), (0.5, 5)])
def test_share_female_is_the_count_asked_for(share, women):
    pop = Population.sampled(10, seed=0, share_female=share)
    assert sum(a.sex == "female" for a in pop.members) == women
    assert all(label[0] == a.sex[0].upper() for label, a in zip(pop.labels, pop.members, strict=True))


def test_label_width_grows_with_n():
    assert Population.sampled(1000, seed=0).labels[-1] == "M-1000"


def test_reproducible_whatever_the_order_of_use():
    a, b = Population.sampled(12, seed=5), Population.sampled(12, seed=5)
    assert a == b
    forward = [m.anthropometry for m in a]
    backward = [b[i].anthropometry for i in reversed(range(len(b)))][::-1]
    assert forward == backward == list(a.members)
    assert pickle.loads(pickle.dumps(a)) == a
    # A person depends on (seed, place, sex), not on n: the first 8 of 12 are the 8 of a draw of 8.
    assert Population.sampled(8, seed=5).members == a.members[:8]
    assert Population.sampled(12, seed=6).members != a.members


ALLOWED = {"n": r"integer >= 1", "seed": r"integer >= 0", "share_female": r"in \[0, 1\]",
           "posture": r"'standing', 'seated'"}


@pytest.mark.parametrize("kwargs, field", [
    ({"n": 0}, "n"), ({"n": 2.5}, "n"), ({"n": True}, "n"), ({"n": "3"}, "n"),
    ({"n": 3, "seed": -1}, "seed"), ({"n": 3, "seed": 1.5}, "seed"), ({"n": 3, "seed": None}, "seed"),
    ({"n": 3, "share_female": 1.5}, "share_female"), ({"n": 3, "share_female": -0.1}, "share_female"),
    ({"n": 3, "share_female": float("nan")}, "share_female"), ({"n": 3, "share_female": "half"}, "share_female"),
    ({"n": 3, "posture": "lying"}, "posture"),
])
def test_bad_input_names_the_field_and_the_allowed_values(kwargs, field):
    n = kwargs.pop("n")
    with pytest.raises(InputError, match=rf"^{field}=.*{ALLOWED[field]}"):
        Population.sampled(n, **kwargs)
