"""sbw.sweep (issue 19): reproducibility across executors, worker counts and
chunkings, a killed Dask worker, spec errors naming the field, a
single-point sweep against sbw.margins / sbw.bandwidth, and the sample
distributions against scipy. Kept small for CI (about 20-30 s)."""

from __future__ import annotations

import math
import os
import signal
import time
from typing import Any

import numpy as np
import pandas as pd
import pytest
import scipy.stats as stats
from scipy.stats import qmc

import sbw
import sbw.sweep as sw

# pandas, scipy: in scripts/requirements-test.txt; imported plainly, so a
# missing one fails the run rather than skipping these tests.

# A cheap metric set (torque control at one sample of delay, bandwidth,
# contact): ~10-20 ms a sample.
SMALL: dict[str, Any] = {
    "base": "rig",
    "sampler": "sobol",
    "seed": 7,
    "params": {
        "c_tb": {"dist": "uniform", "low": 300.0, "high": 2000.0},
        "b_mot": {"dist": "loguniform", "low": 0.01, "high": 0.5},
        "j_arm": {"dist": "uniform", "low": 0.0, "high": 0.15},
        "j_mot": {"dist": "normal", "mean": 0.0048, "std": 0.001},
    },
    "metrics": {"domains": ["d1"], "controllers": ["torque"], "bandwidth": True, "contact": True},
}


def _frame_equal(a: Any, b: Any) -> None:
    assert list(a.columns) == list(b.columns)
    pd.testing.assert_frame_equal(a.reset_index(drop=True), b.reset_index(drop=True), check_exact=True)


@pytest.fixture(scope="module")
def reference() -> Any:
    return sw.run(SMALL, 24, workers=1, chunk_size=24)


def test_identical_across_worker_counts_and_chunk_sizes(reference: Any) -> None:
    df = reference
    # Not a constant table: the samples differ and so do their margins.
    assert df["c_tb"].nunique() == 24
    assert df["L_in_M.rigid.d1.pm"].nunique() > 20
    assert (df["error"] == "").all()
    for workers, chunk in [(2, 1), (2, 5), (3, 7)]:
        _frame_equal(sw.run(SMALL, 24, workers=workers, chunk_size=chunk), df)


def test_single_point_equals_margins_and_bandwidth(reference: Any) -> None:
    # Row 13 of the sweep, recomputed through the public single-point API.
    row = reference.iloc[13]
    p = sbw.preset("rig")
    for k in sw.RANGES:
        p[k] = float(row[k])  # type: ignore[literal-required]
    for lp in ("L_in_M", "L_o_M"):
        for arm in ("none", "rigid"):
            m = sbw.margins(p, lp, arm, "discrete", 1)
            assert row[f"{lp}.{arm}.d1.pm"] == (math.inf if m["pm_deg"] is None else m["pm_deg"])
            assert row[f"{lp}.{arm}.d1.gm_up"] == (math.inf if m["gm_upper_db"] is None else m["gm_upper_db"])
            assert bool(row[f"{lp}.{arm}.d1.stable"]) == m["stable"]
    for arm in ("none", "rigid"):
        b = sbw.bandwidth(p, "torque", arm, "discrete", 1)
        assert row[f"bw.torque.{arm}.d1"] == (math.inf if b is None else b)
    m = sbw.margins(p, "L_d_torque", "rigid")
    assert row["L_d_torque.pm"] == m["pm_deg"]

    # A sweep whose every parameter is fixed is that one point.
    fixed = {"base": "rig", "params": {k: float(row[k]) for k in sw.RANGES}, "metrics": SMALL["metrics"]}
    one = sw.run(fixed, 1)
    assert len(one) == 1
    m = sbw.margins(p, "L_in_M", "rigid", "discrete", 1)
    assert one["L_in_M.rigid.d1.pm"].iloc[0] == m["pm_deg"]
    assert one["torque.d1.pm"].iloc[0] == min(
        row[f"{lp}.{arm}.d1.pm"] for lp in ("L_in_M", "L_o_M") for arm in ("none", "rigid")
    )


