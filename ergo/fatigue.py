"""Muscle fatigue: the dynamic model of Ma et al. (2009), its recovery extension and endurance times.

Ma, Chablat, Bennis & Zhang 2009, "A new simple dynamic muscle fatigue model and its validation",
Int. J. Ind. Ergon. 39(1):211-220:

    dF_cem/dt = -k (F_cem / MVC) F_load(t),     F_cem(0) = MVC

so with x = F_cem / MVC and f = F_load / MVC, dx/dt = -k f x and x(t) = exp(-k ∫ f dt). For a
constant f the capacity falls to the demand (x = f) at the maximum endurance time

    MET = -ln(f) / (k f)                        (time unit of 1/k)

Recovery (Ma et al. 2010, Virtual and Physical Prototyping 5(3):123-137) adds R (MVC - F_cem):

    dx/dt = -k f x + R (1 - x)

applied only while resting (f <= ``rest_below``, ``recovery="rest"``, the default) or at all times
(``recovery="always"``). R defaults to 0 (no recovery): the caller gives it.

The fatigue rate ``k`` has two sources, both defined here and nowhere else: a mannequin's
joints use a ``k`` fitted per joint to Frey-Law & Avin's (2010) endurance curves (:func:`fit_k`,
:data:`K_FIT_PER_MIN`); a planar robot's joints, which have no muscle group to fit, default to
Ma et al.'s constant ``k = 1 min^-1`` (:data:`MA_2009_K_PER_MIN`, :data:`MA_2009_K_PER_S`), which
``ergo.evaluate.EvaluationSettings.rrr_k_per_s`` takes as its default.

For a piecewise-constant load the model is linear in x with constant coefficients on each step,
so the exact closed form per step is x_{i+1} = x_inf + (x_i - x_inf) exp(-(k f_i + R) dt_i),
x_inf = R / (k f_i + R). :func:`residual_capacity` computes it that way (``method="closed"``) and
by numerical integration with SciPy's ``solve_ivp`` (``method="ode"``) as the reference.

Joint moments and strengths are in :mod:`ergo.statics` (re-exported here). Units: SI (seconds,
N·m, kg) except where a name says otherwise (``..._per_min``); the functions on bare load
histories (:func:`residual_capacity`, :func:`max_endurance_time`) work in the time unit of 1/k.
"""

from __future__ import annotations

import enum
import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from kinematics.errors import (
    InputError,
    check_choice,
    check_finite_array,
    check_finite_number,
    check_int,
    fail,
    frozen_array,
)
from kinematics.frozen import FrozenMap
from kinematics.model import Mannequin, PlanarRobot, Side

from .statics import (
    DEFAULT_AGE_YEARS,
    STATIC_JOINTS,
    G,
    JointStrength,
    JointTorques,
    joint_strength,
    joint_torques,
    planar_joint_torques,
)

__all__ = [
    "InputError", "residual_capacity", "max_endurance_time", "rohmert_met_min",
    "power_model_et_min", "fit_k", "FIT_RANGE", "FREY_LAW_AVIN_POWER", "K_FIT_PER_MIN", "JOINT_REGION",
    "MA_2009_K_PER_MIN", "MA_2009_K_PER_S",
    "STATIC_JOINTS", "REST_BELOW", "JointStrength", "joint_strength", "JointTorques", "joint_torques",
    "planar_joint_torques", "FatigueResult", "fatigue_from_torques", "fatigue_over_trajectory",
    "planar_fatigue_over_trajectory", "Method", "Recovery",
]


class Method(str, enum.Enum):
    """How :func:`residual_capacity` integrates: the exact step solution, or SciPy as reference."""

    CLOSED = "closed"
    ODE = "ode"


class Recovery(str, enum.Enum):
    """When the recovery rate R acts: on resting intervals only, or on every interval."""

    REST = "rest"
    ALWAYS = "always"


METHODS = tuple(m.value for m in Method)
RECOVERY_MODES = tuple(r.value for r in Recovery)


