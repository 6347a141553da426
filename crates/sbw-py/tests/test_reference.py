"""Reference cascades ``G_ref`` (7), ``G_ref⁻¹F`` (8) and the filters of (29)
against an independent bilinear transform, factor by factor.

The independent construction follows the conventions documented in
``sbw_core::reference``: the quartic denominator is split into its two
quadratic factors (yaw: lower natural frequency, pinion: higher) from
``numpy.roots``; every factor is mapped by the bilinear transform with
``K = 2/T_s``, except the filter denominator ``s² + 2 D_f ω_f s + ω_f²``,
which is pre-warped at ``ω_f`` (``K_f = ω_f / tan(ω_f T_s/2)``). A factor
``p(s)`` of degree ≤ 2 is mapped alone as ``scipy.signal.bilinear(p, [1], fs)``
(``fs = K/2``), i.e. ``p(s)/(1 + z⁻¹)²``; the ``(1 + z⁻¹)²`` cancels in each
ratio of two factors, which is what lets numerator and denominator use
different ``K``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy import signal

import sbw
from conftest import assert_rel

HZ_LOW = np.array([0.05, 0.1, 0.3, 0.5, 1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0])
HZ_ALL = np.concatenate([HZ_LOW, [10.0, 20.0, 50.0, 100.0, 200.0]])


def factor_response(p: np.ndarray, k: float, theta: np.ndarray) -> np.ndarray:
    """``p(s)/(1 + z⁻¹)²`` at ``s = K(1 − z⁻¹)/(1 + z⁻¹)``, ``z = e^{jθ}``."""
    p2 = np.zeros(3)
    p2[3 - len(p) :] = p
    b, a = signal.bilinear(p2, [1.0], fs=k / 2.0)
    _, h = signal.freqz(b, a, worN=theta)
    return np.asarray(h)


def quadratic_factors(den: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """Monic (yaw, pinion) quadratics of the quartic, by natural frequency."""
    roots = np.roots(den)
    upper = sorted((r for r in roots if r.imag > 0), key=abs)
    assert len(upper) == 2, "the reference poles are two complex pairs"
    return tuple(np.real(np.poly([r, r.conjugate()])) for r in upper)


def independent(p: Any, which: str, theta: np.ndarray) -> np.ndarray:
    ref, ts = p["reference"], p["ts"]
    k = 2.0 / ts
    wf, df = ref["omega_f"], ref["d_f"]
    kf = wf / np.tan(wf * ts / 2.0)
    yaw, pinion = quadratic_factors(ref["den"])
    num = np.asarray(ref["num"]) / ref["num"][0]  # monic zero factor
    gain = ref["num"][0] / ref["den"][0]
    g = gain * factor_response(num, k, theta) / (
        factor_response(yaw, k, theta) * factor_response(pinion, k, theta)
    )
    if which == "g_ref":
        return g
    f = factor_response(np.array([wf * wf]), kf, theta) / factor_response(
        np.array([1.0, 2.0 * df * wf, wf * wf]), kf, theta
    )
    return f / g if which == "g_ref_inv_f" else f


def sos_response(sos: np.ndarray, theta: np.ndarray) -> np.ndarray:
    _, h = signal.sosfreqz(sos, worN=theta)
    return np.asarray(h)


def continuous(p: Any, which: str, w: np.ndarray) -> np.ndarray:
    ref = p["reference"]
    _, g = signal.freqs(ref["num"], ref["den"], worN=w)
    if which == "g_ref":
        return np.asarray(g)
    wf, df = ref["omega_f"], ref["d_f"]
    _, f = signal.freqs([wf * wf], [1.0, 2.0 * df * wf, wf * wf], worN=w)
    return np.asarray(f / g)


@pytest.mark.parametrize("which", ["g_ref", "g_ref_inv_f"])
def test_sos_layout(start: Any, which: str) -> None:
    sos = sbw.sos_reference(start, which)
    assert sos.shape == (2, 6) and sos.dtype == np.float64
    np.testing.assert_array_equal(sos[:, 3], 1.0)
    # Stable: every pole inside the unit circle (scipy's own zpk view).
    _, poles, _ = signal.sos2zpk(sos)
    assert np.all(np.abs(poles) < 1.0)


def test_default_is_g_ref(start: Any) -> None:
    np.testing.assert_array_equal(sbw.sos_reference(start), sbw.sos_reference(start, "g_ref"))


@pytest.mark.parametrize("which", ["g_ref", "g_ref_inv_f"])
@pytest.mark.parametrize("ts", [1e-3, 2e-4, 4e-3])
def test_matches_the_independent_factor_bilinear(start: Any, which: str, ts: float) -> None:
    """Same discretisation, computed independently: equal to round-off,
    1e-9 relative over 0.05-200 Hz (below 0.4 Nyquist). The limit is the
    conditioning of evaluating a biquad with poles at |z − 1| ≈ ωT, ~eps/(ωT)²:
    observed 2e-12 at 1 kHz, 5e-10 at 5 kHz."""
    start["ts"] = ts
    hz = HZ_ALL[HZ_ALL < 0.4 / (2.0 * ts)]
    theta = 2.0 * np.pi * hz * ts
    got = sos_response(sbw.sos_reference(start, which), theta)
    want = independent(start, which, theta)
    assert_rel(got, want, 1e-9, which)
    np.testing.assert_allclose(got, want, rtol=1e-9)  # point-wise too


@pytest.mark.parametrize(("which", "rtol"), [("g_ref", 5e-4), ("g_ref_inv_f", 2e-3)])
def test_tracks_the_continuous_reference_at_low_frequency(start: Any, which: str, rtol: float) -> None:
    """0.05-5 Hz at 1 kHz: bilinear warping ≈ (ωT)²/12 plus resonance
    sensitivity; F's corner is exact by the pre-warp."""
    w = 2.0 * np.pi * HZ_LOW
    got = sos_response(sbw.sos_reference(start, which), w * start["ts"])
    want = continuous(start, which, w)
    np.testing.assert_allclose(got, want, rtol=rtol)


