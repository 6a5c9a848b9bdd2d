"""RULA against the published tables and worked examples, band boundaries, adjustments, loads.

The tables below are typed again, independently of ``ergo.rula``'s arrays and in a different
layout (column by column rather than row by row), from:

* Table A, B, C: the UPV / Ergonautas RULA tables (Diego-Mas J.A., Universidad Politecnica de
  Valencia, https://www.ergonautas.upv.es/ergoniza/app_en/land/index.html?method=rula), as
  reproduced cell by cell in "Metodo RULA", https://es.scribd.com/document/525897941/Metodo-Rula
  ("Puntuacion grupo A / grupo B", "Puntuacion final"); these are McAtamney & Corlett (1993)
  Tables 1, 2 and Fig. 6, and the tables of the ErgoPlus worksheet (A(2,2,2,1) = 3).
* Table A columns (wrist 1, twist 1), (1, 2), (2, 1) also read column-wise from V. Saez Araya,
  "Metodo de evaluacion RULA", http://www.buenastareas.com/ensayos/Método-Rula/6377132.html.
* Table B neck rows 1-4 also agree with the Cornell University worksheet,
  https://www.scribd.com/document/36693774/RULA-Assessment (whose Table A differs: see docs/sources.md).
"""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ergo import rula, rula_worksheet
from ergo.rula import (
    RulaInput,
    action_level,
    force_score,
    legs_score,
    lower_arm_score,
    muscle_use_score,
    neck_score,
    score,
    table_a,
    table_b,
    table_c,
    trunk_score,
    upper_arm_score,
    worst_frame,
    wrist_score,
    wrist_twist_score,
)
from kinematics.errors import InputError
from kinematics.model import Side

# Table A, one column per (wrist, wrist twist); each column lists upper arm 1..6 x lower arm 1..3
# in the printed row order (UA1 LA1, UA1 LA2, UA1 LA3, UA2 LA1, ...).
TABLE_A_COLUMNS = {
    (1, 1): [1, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 6, 7, 8, 9],
    (1, 2): [2, 2, 3, 3, 3, 4, 3, 4, 4, 4, 4, 4, 5, 6, 6, 7, 8, 9],
    (2, 1): [2, 2, 3, 3, 3, 4, 4, 4, 4, 4, 4, 4, 5, 6, 6, 7, 8, 9],
    (2, 2): [2, 2, 3, 3, 3, 4, 4, 4, 4, 4, 4, 5, 5, 6, 7, 7, 8, 9],
    (3, 1): [2, 3, 3, 3, 3, 4, 4, 4, 4, 4, 4, 5, 5, 6, 7, 7, 8, 9],
    (3, 2): [3, 3, 3, 4, 4, 4, 4, 4, 5, 5, 5, 5, 6, 7, 7, 8, 9, 9],
    (4, 1): [3, 3, 4, 4, 4, 5, 5, 5, 5, 5, 5, 6, 6, 7, 7, 8, 9, 9],
    (4, 2): [3, 3, 4, 4, 4, 5, 5, 5, 5, 5, 5, 6, 7, 7, 8, 9, 9, 9],
}

# Table B, one column per (trunk, legs); each column lists neck 1..6.
TABLE_B_COLUMNS = {
    (1, 1): [1, 2, 3, 5, 7, 8], (1, 2): [3, 3, 3, 5, 7, 8],
    (2, 1): [2, 2, 3, 5, 7, 8], (2, 2): [3, 3, 4, 6, 7, 8],
    (3, 1): [3, 4, 4, 6, 7, 8], (3, 2): [4, 5, 5, 7, 8, 8],
    (4, 1): [5, 5, 5, 7, 8, 8], (4, 2): [5, 5, 6, 7, 8, 9],
    (5, 1): [6, 6, 6, 7, 8, 9], (5, 2): [6, 7, 7, 7, 8, 9],
    (6, 1): [7, 7, 7, 8, 8, 9], (6, 2): [7, 7, 7, 8, 8, 9],
}

# Table C, one column per score D 1..7+; each column lists score C 1..8+.
TABLE_C_COLUMNS = {
    1: [1, 2, 3, 3, 4, 4, 5, 5],
    2: [2, 2, 3, 3, 4, 4, 5, 5],
    3: [3, 3, 3, 3, 4, 5, 6, 6],
    4: [3, 4, 4, 4, 5, 6, 6, 7],
    5: [4, 4, 4, 5, 6, 6, 7, 7],
    6: [5, 5, 5, 6, 7, 7, 7, 7],
    7: [5, 5, 6, 6, 7, 7, 7, 7],
}


