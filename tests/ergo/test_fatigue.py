"""Ma et al. (2009) fatigue: closed form vs ODE, MET, recovery, literature curves, task fatigue, bad input."""

import ast
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ergo import fatigue as fm
from ergo import statics
from ergo.evaluate import EvaluationSettings
from ergo.fatigue import (
    FIT_POINTS,
    FIT_RANGE,
    FREY_LAW_AVIN_POWER,
    K_FIT_PER_MIN,
    InputError,
    Method,
    Recovery,
    fatigue_from_torques,
    fatigue_over_trajectory,
    fit_k,
    max_endurance_time,
    planar_fatigue_over_trajectory,
    power_model_et_min,
    residual_capacity,
    rohmert_met_min,
)
from ergo.statics import STATIC_JOINTS, JointStrength, planar_joint_torques
from kinematics.model import JOINT_NAMES, Anthropometry, mannequin, planar_robot

M50 = Anthropometry(1.755, 84.6, "male")      # ANSUR II median man (Gordon et al. 2014)


@pytest.fixture(scope="module")
def man():
    return mannequin(M50, label="M50")


def q_of(**deg):
    q = np.zeros(28)
    for name, d in deg.items():
        q[JOINT_NAMES.index(name)] = math.radians(d)
    return q


def rel_close(a, b, rtol):
    a, b = np.asarray(a), np.asarray(b)
    assert np.all(np.abs(a - b) <= rtol * np.abs(b)), np.max(np.abs(a - b) / np.abs(b))


# --------------------------------------------------------------------------- closed form vs ODE
LOADS = {
    "constant": lambda t: np.full_like(t, 0.4),
    "step": lambda t: np.where(t < 1.0, 0.2, np.where(t < 2.0, 0.7, 0.0)),
    "sinusoid": lambda t: 0.35 + 0.3 * np.sin(2 * np.pi * t / 1.3),
}


@pytest.mark.parametrize("kind", LOADS)
@pytest.mark.parametrize("R,recovery", [(0.0, "rest"), (0.3, "rest"), (0.3, "always")])
def test_closed_form_matches_ode(kind, R, recovery):
    t = np.linspace(0.0, 3.0, 61)
    load = LOADS[kind](t)
    closed = residual_capacity(load, times=t, k=0.9, R=R, recovery=recovery)
    ode = residual_capacity(load, times=t, k=0.9, R=R, recovery=recovery, method="ode")
    rel_close(closed, ode, 1e-6)
    assert closed[0] == 1.0


def test_closed_form_matches_ode_for_several_muscles_and_mvc():
    rng = np.random.default_rng(1)
    load = rng.uniform(0.0, 80.0, size=(40, 3))        # newtons
    load[10:15] = 0.0                                   # a rest
    k, R = np.array([0.5, 1.0, 2.0]), np.array([0.0, 0.2, 0.8])
    closed = residual_capacity(load, dt=0.05, k=k, mvc=200.0, R=R)
    ode = residual_capacity(load, dt=0.05, k=k, mvc=200.0, R=R, method="ode")
    assert closed.shape == (40, 3)
    rel_close(closed, ode, 1e-6)


def test_fine_sampling_converges_to_continuous_solution():
    # Without recovery x(t) = exp(-k * integral f): for f = a + b sin(w t) the integral is closed form.
    a, b, w, k = 0.35, 0.3, 2 * np.pi / 1.3, 0.9
    t = np.linspace(0.0, 3.0, 30001)
    x = residual_capacity(a + b * np.sin(w * t), times=t, k=k)
    exact = np.exp(-k * (a * t + b * (1 - np.cos(w * t)) / w))
    rel_close(x, exact, 1e-4)


# --------------------------------------------------------------------------- MET
@pytest.mark.parametrize("f", [0.1, 0.3, 0.5, 0.8])
def test_met_from_simulation_equals_formula(f):
    k = 1.2
    met = float(max_endurance_time(f, k))
    # Simulate past the MET on a fine grid and find when capacity falls to the demand.
    t = np.linspace(0.0, 1.5 * met, 20001)
    x = residual_capacity(np.full_like(t, f), times=t, k=k)
    i = int(np.argmax(x <= f))
    t_cross = t[i - 1] + (x[i - 1] - f) / (x[i - 1] - x[i]) * (t[i] - t[i - 1])
    assert t_cross == pytest.approx(met, rel=1e-6)
    # And by the ODE reference at the formula's MET.
    x_ode = residual_capacity(np.array([f, f]), times=[0.0, met], k=k, method="ode")
    assert x_ode[-1] == pytest.approx(f, rel=1e-8)


