"""Plant state space (SPEC §2) against an independent NumPy construction.

The reference model is written in second-order form ``M q̈ + Dm q̇ + K q = F u``
with ``q = [θ_s, θ_mot]`` (eqs. (1)-(4) with the sign convention of (2): the
motor torque enters the motor side with a minus sign), then converted to
first order and permuted to sbw's state order ``[θ_s, ω_s, θ_mot, ω_mot]``.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sbw

CONFIGS = ["hands_off", "rigid", "impedance"]


def reference_plant(p: Any, config: str) -> tuple[np.ndarray, ...]:
    hands_on = config != "hands_off"
    j_w = p["j_s"] + (p["j_arm"] if hands_on else 0.0)
    c, k = p["c_tb"], p["k_tb"]
    mass = np.diag([j_w, p["j_mot"]])
    damp = np.array([[p["b_s"] + k, -k], [-k, p["b_mot"] + k]])
    stiff = np.array([[c, -c], [-c, c]])
    if config == "impedance":
        # (4): M_arm = k_arm (ω_req − ω_s) + c_arm (θ_req − θ_s) acts on the wheel.
        stiff[0, 0] += p["c_arm"]
        damp[0, 0] += p["k_arm"]
        force = np.array([[p["c_arm"], p["k_arm"], 0.0], [0.0, 0.0, -1.0]])
    else:
        # u = [M_ext or M_arm, M_mot]; −M_mot on the motor side (2).
        force = np.array([[1.0, 0.0], [0.0, -1.0]])
    minv = np.linalg.inv(mass)
    # First-order form in the order [θ_s, θ_mot, ω_s, ω_mot] ...
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ stiff, -minv @ damp]])
    b = np.vstack([np.zeros((2, force.shape[1])), minv @ force])
    # ... permuted to [θ_s, ω_s, θ_mot, ω_mot].
    perm = [0, 2, 1, 3]
    a = a[np.ix_(perm, perm)]
    b = b[perm, :]
    n_in = b.shape[1]
    # Outputs [M_tb, θ_mot, ω_mot, θ_s, ω_s] (+ M_arm), in sbw's state order.
    c_rows = [
        [c, k, -c, -k],
        [0, 0, 1, 0],
        [0, 0, 0, 1],
        [1, 0, 0, 0],
        [0, 1, 0, 0],
    ]
    d_rows = [[0.0] * n_in for _ in c_rows]
    if config == "impedance":
        c_rows.append([-p["c_arm"], -p["k_arm"], 0, 0])
        d_rows.append([p["c_arm"], p["k_arm"], 0.0])
    return a, b, np.array(c_rows, dtype=float), np.array(d_rows)


@pytest.mark.parametrize("config", CONFIGS)
def test_matches_the_second_order_construction(start: Any, config: str) -> None:
    got = sbw.plant_state_space(start, config)
    want = reference_plant(start, config)
    for name, g, w in zip("ABCD", got, want):
        assert g.dtype == np.float64 and g.flags.c_contiguous
        np.testing.assert_allclose(g, w, rtol=1e-14, atol=0.0, err_msg=f"{config} {name}")


@pytest.mark.parametrize(
    ("config", "shapes"),
    [
        ("hands_off", ((4, 4), (4, 2), (5, 4), (5, 2))),
        ("rigid", ((4, 4), (4, 2), (5, 4), (5, 2))),
        ("impedance", ((4, 4), (4, 3), (6, 4), (6, 3))),
    ],
)
def test_shapes(start: Any, config: str, shapes: tuple[tuple[int, int], ...]) -> None:
    assert tuple(m.shape for m in sbw.plant_state_space(start, config)) == shapes


def _freq_response(ss: tuple[np.ndarray, ...], s: complex) -> np.ndarray:
    a, b, c, d = ss
    return c @ np.linalg.solve(s * np.eye(a.shape[0]) - a, b) + d


def test_motor_torque_resists_motion(start: Any) -> None:
    """SPEC §1: θ_mot/M_mot is negative at low frequency; steady rates
    ω = −M_mot/(b_s + b_mot) and M_tb = b_s M_mot/(b_s + b_mot) (hands off)."""
    ss = sbw.plant_state_space(start, "hands_off")
    s = 1e-7j
    h = _freq_response(ss, s)[:, 1]  # column of M_mot
    b_tot = start["b_s"] + start["b_mot"]
    # θ_mot ≈ −1/(b_tot s) near the free-rotation pole: residue −1/b_tot.
    np.testing.assert_allclose((h[1] * s).real, -1.0 / b_tot, rtol=1e-6)
    np.testing.assert_allclose(h[2].real, -1.0 / b_tot, rtol=1e-6)  # ω_mot
    np.testing.assert_allclose(h[4].real, -1.0 / b_tot, rtol=1e-6)  # ω_s
    np.testing.assert_allclose(h[0].real, start["b_s"] / b_tot, rtol=1e-6)  # M_tb


def test_impedance_holds_the_wheel_like_a_spring(start: Any) -> None:
    """With the arm (4) the wheel is held: a static M_mot twists the bar by
    M_mot/c_tb and turns the wheel by −M_mot/c_arm (DC gains of impedance)."""
    a, b, c, d = sbw.plant_state_space(start, "impedance")
    dc = d - c @ np.linalg.solve(a, b)
    m_mot = dc[:, 2]
    np.testing.assert_allclose(m_mot[3], -1.0 / start["c_arm"], rtol=1e-12)  # θ_s
    np.testing.assert_allclose(m_mot[0], 1.0, rtol=1e-12)  # M_tb = M_mot in steady holding
    np.testing.assert_allclose(m_mot[5], 1.0, rtol=1e-12)  # M_arm balances M_tb
    # The requested angle is followed statically: θ_s = θ_mot = θ_req.
    np.testing.assert_allclose(dc[[1, 3], 0], [1.0, 1.0], rtol=1e-12)


@pytest.mark.parametrize("config", ["", "Rigid", "arm", "hands off"])
def test_bad_config_names_the_argument(start: Any, config: str) -> None:
    with pytest.raises(ValueError, match="argument `config`: unknown plant configuration"):
        sbw.plant_state_space(start, config)


def test_config_must_be_a_str(start: Any) -> None:
    # pyo3 names the argument in a PEP 678 note, which exists from Python 3.11.
    match = "config" if sys.version_info >= (3, 11) else None
    with pytest.raises(TypeError, match=match):
        sbw.plant_state_space(start, 1)


def spec_params() -> st.SearchStrategy[dict[str, float]]:
    """Plant and arm values inside the SPEC §7 physical ranges."""

    def r(lo: float, hi: float) -> st.SearchStrategy[float]:
        return st.floats(lo, hi, allow_nan=False, allow_infinity=False)

    return st.fixed_dictionaries(
        {
            "j_s": r(0.02, 0.06),
            "b_s": r(0.005, 0.5),
            "c_tb": r(50.0, 2000.0),
            "k_tb": r(0.01, 1.0),
            "j_mot": r(0.002, 0.03),
            "b_mot": r(0.01, 0.5),
            "j_arm": r(0.0, 0.15),
            "c_arm": r(0.0, 100.0),
            "k_arm": r(0.5, 5.0),
        }
    )


@given(values=spec_params(), config=st.sampled_from(CONFIGS))
def test_matches_the_construction_for_spec_ranges(values: dict[str, float], config: str) -> None:
    p: Any = sbw.preset("start")
    p.update(values)
    got = sbw.plant_state_space(p, config)
    want = reference_plant(p, config)
    for g, w in zip(got, want):
        np.testing.assert_allclose(g, w, rtol=1e-13, atol=0.0)