# --------------------------------------------------------------------------- helpers
def _check_fraction(name, f, low: float = 0.0) -> np.ndarray:
    f = check_finite_array(name, f)
    if np.any(f <= low) or np.any(f > 1.0):
        raise fail(name, _short(f), f"every relative load must be in ({low:g}, 1]")
    return f


def _short(a: np.ndarray):
    a = np.asarray(a)
    return a.tolist() if a.size <= 8 else f"array of shape {a.shape} (min {a.min():g}, max {a.max():g})"


# --------------------------------------------------------------------------- empirical endurance
# --------------------------------------------------------------------------- Ma et al.'s constant k
# The fatigue rate Ma et al. use for their model: k = 1 min^-1 (Ma, Chablat, Bennis & Zhang 2009,
# "A new simple dynamic muscle fatigue model and its validation", Int. J. Ind. Ergon.
# 39(1):211-220, as quoted by later papers; cedo's fit to Rohmert's curve, K_FIT_PER_MIN["rohmert"]
# = 1.08 min^-1, agrees). The planar robot's default; a mannequin's joints use K_FIT_PER_MIN.
MA_2009_K_PER_MIN = 1.0
MA_2009_K_PER_S = MA_2009_K_PER_MIN / 60.0


# Frey-Law & Avin 2010, Ergonomics 53(1):109-129, Table 2, power model ET = b0 * f**b1,
# f the fraction of MVC in (0, 1], ET in SECONDS; fitted on 10-100% MVC.
FREY_LAW_AVIN_POWER = FrozenMap({
    #            (b0 [s], b1)           R^2 of the fit (Table 2)
    "general":  (21.92, -1.98),       # 0.814, all joints pooled
    "ankle":    (34.71, -2.06),       # 0.884
    "trunk":    (22.69, -2.27),       # 0.885
    "elbow":    (17.98, -2.21),       # 0.915
    "grip":     (33.55, -1.61),       # 0.748, hand/grip
    "knee":     (19.38, -1.88),       # 0.789
    "shoulder": (14.86, -1.83),       # 0.897
})

# The f range the per-joint k are fitted over: the nine 10%-step intensities 0.10-0.90 of
# Frey-Law, Looft & Heitsman 2012, inside the range the 2010 curves were fitted on. Least squares
# in log time on a uniform grid of FIT_POINTS.
FIT_RANGE = (0.10, 0.90)
FIT_POINTS = 81


def rohmert_met_min(f: ArrayLike) -> np.ndarray:
    """Rohmert's (1960) endurance curve [min], the polynomial form.

    MET = -1.5 + 2.1/f - 0.6/f^2 + 0.1/f^3 (Rohmert 1960, as reproduced by El ahrache, Imbeau &
    Farbos 2006).

    Parameters
    ----------
    f : float or array, fraction of MVC in (0.15, 1]

    Returns
    -------
    (same shape) float, minutes (0.1 min at f = 1, 15.5 min at f = 0.15).
    """
    f = _check_fraction("f", f, low=0.15)
    return -1.5 + 2.1 / f - 0.6 / f**2 + 0.1 / f**3


def power_model_et_min(f: ArrayLike, region: str) -> np.ndarray:
    """Frey-Law & Avin (2010) power-model endurance time [min] of one joint region.

    Parameters
    ----------
    f : float or array, fraction of MVC in (0, 1]
    region : one of :data:`FREY_LAW_AVIN_POWER` ("general", "ankle", "trunk", "elbow", "grip",
        "knee", "shoulder")

    Returns
    -------
    (same shape as f) float [min]
    """
    check_choice("region", region, FREY_LAW_AVIN_POWER)
    f = _check_fraction("f", f)
    b0, b1 = FREY_LAW_AVIN_POWER[region]
    return b0 * f**b1 / 60.0