def frames(F, **kw):
    """A RulaInput of F neutral-ish frames (every part at its lowest but the lower arm), overridden by kw."""
    base = dict(
        upper_arm_flexion_deg=np.zeros((2, F)),
        lower_arm_flexion_deg=np.full((2, F), 80.0),
        wrist_flexion_deg=np.zeros((2, F)),
        neck_flexion_deg=np.zeros(F),
        trunk_flexion_deg=np.zeros(F),
    )
    base.update(kw)
    return RulaInput(**base)


# --------------------------------------------------------------------------------- the tables

def test_table_a_every_cell():
    rows = list(itertools.product(range(1, 7), range(1, 4)))
    n = 0
    for (w, t), column in TABLE_A_COLUMNS.items():
        assert len(column) == 18
        for (ua, la), expected in zip(rows, column, strict=True):
            assert int(table_a(ua, la, w, t)) == expected, (ua, la, w, t)
            n += 1
    assert n == 6 * 3 * 4 * 2


def test_table_a_the_ergoplus_upv_cell():
    # The cell where the Cornell worksheet (2) and the ErgoPlus/UPV worksheets (3) disagree.
    assert int(table_a(2, 2, 2, 1)) == 3


def test_table_b_every_cell():
    n = 0
    for (t, legs), column in TABLE_B_COLUMNS.items():
        for neck, expected in zip(range(1, 7), column, strict=True):
            assert int(table_b(neck, t, legs)) == expected, (neck, t, legs)
            n += 1
    assert n == 6 * 6 * 2


def test_table_c_every_cell():
    n = 0
    for d, column in TABLE_C_COLUMNS.items():
        for c, expected in zip(range(1, 9), column, strict=True):
            assert int(table_c(c, d)) == expected, (c, d)
            n += 1
    assert n == 8 * 7


@pytest.mark.parametrize("table", [rula.TABLE_A, rula.TABLE_B, rula.TABLE_C], ids=["A", "B", "C"])
def test_tables_never_decrease_along_any_axis(table):
    for axis in range(table.ndim):
        assert (np.diff(table, axis=axis) >= 0).all(), axis


def test_tables_are_read_only():
    with pytest.raises(ValueError):
        rula.TABLE_A[0, 0, 0, 0] = 5


def test_table_lookups_vectorise_and_broadcast():
    ua = np.arange(1, 7)[:, None, None, None]
    la = np.arange(1, 4)[None, :, None, None]
    w = np.arange(1, 5)[None, None, :, None]
    t = np.arange(1, 3)[None, None, None, :]
    got = table_a(ua, la, w, t)
    assert got.shape == (6, 3, 4, 2) and got.dtype == np.int64
    np.testing.assert_array_equal(got, rula.TABLE_A)
    np.testing.assert_array_equal(table_b(np.arange(1, 7), 2, [[1], [2]]),
                                  [[2, 2, 3, 5, 7, 8], [3, 3, 4, 6, 7, 8]])


def test_table_c_clamps_c_and_d_above_the_table():
    for d in range(1, 8):
        for c in range(8, 20):
            assert int(table_c(c, d)) == int(table_c(8, d))
    for c in range(1, 9):
        for d in range(7, 20):
            assert int(table_c(c, d)) == int(table_c(c, 7))
    assert int(table_c(13, 13)) == 7


@pytest.mark.parametrize("call", [
    lambda: table_a(0, 1, 1, 1), lambda: table_a(7, 1, 1, 1), lambda: table_a(1, 4, 1, 1),
    lambda: table_a(1, 1, 5, 1), lambda: table_a(1, 1, 1, 3), lambda: table_a(1, 1, 1, 0),
    lambda: table_b(7, 1, 1), lambda: table_b(1, 7, 1), lambda: table_b(1, 1, 3),
    lambda: table_b(0, 1, 1), lambda: table_c(0, 1), lambda: table_c(1, 0),
    lambda: table_a(2.0, 1, 1, 1), lambda: table_a(True, 1, 1, 1), lambda: table_b("1", 1, 1),
    lambda: table_a([1, 2], [1, 2, 3], 1, 1), lambda: action_level(8), lambda: action_level(0),
])
def test_tables_reject_bad_scores(call):
    with pytest.raises(InputError):
        call()


