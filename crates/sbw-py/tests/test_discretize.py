"""``sbw.discretize`` against ``scipy.signal.cont2discrete``.

Tolerance (SPEC §2): each discrete matrix within 1e-10 norm-wise relative
(``‖got − want‖_F ≤ 1e-10 ‖want‖_F``). Pre-warped Tustin at ω₀ is scipy's
bilinear at the effective step ``dt_eff = 2 tan(ω₀ dt/2)/ω₀``.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import signal

import sbw
from conftest import assert_rel
from test_plant import CONFIGS, spec_params

RTOL = 1e-10


def scipy_c2d(
    ss: tuple[np.ndarray, ...], dt: float, method: str, prewarp: float | None = None
) -> tuple[np.ndarray, ...]:
    if prewarp is not None:
        dt = 2.0 * np.tan(prewarp * dt / 2.0) / prewarp
    ad, bd, cd, dd, _ = signal.cont2discrete(ss, dt, method=method)
    return ad, bd, cd, dd


def check(ss: tuple[np.ndarray, ...], dt: float, method: str, prewarp: float | None = None) -> float:
    got = sbw.discretize(*ss, dt, method=method, prewarp=prewarp)
    want = scipy_c2d(ss, dt, "zoh" if method == "zoh" else "bilinear", prewarp)
    worst = 0.0
    for name, g, w in zip(["Ad", "Bd", "Cd", "Dd"], got, want):
        assert g.dtype == np.float64 and g.shape == w.shape
        worst = max(worst, assert_rel(g, w, RTOL, f"{method} {name}"))
    return worst


@pytest.mark.parametrize("config", CONFIGS)
@pytest.mark.parametrize("dt", [1e-4, 1e-3, 1e-2])
@pytest.mark.parametrize("method", ["zoh", "tustin"])
def test_plant_matches_scipy(start: Any, config: str, dt: float, method: str) -> None:
    check(sbw.plant_state_space(start, config), dt, method)


@pytest.mark.parametrize("config", CONFIGS)
@pytest.mark.parametrize("w0", [1.0, 200.0, 2500.0])
def test_prewarped_tustin_matches_scipy_at_dt_eff(start: Any, config: str, w0: float) -> None:
    check(sbw.plant_state_space(start, config), 1e-3, "tustin", prewarp=w0)


def test_zoh_with_many_squarings(start: Any) -> None:
    # ‖A dt‖₁ ≈ 5e3 at dt = 0.01 for the stiff torsion bar: ~14 squarings.
    check(sbw.plant_state_space(start, "hands_off"), 0.01, "zoh")


def test_default_method_is_zoh(start: Any) -> None:
    ss = sbw.plant_state_space(start, "rigid")
    for g, w in zip(sbw.discretize(*ss, 1e-3), sbw.discretize(*ss, 1e-3, "zoh")):
        np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize("shape", [(1, 1, 1), (3, 1, 2), (2, 4, 1), (5, 3, 3), (6, 0, 2), (2, 2, 0)])
@pytest.mark.parametrize("method", ["zoh", "tustin"])
def test_arbitrary_shapes(shape: tuple[int, int, int], method: str) -> None:
    n, m, p = shape
    rng = np.random.default_rng(n * 100 + m * 10 + p)
    a = rng.standard_normal((n, n)) - 2.0 * np.eye(n)
    ss = (a, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m)))
    check(ss, 0.05, method)


def test_array_likes_and_memory_layouts() -> None:
    a = np.array([[0.0, 1.0], [-4.0, -0.5]])  # exact in float32 too
    b = np.array([[0.0], [1.0]])
    c = np.array([[1.0, 0.0]])
    d = np.zeros((1, 1))
    want = sbw.discretize(a, b, c, d, 0.1, "tustin")
    # lists, ints, Fortran order and strided views give the same result
    a_f = np.asfortranarray(a)
    a_strided = np.zeros((4, 4))[::2, ::2]
    a_strided[...] = a
    for args in [
        (a.tolist(), b.tolist(), c.tolist(), [[0]]),
        (a_f, b, c, np.zeros((1, 1), dtype=int)),
        (a_strided, b, c, d),
        (a.astype(np.float32), b.astype(np.int32), c, d),
    ]:
        got = sbw.discretize(*args, 0.1, "tustin")
        for g, w in zip(got, want):
            np.testing.assert_allclose(g, w, rtol=1e-15)


@given(
    values=spec_params(),
    config=st.sampled_from(CONFIGS),
    dt=st.floats(1e-4, 5e-3),
    method=st.sampled_from(["zoh", "tustin"]),
)
def test_spec_range_plants_match_scipy(
    values: dict[str, float], config: str, dt: float, method: str
) -> None:
    p: Any = sbw.preset("start")
    p.update(values)
    check(sbw.plant_state_space(p, config), dt, method)


@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 8),
    m=st.integers(1, 4),
    p=st.integers(1, 4),
    dt=st.floats(1e-3, 1.0),
    w0_frac=st.one_of(st.none(), st.floats(0.01, 0.9)),
)
def test_random_models_match_scipy(
    seed: int, n: int, m: int, p: int, dt: float, w0_frac: float | None
) -> None:
    rng = np.random.default_rng(seed)
    # Stable random A with ‖A dt‖ up to ~40 (exercise scaling and squaring).
    a = rng.standard_normal((n, n)) * 3.0 - 4.0 * np.eye(n)
    ss = (a, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m)))
    check(ss, dt, "zoh")
    prewarp = None if w0_frac is None else w0_frac * np.pi / dt
    check(ss, dt, "tustin", prewarp)


# ---------------------------------------------------------------- errors

A2 = np.array([[0.0, 1.0], [-4.0, -0.4]])
B2 = np.array([[0.0], [1.0]])
C2 = np.array([[1.0, 0.0]])
D2 = np.zeros((1, 1))


@pytest.mark.parametrize(
    ("args", "arg", "message"),
    [
        ((np.zeros((2, 3)), B2, C2, D2), "A", "must be square"),
        ((np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), D2), "A", "must have at least one state"),
        ((A2, np.zeros((3, 1)), C2, D2), "B", "must have 2 rows"),
        ((A2, B2, np.zeros((1, 3)), D2), "C", "must have 2 columns"),
        ((A2, B2, C2, np.zeros((1, 2))), "D", "must be 1x1"),
        ((A2, B2, C2, np.zeros((2, 1))), "D", "must be 1x1"),
        ((np.zeros(4), B2, C2, D2), "A", r"must be a 2-D array, got shape \(4,\)"),
        ((A2, np.zeros((2, 1, 1)), C2, D2), "B", r"must be a 2-D array, got shape \(2, 1, 1\)"),
        ((A2, B2, C2, 0.0), "D", r"must be a 2-D array, got shape \(\)"),
    ],
)
def test_bad_shapes_name_the_argument(args: tuple[Any, ...], arg: str, message: str) -> None:
    for method in ["zoh", "tustin"]:
        with pytest.raises(ValueError, match=f"argument `{arg}`: {message}"):
            sbw.discretize(*args, 0.1, method)


@pytest.mark.parametrize("index", range(4))
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_entries_name_the_argument(index: int, bad: float) -> None:
    args = [A2.copy(), B2.copy(), C2.copy(), D2.copy()]
    args[index][0, 0] = bad
    name = "ABCD"[index]
    with pytest.raises(ValueError, match=f"argument `{name}`: contains non-finite"):
        sbw.discretize(*args, 0.1, "tustin")


@pytest.mark.parametrize("dt", [0.0, -1e-3, np.nan, np.inf])
def test_bad_dt(dt: float) -> None:
    with pytest.raises(ValueError, match="argument `dt`"):
        sbw.discretize(A2, B2, C2, D2, dt)


@pytest.mark.parametrize("method", ["bilinear", "ZOH", "foh", ""])
def test_bad_method(method: str) -> None:
    with pytest.raises(ValueError, match="argument `method`: unknown method"):
        sbw.discretize(A2, B2, C2, D2, 0.1, method)


@pytest.mark.parametrize("w0", [0.0, -1.0, np.nan, np.pi / 0.1, 100.0])
def test_bad_prewarp(w0: float) -> None:
    with pytest.raises(ValueError, match="argument `prewarp`"):
        sbw.discretize(A2, B2, C2, D2, 0.1, "tustin", prewarp=w0)


def test_prewarp_is_tustin_only() -> None:
    with pytest.raises(ValueError, match="argument `prewarp`: applies only to method='tustin'"):
        sbw.discretize(A2, B2, C2, D2, 0.1, "zoh", prewarp=1.0)


def test_singular_tustin() -> None:
    # A has an eigenvalue at 2/dt: I − (dt/2) A is singular.
    with pytest.raises(ValueError, match="argument `A`: .*singular"):
        sbw.discretize([[20.0]], [[1.0]], [[1.0]], [[0.0]], 0.1, "tustin")


def test_non_numeric_input_is_rejected() -> None:
    with pytest.raises((TypeError, ValueError)):
        sbw.discretize("abc", B2, C2, D2, 0.1)
    # pyo3 names the argument in a PEP 678 note, which exists from Python 3.11.
    with pytest.raises(TypeError, match="dt" if sys.version_info >= (3, 11) else None):
        sbw.discretize(A2, B2, C2, D2, "0.1")