def fit_k(region: str, f_range: tuple[float, float] = FIT_RANGE, n: int = FIT_POINTS) -> float:
    """The k [min^-1] of Ma's MET that best fits an empirical curve, least squares in log time.

    ln MET_Ma(f) = ln(-ln f / f) - ln k is linear in ln k, so the fit is closed form:
    ln k = mean over the grid of [ln(-ln f / f) - ln ET(f)].

    Parameters
    ----------
    region : a :data:`FREY_LAW_AVIN_POWER` key, or "rohmert" (then the grid is clipped to
        f > 0.15, the curve's domain)
    f_range : (low, high) fractions of MVC, 0 < low < high < 1
    n : number of grid points, an integer >= 2

    Returns
    -------
    k [min^-1]
    """
    check_choice("region", region, (*FREY_LAW_AVIN_POWER, "rohmert"))
    lo = check_finite_number("f_range[0]", f_range[0], low=0.0, low_open=True)
    hi = check_finite_number("f_range[1]", f_range[1], high=1.0)
    if not lo < hi < 1.0:
        raise fail("f_range", f_range, "expected 0 < low < high < 1")
    n = check_int("n", n, low=2)
    if region == "rohmert":
        f = np.linspace(max(lo, 0.15), hi, n)
        f = f[f > 0.15]               # the curve's domain is open at 0.15
        et = rohmert_met_min(f)
    else:
        f = np.linspace(lo, hi, n)
        et = power_model_et_min(f, region)
    return float(np.exp(np.mean(np.log(-np.log(f) / f) - np.log(et))))


# k per Frey-Law & Avin region [min^-1]: fit_k(region) with the defaults, Rohmert's over
# (0.15, 0.90]. Written out so that nothing is fitted at import; tests/ergo/test_fatigue.py
# re-derives every value from the table and the fit range above.
K_FIT_PER_MIN = FrozenMap({
    "general": 0.7621770429559888,
    "ankle": 0.45021170824203705,
    "trunk": 0.5778914109030737,
    "elbow": 0.7667606362421862,
    "grip": 0.6783355549160227,
    "knee": 0.93718193548987,
    "shoulder": 1.2743816407481072,
    "rohmert": 1.0786155152317267,
})


def max_endurance_time(f: ArrayLike, k: ArrayLike) -> np.ndarray:
    """Maximum endurance time MET = -ln(f) / (k f) of Ma et al. (2009), vectorised.

    Parameters
    ----------
    f : float or array, constant relative load F_load / MVC in (0, 1]. At f = 1 the model gives
        MET = 0: the capacity starts at MVC and falls below the demand at once.
    k : float or array broadcastable with f, fatigue rate > 0 [1/time]; MET is in the time unit
        of 1/k (k in min^-1 gives minutes).

    Returns
    -------
    MET : array of the broadcast shape [time unit of 1/k]
    """
    f = _check_fraction("f", f)
    k = check_finite_array("k", k)
    if np.any(k <= 0):
        raise fail("k", k.tolist() if k.size <= 8 else f"array of shape {k.shape}", "must be > 0")
    return -np.log(f) / (k * f)


