"""Linear analysis (SPEC §5) against scipy and python-control.

Three independent references:

1. the state space sbw returns (``loop_state_space``) evaluated by numpy,
   python-control and, where its polynomial conversion is accurate,
   ``scipy.signal.freqresp`` / ``dfreqresp``: the frequency response is that
   model's;
2. the loops assembled in python-control from the plant state space and the
   controller / reference formulas (``independent_loops.py``): the model is
   the right one;
3. ``control.stability_margins`` and ``control.bandwidth`` of (2), and
   closed-loop eigenvalues computed here with numpy: the margins, bandwidth
   and stability verdicts are right.

Tolerances (stated per assertion): freqresp vs its own state space
(numpy / python-control resolvent) 1e-9 relative per frequency; vs the independent continuous loop 1e-9;
vs the independent discrete loop 2e-6 (the independent discrete parts are
polynomials in ``z`` whose roots cluster near ``z = 1`` — poles at 1-3 Hz
sampled at 1 kHz — which costs ~1e-7 in their evaluation; the continuous
ones agree to ~1e-11); PM within 0.5°; bandwidth within 1 %.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Callable, TypeVar

import control
import numpy as np
import pytest
import scipy.signal as sig
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import independent_loops as il
import sbw

_T = TypeVar("_T")

LOOPS = ["L_O", "L_in_M", "L_o_M", "L_in_theta", "L_o_theta"]
ARMS = ["none", "rigid"]
SETTINGS = [("continuous", 0), ("discrete", 0), ("discrete", 1)]
PRESETS = ["start", "chugh2018", "rig"]
DB_3 = 20.0 * math.log10(1.0 / math.sqrt(2.0))  # SPEC §5: |T(0)|/√2

PM_TOL_DEG = 0.5
BW_RTOL = 0.01


AXES: dict[str, list[Any]] = {
    "preset": PRESETS,
    "domain,delay": SETTINGS,
    "arm": ARMS,
    "name": LOOPS,
}


def each(*axes: str | tuple[str, list[Any]]) -> Callable[[_T], _T]:
    """The ``pytest.mark.parametrize`` of each axis, outermost first, as if
    written one above the other: an axis is a key of ``AXES`` or an
    ``(argnames, values)`` pair."""

    def apply(test: _T) -> _T:
        for axis in reversed(axes):
            names, values = (axis, AXES[axis]) if isinstance(axis, str) else axis
            test = pytest.mark.parametrize(names, values)(test)
        return test

    return apply


def grid(p: Any, domain: str, n: int = 400, low: float = -1.0) -> np.ndarray:
    """``n`` log-spaced frequencies [rad/s] from ``10**low`` to 1e4 rad/s
    (continuous) or just below the Nyquist frequency (discrete)."""
    top = math.log10(math.pi / p["ts"]) - 1e-4 if domain == "discrete" else 4.0
    return np.logspace(low, top, n)


def at(sys: control.LTI, w: np.ndarray, dt: float | None) -> np.ndarray:
    x = np.exp(1j * w * dt) if dt else 1j * w
    return np.asarray(sys(x)).reshape(-1)


def rel(got: np.ndarray, want: np.ndarray) -> float:
    return float(np.max(np.abs(got - want) / np.abs(want)))


def resolvent(A: Any, B: Any, C: Any, D: Any, x: np.ndarray) -> np.ndarray:
    """``C (xI − A)⁻¹ B + D`` by a dense solve per point (numpy)."""
    n = A.shape[0]
    return np.array([(C @ np.linalg.solve(xi * np.eye(n) - A, B) + D)[0, 0] for xi in x])


@each("preset", "domain,delay", "arm", "name")
def test_freqresp_is_that_of_the_returned_state_space(
    preset: str, name: str, arm: str, domain: str, delay: int
) -> None:
    p = sbw.preset(preset)
    # Discrete from 1 rad/s: below it zI − A is too ill-conditioned (double
    # pole at z = 1, |z − 1| < 1e-3) for a float64 reference to be better
    # than ~1e-7.
    w = grid(p, domain, low=-1.0 if domain == "continuous" else 0.0)
    got = sbw.loop_freqresp(p, name, arm, w, domain, delay)
    A, B, C, D, dt = sbw.loop_state_space(p, name, arm, domain, delay)
    assert got.dtype == np.complex128 and got.shape == w.shape
    assert B.shape == (A.shape[0], 1) and C.shape == (1, A.shape[0]) and D.shape == (1, 1)
    assert dt == (None if domain == "continuous" else p["ts"])
    x = 1j * w if dt is None else np.exp(1j * w * dt)
    # numpy's dense solve, and python-control's evaluation of the same model:
    # 1e-9 relative continuous, 1e-7 discrete (zI − A is ill-conditioned at
    # the low end of the grid, |z − 1| = 1e-3 next to a double pole at z = 1:
    # the two float64 solves differ by up to ~3e-8 there)
    tol = 1e-9 if dt is None else 1e-7
    assert rel(got, resolvent(A, B, C, D, x)) <= tol
    sys = control.ss(A, B, C, D) if dt is None else control.ss(A, B, C, D, dt)
    assert rel(got, np.asarray(sys(x)).reshape(-1)) <= tol


# Only where L_in_M is low-order: the rig preset's feedback filter H adds two
# states, and scipy's polynomial conversion then loses 5e-5 (measured); its
# L_in_M is checked against python-control's state-space evaluation above
# and the independent model below.
@each(("preset", ["start", "chugh2018"]), "domain,delay", "arm")
def test_freqresp_equals_scipy_freqresp_where_scipy_is_accurate(
    preset: str, arm: str, domain: str, delay: int
) -> None:
    # scipy.signal.freqresp / dfreqresp convert a state space to polynomial
    # form first; for the 7-12-state loops with poles at 1-3 Hz and 30 Hz
    # next to ω_f = 200 rad/s that loses up to 100 % (measured), so scipy is
    # a usable reference only for the low-order L_in_M (3 plant states and
    # the integrator): 1e-9 relative continuous, 1e-7 discrete (poles near
    # z = 1 in the polynomial, measured ~3e-8).
    p = sbw.preset(preset)
    w = grid(p, domain)
    got = sbw.loop_freqresp(p, "L_in_M", arm, w, domain, delay)
    A, B, C, D, dt = sbw.loop_state_space(p, "L_in_M", arm, domain, delay)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sig.BadCoefficients)
        if dt is None:
            _, want = sig.freqresp((A, B, C, D), w)
        else:
            _, want = sig.dfreqresp((A, B, C, D, dt), w * dt)
    assert rel(got, want) <= (1e-9 if dt is None else 1e-7)


@each("preset", "domain,delay", "arm", "name")
def test_freqresp_equals_the_independent_python_control_loop(
    preset: str, name: str, arm: str, domain: str, delay: int
) -> None:
    p = sbw.preset(preset)
    w = grid(p, domain)
    got = sbw.loop_freqresp(p, name, arm, w, domain, delay)
    dt = p["ts"] if domain == "discrete" else None
    want = at(il.loop(p, name, arm, domain, delay), w, dt)
    # tolerance: 1e-9 continuous, 2e-6 discrete (module docs)
    assert rel(got, want) <= (1e-9 if dt is None else 2e-6)


def test_freqresp_keeps_any_shape() -> None:
    p = sbw.preset("start")
    w = np.array([[1.0, 2.0], [3.0, 4.0]])
    got = sbw.loop_freqresp(p, "L_O", "none", w)
    assert got.shape == (2, 2)
    assert np.array_equal(got.reshape(-1), sbw.loop_freqresp(p, "L_O", "none", w.reshape(-1)))
    assert sbw.loop_freqresp(p, "L_O", "none", 3.0).shape == ()


def ctl_margins(lp: control.LTI) -> tuple[float, float, float, float]:
    """python-control's (gm, signed pm, wpc, wgc) of a continuous loop."""
    gm, pm, _, wpc, wgc, _ = control.stability_margins(lp)
    return float(gm), float(pm), float(wpc), float(wgc)