def test_table_error_names_field_and_value():
    with pytest.raises(InputError, match=r"lower_arm=4.*1\.\.3"):
        table_a(1, [1, 4], 1, 1)


def test_action_levels():
    np.testing.assert_array_equal(action_level(np.arange(1, 8)), [1, 1, 2, 2, 3, 3, 4])
    assert set(rula.ACTION_LEVEL_TEXT) == {1, 2, 3, 4}


# ------------------------------------------------------------------ published worked examples

def test_upv_worked_example_cardboard_factory():
    """UPV / Ergonautas-style "EJERCICIO resuelto Metodo RULA", https://studylib.es/doc/9445509/rula.

    In a cardboard factory the worker grips a piece with the right arm: shoulder flexed about 45 deg
    without separating it from the body, elbow semi-extended (flexion below 60 deg), wrist neutral,
    forearm twisted in mid-range; neck and trunk neutral; legs straight with room to move. One piece
    of 250 g every 10 s (6 a minute). Published: arm 2, forearm 2, wrist 1, twist 1 -> Table A 3;
    neck 1, trunk 1, legs 1 -> Table B 1; C = 3 + 0 + 1 = 4; D = 1 + 0 + 1 = 2; grand 3; action
    level 2 ("can be improved, no intervention needed in the short term").
    """
    muscle = int(muscle_use_score(hold_s=2.0, repetitions_per_min=6.0))
    assert muscle == 1 and int(force_score(0.25, "repeated")) == 0
    inp = RulaInput(
        upper_arm_flexion_deg=[[45.0], [0.0]],       # right 45 deg; left arm hanging, unloaded
        lower_arm_flexion_deg=[[40.0], [0.0]],
        wrist_flexion_deg=[[0.0], [0.0]],
        neck_flexion_deg=[0.0],
        trunk_flexion_deg=[0.0],
        arm_muscle_use=[[muscle], [0]],
        arm_load_kg=[[0.25], [0.0]],
        arm_load_mode="repeated",
        body_muscle_use=[muscle],
        body_load_kg=[0.25],
        body_load_mode="repeated",
    )
    r = score(inp)
    right = r.for_side("right")
    assert (int(right["upper_arm"][0]), int(right["lower_arm"][0]),
            int(right["wrist"][0]), int(right["wrist_twist"][0])) == (2, 2, 1, 1)
    assert int(right["table_a"][0]) == 3
    assert (int(r.neck[0]), int(r.trunk[0]), int(r.legs[0]), int(r.table_b[0])) == (1, 1, 1, 1)
    assert int(right["score_c"][0]) == 4 and int(r.score_d[0]) == 2
    assert int(r.grand[0]) == 3 and int(r.action_level[0]) == 2
    assert r.arm_side[0] == "right"


def test_upv_tables_worked_example_grand_seven():
    """The worked sheet in "Metodo RULA", https://es.scribd.com/document/525897941/Metodo-Rula
    (UPV / Ergonautas tables): arm 4, forearm 3, wrist 3, twist 1 -> A 5; C 6 (A + activity + load);
    neck 3, trunk 4, legs 2 -> B 6; D 7; final score 7.

    The sheet gives part scores, not angles, and only the sums C - A = D - B = 1; the angles below
    are chosen inside each published band, and the +1 is a static posture with a light load.
    """
    inp = RulaInput(
        upper_arm_flexion_deg=[[100.0], [0.0]],       # > 90 deg -> 4
        lower_arm_flexion_deg=[[30.0], [80.0]],       # < 60 deg -> 2, +1 across the midline -> 3
        wrist_flexion_deg=[[25.0], [0.0]],            # > 15 deg -> 3
        neck_flexion_deg=[25.0],                      # > 20 deg -> 3
        trunk_flexion_deg=[70.0],                     # > 60 deg -> 4
        arm_across_midline=[[True], [False]],
        legs_supported=[False],                       # -> 2
        arm_muscle_use=[[True], [False]],
        arm_load_kg=[[1.0], [0.0]], arm_load_mode="static",
        body_muscle_use=[True], body_load_kg=[1.0], body_load_mode="static",
    )
    r = score(inp)
    assert (int(r.upper_arm[0, 0]), int(r.lower_arm[0, 0]), int(r.wrist[0, 0]),
            int(r.wrist_twist[0, 0])) == (4, 3, 3, 1)
    assert int(r.table_a[0, 0]) == 5 and int(r.score_c[0, 0]) == 6
    assert (int(r.neck[0]), int(r.trunk[0]), int(r.legs[0])) == (3, 4, 2)
    assert int(r.table_b[0]) == 6 and int(r.score_d[0]) == 7
    assert int(r.grand[0]) == 7 and int(r.action_level[0]) == 4
    w = worst_frame(r)
    assert (w.frame, w.side, w.grand, w.action_level) == (0, "right", 7, 4)