# --------------------------------------------------------------------------- the dynamic model
def residual_capacity(load: ArrayLike, dt: float | None = None, k: ArrayLike | None = None, *,
                      times: ArrayLike | None = None, mvc: float = 1.0, R: ArrayLike = 0.0,
                      recovery: Recovery | str = "rest", rest_below: float = 0.0, x0: ArrayLike = 1.0,
                      method: Method | str = "closed") -> np.ndarray:
    """Residual capacity F_cem / MVC over a load history (Ma et al. 2009 with recovery).

    The load is held constant from one sample to the next (zero-order hold): ``load[i]`` acts on
    [t_i, t_{i+1}); the last sample sets no interval.

    Parameters
    ----------
    load : (F,) or (F, ...) float, F_load(t_i) >= 0 in the unit of ``mvc`` (trailing axes are
        independent muscles/joints)
    dt : float > 0, sample spacing; give either ``dt`` or ``times``
    k : float or array broadcastable to load.shape[1:], fatigue rate > 0 [1/time]; required
    times : (F,) float, strictly increasing sample instants (t_0 need not be 0)
    mvc : float > 0, maximum voluntary contraction, same unit as ``load``
    R : float or array broadcastable to load.shape[1:], recovery rate >= 0 [1/time]; 0 (the
        default) is the 2009 model without recovery
    recovery : {"rest", "always"}, apply R only on resting intervals, or on every interval
    rest_below : float >= 0, an interval rests when its load / mvc <= rest_below (default 0:
        exactly unloaded)
    x0 : float or array in (0, 1], capacity at t_0 (1 = fresh)
    method : {"closed", "ode"}, exact exponential per step, or ``scipy.integrate.solve_ivp``
        (DOP853, rtol 1e-11) on each step as the reference

    Returns
    -------
    x : (F, ...) float, F_cem / MVC at each sample instant; x[0] = x0.
    """
    method = Method(check_choice("method", method, METHODS))
    recovery = Recovery(check_choice("recovery", recovery, RECOVERY_MODES))
    load = check_finite_array("load", load)
    if load.ndim < 1 or load.shape[0] < 1:
        raise fail("load", f"array of shape {load.shape}", "expected shape (F,) or (F, ...) with F >= 1")
    if np.any(load < 0):
        raise fail("load", _short(load), "every load must be >= 0")
    mvc = check_finite_number("mvc", mvc, low=0.0, low_open=True)
    steps = _steps(load.shape[0], dt, times)
    tail = load.shape[1:]
    if k is None:
        raise fail("k", None, "the fatigue rate k > 0 [1/time] is required")
    k = _rate("k", k, tail, positive=True)
    R = _rate("R", R, tail, positive=False)
    x0 = np.broadcast_to(check_finite_array("x0", x0), tail).astype(float)
    if np.any(x0 <= 0) or np.any(x0 > 1):
        raise fail("x0", _short(x0), "every initial capacity must be in (0, 1]")
    rest_below = check_finite_number("rest_below", rest_below, low=0.0)
    f = load / mvc
    if method is Method.CLOSED:
        return _closed(f, steps, k, R, recovery, rest_below, x0)
    return _ode(f, steps, k, R, recovery, rest_below, x0)


def _steps(F: int, dt, times) -> np.ndarray:
    if (dt is None) == (times is None):
        raise fail("dt/times", (dt, times), "give exactly one of dt (a spacing) or times (F,)")
    if dt is not None:
        dt = check_finite_number("dt", dt, low=0.0, low_open=True)
        return np.full(F - 1, dt)
    t = check_finite_array("times", times, (F,))
    steps = np.diff(t)
    if np.any(steps <= 0):
        raise fail("times", _short(t), "sample instants must be strictly increasing")
    return steps


def _rate(name, value, tail, *, positive: bool) -> np.ndarray:
    v = check_finite_array(name, value)
    try:
        v = np.broadcast_to(v, tail).astype(float)
    except ValueError:
        raise fail(name, f"array of shape {v.shape}", f"must broadcast to {tail}") from None
    if positive and np.any(v <= 0):
        raise fail(name, _short(v), "every rate must be > 0")
    if not positive and np.any(v < 0):
        raise fail(name, _short(v), "every rate must be >= 0")
    return v


def _effective_R(f: np.ndarray, R: np.ndarray, recovery: Recovery, rest_below: float) -> np.ndarray:
    """Recovery rate on each interval, (F-1, ...)."""
    if recovery is Recovery.ALWAYS:
        return np.broadcast_to(R, f.shape).copy()
    return np.where(f <= rest_below, R, 0.0)


