"""Shared fixtures and helpers of the sbw binding tests.

Tolerances are stated where they are used, norm-wise:
``‖got − want‖ ≤ rtol · ‖want‖`` (Frobenius / 2-norm), the measure scipy's
and sbw's results are compared by (SPEC §2: 1e-10 relative in f64).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

import sbw

# No example database (it would write .hypothesis/ into the source tree) and
# no deadline (the first call of a test pays for imports / JIT warm-up).
settings.register_profile(
    "sbw",
    database=None,
    deadline=None,
    max_examples=40,
    suppress_health_check=[HealthCheck.too_slow],
)
# SBW_HYPOTHESIS_PROFILE=thorough for a long search before a release.
settings.register_profile("thorough", parent=settings.get_profile("sbw"), max_examples=1000)
settings.load_profile(os.environ.get("SBW_HYPOTHESIS_PROFILE", "sbw"))


def rel_err(got: Any, want: Any) -> float:
    """Norm-wise relative error ``‖got − want‖ / ‖want‖`` (absolute if want = 0)."""
    got = np.asarray(got)
    want = np.asarray(want)
    assert got.shape == want.shape, f"shape {got.shape} != {want.shape}"
    scale = float(np.linalg.norm(want))
    err = float(np.linalg.norm(got - want))
    return err / scale if scale > 0.0 else err


def assert_rel(got: Any, want: Any, rtol: float, what: str = "") -> float:
    """Assert the norm-wise relative error is within ``rtol``; return it."""
    e = rel_err(got, want)
    assert e <= rtol, f"{what}: relative error {e:.3e} > {rtol:.1e}"
    return e


@pytest.fixture
def start() -> sbw.ParamsDict:
    """The ``start`` preset; every call builds a new dict, so tests may mutate it."""
    return sbw.preset("start")