# --------------------------------------------------------------------------- band boundaries

@pytest.mark.parametrize("angle, expected", [
    (0.0, 1), (20.0, 1), (20.01, 2), (-20.0, 1), (-20.01, 2), (-60.0, 2),
    (45.0, 2), (45.01, 3), (90.0, 3), (90.01, 4), (170.0, 4),
])
def test_upper_arm_bands(angle, expected):
    assert int(upper_arm_score(angle)) == expected


@pytest.mark.parametrize("angle, expected", [
    (59.99, 2), (60.0, 1), (80.0, 1), (100.0, 1), (100.01, 2), (0.0, 2), (150.0, 2), (-5.0, 2),
])
def test_lower_arm_bands(angle, expected):
    assert int(lower_arm_score(angle)) == expected


@pytest.mark.parametrize("angle, expected", [
    (0.0, 1), (1e-9, 1), (-1e-9, 1), (0.01, 2), (-0.01, 2), (15.0, 2), (-15.0, 2),
    (15.01, 3), (-15.01, 3), (60.0, 3),
])
def test_wrist_bands(angle, expected):
    assert int(wrist_score(angle)) == expected


@pytest.mark.parametrize("angle, expected", [
    (0.0, 1), (-1e-9, 1), (10.0, 1), (10.01, 2), (20.0, 2), (20.01, 3), (50.0, 3),
    (-0.01, 4), (-30.0, 4),
])
def test_neck_bands(angle, expected):
    assert int(neck_score(angle)) == expected


@pytest.mark.parametrize("angle, expected", [
    (0.0, 1), (1e-9, 1), (0.01, 2), (20.0, 2), (20.01, 3), (60.0, 3), (60.01, 4), (95.0, 4),
    (-10.0, 2), (-25.0, 3),
])
def test_trunk_bands(angle, expected):
    assert int(trunk_score(angle)) == expected


def test_wrist_twist_and_legs():
    np.testing.assert_array_equal(wrist_twist_score([False, True]), [1, 2])
    np.testing.assert_array_equal(legs_score([True, False]), [1, 2])


# ------------------------------------------------------------------------------- adjustments

def test_upper_arm_adjustments():
    assert int(upper_arm_score(30.0, shoulder_raised=True)) == 3
    assert int(upper_arm_score(30.0, abducted=True)) == 3
    assert int(upper_arm_score(30.0, supported=True)) == 1
    assert int(upper_arm_score(100.0, shoulder_raised=True, abducted=True)) == 6
    assert int(upper_arm_score(100.0, True, True, True)) == 5
    # a supported arm in the neutral band cannot go below Table A's first row
    assert int(upper_arm_score(0.0, supported=True)) == 1


def test_lower_arm_adjustment_is_plus_one_once():
    assert int(lower_arm_score(80.0, across_midline=True)) == 2
    assert int(lower_arm_score(80.0, out_to_side=True)) == 2
    assert int(lower_arm_score(30.0, across_midline=True, out_to_side=True)) == 3


def test_wrist_neck_trunk_adjustments():
    assert int(wrist_score(20.0, deviated=True)) == 4
    assert int(wrist_score(0.0, deviated=True)) == 2
    assert int(neck_score(25.0, twisted=True, side_bent=True)) == 5
    assert int(neck_score(-5.0, twisted=True, side_bent=True)) == 6
    assert int(neck_score(5.0, side_bent=True)) == 2
    assert int(trunk_score(70.0, twisted=True, side_bent=True)) == 6
    assert int(trunk_score(10.0, twisted=True)) == 3


def test_trunk_well_supported_seated_scores_one_whatever_the_angle():
    assert int(trunk_score(15.0, supported_seated=True)) == 1
    assert int(trunk_score(30.0, supported_seated=True, twisted=True)) == 2
    assert int(trunk_score(15.0, supported_seated=False)) == 2


def test_part_scores_broadcast():
    got = upper_arm_score(np.array([[10.0, 50.0], [100.0, -30.0]]), shoulder_raised=[True, False])
    np.testing.assert_array_equal(got, [[2, 3], [5, 2]])