def _closed(f, steps, k, R, recovery, rest_below, x0) -> np.ndarray:
    F = f.shape[0]
    x = np.empty(f.shape)
    x[0] = x0
    if F == 1:
        return x
    fi = f[:-1]
    dt = steps.reshape((-1,) + (1,) * (f.ndim - 1))
    Reff = _effective_R(fi, R, recovery, rest_below)
    if not np.any(Reff > 0):
        # No recovery anywhere: x = x0 exp(-k cumsum(f dt)), exact and loop-free.
        x[1:] = x0 * np.exp(-k * np.cumsum(fi * dt, axis=0))
        return x
    a = k * fi + Reff
    decay = -np.expm1(-a * dt)               # 1 - exp(-a dt), accurate for small a dt
    x_inf = np.divide(Reff, a, out=np.zeros_like(a), where=a > 0)
    for i in range(F - 1):                   # a linear recurrence along time (the short axis)
        x[i + 1] = x[i] + (x_inf[i] - x[i]) * decay[i]
    return x


def _ode(f, steps, k, R, recovery, rest_below, x0) -> np.ndarray:
    from scipy.integrate import solve_ivp  # lazy: only the reference path needs SciPy

    F = f.shape[0]
    x = np.empty(f.shape)
    x[0] = x0
    Reff = _effective_R(f[:-1], R, recovery, rest_below) if F > 1 else None
    kk = k.ravel()
    for i in range(F - 1):
        fi, ri = f[i].ravel(), Reff[i].ravel()

        def rhs(_t, y, fi=fi, ri=ri):
            return -kk * fi * y + ri * (1.0 - y)

        sol = solve_ivp(rhs, (0.0, float(steps[i])), x[i].ravel(), method="DOP853",
                        rtol=1e-11, atol=1e-14)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed on step {i}: {sol.message}")
        x[i + 1] = sol.y[:, -1].reshape(f.shape[1:])
    return x


# --------------------------------------------------------------------------- fatigue of a task
# Frey-Law & Avin region for the default k of each static joint. The neck has no curve in that
# meta-analysis, so the pooled "general" curve stands in: a modelling choice.
JOINT_REGION = FrozenMap({
    "right_shoulder": "shoulder", "left_shoulder": "shoulder",
    "right_elbow": "elbow", "left_elbow": "elbow",
    "trunk": "trunk", "neck": "general",
})

# The default strengths of each mannequin (_default_strengths), weakly by mannequin.

# A joint rests when its load is at most this fraction of its strength: a hanging limb's moment is
# zero only to rounding (~1e-15 N.m), and 1e-6 of MVC is far below any muscular effort.
REST_BELOW = 1e-6


@dataclass(frozen=True, eq=False)
class FatigueResult:
    """Fatigue of each joint over a trajectory followed by a hold.

    joints : tuple of J names
    times : (F,) float, sample instants [s]; postures i = 0..M-1 at i * dt_per_step, then the end
        of the hold (F = M + 1)
    torque_nm : (F, J) float, |moment| at each sample (the last repeats the held posture)
    strength_nm : (F, J) float, the strength resisting that moment
    load_fraction : (F, J) float, torque / strength (= %MVC / 100); > 1 means over strength
    capacity : (F, J) float, residual capacity F_cem / MVC at each instant
    final_capacity : (J,) float, capacity at the end of the hold
    fatigue_index : float, 1 - min(final_capacity)
    most_fatigued : str, the joint with the lowest final capacity
    exhausted : (J,) bool, the capacity fell below the demand at some instant (MET exceeded)
    k_per_s, R_per_s : (J,) float, the fatigue and recovery rates used [1/s]
    """

    joints: tuple
    times: np.ndarray
    torque_nm: np.ndarray
    strength_nm: np.ndarray
    load_fraction: np.ndarray
    capacity: np.ndarray
    final_capacity: np.ndarray
    fatigue_index: float
    most_fatigued: str
    exhausted: np.ndarray
    k_per_s: np.ndarray
    R_per_s: np.ndarray

    def joint(self, name: str) -> int:
        """Column index of a joint."""
        check_choice("joint", name, self.joints)
        return self.joints.index(name)