def test_met_formula_properties():
    f = np.array([0.1, 0.5, 1.0])
    met = max_endurance_time(f, 2.0)
    assert met.shape == (3,)
    assert met[-1] == 0.0                                 # 100% MVC: no endurance
    assert np.all(np.diff(met) < 0)
    assert max_endurance_time(0.5, 1.0) == pytest.approx(2 * math.log(2))
    assert max_endurance_time(0.5, np.array([1.0, 2.0])).tolist() == pytest.approx(
        [2 * math.log(2), math.log(2)])


# --------------------------------------------------------------------------- recovery
def test_recovery_returns_toward_mvc_at_rate_R():
    R, k = 0.25, 1.0
    t = np.linspace(0.0, 6.0, 121)
    load = np.where(t < 2.0, 0.6, 0.0)
    for method in ("closed", "ode"):
        x = residual_capacity(load, times=t, k=k, R=R, method=method)
        i0 = int(np.searchsorted(t, 2.0))
        x_rest = x[i0]
        assert x_rest == pytest.approx(math.exp(-k * 0.6 * 2.0), rel=1e-8)   # no recovery while loaded
        expected = 1.0 - (1.0 - x_rest) * np.exp(-R * (t[i0:] - 2.0))
        rel_close(x[i0:], expected, 1e-8)
        assert np.all(np.diff(x[i0:]) > 0) and x[-1] < 1.0


def test_recovery_always_has_a_steady_state():
    k, R, f = 1.0, 0.5, 0.5
    x = residual_capacity(np.full(200, f), dt=0.5, k=k, R=R, recovery="always")
    assert x[-1] == pytest.approx(R / (k * f + R), rel=1e-9)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.0, 1.5), min_size=2, max_size=30), st.floats(0.05, 3.0),
       st.floats(0.0, 1.0))
def test_capacity_bounds_and_monotonicity(loads, k, R):
    load = np.array(loads)
    x0 = residual_capacity(load, 0.1, k)
    assert np.all(np.diff(x0) <= 1e-15) and np.all(x0 > 0) and np.all(x0 <= 1)
    x_rec = residual_capacity(load, dt=0.1, k=k, R=R)
    assert np.all(x_rec >= x0 - 1e-12) and np.all(x_rec <= 1 + 1e-12)
    heavier = residual_capacity(load + 0.1, dt=0.1, k=k)
    assert np.all(heavier <= x0 + 1e-15)
    faster = residual_capacity(load, dt=0.1, k=1.5 * k)
    assert np.all(faster <= x0 + 1e-15)


# --------------------------------------------------------------------------- literature
def test_rohmert_polynomial_values():
    assert rohmert_met_min(1.0) == pytest.approx(0.1)
    assert rohmert_met_min(0.5) == pytest.approx(1.1)
    assert rohmert_met_min(0.2) == pytest.approx(-1.5 + 10.5 - 15.0 + 12.5)


def test_frey_law_avin_table_as_transcribed():
    # Frey-Law & Avin 2010, Table 2 power models (seconds): spot-check transcription and units.
    assert FREY_LAW_AVIN_POWER["shoulder"] == (14.86, -1.83)
    assert FREY_LAW_AVIN_POWER["general"] == (21.92, -1.98)
    assert power_model_et_min(0.5, "shoulder") * 60 == pytest.approx(14.86 * 0.5**-1.83)  # 52.8 s
    # The paper's ranking: ankle most fatigue-resistant, then trunk, hand/grip, elbow, knee, shoulder
    # ("Overall, the ankle was most fatigue-resistant, ...") -- at a mid intensity.
    order = sorted(["ankle", "trunk", "grip", "elbow", "knee", "shoulder"],
                   key=lambda r: -float(power_model_et_min(0.4, r)))
    assert order == ["ankle", "trunk", "grip", "elbow", "knee", "shoulder"]


