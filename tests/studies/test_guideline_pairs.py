"""Known answers (issue 23): pairs of layouts where the guidelines know which is better, and
cedo must rank every pair as they do, on every planner seed, for RULA, fatigue and visibility.
The layouts are in ``guideline_pairs`` (their sources with them); the keyboard's pair is in
``tests/ergo/test_held_posture.py``."""

import pytest

from moo.study import evaluate_case
from tests.studies import guideline_pairs as gp

SEEDS = range(1, 6)
PAIRS = {
    "screen_below_eye_level": (gp.screen_study, gp.screen_design),
    "shelf_at_elbow_height": (lambda label: gp.part_study(label, 2.0, 60.0), gp.shelf_design),
    "load_close_to_the_body": (lambda label: gp.part_study(label, 10.0, 10.0), gp.lift_design),
}


def _score(study, design, seed):
    x = study.space.canonical(study.space.encode(design))
    _, score = evaluate_case(study, x, seed, 0, 0)
    return score

# RULA scores the posture in bands, not the load's distance. Holding the 10 kg load 25 cm
# farther, M95's most comfortable posture leans the trunk (12 deg) and keeps the upper arm below
# 20 deg, as it does close to the body: the same bands, RULA 3 both (seed 1-5, since the hand
# is flat). The guideline's order is the load moment's, which the fatigue ranks strictly.
RULA_MAY_TIE = {"load_close_to_the_body"}


@pytest.mark.parametrize("label", ["F5", "M95"])
@pytest.mark.parametrize("pair", list(PAIRS))
def test_cedo_ranks_the_pair_as_the_guidelines_do_on_every_seed(pair, label):
    make_study, design = PAIRS[pair]
    study = make_study(label)
    for seed in SEEDS:
        good, bad = _score(study, design(label, True), seed), _score(study, design(label, False), seed)
        assert good.status == bad.status == "reached", (seed, good.status, bad.status)
        if pair in RULA_MAY_TIE:
            assert good.rula <= bad.rula, (seed, good.rula, bad.rula)
        else:
            assert good.rula < bad.rula, (seed, good.rula, bad.rula)
        assert good.fatigue < bad.fatigue, (seed, good.fatigue, bad.fatigue)
        if good.visibility is not None:
            assert good.visibility > bad.visibility, (seed, good.visibility, bad.visibility)