# ------------------------------------------------------------------------ muscle use and force

@pytest.mark.parametrize("load, mode, expected", [
    (0.0, "intermittent", 0), (1.99, "intermittent", 0), (2.0, "intermittent", 1),
    (10.0, "intermittent", 1), (10.01, "intermittent", 2), (25.0, "intermittent", 2),
    (1.99, "static", 0), (2.0, "static", 2), (10.0, "static", 2), (10.01, "static", 3),
    (1.99, "repeated", 0), (2.0, "repeated", 2), (10.0, "repeated", 2), (10.01, "repeated", 3),
    (0.5, "shock", 3), (5.0, "shock", 3), (20.0, "shock", 3), (0.0, "shock", 0),
])
def test_force_score(load, mode, expected):
    assert int(force_score(load, mode)) == expected


def test_force_score_vectorises_over_loads_and_modes():
    got = force_score([[1.0, 5.0, 12.0]], [["intermittent"], ["static"]])
    np.testing.assert_array_equal(got, [[0, 1, 2], [0, 2, 3]])


@pytest.mark.parametrize("hold, reps, expected", [
    (60.0, 0.0, 0), (60.01, 0.0, 1), (0.0, 4.0, 0), (0.0, 4.01, 1), (120.0, 10.0, 1), (0.0, 0.0, 0),
])
def test_muscle_use_score(hold, reps, expected):
    assert int(muscle_use_score(hold, reps)) == expected


def test_score_c_and_d_add_muscle_use_and_force():
    inp = frames(1, arm_muscle_use=True, arm_load_kg=[[12.0], [0.0]], arm_load_mode="static",
                 body_muscle_use=False, body_load_kg=5.0, body_load_mode="intermittent")
    r = score(inp)
    np.testing.assert_array_equal(r.arm_force[:, 0], [3, 0])
    np.testing.assert_array_equal(r.score_c[:, 0], r.table_a[:, 0] + [1 + 3, 1 + 0])
    assert int(r.score_d[0]) == int(r.table_b[0]) + 0 + 1


def test_body_load_defaults_to_the_arms():
    inp = frames(2, arm_muscle_use=[[True, False], [False, False]],
                 arm_load_kg=[[3.0, 1.0], [4.0, 1.5]],
                 arm_load_mode=[["intermittent", "intermittent"], ["static", "shock"]])
    np.testing.assert_array_equal(inp.body_muscle_use, [True, False])
    np.testing.assert_allclose(inp.body_load_kg, [7.0, 2.5])
    np.testing.assert_array_equal(inp.body_load_mode, ["static", "shock"])
    np.testing.assert_array_equal(score(inp).body_force, [2, 3])


def test_c_and_d_clamp_through_score():
    # Upper arm 6, lower arm 3, wrist 4, twist 2 -> A 9, + 1 + 3 = 13; neck 6, trunk 6 -> B 9 -> D 13.
    inp = frames(
        1, upper_arm_flexion_deg=np.full((2, 1), 120.0), shoulder_raised=True, upper_arm_abducted=True,
        lower_arm_flexion_deg=np.full((2, 1), 20.0), arm_out_to_side=True,
        wrist_flexion_deg=np.full((2, 1), 40.0), wrist_deviated=True, wrist_twist_near_end=True,
        neck_flexion_deg=[-10.0], neck_twisted=True, neck_side_bent=True,
        trunk_flexion_deg=[80.0], trunk_twisted=True, trunk_side_bent=True, legs_supported=False,
        arm_muscle_use=True, arm_load_kg=15.0, arm_load_mode="repeated")
    r = score(inp)
    assert (r.score_c == 13).all() and int(r.score_d[0]) == 9 + 1 + 3
    assert int(r.grand[0]) == 7 and int(r.action_level[0]) == 4


# ------------------------------------------------------------------------------ arm selection

def test_the_worse_arm_wins_and_ties_go_right():
    # frame 0: left arm raised above the head; frame 1: right arm; frame 2: both the same
    ua = np.array([[0.0, 100.0, 30.0], [100.0, 0.0, 30.0]])
    r = score(frames(3, upper_arm_flexion_deg=ua))
    np.testing.assert_array_equal(r.arm, [1, 0, 0])
    np.testing.assert_array_equal(r.arm_side, ["left", "right", "right"])
    np.testing.assert_array_equal(r.grand, r.grand_by_side.max(axis=0))
    assert r.grand_by_side[1, 0] > r.grand_by_side[0, 0]
    assert r.grand_by_side[0, 2] == r.grand_by_side[1, 2]