# Tolerance: the one-parameter Ma curve -ln f/f cannot follow every power law exactly; over
# f in [0.2, 0.8] its fitted MET stays within a factor 1.75 of Frey-Law & Avin's mean ET for the
# joints the mannequin uses (general, shoulder, elbow, trunk) and knee/ankle (measured worst:
# shoulder 0.59x at f = 0.8), within Frey-Law & Avin's own 29-47% prediction-interval half width
# (quoted in Frey-Law, Looft & Heitsman 2012) at mid intensities f in [0.3, 0.6]; hand/grip
# (exponent -1.61, the flattest) only within a factor 2 (1.52x at f = 0.3).
@pytest.mark.parametrize("region", list(FREY_LAW_AVIN_POWER))
def test_fitted_k_reproduces_frey_law_avin(region):
    k = K_FIT_PER_MIN[region]
    assert k == pytest.approx(fit_k(region))
    f = np.linspace(0.2, 0.8, 61)
    ratio = max_endurance_time(f, k) / power_model_et_min(f, region)
    factor = 2.0 if region == "grip" else 1.75
    assert np.all(ratio > 1 / factor) and np.all(ratio < factor)
    if region != "grip":
        mid = np.linspace(0.3, 0.6, 31)
        ratio_mid = max_endurance_time(mid, k) / power_model_et_min(mid, region)
        assert np.all(np.abs(ratio_mid - 1) < 0.47)


def test_rohmert_fit_gives_k_near_one_per_minute():
    # Ma et al. 2009 quote k ~ 1 min^-1 (not confirmed from their text); Rohmert's curve agrees.
    k = K_FIT_PER_MIN["rohmert"]
    assert 0.9 < k < 1.25
    f = np.linspace(0.2, 0.8, 61)
    ratio = max_endurance_time(f, k) / rohmert_met_min(f)
    assert np.all(ratio > 1 / 1.6) and np.all(ratio < 1.6)


def test_elbow_fit_agrees_with_measured_fatigue_rates():
    # Ergonomics 61(6):806-817 (2018): k = 0.96 +/- 0.29 min^-1 for isometric elbow flexion.
    assert abs(K_FIT_PER_MIN["elbow"] - 0.96) < 0.29


@pytest.mark.parametrize("region", [*FREY_LAW_AVIN_POWER, "rohmert"])
def test_written_out_k_is_the_fit_of_the_table(region):
    # K_FIT_PER_MIN is written out so that nothing is fitted at import; it must stay the fit of
    # FREY_LAW_AVIN_POWER (or Rohmert's curve) over FIT_RANGE, to the last bits of a double.
    assert set(K_FIT_PER_MIN) == {*FREY_LAW_AVIN_POWER, "rohmert"}
    np.testing.assert_array_max_ulp(K_FIT_PER_MIN[region], fit_k(region, FIT_RANGE, FIT_POINTS), maxulp=2)


def test_fit_k_takes_an_integer_grid_size():
    assert fit_k("elbow", n=FIT_POINTS) == fit_k("elbow")
    for n in (1, True, 2.5, "81"):
        with pytest.raises(InputError, match="n="):
            fit_k("elbow", n=n)


def test_method_and_recovery_accept_their_enum_members():
    load = np.array([0.5, 0.5, 0.0, 0.0])
    by_name = residual_capacity(load, dt=1.0, k=0.5, R=0.1, recovery="always", method="ode")
    by_member = residual_capacity(load, dt=1.0, k=0.5, R=0.1, recovery=Recovery.ALWAYS, method=Method.ODE)
    np.testing.assert_array_equal(by_name, by_member)


def test_statics_names_are_still_importable_from_fatigue():
    for name in ("STATIC_JOINTS", "JointStrength", "joint_strength", "JointTorques", "joint_torques",
                 "planar_joint_torques"):
        assert getattr(fm, name) is getattr(statics, name) and name in fm.__all__


# --------------------------------------------------------------------------- task fatigue
def test_fatigue_over_trajectory_hold(man):
    # A 30 s hold of the arm forward with 2 kg: the shoulder fatigues most, by the closed form.
    path = np.array([q_of(), q_of(right_shoulder_flexion=45), q_of(right_shoulder_flexion=90)])
    r = fatigue_over_trajectory(man, path, dt_per_step=0.5, hold_s=30.0, load_kg=2.0)
    assert r.joints == tuple(STATIC_JOINTS) and r.times.tolist() == [0.0, 0.5, 1.0, 31.0]
    assert r.capacity.shape == (4, 6) and r.load_fraction.shape == (4, 6)
    assert r.most_fatigued == "right_shoulder"
    i = r.joint("right_shoulder")
    k = K_FIT_PER_MIN["shoulder"] / 60
    expected = math.exp(-k * 0.5 * (r.load_fraction[0, i] + r.load_fraction[1, i])
                        - k * 30.0 * r.load_fraction[2, i])
    assert r.final_capacity[i] == pytest.approx(expected, rel=1e-12)
    assert r.fatigue_index == pytest.approx(1 - expected)
    assert not r.exhausted.any()
    ode = fatigue_over_trajectory(man, path, 0.5, 30.0, load_kg=2.0, method="ode")
    rel_close(ode.final_capacity, r.final_capacity, 1e-6)
    # Held long enough, the shoulder passes its MET.
    long = fatigue_over_trajectory(man, path, 0.5, 600.0, load_kg=2.0)
    assert long.exhausted[i] and long.fatigue_index > r.fatigue_index
    with pytest.raises(ValueError):
        r.final_capacity[0] = 0.0