# python-control's polynomial method also returns the root ω = 0 of a loop
# with a pole at the origin, and roots at ~1e10 rad/s where |L| is rounding
# noise; crossings outside this band are not compared.
W_MIN, W_MAX = 1e-4, 1e6  # rad/s


def ctl_gain_margins_db(lp: control.LTI) -> np.ndarray:
    """python-control's gain margins [dB] of every phase crossover in the band."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sig.BadCoefficients)
        gms, _, _, w180, _, _ = control.stability_margins(lp, returnall=True)
    keep = (w180 > W_MIN) & (w180 < W_MAX) & np.isfinite(gms) & (gms > 0)
    return 20.0 * np.log10(gms[keep])


def nyquist_simple(m: dict[str, Any]) -> bool:
    """The case where the margins' signs decide stability: open-loop stable
    but for at most one pole at the origin (P = 0, n0 <= 1)."""
    ny = m["nyquist"]
    return ny is not None and ny["open_loop_unstable"] == 0 and ny["poles_at_origin"] <= 1


def check_margin_signs(p: Any, name: str, arm: str, m: dict[str, Any]) -> bool | None:
    """With P = 0, n0 <= 1 and at most one phase crossover outside the unit
    circle (python-control's gain margins, negative there), the locus
    encircles −1 twice or not at all: stable iff every gain margin is
    positive. Returns the verdict checked, or None where this does not apply."""
    if m["domain"] != "continuous" or not nyquist_simple(m):
        return None
    gm_db = ctl_gain_margins_db(il.loop(p, name, arm))
    if np.sum(gm_db < 0.0) > 1:
        return None
    assert m["stable"] == bool(np.all(gm_db > 0.0)), (m, gm_db)
    return bool(m["stable"])


def check_margins_against_python_control(p: Any, name: str, arm: str) -> dict[str, Any]:
    m = sbw.margins(p, name, arm)
    lp = il.loop(p, name, arm)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sig.BadCoefficients)
        gms, pms, _, w180, wc, _ = control.stability_margins(lp, returnall=True)
    keep = (wc > W_MIN) & (wc < W_MAX)
    theirs = sorted(zip(wc[keep] / (2 * math.pi), np.abs(pms[keep])))
    band = (W_MIN / (2 * math.pi), W_MAX / (2 * math.pi))
    ours = [(c["hz"], c["pm_deg"]) for c in m["crossings"] if band[0] < c["hz"] < band[1]]
    # Every gain crossover, with its PM: python-control's pm is signed,
    # (∠L mod 360°) − 180°; SPEC §5's PM is its magnitude.
    assert len(ours) == len(theirs), (ours, theirs)
    for (hz, pm), (hz_c, pm_c) in zip(ours, theirs):
        assert abs(hz / hz_c - 1.0) <= 1e-3  # 0.1 %
        assert abs(pm - pm_c) <= PM_TOL_DEG, (pm, pm_c)  # 0.5°
    if m["crossings"]:
        assert m["pm_deg"] == min(c["pm_deg"] for c in m["crossings"])
    else:
        assert m["pm_deg"] is None
    # Every phase crossover, with its gain margin −20 log10 |L| [dB].
    keep = (w180 > W_MIN) & (w180 < W_MAX) & np.isfinite(gms) & (gms > 0)
    theirs_g = sorted(zip(w180[keep] / (2 * math.pi), 20.0 * np.log10(gms[keep])))
    ours_g = [(c["hz"], c["gm_db"]) for c in m["phase_crossings"] if band[0] < c["hz"] < band[1]]
    assert len(ours_g) == len(theirs_g), (ours_g, theirs_g)
    for (hz, g), (hz_c, g_c) in zip(ours_g, theirs_g):
        assert abs(hz / hz_c - 1.0) <= 1e-3  # 0.1 %
        assert abs(g - g_c) <= 0.05  # 0.05 dB
    return m


@each("preset", "arm", "name")
def test_continuous_margins_equal_python_control(preset: str, name: str, arm: str) -> None:
    m = check_margins_against_python_control(sbw.preset(preset), name, arm)
    assert m["name"] == name and m["arm"] == arm and m["domain"] == "continuous"
    for c in m["crossings"]:
        assert 0.0 <= c["pm_deg"] <= 180.0
        assert c["pm_deg"] >= m["pm_deg"]


def frd_margins(p: Any, name: str, arm: str, delay: int) -> tuple[float, float]:
    """PM [deg] and crossover [Hz] by python-control's FRD method on a dense
    grid of the independent discrete loop (its polynomial method is not
    usable for these discrete loops: poles near z = 1)."""
    dt = p["ts"]
    w = np.logspace(-1.0, math.log10(math.pi / dt) - 1e-6, 3000)
    h = at(il.loop(p, name, arm, "discrete", delay), w, dt)
    _, pm, _, _, wgc, _ = control.stability_margins(
        (np.abs(h), np.degrees(np.unwrap(np.angle(h))), w)
    )
    return abs(float(pm)), float(wgc) / (2 * math.pi)


@each("preset", ("delay", [0, 1]), "arm", "name")
def test_discrete_margins_equal_python_control_frd(
    preset: str, name: str, arm: str, delay: int
) -> None:
    p = sbw.preset(preset)
    m = sbw.margins(p, name, arm, "discrete", delay)
    pm, hz = frd_margins(p, name, arm, delay)
    assert abs(m["pm_deg"] - pm) <= PM_TOL_DEG, (m["pm_deg"], pm)  # 0.5°
    assert abs(m["crossover_hz"] / hz - 1.0) <= 1e-3  # 0.1 % (grid interpolation)


def ctl_bandwidth_hz(lp: control.LTI) -> float:
    t = control.feedback(lp, 1)
    return float(control.bandwidth(t, dbdrop=DB_3)) / (2 * math.pi)


@each("preset", "arm", ("controller,inner", [("torque", "L_in_M"), ("position", "L_in_theta")]))
def test_bandwidth_equals_python_control(preset: str, controller: str, inner: str, arm: str) -> None:
    p = sbw.preset(preset)
    got = sbw.bandwidth(p, controller, arm)
    assert got is not None and got == sbw.loop_bandwidth(p, inner, arm)
    want = ctl_bandwidth_hz(il.loop(p, inner, arm))
    assert abs(got / want - 1.0) <= BW_RTOL  # 1 %


@each("preset", "arm", ("name", ["L_O", "L_o_M", "L_o_theta"]))
def test_outer_loop_bandwidth_equals_python_control(preset: str, name: str, arm: str) -> None:
    p = sbw.preset(preset)
    got = sbw.loop_bandwidth(p, name, arm)
    want = ctl_bandwidth_hz(il.loop(p, name, arm))
    if got is None:
        assert math.isinf(want) or math.isnan(want)
    else:
        assert abs(got / want - 1.0) <= BW_RTOL  # 1 %


def closed_loop_eigenvalues(p: Any, name: str, arm: str, domain: str, delay: int) -> np.ndarray:
    """Eigenvalues of L under unity negative feedback, from the state space."""
    A, B, C, D, _ = sbw.loop_state_space(p, name, arm, domain, delay)
    d = float(D[0, 0])
    return np.linalg.eigvals(A - B @ C / (1.0 + d))


def unstable_count(ev: np.ndarray, discrete: bool) -> int:
    if discrete:
        return int(np.sum(np.abs(ev) > 1.0 + 1e-9))
    scale = max(1.0, float(np.max(np.abs(ev))))
    return int(np.sum(ev.real > 1e-9 * scale))


def check_stability(p: Any, name: str, arm: str, domain: str, delay: int) -> dict[str, Any]:
    m = sbw.margins(p, name, arm, domain, delay)
    ev = closed_loop_eigenvalues(p, name, arm, domain, delay)
    n_bad = unstable_count(ev, domain == "discrete")
    assert m["stable"] == (n_bad == 0)
    assert m["closed_loop_unstable"] == n_bad
    ny = m["nyquist"]
    if ny is not None:
        # The Nyquist count (from the crossings) predicts the eigenvalues.
        assert ny["predicted_unstable"] == n_bad, (name, arm, domain, delay, ny, n_bad)
    return m


@each("preset", "domain,delay", "arm", "name")
def test_stability_is_the_eigenvalues_and_the_nyquist_count(
    preset: str, name: str, arm: str, domain: str, delay: int
) -> None:
    check_stability(sbw.preset(preset), name, arm, domain, delay)


# SPEC §7 physical ranges.
RANGES = {
    "j_s": (0.02, 0.06),
    "b_s": (0.005, 0.5),
    "c_tb": (50.0, 2000.0),
    "k_tb": (0.01, 1.0),
    "j_mot": (0.002, 0.03),
    "b_mot": (0.01, 0.5),
    "j_arm": (0.0, 0.15),
    "c_arm": (0.0, 100.0),
    "k_arm": (0.5, 5.0),
}


@st.composite
def physical_params(draw: Any) -> Any:
    """A params dict with the plant and arm inside the SPEC §7 ranges and
    the gains of a preset scaled by up to ×3 either way."""
    p = sbw.preset(draw(st.sampled_from(PRESETS)))
    for k, (lo, hi) in RANGES.items():
        p[k] = draw(st.floats(lo, hi))
    scale = st.floats(1.0 / 3.0, 3.0)
    p["gains"]["torque"]["kp"] *= draw(scale)
    p["gains"]["torque"]["ki"] *= draw(scale)
    p["gains"]["position"]["kp"] *= draw(scale)
    p["gains"]["position"]["kd"] *= draw(scale)
    sbw.validate(p)
    return p


@settings(max_examples=30)
@given(p=physical_params(), name=st.sampled_from(LOOPS), arm=st.sampled_from(ARMS))
def test_random_stable_loops_margins_and_bandwidth_equal_python_control(
    p: Any, name: str, arm: str
) -> None:
    m = sbw.margins(p, name, arm)
    assume(m["stable"] and m["pm_deg"] is not None)
    check_margins_against_python_control(p, name, arm)
    got = sbw.loop_bandwidth(p, name, arm)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # python-control on ill-conditioned polynomials
        want = ctl_bandwidth_hz(il.loop(p, name, arm))
    if got is not None:
        assert abs(got / want - 1.0) <= BW_RTOL  # 1 %


@settings(max_examples=40)
@given(
    p=physical_params(),
    name=st.sampled_from(LOOPS),
    arm=st.sampled_from(ARMS),
    setting=st.sampled_from(SETTINGS),
    boost=st.floats(0.5, 30.0),
)
def test_random_loops_stability_agrees_with_eigenvalues_nyquist_and_pm_sign(
    p: Any, name: str, arm: str, setting: tuple[str, int], boost: float
) -> None:
    # Raise the gains to reach unstable loops too.
    for g in ("kp", "ki"):
        p["gains"]["torque"][g] *= boost
    p["gains"]["position"]["kp"] *= boost
    domain, delay = setting
    m = check_stability(p, name, arm, domain, delay)
    # Where the margins' signs decide stability, they agree with it.
    check_margin_signs(p, name, arm, m)


@each(("controller", ["open_loop", "torque", "position"]), "arm")
def test_contact_loop_is_the_closed_haptic_loop_with_the_arm(controller: str, arm: str) -> None:
    # L_d = (c_arm + k_arm s) θ_s/M_arm of the closed haptic loop (24):
    # rebuilt here from haptic_state_space's θ_s, ω_s outputs.
    p = sbw.preset("start")
    A, B, C, D, _ = sbw.haptic_state_space(p, controller, arm)
    w = np.logspace(-1, 3, 200)
    c = (p["c_arm"] * C[3] + p["k_arm"] * C[4]).reshape(1, -1)
    h = resolvent(A, B, c, np.zeros((1, 1)), 1j * w)
    got = sbw.loop_freqresp(p, f"L_d_{controller}", arm, w)
    assert rel(got, h) <= 1e-9  # tolerance: 1e-9 relative
    m = sbw.margins(p, f"L_d_{controller}", arm)
    ev = np.linalg.eigvals(A)
    assert np.all(ev.real < 0) == sbw.tracking(p, controller, arm, [1.0])["stable"]
    # 1 + L_d = 0 closes the arm: stable iff the impedance loop is.
    assert m["stable"] == (m["closed_loop_unstable"] == 0)


@each(("controller,outer", [("open_loop", "L_O"), ("torque", "L_o_M"), ("position", "L_o_theta")]), "arm", "domain,delay")
def test_haptic_loop_has_the_outer_loops_stability(
    controller: str, outer: str, arm: str, domain: str, delay: int
) -> None:
    p = sbw.preset("chugh2018")
    A, _, _, _, dt = sbw.haptic_state_space(p, controller, arm, domain, delay)
    ev = np.linalg.eigvals(A)
    stable = bool(np.all(np.abs(ev) < 1.0)) if dt else bool(np.all(ev.real < 0.0))
    assert stable == sbw.margins(p, outer, arm, domain, delay)["stable"]


@pytest.mark.parametrize("controller", ["open_loop", "torque", "position"])
def test_tracking_is_the_ratio_of_closed_loop_responses(controller: str) -> None:
    # Fig. 6 functions from haptic_state_space with scipy: M_arm → outputs.
    p = sbw.preset("chugh2018")
    A, B, C, D, _ = sbw.haptic_state_space(p, controller, "rigid")
    w = np.logspace(-1, 2.5, 100)
    resp = [resolvent(A, B, C[[i]], D[[i]], 1j * w) for i in range(6)]
    m_tb, th, om, r = resp[0], resp[1], resp[2], resp[5]
    t = sbw.tracking(p, controller, "rigid", w)
    haptic = th / r if controller == "position" else m_tb / r
    assert rel(t["haptic"], haptic) <= 1e-9  # 1e-9 relative
    assert rel(t["theta_per_m_tb"], th / m_tb) <= 1e-9
    assert rel(t["omega_per_m_tb"], om / m_tb) <= 1e-9
    # And the open-loop reference haptic function (10) is 1 + Z/(G_ref⁻¹F),
    # Z = J_mot s² + b_mot s, with G_ref⁻¹F from its formula.
    if controller == "open_loop":
        s = 1j * w
        ref = p["reference"]
        wf, df = ref["omega_f"], ref["d_f"]
        g_inv_f = np.polyval(ref["den"], s) / np.polyval(ref["num"], s) * wf**2 / (s**2 + 2 * df * wf * s + wf**2)
        z = p["j_mot"] * s**2 + p["b_mot"] * s
        assert rel(t["haptic"], 1 + z / g_inv_f) <= 1e-9


@pytest.mark.parametrize(
    "call,arg",
    [
        (lambda p: sbw.loop_freqresp(p, "L_x", "none", [1.0]), "loop"),
        (lambda p: sbw.loop_freqresp(p, "L_d", "none", [1.0]), "loop"),
        (lambda p: sbw.loop_freqresp(p, "L_O", "loose", [1.0]), "arm"),
        (lambda p: sbw.loop_freqresp(p, "L_O", "none", [1.0], "z"), "domain"),
        (lambda p: sbw.loop_freqresp(p, "L_O", "none", [1.0], "continuous", 1), "delay_samples"),
        (lambda p: sbw.loop_freqresp(p, "L_O", "none", [1.0], "discrete", -1), "delay_samples"),
        (lambda p: sbw.loop_freqresp(p, "L_O", "none", [1.0], "discrete", 17), "delay_samples"),
        (lambda p: sbw.loop_freqresp(p, "L_O", "none", [np.nan]), "omega"),
        (lambda p: sbw.loop_freqresp(p, "L_O", "none", [0.0]), "omega"),
        (lambda p: sbw.margins(p, "L_d_torque", "none", "discrete"), "domain"),
        (lambda p: sbw.bandwidth(p, "open_loop", "none"), "controller"),
        (lambda p: sbw.tracking(p, "pid", "none", [1.0]), "controller"),
        (lambda p: sbw.tracking(p, "torque", "none", [[1.0]]), "omega"),
        (lambda p: sbw.fig4b(p, [np.inf]), "j_arm"),
    ],
)
def test_bad_arguments_raise_value_error_naming_them(call: Any, arg: str) -> None:
    with pytest.raises(ValueError, match=f"argument `{arg}`"):
        call(sbw.preset("start"))


def test_bad_params_raise_naming_the_field() -> None:
    p = sbw.preset("start")
    p["j_mot"] = -1.0
    with pytest.raises(ValueError, match="j_mot"):
        sbw.margins(p, "L_O", "none")
    with pytest.raises(ValueError, match="j_arm"):
        sbw.fig4b(sbw.preset("start"), [-0.1])
    with pytest.raises(TypeError):
        sbw.margins("start", "L_O", "none")  # type: ignore[arg-type]


def test_margins_dict_has_the_json_keys() -> None:
    m = sbw.margins(sbw.preset("start"), "L_in_theta", "rigid", "discrete", 1)
    for k in ["name", "arm", "domain", "delay_samples", "pm_deg", "gm_upper_db", "gm_lower_db",
              "crossover_hz", "stable", "crossings", "delay_margin_s", "phase_crossings", "nyquist"]:
        assert k in m
    assert (m["name"], m["arm"], m["domain"], m["delay_samples"]) == ("L_in_theta", "rigid", "discrete", 1)
    # The delay margin of a crossover rotates L onto −1: check it on the
    # frequency response, L(ω_c) e^{−jω_c τ} = −1 within 1e-6.
    p = sbw.preset("start")
    for c in m["crossings"]:
        w = 2 * math.pi * c["hz"]
        val = sbw.loop_freqresp(p, "L_in_theta", "rigid", w, "discrete", 1) * np.exp(-1j * w * c["delay_margin_s"])
        assert abs(val + 1.0) <= 1e-6


@pytest.mark.parametrize("name", ["L_in_theta", "L_o_theta"])
def test_margin_signs_are_stability_across_the_gain_margin(name: str) -> None:
    # Scale every position gain of "start" (K_i,θ = 0: one pole at the
    # origin) by k, so L scales by k, through the upper gain margin: the
    # eigenvalue verdict equals the sign of python-control's gain margins
    # (check_margin_signs); both verdicts must occur.
    seen = set()
    for k in np.logspace(-0.5, 1.5, 15):
        p = sbw.preset("start")
        for g in ("kp", "kd", "ki", "kd2"):
            p["gains"]["position"][g] *= float(k)
        m = check_stability(p, name, "rigid", "continuous", 0)
        seen.add(check_margin_signs(p, name, "rigid", m))
    assert {True, False} <= seen