def test_dc_gains_are_the_reference_stiffness(start: Any) -> None:
    ref = start["reference"]
    c_ref = ref["den"][4] / ref["num"][2]
    for which, want in [("g_ref", 1.0 / c_ref), ("g_ref_inv_f", c_ref)]:
        dc = sos_response(sbw.sos_reference(start, which), np.array([0.0]))[0]
        # Evaluating at z = 1 sums the coefficients: 1 + a1 + a2 ≈ 1e-4 for the
        # 1.2 Hz yaw pair at 1 kHz costs ~4 digits of the evaluation itself.
        np.testing.assert_allclose(dc.real, want, rtol=1e-10)
        assert abs(dc.imag) < 1e-15


def test_product_is_the_filter(start: Any) -> None:
    theta = 2.0 * np.pi * HZ_ALL * start["ts"]
    prod = sos_response(sbw.sos_reference(start, "g_ref"), theta) * sos_response(
        sbw.sos_reference(start, "g_ref_inv_f"), theta
    )
    f = sos_response(sbw.sos_filter("lowpass", start), theta)
    np.testing.assert_allclose(prod, f, rtol=1e-10)


def test_bad_which(start: Any) -> None:
    with pytest.raises(ValueError, match="argument `which`: unknown reference 'G_ref'"):
        sbw.sos_reference(start, "G_ref")


# ------------------------------------------------------------ filters (29)


def test_lowpass_is_scipy_bilinear_prewarped(start: Any) -> None:
    ref, ts = start["reference"], start["ts"]
    wf, df = ref["omega_f"], ref["d_f"]
    # Pre-warping at ω_f is scipy's bilinear at fs_eff = ω_f / (2 tan(ω_f T/2)).
    fs_eff = wf / (2.0 * np.tan(wf * ts / 2.0))
    b, a = signal.bilinear([wf * wf], [1.0, 2.0 * df * wf, wf * wf], fs=fs_eff)
    want = np.concatenate([b / a[0], a / a[0]])[None, :]
    got = sbw.sos_filter("lowpass", start)
    assert got.shape == (1, 6)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
    # exact at the corner: F(jω_f) = −j/(2 D_f)
    h = sos_response(got, np.array([wf * ts]))[0]
    np.testing.assert_allclose([h.real, h.imag], [0.0, -0.5 / df], atol=1e-12)


def bilinear_poly(p: np.ndarray, k: float) -> np.ndarray:
    """``Σ p_i K^i (1 − z⁻¹)^i (1 + z⁻¹)^(2−i)`` as ``[c0, c1, c2]`` in z⁻¹
    (``p = [p2, p1, p0]``), by NumPy convolutions."""
    minus, plus = np.array([1.0, -1.0]), np.array([1.0, 1.0])
    out = np.zeros(3)
    for i, coef in enumerate(p[::-1]):  # i = power of s
        term = np.array([coef * k**i])
        for _ in range(i):
            term = np.convolve(term, minus)
        for _ in range(2 - i):
            term = np.convolve(term, plus)
        out += term
    return out


@pytest.mark.parametrize(
    ("name", "power"), [("lowpass", 0), ("lowpass_derivative", 1), ("lowpass_second_derivative", 2)]
)
@pytest.mark.parametrize("ts", [1e-3, 2e-4])
def test_filters_match_the_independent_factor_bilinear(
    start: Any, name: str, power: int, ts: float
) -> None:
    """F(s)·sᵖ: the numerator ω_f² sᵖ maps with ``K = 2/T`` (exact
    low-frequency slope), the denominator is pre-warped at ω_f; F's own
    numerator is a constant, so its ``K`` does not matter."""
    start["ts"] = ts
    ref = start["reference"]
    wf, df = ref["omega_f"], ref["d_f"]
    kf = wf / np.tan(wf * ts / 2.0)
    num = np.zeros(3)
    num[2 - power] = wf * wf
    n = bilinear_poly(num, 2.0 / ts)
    d = bilinear_poly(np.array([1.0, 2.0 * df * wf, wf * wf]), kf)
    want = np.concatenate([n / d[0], d / d[0]])
    got = sbw.sos_filter(name, start)
    assert got.shape == (1, 6)
    # Coefficients (not responses: a response near z = 1 evaluates the
    # cancelling sum of the coefficients and loses digits of its own).
    np.testing.assert_allclose(got[0], want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    # Against the continuous F(jω)(jω)ᵖ below 5 Hz. The pre-warp makes F exact
    # at ω_f but evaluates its denominator at ω·K_f T/2 ≈ 0.9967 ω at low
    # frequency (1 kHz), so F's small phase lag 2 D_f ω/ω_f is 0.33 % short:
    # ≈ 1e-3 relative at 5 Hz. Hence 2e-3, not the (ωT)²/12 of plain Tustin.
    w = 2.0 * np.pi * HZ_LOW
    h = sos_response(got, w * ts)
    cont = wf * wf / ((1j * w) ** 2 + 2.0 * df * wf * 1j * w + wf * wf) * (1j * w) ** power
    np.testing.assert_allclose(h, cont, rtol=2e-3)


def test_bad_filter_name(start: Any) -> None:
    with pytest.raises(ValueError, match="argument `name`: unknown filter 'F'"):
        sbw.sos_filter("F", start)