def test_sobol_and_lhs_points_are_scipys() -> None:
    spec = sw.parse_spec(SMALL)
    n = 64
    u = qmc.Sobol(4, scramble=True, seed=7).random(n)
    vals = sw.sample_values(spec, n)
    names = list(sw.RANGES)
    # Columns in RANGES order: c_tb, j_mot, b_mot, j_arm are sampled.
    np.testing.assert_array_equal(vals[:, names.index("c_tb")], 300.0 + u[:, 0] * 1700.0)
    want_j_mot = stats.truncnorm.ppf(u[:, 1], (0.002 - 0.0048) / 0.001, (0.03 - 0.0048) / 0.001, loc=0.0048, scale=0.001)
    np.testing.assert_allclose(vals[:, names.index("j_mot")], want_j_mot, rtol=1e-15)
    np.testing.assert_allclose(vals[:, names.index("b_mot")], np.exp(np.log(0.01) + u[:, 2] * (np.log(0.5) - np.log(0.01))), rtol=1e-14)
    # Unsampled parameters keep the base value.
    assert (vals[:, names.index("k_arm")] == sbw.preset("rig")["k_arm"]).all()
    lhs = sw.sample_values(sw.parse_spec({**SMALL, "sampler": "lhs"}), n)
    u2 = qmc.LatinHypercube(4, seed=7).random(n)
    np.testing.assert_array_equal(lhs[:, names.index("j_arm")], u2[:, 3] * 0.15)
    # LHS stratification: exactly one point per 1/n stratum in each dimension.
    for k, name in enumerate(["c_tb", "j_arm"]):
        lo, hi = {"c_tb": (300.0, 2000.0), "j_arm": (0.0, 0.15)}[name]
        strata = np.floor((lhs[:, names.index(name)] - lo) / (hi - lo) * n).astype(int)
        assert sorted(strata) == list(range(n))


def test_mc_distributions_against_scipy() -> None:
    n = 2000
    spec = sw.parse_spec({**SMALL, "sampler": "mc", "seed": 3})
    vals = sw.sample_values(spec, n)
    names = list(sw.RANGES)
    j = vals[:, names.index("j_mot")]
    b = vals[:, names.index("b_mot")]
    c = vals[:, names.index("c_tb")]
    tn = stats.truncnorm((0.002 - 0.0048) / 0.001, (0.03 - 0.0048) / 0.001, loc=0.0048, scale=0.001)
    assert stats.kstest(j, tn.cdf).pvalue > 1e-3
    assert stats.kstest(np.log(b), stats.uniform(np.log(0.01), np.log(0.5) - np.log(0.01)).cdf).pvalue > 1e-3
    assert stats.kstest(c, stats.uniform(300.0, 1700.0).cdf).pvalue > 1e-3
    # A wrong distribution is rejected by the same check (the test can fail).
    assert stats.kstest(c, stats.uniform(300.0, 1500.0).cdf).pvalue < 1e-6
    # MC sample i depends only on (seed, i): a shorter sweep is a prefix.
    np.testing.assert_array_equal(sw.sample_values(spec, 10), vals[:10])
    u0 = np.random.default_rng(np.random.SeedSequence(3, spawn_key=(5,))).random(4)
    assert c[5] == 300.0 + u0[0] * 1700.0


@pytest.mark.parametrize(
    "patch, field",
    [
        ({"params": {"j_foo": {"dist": "uniform", "low": 0.0, "high": 1.0}}}, r"params\.j_foo: unknown parameter"),
        ({"params": {"c_tb": {"dist": "uniform", "low": 900.0, "high": 800.0}}}, r"params\.c_tb\.high: negative width"),
        ({"params": {"b_mot": {"dist": "normal", "mean": 0.1, "std": -0.01}}}, r"params\.b_mot\.std: negative width"),
        ({"params": {"c_tb": {"dist": "uniform", "low": 500.0, "high": 3000.0}}}, r"params\.c_tb\.high = 3000 is outside the SPEC §7 range \[50, 2000\]"),
        ({"params": {"j_arm": {"dist": "fixed", "value": -0.01}}}, r"params\.j_arm\.value = -0\.01 is outside"),
        ({"params": {"k_arm": {"dist": "loguniform", "low": 0.5, "hgh": 2.0}}}, r"params\.k_arm\.hgh: unknown key"),
        ({"params": {"k_arm": {"dist": "gamma"}}}, r"params\.k_arm\.dist: must be one of"),
        ({"samples": 0}, r"samples: must be in \[1,"),
        ({"sampler": "halton"}, r"sampler: must be one of"),
        ({"metrics": {"domains": ["d2"]}}, r"metrics\.domains: 'd2'"),
        ({"metrics": {"controllers": []}}, r"metrics: nothing to evaluate"),
    ],
)
def test_bad_spec_names_the_field(patch: dict[str, Any], field: str) -> None:
    with pytest.raises(sw.SpecError, match=field):
        sw.run({**SMALL, **patch}, 4)


