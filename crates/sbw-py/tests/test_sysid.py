"""System identification (SPEC §6) through the bindings.

* ``welch`` / ``csd`` / ``coherence`` equal ``scipy.signal``'s to 1e-10
  relative, on hypothesis-drawn signals and settings; ``h1`` is
  ``csd / welch``.
* ``identify`` recovers known ``J_mot``, ``b_mot`` from closed-loop runs of
  ``sbw.simulate`` for the paper's three tests: within 2 % from ideal
  sensors, inside the reported 95 % intervals with the rig's quantised,
  noisy sensors.
* The coherence gate drops an uncorrelated band; weak or bad data raise.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
import scipy.signal as sig
from hypothesis import given, settings
from hypothesis import strategies as st

import sbw

SCIPY_RTOL = 1e-10  # SPEC §6: equal to scipy to 1e-10 relative


def rel_pointwise(got: np.ndarray, want: np.ndarray) -> float:
    """Largest ``|got − want| / |want|`` over the bins, with bins whose
    reference is rounding noise (``< 1e-12 max |want|``, e.g. the DC bin of
    a mean-detrended boxcar segment) measured against ``max |want|``."""
    scale = np.abs(want)
    floor = 1e-12 * float(np.max(scale))
    return float(np.max(np.abs(got - want) / np.maximum(scale, max(floor, 1e-300))))


@st.composite
def welch_case(draw: Any) -> dict[str, Any]:
    nperseg = draw(st.integers(8, 512))
    n = draw(st.integers(nperseg, 4 * nperseg + 300))
    noverlap = draw(st.one_of(st.none(), st.integers(0, nperseg - 1)))
    nfft = draw(st.one_of(st.none(), st.integers(nperseg, 2 * nperseg)))
    return {
        "n": n,
        "seed": draw(st.integers(0, 2**32 - 1)),
        "kw": {
            "fs": draw(st.floats(0.5, 5000.0)),
            "nperseg": nperseg,
            "noverlap": noverlap,
            "nfft": nfft,
            "window": draw(st.sampled_from(["hann", "boxcar"])),
            "detrend": draw(st.sampled_from(["constant", "linear", False])),
        },
        "scaling": draw(st.sampled_from(["density", "spectrum"])),
    }


def signals(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n) + 0.3 * np.arange(n) / n  # with a trend
    y = sig.lfilter([0.2, 0.1], [1.0, -0.6], x) + 0.5 * rng.standard_normal(n)
    return x, y


@settings(max_examples=60)
@given(c=welch_case())
def test_spectra_equal_scipy(c: dict[str, Any]) -> None:
    x, y = signals(c["n"], c["seed"])
    kw, scaling = c["kw"], c["scaling"]
    f, pxx = sbw.welch(x, scaling=scaling, **kw)
    f_s, pxx_s = sig.welch(x, scaling=scaling, **kw)
    assert np.array_equal(f, f_s)
    assert rel_pointwise(pxx, pxx_s) <= SCIPY_RTOL
    f, pxy = sbw.csd(x, y, scaling=scaling, **kw)
    _, pxy_s = sig.csd(x, y, scaling=scaling, **kw)
    assert pxy.dtype == np.complex128
    assert rel_pointwise(pxy, pxy_s) <= SCIPY_RTOL  # conj on the first argument, as scipy
    f, cxy = sbw.coherence(x, y, **kw)
    with np.errstate(invalid="ignore", divide="ignore"):  # 0/0 at a zero bin
        _, cxy_s = sig.coherence(x, y, **kw)
    # Coherence is 0/0 where an auto-spectrum is rounding noise.
    ok = (pxx_s := sig.welch(x, **kw)[1]) > 1e-12 * pxx_s.max()
    assert rel_pointwise(cxy[ok], cxy_s[ok]) <= SCIPY_RTOL


def test_csd_conjugates_the_first_argument() -> None:
    # y is x delayed by one sample: csd(x, y)/welch(x) = e^{−jω} (phase lag).
    rng = np.random.default_rng(3)
    x = rng.standard_normal(20000)
    y = np.concatenate([[0.0], x[:-1]])
    f, pxy = sbw.csd(x, y, fs=1.0, nperseg=256)
    _, pxx = sbw.welch(x, fs=1.0, nperseg=256)
    h = pxy / pxx
    k = slice(5, 60)
    assert np.allclose(np.angle(h[k]), -2 * np.pi * f[k], atol=0.05)


def test_h1_is_csd_over_welch_and_coherence() -> None:
    x, y = signals(5000, 7)
    r = sbw.h1(x, y, fs=1000.0, nperseg=512)
    _, pxy = sig.csd(x, y, fs=1000.0, nperseg=512)
    _, pxx = sig.welch(x, fs=1000.0, nperseg=512)
    _, cxy = sig.coherence(x, y, fs=1000.0, nperseg=512)
    assert rel_pointwise(r["h"], pxy / pxx) <= SCIPY_RTOL
    assert rel_pointwise(r["coherence"], cxy) <= SCIPY_RTOL
    assert r["segments"] == (5000 - 256) // 256


@pytest.mark.parametrize(
    "call,arg",
    [
        (lambda x: sbw.welch(x, nperseg=4096), "nperseg"),
        (lambda x: sbw.welch(x, nperseg=64, noverlap=64), "noverlap"),
        (lambda x: sbw.welch(x, nperseg=64, nfft=32), "nfft"),
        (lambda x: sbw.welch(x, nperseg=64, window="flattop"), "window"),
        (lambda x: sbw.welch(x, nperseg=64, detrend="quadratic"), "detrend"),
        (lambda x: sbw.welch(x, nperseg=64, scaling="psd"), "scaling"),
        (lambda x: sbw.welch(x, fs=-1.0, nperseg=64), "fs"),
        (lambda x: sbw.welch(np.vstack([x, x]), nperseg=64), "x"),
        (lambda x: sbw.csd(x, x[:-1], nperseg=64), "y"),
        (lambda x: sbw.csd(x, np.where(np.arange(x.size) == 9, np.nan, x), nperseg=64), "y"),
        (lambda x: sbw.identify(x, x, "wobble", 1000.0, 64), "test"),
        (lambda x: sbw.identify(x, x, "reference", 1000.0, 64), "c_ref"),
        (lambda x: sbw.identify(x, x, "passive", 1000.0, 64, c_ref=1.0, k_ref=0.1), "c_ref"),
        (lambda x: sbw.identify(x, x, "passive", 1000.0, 64, coherence_min=1.5), "coherence_min"),
        (lambda x: sbw.identify(x, x, "motor", 1000.0, 64, wheel={"j_s": 0.04}), "wheel"),
    ],
)
def test_bad_arguments_raise_value_error_naming_them(call: Any, arg: str) -> None:
    x = np.random.default_rng(0).standard_normal(1000)
    with pytest.raises(ValueError, match=f"argument `{arg}`"):
        call(x)


# ---------------------------------------------------------------------------
# The paper's three tests on sbw.simulate data
# ---------------------------------------------------------------------------

FS = 1000.0
TOL_IDEAL = 0.02  # noise-free recovery within 2 %
N_CASES = 4  # random true (J_mot, b_mot) per test (sbw-core's tests/sysid.rs runs 10)
# Of the 2 × N_CASES = 8 intervals of one test at most this many may miss
# the true value (expected 0.4 for calibrated 95 % intervals; P(≥ 2 misses)
# = 5.7 %, P(≥ 3) = 0.6 % for Binomial(8, 0.05)). The seeds are fixed.
MISSES_ALLOWED = 2


def true_values(i: int) -> tuple[float, float]:
    """Log-uniform in the SPEC §7 ranges J_mot 0.002-0.03, b_mot 0.01-0.5."""
    r = np.random.default_rng(0x5B1D + i)
    j = math.exp(r.uniform(math.log(0.002), math.log(0.03)))
    b = math.exp(r.uniform(math.log(0.01), math.log(0.5)))
    return j, b


def plant(j: float, b: float) -> Any:
    p = sbw.preset("start")
    p["j_mot"], p["b_mot"] = j, b
    return p


def run_test(test: str, p: Any, sensors: str, seed: int) -> dict[str, Any]:
    """One identification experiment, simulated and fitted (module docs of
    ``sbw_analysis::sysid`` and ``tests/sysid.rs`` for the set-up)."""
    noise = {"torque_noise": 5e-3, "angle_noise": 1e-4} if sensors == "rig" else {}
    if test == "passive":
        # (a) motor off, the driver excites through the arm's impedance;
        # M_tb → θ_mot, model (5).
        r = sbw.simulate(p, "none", "impedance", {"kind": "noise", "rms": 0.2, "cutoff_hz": 8.0},
                         60.0, seed=seed, sensors=sensors, **noise)
        return sbw.identify(r["measurement.m_tb"], r["measurement.theta_mot"], "passive", FS, 8192,
                            f_min=2.5, f_max=60.0)
    if test == "reference":
        # (b) M_mot = c_ref θ_mot + k_ref ω_mot (the drive's ω_mot), driver
        # excitation; M_mot → M_tb, model (6) with the sampled-data terms.
        r = sbw.simulate(p, "reference", "impedance", {"kind": "noise", "rms": 0.1, "cutoff_hz": 8.0},
                         60.0, seed=seed, sensors=sensors, c_ref=12.0, k_ref=0.2, **noise)
        return sbw.identify(r["command.m_mot"], r["measurement.m_tb"], "reference", FS, 8192,
                            c_ref=12.0, k_ref=0.2, k_tb=p["k_tb"], f_min=1.0, f_max=30.0)
    # (c) hands off, motor-torque excitation; M_mot → θ_mot with the wheel
    # side known, −1/(J s² + b s + Q).
    r = sbw.simulate(p, "motor", "hands_off", {"kind": "noise", "rms": 0.3, "cutoff_hz": 20.0},
                     60.0, seed=seed, sensors=sensors, **noise)
    wheel = {k: p[k] for k in ("j_s", "b_s", "c_tb", "k_tb")}
    return sbw.identify(r["command.m_mot"], r["measurement.theta_mot"], "motor", FS, 8192,
                        wheel=wheel, f_min=2.5, f_max=60.0)


@pytest.mark.parametrize("test", ["passive", "reference", "motor"])
def test_identification_recovers_known_motor_parameters(test: str) -> None:
    misses, table = 0, []
    for i in range(N_CASES):
        j, b = true_values(i)
        p = plant(j, b)
        ideal = run_test(test, p, "ideal", 100 + i)
        ej, eb = ideal["j_mot"] / j - 1.0, ideal["b_mot"] / b - 1.0
        assert abs(ej) <= TOL_IDEAL and abs(eb) <= TOL_IDEAL, (test, i, j, b, ej, eb)  # 2 %
        rig = run_test(test, p, "rig", 200 + i)
        lo_j, hi_j = rig["j_mot_ci"]
        lo_b, hi_b = rig["b_mot_ci"]
        misses += int(not lo_j <= j <= hi_j) + int(not lo_b <= b <= hi_b)
        assert rig["bins_used"] >= 10 and np.count_nonzero(rig["used"]) == rig["bins_used"]
        table.append((j, b, ideal["j_mot"], ideal["b_mot"], rig["j_mot_ci"], rig["b_mot_ci"]))
    assert misses <= MISSES_ALLOWED, (test, misses, table)


def test_lumped_motor_test_identifies_the_total_inertia() -> None:
    # (c) in the paper's form −1/(J s² + b s): below the torsion mode it
    # measures J_mot + J_s, b_mot + b_s (sbw_analysis::sysid::models docs), on a
    # light wheel and stiff bar where that band is wide enough (1.2-3.25 Hz).
    j, b = 0.0045, 0.09
    p = plant(j, b)
    p["j_s"], p["c_tb"] = 0.02, 2000.0
    r = sbw.simulate(p, "motor", "hands_off", {"kind": "noise", "rms": 0.3, "cutoff_hz": 20.0},
                     120.0, seed=5, sensors="ideal")
    fit = sbw.identify(r["command.m_mot"], r["measurement.theta_mot"], "motor", FS, 32768,
                       f_min=40 * FS / 32768, f_max=3.0)
    assert abs(fit["j_mot"] / (j + p["j_s"]) - 1.0) <= 0.02  # 2 %
    assert abs(fit["b_mot"] / (b + p["b_s"]) - 1.0) <= 0.02


def test_model_and_mask_are_consistent() -> None:
    p = plant(0.0045, 0.09)
    fit = run_test("passive", p, "ideal", 1)
    f, h, used = fit["freqs"], fit["h"], fit["used"]
    assert np.all(fit["coherence"][used] >= 0.95)
    assert np.all((f[used] >= 2.5) & (f[used] <= 60.0))
    assert np.all(fit["weight"][~used] == 0.0) and np.all(fit["weight"][used] > 0.0)
    # The model column is (5) at the fitted values: 1/(J s² + b s).
    s = 2j * np.pi * f[1:]
    assert np.allclose(fit["model"][1:], 1.0 / (fit["j_mot"] * s**2 + fit["b_mot"] * s), rtol=1e-12)
    assert math.isnan(fit["model"][0].real)
    # And it fits: log-gain and phase residuals of a few percent at most.
    assert np.max(np.abs(np.log(h[used] / fit["model"][used]))) < 0.05


def test_coherence_gate_removes_an_uncorrelated_band() -> None:
    # Passive test; strong noise uncorrelated with the input is added to the
    # output in 20-30 Hz, so those bins lose coherence and must not be fitted.
    p = plant(0.0045, 0.09)
    r = sbw.simulate(p, "none", "impedance", {"kind": "noise", "rms": 0.2, "cutoff_hz": 8.0},
                     60.0, seed=3, sensors="ideal")
    u, y = r["measurement.m_tb"], r["measurement.theta_mot"]
    rng = np.random.default_rng(9)
    bp = sig.butter(4, [20.0, 30.0], btype="bandpass", fs=FS, output="sos")
    y_noisy = y + sig.sosfilt(bp, rng.standard_normal(y.size)) * 200 * np.std(np.diff(y))
    clean = sbw.identify(u, y, "passive", FS, 8192, f_min=2.5, f_max=60.0)
    noisy = sbw.identify(u, y_noisy, "passive", FS, 8192, f_min=2.5, f_max=60.0)
    band = (noisy["freqs"] >= 21.0) & (noisy["freqs"] <= 29.0)
    assert np.all(clean["used"][band])  # used without the noise
    assert not np.any(noisy["used"][band])  # gated out with it
    assert np.all(noisy["coherence"][noisy["used"]] >= 0.95)
    assert noisy["bins_used"] < clean["bins_used"]
    # The remaining bins still identify the motor.
    assert abs(noisy["j_mot"] / 0.0045 - 1.0) <= TOL_IDEAL
    assert abs(noisy["b_mot"] / 0.09 - 1.0) <= TOL_IDEAL


def test_weak_excitation_and_short_logs_are_errors_not_fits() -> None:
    p = plant(0.0045, 0.09)
    r = sbw.simulate(p, "none", "impedance", {"kind": "noise", "rms": 0.2, "cutoff_hz": 8.0},
                     10.0, seed=3, sensors="ideal")
    u, y = r["measurement.m_tb"], r["measurement.theta_mot"]
    with pytest.raises(ValueError, match="too weak to identify"):
        # Output drowned in noise: no bin passes the gate.
        noise = np.random.default_rng(1).standard_normal(y.size)
        sbw.identify(u, noise, "passive", FS, 1024, f_min=2.5, f_max=60.0)
    with pytest.raises(ValueError, match="argument `nperseg`"):
        sbw.identify(u[:500], y[:500], "passive", FS, 1024)
    with pytest.raises(ValueError, match="argument `u`"):
        sbw.identify(np.where(np.arange(u.size) == 3, np.inf, u), y, "passive", FS, 1024)