def test_fatigue_index_grows_with_load_and_hold(man):
    path = np.array([q_of(right_shoulder_flexion=90, right_elbow_flexion=30)])
    idx = [fatigue_over_trajectory(man, path, 1.0, h, load_kg=kg).fatigue_index
           for kg, h in ((0.0, 10.0), (1.0, 10.0), (1.0, 40.0), (3.0, 40.0))]
    assert np.all(np.diff(idx) > 0)
    rest = fatigue_over_trajectory(man, path, 1.0, 0.0)
    assert rest.fatigue_index == 0.0 and rest.times.tolist() == [0.0]


def test_fatigue_with_custom_strength_k_and_recovery(man):
    path = np.array([q_of(right_shoulder_flexion=90), q_of()])
    strong = {j: JointStrength(j, 1e4, 1e4, "test") for j in STATIC_JOINTS}
    r = fatigue_over_trajectory(man, path, 10.0, 10.0, strengths=strong, k=0.01)
    assert r.fatigue_index < 1e-3
    rec = fatigue_over_trajectory(man, path, 10.0, 100.0, k=0.05, R=0.01)
    norec = fatigue_over_trajectory(man, path, 10.0, 100.0, k=0.05)
    i = rec.joint("right_shoulder")
    assert rec.final_capacity[i] > norec.final_capacity[i]
    assert norec.final_capacity[i] == pytest.approx(norec.capacity[1, i])   # no recovery: frozen


def test_planar_rrr_torques_and_fatigue():
    robot = planar_robot((0.20, 0.10, 0.20))
    # Links horizontal (along x), gravity -y: joint 1 carries all three links.
    t = planar_joint_torques(robot, np.zeros(3), [1.0, 0.5, 1.0], payload_kg=0.2)
    c = np.array([0.10, 0.25, 0.40])
    m = np.array([1.0, 0.5, 1.0])
    expected = [9.81 * (np.sum(m * c) + 0.2 * 0.5),
                9.81 * (np.sum(m[1:] * (c[1:] - 0.2)) + 0.2 * 0.3),
                9.81 * (m[2] * 0.10 + 0.2 * 0.2)]
    np.testing.assert_allclose(t.magnitude[0], expected, rtol=1e-12)
    assert np.all(t.axial[0] < 0)                        # gravity turns a horizontal arm down (-z)
    up = planar_joint_torques(robot, [math.pi / 2, 0, 0], 1.0)
    np.testing.assert_allclose(up.magnitude[0], 0.0, atol=1e-12)   # arm vertical: no moment
    path = np.array([[0.0, 0.0, 0.0], [0.3, 0.3, 0.3]])
    r = planar_fatigue_over_trajectory(robot, path, 1.0, 20.0, link_mass_kg=1.0, strength_nm=10.0,
                                       k=0.02)
    assert r.joints == ("q1", "q2", "q3") and r.most_fatigued == "q1"
    assert np.all(np.diff(r.final_capacity) > 0)


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("call", [
    lambda: max_endurance_time(0.0, 1.0),
    lambda: max_endurance_time(1.2, 1.0),
    lambda: max_endurance_time(-0.5, 1.0),
    lambda: max_endurance_time(float("nan"), 1.0),
    lambda: max_endurance_time(0.5, 0.0),
    lambda: rohmert_met_min(0.1),
    lambda: power_model_et_min(0.5, "wrist"),
    lambda: residual_capacity([0.1, -0.2], dt=1.0, k=1.0),
    lambda: residual_capacity([0.1, float("nan")], dt=1.0, k=1.0),
    lambda: residual_capacity([0.1, 0.2], dt=0.0, k=1.0),
    lambda: residual_capacity([0.1, 0.2], times=[0.0, 0.0], k=1.0),
    lambda: residual_capacity([0.1, 0.2], dt=1.0, times=[0.0, 1.0], k=1.0),
    lambda: residual_capacity([0.1, 0.2], k=1.0),
    lambda: residual_capacity([0.1, 0.2], dt=1.0),
    lambda: residual_capacity([0.1, 0.2], dt=1.0, k=-1.0),
    lambda: residual_capacity([0.1, 0.2], dt=1.0, k=1.0, R=-0.1),
    lambda: residual_capacity([0.1, 0.2], dt=1.0, k=1.0, mvc=0.0),
    lambda: residual_capacity([0.1, 0.2], dt=1.0, k=1.0, method="euler"),
    lambda: residual_capacity([0.1, 0.2], dt=1.0, k=1.0, recovery="sometimes"),
    lambda: residual_capacity([0.1, 0.2], dt=1.0, k=1.0, x0=1.5),
    lambda: fit_k("neck"),
    lambda: fatigue_from_torques(["a"], [[1.0]], [0.0], 1.0, 1.0, 0.1),
    lambda: fatigue_from_torques(["a"], [[-1.0]], [1.0], 1.0, 1.0, 0.1),
    lambda: fatigue_from_torques(["a"], [[1.0]], [1.0], 1.0, -1.0, 0.1),
])
def test_bad_input_raises(call):
    with pytest.raises(InputError):
        call()