def test_zero_samples_argument_is_an_error() -> None:
    with pytest.raises(sw.SpecError, match=r"samples: must be an integer >= 1, got 0"):
        sw.run(SMALL, 0)
    with pytest.raises(ValueError, match=r"chunk_size"):
        sw.run(SMALL, 4, chunk_size=0)


def test_toml_spec_and_cli(tmp_path: Any, reference: Any) -> None:
    from sbw.sweep.__main__ import main

    toml = tmp_path / "s.toml"
    toml.write_text(
        'base = "rig"\nsampler = "sobol"\nseed = 7\n'
        '[params.c_tb]\ndist = "uniform"\nlow = 300.0\nhigh = 2000.0\n'
        '[params.j_mot]\ndist = "normal"\nmean = 0.0048\nstd = 0.001\n'
        '[params.b_mot]\ndist = "loguniform"\nlow = 0.01\nhigh = 0.5\n'
        '[params.j_arm]\ndist = "uniform"\nlow = 0.0\nhigh = 0.15\n'
        '[metrics]\ndomains = ["d1"]\ncontrollers = ["torque"]\n'
    )
    assert main([str(toml), "--samples", "24", "--out", str(tmp_path / "o"), "--workers", "2", "--no-progress"]) == 0
    df = pd.read_parquet(tmp_path / "o" / "sweep.parquet")
    _frame_equal(df, reference)
    md = (tmp_path / "o" / "summary.md").read_text()
    st = reference["torque.d1.stable"].to_numpy()
    pm = reference["torque.d1.pm"].to_numpy()
    assert f"| torque | d1 | {st.mean():.4f}" in md
    assert f"| {(st & (pm >= 30)).mean():.4f}" in md
    assert (tmp_path / "o" / "stability_map.png").stat().st_size > 1000
    bad = tmp_path / "bad.toml"
    bad.write_text('[params.c_tb]\ndist = "uniform"\nlow = 10.0\nhigh = 100.0\n')
    assert main([str(bad), "--samples", "4", "--out", str(tmp_path / "b")]) == 1


def test_summary_numbers(reference: Any) -> None:
    s = sw.summarize(reference, sw.parse_spec(SMALL))
    (r,) = s["rows"]
    st = reference["torque.d1.stable"].to_numpy()
    pm = reference["torque.d1.pm"].to_numpy()
    assert r["p_stable"] == st.mean()
    assert r["pm_min"] == pm[st].min()
    assert r["pm_p1"] == np.sort(pm[st])[0]  # 1st percentile of 24 samples: the smallest
    k = int(st.sum())
    lo, hi = r["p_stable_ci"]
    ci = stats.binomtest(k, len(st)).proportion_ci(0.95, method="exact")
    assert abs(lo - ci.low) < 1e-12 and abs(hi - ci.high) < 1e-12


@pytest.fixture(scope="module")
def cluster() -> Any:
    import distributed
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    ) as c, distributed.Client(c) as client:
        yield client


def test_dask_local_cluster_equals_threads(cluster: Any, reference: Any) -> None:
    _frame_equal(sw.run(SMALL, 24, client=cluster, chunk_size=5), reference)
    # By scheduler address, as on a remote cluster.
    _frame_equal(sw.run(SMALL, 24, scheduler=cluster.scheduler.address, chunk_size=24), reference)


