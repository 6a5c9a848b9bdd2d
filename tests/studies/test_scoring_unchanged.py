"""What a design's scoring keeps between cases and designs changes no result: per obstacle (mesh
chunks, FCL objects), per body (packed shapes), per file (mesh reads), per scene (the rays'
packed obstacles). A design of each built-in study evaluated cold, after another design, and
with visibility's rays cast by the plain numpy caster (``ergo.raycast.reference_ray_hits``,
obstacle by obstacle, nothing packed) gives the same breakdown and objectives."""

import math

import numpy as np
import pytest

import ergo.visibility
from ergo.raycast import reference_ray_hits
from moo.study import evaluate_design
from studies import maintenance, office, workstation


def _same(a, b, path="") -> None:
    """Equal breakdowns: every field equal, floats within 1e-12 (the reference caster turns the
    rays into a quadric's frame by numpy's matrix product, which may round differently)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _same(a[k], b[k], f"{path}/{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (u, v) in enumerate(zip(a, b, strict=True)):
            _same(u, v, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float) and not (math.isnan(a) and math.isnan(b)):
        assert a == pytest.approx(b, abs=1e-12, rel=0.0), path
    else:
        assert a == b or (a != a and b != b), path


@pytest.mark.parametrize("module", [maintenance, office, workstation], ids=lambda m: m.__name__.split(".")[-1])
def test_a_design_scores_the_same_cold_warm_and_with_the_plain_caster(module, monkeypatch):
    study = module.STUDY
    sp = study.space
    X = sp.xl + np.random.default_rng(5).random((2, len(sp))) * (sp.xu - sp.xl)
    cold = evaluate_design(study, X[0], 2).evaluation.as_dict()
    assert any(c["visibility"] for c in cold["cases"])           # something was seen: rays were cast
    evaluate_design(study, X[1], 2)
    _same(evaluate_design(study, X[0], 2).evaluation.as_dict(), cold)
    monkeypatch.setattr(ergo.visibility, "ray_hits", reference_ray_hits)
    _same(evaluate_design(study, X[0], 2).evaluation.as_dict(), cold)
