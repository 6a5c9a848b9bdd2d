"""The decision aids: rank correlations between objectives (validated against SciPy, in the
sense "better with better"), the span of each variable over the front designs everyone
reaches, the plot of each variable against every objective, and their section of the report."""

import dataclasses

import numpy as np
import pytest
from scipy.stats import spearmanr

from kinematics import InputError
from moo.report import render_html
from moo.report.decision import (
    VariableSpan,
    conflict_sentence,
    everyone_reaches,
    objective_correlations,
    ranks,
    span_lines,
    spearman_matrix,
)
from moo.report.display import value_text
from moo.report.drivers import plot_driver, plot_drivers
from moo.report.page import esc
from moo.search.run import run_study
from moo.space import Variable
from tests.moo.small_study import STUDY

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A tiny real run of the part placement (accessibility and fatigue, one robot, one task)."""
    out = tmp_path_factory.mktemp("small_part")
    return run_study(STUDY, seed=3, pop_size=6, n_gen=2, n_jobs=1, out=out)


def _with_objectives(result, F):
    """The real run with its objectives replaced (G cleared so every design counts)."""
    F = np.asarray(F, dtype=float)
    return dataclasses.replace(result, F=F, G=np.zeros((len(F), np.asarray(result.G).reshape(len(F), -1).shape[1])))


# --------------------------------------------------------------------------- rank correlation
def test_ranks_average_ties_and_the_matrix_matches_scipy():
    rng = np.random.default_rng(11)
    A = np.column_stack([rng.integers(0, 4, 30), rng.normal(size=30), rng.integers(0, 2, 30), rng.normal(size=30)])
    A[:, 3] += 2 * A[:, 1]                                   # one strongly related pair
    np.testing.assert_array_equal(ranks([3.0, 1.0, 3.0, 2.0]), [3.5, 1.0, 3.5, 2.0])
    expected = spearmanr(A).statistic
    np.testing.assert_allclose(spearman_matrix(A), expected, atol=1e-12)
    constant = spearman_matrix(np.column_stack([A[:, 0], np.ones(30)]))
    assert np.isnan(constant[0, 1]) and np.isnan(constant[1, 1]) and constant[0, 0] == 1.0
    assert np.isnan(spearman_matrix(A[:2])).all()            # two designs say nothing


def test_correlations_are_better_with_better(small):
    """Accessibility (max) rising with fatigue (min) is a conflict: -1, although both numbers
    rise together; the sentence names the pair."""
    E = len(small.X)
    t = np.arange(E, dtype=float)
    result = _with_objectives(small, np.column_stack([t, t / E]))
    corr = objective_correlations(result)
    assert corr.n_archive == E and corr.n_front == len(result.front)
    assert corr.archive[0, 1] == pytest.approx(-1.0)
    assert spearmanr(result.F[:, 0], result.F[:, 1]).statistic == pytest.approx(1.0)   # the raw numbers agree
    assert corr.most_conflicting()[:2] == ("accessibility", "fatigue")
    # one front design: no correlation on the front, so the sentence says it is over the evaluated designs
    assert conflict_sentence(corr).startswith("The most conflicting objectives over the evaluated designs are "
                                              f"accessibility and fatigue (\u03c1 \u22121.00 over the {E} evaluated "
                                              "designs; undefined over the 1 front designs")
    # accessibility rising as fatigue falls: both better together, no conflict
    agree = objective_correlations(_with_objectives(small, np.column_stack([t, 1 - t / E])))
    assert agree.archive[0, 1] == pytest.approx(1.0)
    assert conflict_sentence(agree).startswith("No pair of objectives conflicts")


def test_failed_designs_are_left_out_of_the_correlations(small):
    E = len(small.X)
    result = _with_objectives(small, np.column_stack([np.arange(E), np.arange(E) / E]))
    G = result.G.copy()
    G[0] = 1.0e6                                             # moo.faults.FAILED_VIOLATION
    assert objective_correlations(dataclasses.replace(result, G=G)).n_archive == E - 1


# --------------------------------------------------------------------------- spans
def test_a_span_in_the_variables_unit():
    x = Variable("desk_height", 0.5, 1.0, unit="m")
    assert VariableSpan(x, (0.72, 0.68, 0.7)).text == "desk_height 0.680\u20130.720 m"     # to the millimetre
    assert VariableSpan(x, (0.7, 0.7004)).text == "desk_height 0.700 m"
    assert VariableSpan(Variable("y", -1, 1, unit="m"), (0.1, -0.2)).text == "y -0.200 to 0.100 m"
    assert VariableSpan(Variable("posts", 1, 3, kind="integer"), (3, 1)).text == "posts 1\u20133"
    side = Variable("side", kind="choice", choices=("left", "middle", "right"))
    assert VariableSpan(side, ("right", "left", "right")).text == "side left or right"
    assert VariableSpan(side, ("middle",)).text == "side middle"


def test_the_span_lines_over_the_front_designs_everyone_reaches(small):
    front = [0, 1, 2, 3]                                     # four of the real designs taken as the front
    fitting = [0, 2]
    F = small.F.copy()
    F[:, 0] = 0.0                                            # accessibility: 0 of 1 case ...
    F[fitting, 0] = 1.0                                      # ... but for two front designs
    result = dataclasses.replace(_with_objectives(small, F), front=np.array(front))
    assert np.flatnonzero(everyone_reaches(result)).tolist() == sorted(fitting)
    lines = span_lines(result)
    who = STUDY.members[0].label
    assert lines[0].startswith(f"2 of {len(front)} front designs let everyone ({who}) reach every task; the span "
                               "of each variable across them (the values these designs take, not a recommended range")
    for line, name in zip(lines[1:], STUDY.space.names, strict=True):
        values = [result.designs[i][name] for i in fitting]
        lo, hi = min(values), max(values)
        dash = "\u2013" if lo >= 0 else " to "
        v = STUDY.space.variables[STUDY.space.names.index(name)]
        assert line == f"{name} {value_text(v, lo, unit=False)}{dash}{value_text(v, hi, unit=False)} m: the span of " \
            f"the front designs everyone ({who}) reaches"
    F[:, 0] = 0.0
    nobody = span_lines(dataclasses.replace(_with_objectives(small, F), front=np.array(front)))
    assert nobody == [f"no front design lets everyone ({who}) reach: the best reaches 0 of 1 (person, task) cases"]


# --------------------------------------------------------------------------- the plots and the report
def test_one_valid_png_per_variable_and_the_report_section(small, tmp_path):
    import matplotlib.image

    paths = plot_drivers(small, tmp_path)
    assert [p.name for p in paths] == [f"driver_{n}.png" for n in STUDY.space.names]
    for path in paths:
        assert path.read_bytes()[:8] == PNG_SIGNATURE
        pixels = matplotlib.image.imread(path)             # decodes the whole file
        assert pixels.shape[0] > 300 and pixels.shape[1] > 500
        rgb = (np.asarray(pixels)[..., :3] * 255).astype(np.uint32).reshape(-1, 3)
        assert len(np.unique((rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2])) > 40, f"{path.name} looks blank"
    with pytest.raises(InputError, match="allowed: part_x, part_y"):
        plot_driver(small, "desk_height", tmp_path / "x.png")
    page = render_html(small, paths)
    section = page[page.index('<section id="decision">'):]
    section = section[:section.index("</section>")]
    assert conflict_sentence(objective_correlations(small)).split(" (")[0] in section
    assert "better with better" in section
    assert section.count('<img src="data:image/png;base64,') == len(STUDY.space.names)
    assert all(esc(line) in section for line in span_lines(small))