def test_load_in_one_hand_makes_that_arm_worse():
    r = score(frames(1, arm_load_kg=[[0.0], [12.0]], arm_load_mode="static"))
    assert r.arm_side[0] == "left"
    np.testing.assert_array_equal(r.for_side("left")["grand"], r.grand)


# ---------------------------------------------------------------------------- vectorisation

def _random_input(rng, F):
    def b2(p=0.3):
        return rng.random((2, F)) < p

    def b1(p=0.3):
        return rng.random(F) < p

    return RulaInput(
        upper_arm_flexion_deg=rng.uniform(-60, 180, (2, F)),
        lower_arm_flexion_deg=rng.uniform(0, 150, (2, F)),
        wrist_flexion_deg=rng.uniform(-40, 40, (2, F)) * (rng.random((2, F)) < 0.8),
        neck_flexion_deg=rng.uniform(-20, 50, F),
        trunk_flexion_deg=rng.uniform(-10, 90, F) * (rng.random(F) < 0.8),
        shoulder_raised=b2(), upper_arm_abducted=b2(), arm_supported=b2(),
        arm_across_midline=b2(), arm_out_to_side=b2(), wrist_deviated=b2(),
        wrist_twist_near_end=b2(), neck_twisted=b1(), neck_side_bent=b1(), trunk_twisted=b1(),
        trunk_side_bent=b1(), trunk_supported_seated=b1(0.2), legs_supported=b1(0.7),
        arm_muscle_use=b2(0.5), arm_load_kg=rng.uniform(0, 15, (2, F)),
        arm_load_mode=rng.choice(rula.LOAD_MODES, (2, F)),
    )


def _result_fields():
    return list(rula.RulaResult.__dataclass_fields__)


def _frame(inp, f):
    names = [n for n in RulaInput.__dataclass_fields__]
    kw = {}
    for n in names:
        v = getattr(inp, n)
        kw[n] = v[:, f:f + 1] if v.ndim == 2 else v[f:f + 1]
    return RulaInput(**kw)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 12))
def test_a_batch_equals_frame_by_frame(seed, F):
    inp = _random_input(np.random.default_rng(seed), F)
    batch = score(inp)
    for f in range(F):
        one = score(_frame(inp, f))
        for name in _result_fields():
            b, o = getattr(batch, name), getattr(one, name)
            np.testing.assert_array_equal(b[..., f:f + 1], o, err_msg=f"{name} at frame {f}")


def test_result_types_and_shapes_never_change():
    for F in (1, 7):
        r = score(frames(F))
        for name in _result_fields():
            a = getattr(r, name)
            assert a.dtype == np.int64, name
            assert a.shape in ((F,), (2, F)), name
            assert not a.flags.writeable, name
        assert r.n_frames == F


def test_input_arrays_are_read_only_copies():
    ua = np.zeros((2, 3))
    inp = frames(3, upper_arm_flexion_deg=ua)
    ua[0, 0] = 100.0
    assert inp.upper_arm_flexion_deg[0, 0] == 0.0
    with pytest.raises(ValueError):
        inp.upper_arm_flexion_deg[0, 0] = 1.0
    assert inp.shoulder_raised.shape == (2, 3) and inp.legs_supported.shape == (3,)


# ------------------------------------------------------------------------------ worst frame

def test_worst_frame_finds_the_first_highest_frame_and_its_driver():
    trunk = np.array([0.0, 70.0, 70.0, 5.0])                        # frames 1 and 2 tie
    r = score(frames(4, trunk_flexion_deg=trunk, trunk_twisted=[False, True, True, False]))
    w = worst_frame(r)
    assert w.frame == 1 and w.grand == int(r.grand.max())
    assert w.driver == "trunk" and w.driver_score == 5 and w.driver_max == 6
    assert w.reduction > 0 and w.parts["trunk"] == 5
    assert w.load_reduction == 0


def test_worst_frame_driver_is_the_part_whose_neutral_score_lowers_the_grand_most():
    # Upper arm 4 (above the head) and a wrist bent 20 deg: the upper arm is the bigger lever.
    r = score(frames(1, upper_arm_flexion_deg=[[100.0], [0.0]], wrist_flexion_deg=[[20.0], [0.0]]))
    w = worst_frame(r)
    assert w.side == "right" and w.driver == "upper_arm"
    p = dict(w.parts)
    for part in rula.PARTS:
        q = {**p, part: 1}
        a = table_a(q["upper_arm"], q["lower_arm"], q["wrist"], q["wrist_twist"])
        b = table_b(q["neck"], q["trunk"], q["legs"])
        assert w.grand - int(table_c(a, b)) <= w.reduction


