"""``sbw.sosfilt`` (sbw's own biquad realisations) against ``scipy.signal.sosfilt``.

Tolerances, norm-wise relative over the whole output:

* float64, every realisation: 1e-10 (observed: DF2T bit-identical to scipy,
  which is a DF2T too; DF1 and SVF ≤ 3e-12 on the reference's 1.2 Hz poles
  at 1 kHz, ~1e-15 elsewhere).
* float32 SVF: 2e-5 on ``G_ref`` (observed ~1.5e-6): the robust realisation
  for poles near z = 1.
* float32 DF2T / DF1: 5e-3 on ``G_ref`` (observed ~1.4e-3): their round-off
  grows like 1/(ωT)², which is why sbw steps the reference in SVF form. On
  the other designs (``G_ref⁻¹F``, F, F·s, F·s², a Butterworth) every
  float32 form is within 5e-4 (observed: DF2T / DF1 ≤ 1.4e-4, SVF ≤ 5e-6).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import signal

import sbw
from conftest import assert_rel

REALISATIONS = ["df2t", "df1", "svf"]
FILTERS = ["lowpass", "lowpass_derivative", "lowpass_second_derivative"]


def signals(ts: float = 1e-3) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(20180704)
    t = np.arange(30_000) * ts
    return {
        "noise": rng.standard_normal(t.size),
        # 0.1 → 10 Hz log chirp, 0.1 rad: the steering range of interest.
        "chirp": 0.1 * signal.chirp(t, 0.1, t[-1], 10.0, method="logarithmic"),
        "steps": np.repeat(rng.uniform(-1.0, 1.0, t.size // 1000), 1000),
    }


def designs(p: Any) -> dict[str, np.ndarray]:
    out = {w: sbw.sos_reference(p, w) for w in ["g_ref", "g_ref_inv_f"]}
    out.update({f: sbw.sos_filter(f, p) for f in FILTERS})
    out["butter8"] = signal.butter(8, 0.1, output="sos")
    return out


@pytest.mark.parametrize("realisation", REALISATIONS)
@pytest.mark.parametrize("design", ["g_ref", "g_ref_inv_f", *FILTERS, "butter8"])
def test_float64_matches_scipy(start: Any, design: str, realisation: str) -> None:
    sos = designs(start)[design]
    for name, x in signals().items():
        y = sbw.sosfilt(sos, x, realisation)
        assert y.dtype == np.float64 and y.shape == x.shape
        assert_rel(y, signal.sosfilt(sos, x), 1e-10, f"{design} {realisation} {name}")


def test_df2t_float64_is_scipy_bit_for_bit(start: Any) -> None:
    for sos in designs(start).values():
        x = signals()["noise"]
        np.testing.assert_array_equal(sbw.sosfilt(sos, x), signal.sosfilt(sos, x))


def test_float32_svf_is_robust_for_the_reference(start: Any) -> None:
    sos = sbw.sos_reference(start, "g_ref")
    for name, x in signals().items():
        want = signal.sosfilt(sos, x)
        y_svf = sbw.sosfilt(sos, x, "svf", "float32")
        assert y_svf.dtype == np.float32 and y_svf.shape == x.shape
        e_svf = assert_rel(y_svf.astype(np.float64), want, 2e-5, f"svf {name}")
        for r in ["df2t", "df1"]:
            y = sbw.sosfilt(sos, x, r, "float32")
            e = assert_rel(y.astype(np.float64), want, 5e-3, f"{r} {name}")
            assert e_svf < e, f"{name}: svf {e_svf:.1e} should beat {r} {e:.1e}"


@pytest.mark.parametrize("realisation", REALISATIONS)
@pytest.mark.parametrize("design", ["g_ref_inv_f", *FILTERS, "butter8"])
def test_float32_well_conditioned_designs(start: Any, design: str, realisation: str) -> None:
    sos = designs(start)[design]
    for name, x in signals().items():
        y = sbw.sosfilt(sos, x, realisation, "float32")
        assert_rel(y.astype(np.float64), signal.sosfilt(sos, x), 5e-4, f"{design} {name}")


def stable_sections(draw: Any, n: int) -> np.ndarray:
    rows = []
    for _ in range(n):
        if draw(st.booleans()):  # complex pole pair
            r = draw(st.floats(0.0, 0.995))
            th = draw(st.floats(0.0, np.pi))
            a = [1.0, -2.0 * r * np.cos(th), r * r]
        else:  # two real poles
            p1, p2 = draw(st.floats(-0.995, 0.995)), draw(st.floats(-0.995, 0.995))
            a = [1.0, -(p1 + p2), p1 * p2]
        b = [draw(st.floats(-2.0, 2.0)) for _ in range(3)]
        rows.append(b + a)
    return np.array(rows)


@st.composite
def sos_and_signal(draw: Any) -> tuple[np.ndarray, np.ndarray]:
    sos = stable_sections(draw, draw(st.integers(1, 5)))
    seed = draw(st.integers(0, 2**32 - 1))
    x = np.random.default_rng(seed).standard_normal(draw(st.integers(1, 3000)))
    return sos, x


@given(case=sos_and_signal(), realisation=st.sampled_from(REALISATIONS))
def test_random_stable_cascades_match_scipy(
    case: tuple[np.ndarray, np.ndarray], realisation: str
) -> None:
    sos, x = case
    want = signal.sosfilt(sos, x)
    got = sbw.sosfilt(sos, x, realisation)
    # Relative to the larger of the output and input norms: round-off is of
    # the size of the signals inside the cascade, so an output far smaller
    # than its input (a near-zero numerator, a deep notch) is compared in
    # absolute terms. Poles up to |z| = 0.995 over five sections stay far
    # below 1e-10.
    scale = max(float(np.linalg.norm(want)), float(np.linalg.norm(x)))
    assert float(np.linalg.norm(got - want)) <= 1e-10 * scale


def test_array_likes_and_layouts(start: Any) -> None:
    sos = sbw.sos_reference(start, "g_ref_inv_f")
    x = signals()["chirp"][:2000]
    want = sbw.sosfilt(sos, x)
    np.testing.assert_array_equal(sbw.sosfilt(sos.tolist(), x.tolist()), want)
    np.testing.assert_array_equal(sbw.sosfilt(np.asfortranarray(sos), x), want)
    strided = np.zeros(2 * x.size)
    strided[::2] = x
    np.testing.assert_array_equal(sbw.sosfilt(sos, strided[::2]), want)
    # float32 input is widened, integers are converted
    x32 = x.astype(np.float32)
    np.testing.assert_array_equal(sbw.sosfilt(sos, x32), sbw.sosfilt(sos, x32.astype(np.float64)))
    np.testing.assert_array_equal(sbw.sosfilt(sos, [1, 0, 0]), sbw.sosfilt(sos, [1.0, 0.0, 0.0]))


def test_empty_signal_and_nan_propagation(start: Any) -> None:
    sos = sbw.sos_filter("lowpass", start)
    assert sbw.sosfilt(sos, np.zeros(0)).shape == (0,)
    y = sbw.sosfilt(sos, [1.0, np.nan, 1.0])
    assert np.isfinite(y[0]) and np.isnan(y[1:]).all()  # data, not an error (as scipy)


def test_direct_forms_accept_unstable_sections_like_scipy() -> None:
    sos = np.array([[1.0, 0.0, 0.0, 1.0, -2.0, 1.0]])  # double pole at z = 1
    x = np.ones(10)
    for r in ["df2t", "df1"]:
        np.testing.assert_allclose(sbw.sosfilt(sos, x, r), signal.sosfilt(sos, x))


def test_threads_share_nothing(start: Any) -> None:
    """The loop runs without the GIL: concurrent calls give the serial results."""
    sos = sbw.sos_reference(start, "g_ref")
    xs = [np.random.default_rng(i).standard_normal(200_000) for i in range(8)]
    serial = [sbw.sosfilt(sos, x, "svf") for x in xs]
    with ThreadPoolExecutor(max_workers=4) as pool:
        parallel = list(pool.map(lambda x: sbw.sosfilt(sos, x, "svf"), xs))
    for a, b in zip(serial, parallel):
        np.testing.assert_array_equal(a, b)


# ---------------------------------------------------------------- errors

LP = np.array([[0.1, 0.2, 0.1, 1.0, -0.5, 0.1]])


@pytest.mark.parametrize(
    ("sos", "message"),
    [
        (np.zeros((2, 5)), r"must have shape \(n_sections, 6\), got \(2, 5\)"),
        (np.zeros(6), r"must have shape \(n_sections, 6\), got \(6,\)"),
        (np.zeros((1, 1, 6)), r"must have shape \(n_sections, 6\), got \(1, 1, 6\)"),
        (np.zeros((0, 6)), "must have at least one section"),
        (np.array([[0.1, 0.2, 0.1, 2.0, -0.5, 0.1]]), "row 0 has a0 = 2"),
        (np.vstack([LP, [[0.1, 0.2, 0.1, 0.0, -0.5, 0.1]]]), "row 1 has a0 = 0"),
        (np.array([[np.nan, 0.2, 0.1, 1.0, -0.5, 0.1]]), "row 0 contains non-finite"),
        (np.array([[0.1, 0.2, 0.1, 1.0, np.inf, 0.1]]), "row 0 contains non-finite"),
    ],
)
def test_bad_sos(sos: np.ndarray, message: str) -> None:
    for r in REALISATIONS:
        with pytest.raises(ValueError, match=f"argument `sos`: {message}"):
            sbw.sosfilt(sos, np.ones(4), r)


@pytest.mark.parametrize(
    "a", [[-2.0, 1.0], [0.0, 1.0], [0.0, -1.01], [1.5, 0.4], [-1.9, 0.9]]
)
def test_svf_rejects_sections_that_are_not_strictly_stable(a: list[float]) -> None:
    sos = np.vstack([LP, [[1.0, 0.0, 0.0, 1.0, *a]]])
    with pytest.raises(ValueError, match="argument `sos`: row 1 is not strictly stable"):
        sbw.sosfilt(sos, np.ones(4), "svf")


@pytest.mark.parametrize("x", [np.ones((2, 3)), np.float64(1.0)])
def test_x_must_be_one_dimensional(x: Any) -> None:
    with pytest.raises(ValueError, match="argument `x`: must be a 1-D array"):
        sbw.sosfilt(LP, x)


def test_unknown_realisation_and_dtype() -> None:
    with pytest.raises(ValueError, match="argument `realisation`: unknown realisation 'tdf2'"):
        sbw.sosfilt(LP, np.ones(3), "tdf2")
    with pytest.raises(ValueError, match="argument `dtype`: unknown dtype 'float16'"):
        sbw.sosfilt(LP, np.ones(3), dtype="float16")