def fatigue_from_torques(joints: Sequence[str], torque_nm: ArrayLike, strength_nm: ArrayLike,
                         dt_per_step: float, hold_s: float, k: ArrayLike, R: ArrayLike = 0.0, *,
                         recovery: Recovery | str = "rest", rest_below: float = REST_BELOW,
                         method: Method | str = "closed") -> FatigueResult:
    """Fatigue of J joints from their torque along a trajectory of M postures and a final hold.

    Parameters
    ----------
    joints : J names
    torque_nm : (M, J) float >= 0, torque magnitude at each posture [N.m]
    strength_nm : (J,) or (M, J) float > 0, the strength resisting it [N.m]
    dt_per_step : float > 0, time between consecutive postures [s]
    hold_s : float >= 0, time the last posture is held [s]
    k : float or (J,) float > 0, fatigue rate [1/s] (k [min^-1] / 60)
    R : float or (J,) float >= 0, recovery rate [1/s]
    recovery, rest_below, method : as in :func:`residual_capacity`; ``rest_below`` defaults
        to :data:`REST_BELOW`

    Returns
    -------
    FatigueResult
    """
    joints = tuple(joints)
    J = len(joints)
    tau = check_finite_array("torque_nm", torque_nm)
    if tau.ndim != 2 or tau.shape[1] != J or tau.shape[0] < 1:
        raise fail("torque_nm", f"array of shape {tau.shape}", f"expected shape (M, {J}), M >= 1")
    if np.any(tau < 0):
        raise fail("torque_nm", _short(tau), "torque magnitudes must be >= 0")
    M = tau.shape[0]
    s = check_finite_array("strength_nm", strength_nm)
    try:
        s = np.broadcast_to(s, (M, J)).astype(float)
    except ValueError:
        raise fail("strength_nm", f"array of shape {s.shape}", f"expected (J,) or (M, J) with J = {J}") from None
    if np.any(s <= 0):
        raise fail("strength_nm", _short(s), "every strength must be > 0")
    dt = check_finite_number("dt_per_step", dt_per_step, low=0.0, low_open=True)
    hold = check_finite_number("hold_s", hold_s, low=0.0)
    k = _rate("k", k, (J,), positive=True)
    R = _rate("R", R, (J,), positive=False)
    return _fatigue(joints, tau, s, dt, hold, k, R, *_integration(method, recovery, rest_below))


def _integration(method, recovery, rest_below) -> tuple:
    """The checked (Method, Recovery, rest_below) of the fatigue functions; the defaults (a
    str or enum and a float) are checked once."""
    if isinstance(method, str) and isinstance(recovery, str) and type(rest_below) is float:
        return _cached_integration(method, recovery, rest_below)
    return _checked_integration(method, recovery, rest_below)


def _checked_integration(method, recovery, rest_below) -> tuple:
    return (Method(check_choice("method", method, METHODS)),
            Recovery(check_choice("recovery", recovery, RECOVERY_MODES)),
            check_finite_number("rest_below", rest_below, low=0.0))


@functools.lru_cache(maxsize=32)
def _cached_integration(method: str, recovery: str, rest_below: float) -> tuple:
    return _checked_integration(method, recovery, rest_below)


def _held(a: np.ndarray, rows: int) -> np.ndarray:
    """A copy of ``a`` (M, J) with its last row repeated up to ``rows`` (M or M + 1) rows."""
    out = np.empty((rows, a.shape[1]))
    out[:len(a)] = a
    out[len(a):] = a[-1]
    return out