def test_bad_input_task_fatigue(man):
    with pytest.raises(InputError):
        fatigue_over_trajectory(man, np.zeros((2, 28)), 0.0, 1.0)
    with pytest.raises(InputError, match="k"):
        fatigue_over_trajectory(man, np.zeros((2, 28)), 1.0, 1.0, k={"neck": 0.1})
    with pytest.raises(InputError, match="strengths"):
        fatigue_over_trajectory(man, np.zeros((2, 28)), 1.0, 1.0, strengths={})


def test_error_message_names_field_value_and_allowed():
    with pytest.raises(InputError) as e:
        max_endurance_time(1.5, 1.0)
    assert "f=" in str(e.value) and "1.5" in str(e.value) and "(0, 1]" in str(e.value)
    assert fm.InputError is InputError


def test_the_robots_k_has_one_source():
    """The RRR robot's fatigue rate is Ma et al.'s k = 1 min^-1 as ergo.fatigue defines it, and
    no module writes 1/60 s^-1 a second time."""
    assert fm.MA_2009_K_PER_MIN == 1.0
    assert fm.MA_2009_K_PER_S == fm.MA_2009_K_PER_MIN / 60.0
    assert EvaluationSettings().rrr_k_per_s == fm.MA_2009_K_PER_S
    robot = planar_robot((0.3, 0.25, 0.15))
    path = np.zeros((4, 3))
    default = planar_fatigue_over_trajectory(robot, path, 0.1, 30.0, link_mass_kg=1.0, strength_nm=20.0)
    assert np.all(default.k_per_s == fm.MA_2009_K_PER_S)
    root = Path(__file__).resolve().parents[2]
    bad = []
    for package in ("kinematics", "ergo", "moo", "studies"):
        for path_ in sorted((root / package).rglob("*.py")):
            for node in ast.walk(ast.parse(path_.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Constant) and isinstance(node.value, float) \
                        and math.isclose(node.value, 1 / 60, rel_tol=1e-3):
                    bad.append(f"{path_.relative_to(root)}:{node.lineno}")
                if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div) \
                        and all(isinstance(v, ast.Constant) for v in (node.left, node.right)) \
                        and (node.left.value, node.right.value) in ((1, 60), (1.0, 60.0), (1, 60.0), (1.0, 60)):
                    bad.append(f"{path_.relative_to(root)}:{node.lineno}")
    assert not bad, "a second literal of k = 1/60 s^-1: " + ", ".join(bad)


@pytest.mark.parametrize("R, recovery, method", [(0.0, "rest", "closed"), (0.01, "rest", "closed"),
                                                 (0.02, "always", "closed"), (0.01, "rest", "ode")])
def test_a_tasks_capacity_is_residual_capacity_of_its_load_bitwise(R, recovery, method):
    """fatigue_from_torques integrates its checked load history without residual_capacity's
    repeated checks; the capacities are residual_capacity's, bit for bit."""
    rng = np.random.default_rng(6)
    tau = rng.uniform(0.0, 30.0, (25, 3)) * (rng.random((25, 3)) < 0.7)
    strength = np.array([40.0, 60.0, 90.0])
    k = np.array([0.02, 0.01, 0.015])
    res = fm.fatigue_from_torques(("a", "b", "c"), tau, strength, 0.1, 12.0, k, R, recovery=recovery,
                                  method=method)
    ref = fm.residual_capacity(res.load_fraction, times=res.times, k=k, R=R, recovery=recovery,
                               rest_below=fm.REST_BELOW, method=method)
    assert np.array_equal(res.capacity, ref) and res.capacity[-1].min() < 0.99