def test_worst_frame_reports_when_the_load_drives_the_score():
    r = score(frames(2, arm_muscle_use=True, arm_load_kg=[[15.0, 0.0], [0.0, 0.0]], arm_load_mode="static"))
    w = worst_frame(r)
    assert w.frame == 0 and w.side == "right"
    assert w.load_reduction > w.reduction


def test_worst_frame_of_one_side():
    r = score(frames(2, upper_arm_flexion_deg=[[0.0, 30.0], [100.0, 0.0]]))
    assert worst_frame(r).side == "left"
    w = worst_frame(r, side="right")
    assert w.side == "right" and w.frame == 1 and w.grand == int(r.grand_by_side[0].max())


def test_sides_follow_the_body_side_enum():
    assert rula.SIDES == tuple(side.value for side in Side) == ("right", "left")
    assert [rula.side_index(side) for side in Side] == [rula.side_index(side.value) for side in Side] == [0, 1]
    r = score(frames(2, upper_arm_flexion_deg=[[0.0, 30.0], [100.0, 0.0]]))
    assert worst_frame(r, side=Side.RIGHT) == worst_frame(r, side="right")
    np.testing.assert_array_equal(r.for_side(Side.LEFT)["grand"], r.for_side("left")["grand"])


def test_the_worksheet_is_importable_from_ergo_rula():
    for name in rula_worksheet.__all__:
        assert getattr(rula, name) is getattr(rula_worksheet, name) and name in rula.__all__


# ------------------------------------------------------------------------------- bad input

@pytest.mark.parametrize("kw, field", [
    (dict(upper_arm_flexion_deg=np.array([[np.nan], [0.0]])), "upper_arm_flexion_deg"),
    (dict(neck_flexion_deg=[np.inf]), "neck_flexion_deg"),
    (dict(trunk_flexion_deg=[0.0, 0.0]), "trunk_flexion_deg"),
    (dict(upper_arm_flexion_deg=np.zeros(1)), "upper_arm_flexion_deg"),
    (dict(upper_arm_flexion_deg=np.zeros((2, 0)), lower_arm_flexion_deg=np.zeros((2, 0)),
          wrist_flexion_deg=np.zeros((2, 0)), neck_flexion_deg=np.zeros(0),
          trunk_flexion_deg=np.zeros(0)), "upper_arm_flexion_deg"),
    (dict(arm_load_kg=-1.0), "arm_load_kg"),
    (dict(body_load_kg=[-0.5]), "body_load_kg"),
    (dict(arm_load_mode="lifting"), "arm_load_mode"),
    (dict(arm_load_mode=[["static"], ["sometimes"]]), "arm_load_mode"),
    (dict(body_load_mode=3), "body_load_mode"),
    (dict(shoulder_raised=0.5), "shoulder_raised"),
    (dict(legs_supported=[True, False]), "legs_supported"),
])
def test_rula_input_rejects_bad_input(kw, field):
    with pytest.raises(InputError, match=field):
        frames(1, **kw)


@pytest.mark.parametrize("call", [
    lambda: upper_arm_score(np.nan), lambda: wrist_score([0.0, np.nan]),
    lambda: neck_score(np.inf), lambda: trunk_score(np.nan), lambda: lower_arm_score(np.nan),
    lambda: force_score(-0.1, "static"), lambda: force_score(np.nan, "static"),
    lambda: force_score(1.0, "heavy"), lambda: force_score([1.0, 2.0], ["static", "jolt"]),
    lambda: muscle_use_score(-1.0, 0.0), lambda: upper_arm_score([1.0, 2.0], [True, False, True]),
    lambda: score("not an input"), lambda: worst_frame("not a result"),
    lambda: rula.side_index("middle"),
])
def test_functions_reject_bad_input(call):
    with pytest.raises(InputError):
        call()


def test_unknown_side_is_an_input_error():
    r = score(frames(1))
    with pytest.raises(InputError, match="side='centre'"):
        r.for_side("centre")
    with pytest.raises(InputError, match="side"):
        worst_frame(r, side="both")