def _fatigue(joints: tuple, tau: np.ndarray, s: np.ndarray, dt: float, hold: float, k: np.ndarray,
             R: np.ndarray, method: Method, recovery: Recovery, rest_below: float) -> FatigueResult:
    """:func:`fatigue_from_torques` on checked items: tau (M, J) finite >= 0 [N.m], s (M, J)
    > 0 [N.m], dt > 0, hold >= 0 [s], k (J,) > 0 and R (J,) >= 0 [1/s] arrays of the caller's
    own (they are frozen, not copied). ``fatigue_over_trajectory`` calls it on the torques it
    computed: the checks of arrays built finite and of the right shapes were a third of its
    time."""
    M, J = tau.shape
    # Samples: the M postures, then the end of the hold; a zero-length hold adds no time.
    times = np.arange(M) * dt
    rows = M if hold == 0.0 else M + 1
    tau, s = _held(tau, rows), _held(s, rows)
    if hold != 0.0:
        times = np.append(times, times[-1] + hold)
    frac = tau / s
    if times.size == 1:
        cap = np.ones((1, J))
    else:
        # residual_capacity's model on what is checked here (frac finite and >= 0, k and R (J,),
        # fresh muscles): its own checks of these arrays were most of a case's fatigue time.
        steps = np.diff(times)
        if np.any(steps <= 0):           # a hold too short to add to the motion's time
            raise fail("times", _short(times), "sample instants must be strictly increasing")
        integrate = _closed if method is Method.CLOSED else _ode
        cap = integrate(frac, steps, k, R, recovery, rest_below, np.ones(J))
    final = cap[-1]
    worst = int(np.argmin(final))
    exhausted = np.any(cap < frac - 1e-12, axis=0)
    for a in (times, tau, s, frac, cap, final, exhausted, k, R):
        a.setflags(write=False)
    return FatigueResult(
        joints=joints, times=times, torque_nm=tau, strength_nm=s, load_fraction=frac, capacity=cap,
        final_capacity=final, fatigue_index=float(1.0 - final[worst]), most_fatigued=joints[worst],
        exhausted=exhausted, k_per_s=k, R_per_s=R)


def fatigue_over_trajectory(mannequin: Mannequin, path: ArrayLike, dt_per_step: float, hold_s: float,
                            load_kg: float = 0.0, hand: Side | str = "right", *,
                            k: float | Mapping[str, float] | None = None,
                            R: float | Mapping[str, float] = 0.0,
                            strengths: Mapping[str, JointStrength] | None = None,
                            age_years: float = DEFAULT_AGE_YEARS, recovery: Recovery | str = "rest",
                            rest_below: float = REST_BELOW, method: Method | str = "closed",
                            g: float = G, frames: np.ndarray | None = None) -> FatigueResult:
    """Fatigue of the mannequin's shoulders, elbows, trunk and neck along a path and a hold.

    Parameters
    ----------
    mannequin : kinematics.model.Mannequin
    path : (M, 28) float, the postures of the trajectory [rad] (e.g. PlanResult.path)
    dt_per_step : float > 0, time between consecutive postures [s]
    hold_s : float >= 0, time the final posture is held [s]
    load_kg : float >= 0, mass held in ``hand`` all along [kg]
    hand : Side or {"right", "left"}
    k : None, float, or mapping joint -> float, fatigue rate [1/s]. None: per joint, Ma's k fitted
        to Frey-Law & Avin's curve of that joint (:data:`K_FIT_PER_MIN`, /60; neck: pooled curve)
    R : float or mapping joint -> float, recovery rate [1/s]; default 0 (no recovery)
    strengths : mapping joint -> JointStrength, default :func:`ergo.statics.joint_strength` of
        the mannequin's anthropometry
    age_years : float, for the default strengths
    recovery, rest_below, method : as in :func:`fatigue_from_torques`
    g : float [m/s^2]
    frames : (M, 29, 4, 4) float or None, ``mannequin.fk(path)`` when the caller has it already

    Returns
    -------
    FatigueResult with joints = tuple(STATIC_JOINTS).
    """
    path = mannequin.tree.check_q(path, "path")
    tq = joint_torques(mannequin, path, load_kg=load_kg, hand=hand, g=g, frames=frames)
    names = tq.names
    if strengths is None:
        flex, ext = _default_strengths(mannequin, names, age_years)
    else:
        for j in names:
            if j not in strengths or not isinstance(strengths[j], JointStrength):
                raise fail("strengths", j, "expected a JointStrength for every joint: " + ", ".join(names))
        flex = np.array([strengths[j].resist_flexing_nm for j in names])
        ext = np.array([strengths[j].resist_extending_nm for j in names])
    s = np.where(tq.axial >= 0.0, flex, ext)
    if strengths is not None and np.any(s <= 0):
        raise fail("strength_nm", _short(s), "every strength must be > 0")
    kv = _default_k(names) if k is None else _rate("k", _per_joint("k", k, names), (len(names),), positive=True)
    if isinstance(R, Mapping):
        Rv = _rate("R", _per_joint("R", R, names), (len(names),), positive=False)
    else:                                  # one rate for every joint (0 by default)
        Rv = np.full(len(names), check_finite_number("R", R, low=0.0))
    dt = check_finite_number("dt_per_step", dt_per_step, low=0.0, low_open=True)
    hold = check_finite_number("hold_s", hold_s, low=0.0)
    # The torques are finite and >= 0 (norms of moments of a checked path) and the strengths
    # > 0: fatigue_from_torques's checks of them are skipped.
    return _fatigue(names, tq.magnitude, s, dt, hold, kv, Rv, *_integration(method, recovery, rest_below))