def test_killed_worker_loses_no_sample(cluster: Any, reference: Any) -> None:
    pids = cluster.run(os.getpid)
    victim = sorted(pids.values())[0]
    killed: list[int] = []

    def kill(done: int, total: int) -> None:
        if done == 3 and not killed:
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    df = sw.run(SMALL, 24, client=cluster, chunk_size=1, on_chunk=kill)
    assert killed == [victim]
    # The victim is gone (its nanny reaps it and starts a new worker).
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        try:
            os.kill(victim, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        pytest.fail(f"worker {victim} still alive")
    assert df["index"].tolist() == list(range(24))
    _frame_equal(df, reference)


def test_robust_tune_verification_is_recomputable() -> None:
    spec = {**SMALL, "metrics": {"domains": ["c"], "controllers": ["torque"]}}
    r = sbw.robust_tune(spec, "torque", 30.0, 8.0, 0.9, "c", n_train=8, n_verify=16, factors=[0.5, 1.0, 2.0], refine=0, workers=2)
    assert r["seeds"] == {"train": 7, "verify": 8}
    assert len(r["candidates"]) == 9
    # The verification fractions, recomputed from independent sweeps of
    # each design at the verify seed and the margins columns.
    for name, gains in (("robust", r["gains"]), ("nominal", r["nominal_gains"])):
        p = sbw.preset("rig")
        p["gains"]["torque"]["kp"] = gains["kp"]
        p["gains"]["torque"]["ki"] = gains["ki"]
        df = sw.run({**spec, "base": p, "seed": 8}, 16, workers=1)
        pm = np.min([df[f"{lp}.{arm}.c.pm"] for lp in ("L_in_M", "L_o_M") for arm in ("none", "rigid")], axis=0)
        bw = np.minimum(df["bw.torque.none.c"], df["bw.torque.rigid.c"])
        st = np.all([df[f"{lp}.{arm}.c.stable"] for lp in ("L_in_M", "L_o_M") for arm in ("none", "rigid")], axis=0)
        k = int(np.sum(st & (pm >= 30.0) & (bw >= 8.0)))
        assert r["verify"][name]["k"] == k
    assert r["nominal_gains"] == {k: v for k, v in sbw.preset("rig")["gains"]["torque"].items() if k != "filter"}
    best = r["candidates"]["score"].max()
    assert r["train"]["score"] == best and r["feasible"] == (best >= 0)
    with pytest.raises(ValueError, match="verify_seed: must differ"):
        sbw.robust_tune(spec, "torque", 30.0, 8.0, 0.9, "c", train_seed=3, verify_seed=3)
    with pytest.raises(ValueError, match="probability"):
        sbw.robust_tune(spec, "torque", 30.0, 8.0, 1.0, "c")


def test_simulated_metrics_against_a_direct_run_and_scipy() -> None:
    import scipy.signal as signal_
    spec = {
        **SMALL,
        "sampler": "mc",
        "metrics": {"domains": [], "controllers": [], "bandwidth": False, "contact": False},
        "simulate": {"controllers": ["torque"], "duration": 1.0, "delay_samples": 1, "excitation": "multisine"},
    }
    df = sw.run(spec, 3, workers=2, chunk_size=1)
    i = 2
    p = sw.point_params(sw.parse_spec(spec), {k: float(df[k].iloc[i]) for k in sw.RANGES})
    seed = sw.sample_seed(7, i)
    assert seed == int(np.random.SeedSequence(7, spawn_key=(2,)).generate_state(1, np.uint64)[0])
    tr = sbw.simulate(p, "torque", "impedance", "multisine", 1.0, seed, delay_samples=1)
    u = tr["command.m_mot"]
    assert df["sim.torque.peak"].iloc[i] == np.max(np.abs(u))
    e = tr["controller.error"]
    assert df["sim.torque.track_rms"].iloc[i] == pytest.approx(np.sqrt(np.mean(e**2)), rel=1e-12)
    assert bool(df["sim.torque.fault"].iloc[i]) == bool(np.any(tr["controller.fault"] > 0.5))
    # >40 Hz RMS of the last 80 % against scipy's power spectrum (boxcar,
    # mean removed): the sum of the bins above 40 Hz is the mean square there.
    x = u[len(u) // 5 :]
    f, pxx = signal_.periodogram(x, fs=1000.0, window="boxcar", detrend="constant", scaling="spectrum")
    assert df["sim.torque.hf_rms"].iloc[i] == pytest.approx(np.sqrt(np.sum(pxx[f > 40.0])), rel=1e-9)
    assert df["sim.torque.hf_rms"].iloc[i] > 0.0
    # The three samples have different seeds, hence different runs.
    assert df["sim.torque.peak"].nunique() == 3