def test_error_messages_name_field_value_and_allowed():
    with pytest.raises(InputError, match=r"load_mode='heavy'.*'intermittent', 'static', 'repeated', 'shock'"):
        force_score(1.0, "heavy")
    with pytest.raises(InputError, match=r"arm_load_kg=-2\.0.*>= 0"):
        frames(1, arm_load_kg=[[1.0], [-2.0]])


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 40))
def test_score_equals_the_public_worksheet_functions(seed, F):
    """``score`` reads the worksheet's unchecked cores (RulaInput has checked every field); the
    public, checked functions composed on the same input give the same scores, band edges
    included (angles drawn on the bands' limits and a hair either side)."""
    rng = np.random.default_rng(seed)
    inp = _random_input(rng, F)
    edges = np.array([-20, 0, 10, 15, 20, 45, 60, 90, 100], float)
    def edge(shape):
        return rng.choice(edges, shape) + rng.choice([-1e-6, -1e-7, 0.0, 1e-7, 1e-6], shape)
    kw = {n: getattr(inp, n) for n in RulaInput.__dataclass_fields__}
    for n in ("upper_arm_flexion_deg", "lower_arm_flexion_deg", "wrist_flexion_deg"):
        kw[n] = np.where(rng.random((2, F)) < 0.5, edge((2, F)), kw[n])
    for n in ("neck_flexion_deg", "trunk_flexion_deg"):
        kw[n] = np.where(rng.random(F) < 0.5, edge(F), kw[n])
    kw["arm_load_kg"] = np.where(rng.random((2, F)) < 0.5, rng.choice([0.0, 2.0, 10.0, 10.01], (2, F)),
                                 kw["arm_load_kg"])
    kw.update(body_muscle_use=None, body_load_kg=None, body_load_mode=None)
    inp = RulaInput(**kw)
    got = score(inp)
    ws = rula_worksheet
    ua = ws.upper_arm_score(inp.upper_arm_flexion_deg, inp.shoulder_raised, inp.upper_arm_abducted,
                            inp.arm_supported)
    la = ws.lower_arm_score(inp.lower_arm_flexion_deg, inp.arm_across_midline, inp.arm_out_to_side)
    wr = ws.wrist_score(inp.wrist_flexion_deg, inp.wrist_deviated)
    wt = ws.wrist_twist_score(inp.wrist_twist_near_end)
    sc = ws.table_a(ua, la, wr, wt) + inp.arm_muscle_use + ws.force_score(inp.arm_load_kg, inp.arm_load_mode)
    nk = ws.neck_score(inp.neck_flexion_deg, inp.neck_twisted, inp.neck_side_bent)
    tr = ws.trunk_score(inp.trunk_flexion_deg, inp.trunk_twisted, inp.trunk_side_bent, inp.trunk_supported_seated)
    sd = ws.table_b(nk, tr, ws.legs_score(inp.legs_supported)) + inp.body_muscle_use \
        + ws.force_score(inp.body_load_kg, inp.body_load_mode)
    by_side = ws.table_c(sc, sd[None, :])
    for name, want in (("upper_arm", ua), ("lower_arm", la), ("wrist", wr), ("wrist_twist", wt), ("score_c", sc),
                       ("neck", nk), ("trunk", tr), ("score_d", sd), ("grand_by_side", by_side),
                       ("grand", by_side.max(axis=0)), ("action_level", ws.action_level(by_side.max(axis=0)))):
        np.testing.assert_array_equal(getattr(got, name), want, err_msg=name)


def test_force_of_one_mode_broadcast_is_the_force_mode_by_mode():
    # RulaInput.unchecked broadcasts one load mode over every frame: force_core compares it once.
    force = rula_worksheet.force_core
    load = np.random.default_rng(0).choice([0.0, 1.0, 2.0, 5.0, 10.0, 10.5, 20.0], (2, 50))
    by_mode = {}
    for mode in ("static", "repeated", "shock", "intermittent"):
        once = force(load, np.broadcast_to(np.asarray(mode), (2, 50)))
        by_mode[mode] = force(load, np.full((2, 50), mode))
        assert once.dtype == by_mode[mode].dtype == np.int64 and np.array_equal(once, by_mode[mode])
    shock = np.arange(50) % 2 == 0
    mixed = force(load, np.where(shock, "shock", "static")[None].repeat(2, axis=0))
    assert np.array_equal(mixed, np.where(shock, by_mode["shock"], by_mode["static"]))
    assert len(np.unique(mixed)) >= 3