def planar_fatigue_over_trajectory(robot: PlanarRobot, path: ArrayLike, dt_per_step: float, hold_s: float, *,
                                   link_mass_kg: ArrayLike, strength_nm: ArrayLike,
                                   k: ArrayLike = MA_2009_K_PER_S,
                                   R: ArrayLike = 0.0, payload_kg: float = 0.0,
                                   recovery: Recovery | str = "rest", rest_below: float = REST_BELOW,
                                   method: Method | str = "closed", g: float = G,
                                   gravity_direction: ArrayLike = (0.0, -1.0, 0.0)) -> FatigueResult:
    """Fatigue of a planar robot's joints (the paper's RRR) along a path and a hold.

    ``link_mass_kg`` [kg] and ``strength_nm`` (float or (n,), > 0 [N.m]) are not given by the
    paper and must be given here; see :func:`ergo.statics.planar_joint_torques`. ``k`` [1/s]
    defaults to Ma et al.'s :data:`MA_2009_K_PER_S` (1 min^-1).
    The other parameters are as in :func:`fatigue_from_torques`.

    Returns
    -------
    FatigueResult with joints = robot.tree.names.
    """
    tq = planar_joint_torques(robot, path, link_mass_kg, payload_kg=payload_kg, g=g,
                              gravity_direction=gravity_direction)
    return fatigue_from_torques(tq.names, tq.magnitude, strength_nm, dt_per_step, hold_s, k, R,
                                recovery=recovery, rest_below=rest_below, method=method)


def _default_strengths(mannequin: Mannequin, names: tuple, age_years: float) -> tuple:
    """(flex, ext) (J,) [N.m]: ``ergo.statics.joint_strength`` of each joint for the mannequin,
    kept by the mannequin, by age, as its anthropometry never changes (computed for every
    case of every design otherwise)."""
    age = check_finite_number("age_years", age_years)
    kept = mannequin.derived("ergo.fatigue.strengths", dict)
    if (names, age) not in kept:
        strengths = [joint_strength(j, mannequin.anthropometry, age_years=age) for j in names]
        kept[names, age] = tuple(frozen_array([getattr(st, side) for st in strengths], float)
                                 for side in ("resist_flexing_nm", "resist_extending_nm"))
    return kept[names, age]


@functools.lru_cache(maxsize=16)
def _default_k(names: tuple) -> np.ndarray:
    """(J,) [1/s]: the default per-joint fatigue rates (:data:`K_FIT_PER_MIN` by region, /60),
    read-only, built once per tuple of joints."""
    return frozen_array([K_FIT_PER_MIN[JOINT_REGION[j]] / 60.0 for j in names])


def _per_joint(name, value, names) -> np.ndarray:
    if isinstance(value, Mapping):
        missing = [j for j in names if j not in value]
        if missing:
            raise fail(name, sorted(value), "expected a value for every joint: " + ", ".join(names))
        return np.array([check_finite_number(f"{name}[{j!r}]", value[j]) for j in names])
    return np.broadcast_to(check_finite_number(name, value), (len(names),)).copy()
