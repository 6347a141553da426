"""``sbw.simulate``: the closed loop against scipy and python-control, and its API.

The linear case (``oversampling=1``, ideal sensors, ``m_max`` and
``drive_limit`` at 1e6, no quantisation, no delay) must equal the same
discrete interconnection built independently (``linear_loop.py``):

* ``scipy.signal.dlsim`` of the closed loop assembled by hand in NumPy;
* ``control.forced_response`` of the closed loop assembled by
  ``control.interconnect`` from ``control.ss`` blocks with ``dt = T_s``.

The exogenous input is the driver's ``(θ_s,req, ω_s,req)`` sequence taken from
the result (``excitation.value``, ``excitation.rate``), so the generator is
not under test there. Tolerance: every plant output, the command and the
controller's logged signals within **1e-9** norm-wise relative over the run.
Observed over 20 s, worst signal (usually the small ``controller.error``)
against dlsim / forced_response: open loop 1.0e-11 / 1.1e-11; torque control
with the start gains 2.2e-10 / 1.7e-10 (its ~150 Hz mode is marginally
unstable, |z| = 1.00001, and grows the round-off), at K_p,M = 0.7
4.6e-12 / 4.8e-12; position control 8.8e-13 / 8.2e-13, with K_i,θ and
K_d2,θ on 1.3e-12 / 8.8e-13; hypothesis-drawn SPEC-range plants ≤ 6e-11
(200 draws). The plant outputs and the command alone are ≤ 1.5e-10 (torque,
start gains) and ≤ 1e-12 otherwise. What differs is the realisation: sbw
steps state-variable sections and its own ZOH, the references a
controllable canonical form per section and scipy's ``expm``.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Dict

import control as ct
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy import signal

import linear_loop as ll
import sbw
from conftest import assert_rel
from test_plant import spec_params

RTOL = 1e-9  # see the module docstring
KEYS = [
    "t",
    "measurement.theta_mot",
    "measurement.m_tb",
    "command.m_mot",
    "command.m_mot_applied",
    "controller.reference",
    "controller.error",
    "controller.integrator",
    "controller.saturated",
    "controller.fault",
    "excitation.value",
    "excitation.rate",
    "excitation.m_arm",
    "plant.theta_s",
    "plant.omega_s",
    "plant.theta_mot",
    "plant.omega_mot",
    "plant.m_tb",
]

# ------------------------------------------------------------ linear case

#: Gain variants of the start preset, by name: the start gains, the damped
#: torque gain of sbw's own tests, and a position law with every term on.
VARIANTS: Dict[str, Dict[str, Dict[str, float]]] = {
    "start": {},
    "kp0.7": {"torque": {"kp": 0.7}},
    "pid2": {"position": {"ki": 50.0, "kd2": 0.002}},
}
CASES = [
    ("open", "start"),
    ("torque", "start"),
    ("torque", "kp0.7"),
    ("position", "start"),
    ("position", "pid2"),
]
EXCITATIONS = ["multisine", "noise", "chirp"]


def variant(name: str) -> Any:
    p: Any = sbw.preset("start")
    for law, gains in VARIANTS[name].items():
        p["gains"][law].update(gains)
    return p


def linear_run(p: Any, controller: str, excitation: Any, duration: float) -> Dict[str, np.ndarray]:
    return sbw.simulate(p, controller, "impedance", excitation, duration, seed=3, **ll.LINEAR)


def exogenous(r: Dict[str, np.ndarray]) -> np.ndarray:
    return np.column_stack([r["excitation.value"], r["excitation.rate"]])


def dlsim_reference(p: Any, controller: str, w: np.ndarray) -> np.ndarray:
    _, y, _ = signal.dlsim(ll.dlsim_closed_loop(p, controller), w)
    return np.asarray(y)


def compare(r: Dict[str, np.ndarray], want: Dict[str, np.ndarray], what: str) -> float:
    """Every compared signal within RTOL; also the identities of the linear case."""
    worst = 0.0
    for key, y in want.items():
        if not np.any(y) and not np.any(r[key]):
            continue  # e.g. the integrator of a law without one
        worst = max(worst, assert_rel(r[key], y, RTOL, f"{what} {key}"))
    # Ideal sensors read the plant; nothing limits the command.
    np.testing.assert_array_equal(r["measurement.theta_mot"], r["plant.theta_mot"])
    np.testing.assert_array_equal(r["measurement.m_tb"], r["plant.m_tb"])
    np.testing.assert_array_equal(r["command.m_mot_applied"], r["command.m_mot"])
    assert not r["controller.saturated"].any() and not r["controller.fault"].any()
    return worst


def test_own_plant_is_sbw_plant(start: Any) -> None:
    # The construction is independent; it must still be the same model.
    for got, want in zip(ll.impedance_plant(start), sbw.plant_state_space(start, "impedance")):
        np.testing.assert_allclose(got, want, rtol=1e-15, atol=0.0)


@pytest.mark.parametrize("excitation", EXCITATIONS)
@pytest.mark.parametrize(("controller", "gains"), CASES)
def test_linear_closed_loop_equals_dlsim(controller: str, gains: str, excitation: str) -> None:
    p = variant(gains)
    r = linear_run(p, controller, excitation, 20.0)
    y = dlsim_reference(p, controller, exogenous(r))
    compare(r, {k: y[:, i] for i, k in enumerate(ll.OUTPUTS)}, f"{controller}/{gains}/{excitation}")


@pytest.mark.parametrize(("controller", "gains"), CASES)
def test_linear_closed_loop_equals_control_forced_response(controller: str, gains: str) -> None:
    p = variant(gains)
    r = linear_run(p, controller, "multisine", 20.0)
    resp = ct.forced_response(ll.control_closed_loop(p, controller), r["t"], exogenous(r).T)
    y = np.asarray(resp.outputs)
    compare(r, {k: y[i] for i, k in enumerate(ll.OUTPUTS[:-1])}, f"{controller}/{gains}")


# A third of the profile's examples (15 by default): each runs 5 000 periods.
@settings(max_examples=max(15, settings.default.max_examples // 3))
@given(
    values=spec_params(),
    controller=st.sampled_from(["open", "torque", "position"]),
    seed=st.integers(0, 2**64 - 1),
)
def test_spec_range_linear_loops_equal_dlsim(
    values: Dict[str, float], controller: str, seed: int
) -> None:
    p: Any = sbw.preset("start")
    p.update(values)
    p["gains"]["torque"]["kp"] = 0.7  # damped (the start gain is marginal)
    plant = ll.zoh(ll.impedance_plant(p), p["ts"])
    cl = ll.closed_loop(plant, ll.controller(p, controller, ll.designs(p)))
    # Unstable loops diverge into the plausibility limits (then faults, not
    # linear); the marginal integrator mode at z = 1 is fine.
    assume(max(abs(np.linalg.eigvals(cl[0]))) <= 1.0 + 1e-6)
    r = sbw.simulate(p, controller, "impedance", "noise", 5.0, seed=seed, **ll.LINEAR)
    # A stable but slowly decaying loop (|λ| ≈ 0.999, e.g. c_arm = 0) can
    # still drift into the controller's plausibility limits: a latched
    # fault is not the linear loop either.
    assume(float(np.max(r["controller.fault"])) == 0.0)
    _, y, _ = signal.dlsim(cl + (p["ts"],), exogenous(r))
    compare(r, {k: y[:, i] for i, k in enumerate(ll.OUTPUTS)}, controller)


# ------------------------------------------------------------ the result


def test_result_layout(start: Any) -> None:
    r = sbw.simulate(start, "torque", "impedance", "multisine", 1.2344)
    assert list(r) == KEYS
    n = 1234
    for key, v in r.items():
        assert isinstance(v, np.ndarray) and v.dtype == np.float64 and v.shape == (n,), key
        assert np.isfinite(v).all(), key
    np.testing.assert_allclose(r["t"], np.arange(n) * start["ts"], rtol=0, atol=1e-12)
    # Halves round up (Rust's f64::round, as in the CLI; Python's round gives 2).
    assert 2.5e-3 / start["ts"] == 2.5
    assert sbw.simulate(start, "open", "impedance", "step", 2.5e-3)["t"].size == 3


def test_defaults_are_the_documented_ones(start: Any) -> None:
    r = sbw.simulate(start, "torque", "impedance", "multisine", 2.0, seed=5)
    explicit = sbw.simulate(
        start,
        "torque",
        "impedance",
        {"kind": "multisine", "rms": 0.05, "f0": 0.2, "f1": 10.0, "tones": 40},
        2.0,
        seed=5,
        oversampling=10,
        delay_samples=0,
        drive_limit=7.5,
        m_max=7.5,
        quantum=None,
        rate_max=None,
        sensors="rig",
        torque_noise=0.0,
        angle_noise=0.0,
        dtype="float64",
    )
    for key in KEYS:
        np.testing.assert_array_equal(r[key], explicit[key], err_msg=key)
    assert sbw.simulate(start, "open", "impedance", {"kind": "multisine"}, 0.5)["t"].size == 500


@pytest.mark.parametrize(
    ("excitation", "formula"),
    [
        ({"kind": "sine", "amplitude": 0.1, "hz": 3.0}, lambda t: 0.1 * np.sin(6 * np.pi * t)),
        ({"kind": "step", "amplitude": 0.2, "t0": 0.25}, lambda t: np.where(t >= 0.25, 0.2, 0.0)),
        ("sine", lambda t: 0.05 * np.sin(4 * np.pi * t)),  # the CLI defaults
        ("step", lambda t: np.where(t >= 0.5, 0.05, 0.0)),
    ],
)
def test_excitation_fields_reach_the_driver(start: Any, excitation: Any, formula: Any) -> None:
    r = sbw.simulate(start, "open", "impedance", excitation, 1.0)
    np.testing.assert_allclose(r["excitation.value"], formula(r["t"]), rtol=0, atol=1e-12)


def test_default_amplitude_by_configuration(start: Any) -> None:
    for config, amp in [("impedance", 0.05), ("rigid", 1.0), ("hands_off", 1.0)]:
        r = sbw.simulate(start, "open", config, "step", 1.0)
        assert r["excitation.value"].max() == amp, config
        assert not r["excitation.rate"].any()
    r = sbw.simulate(start, "motor", "hands_off", "step", 1.0)
    assert r["excitation.value"].max() == 0.3
    # The motor test: the excitation is the command, the wheel side is idle.
    np.testing.assert_array_equal(r["command.m_mot"], r["excitation.value"])


def test_rigid_input_is_the_arm_torque(start: Any) -> None:
    r = sbw.simulate(start, "torque", "rigid", "sine", 1.0)
    np.testing.assert_array_equal(r["excitation.m_arm"], r["excitation.value"])


def test_reference_law(start: Any) -> None:
    # Hands off, 1 Nm on the wheel from 0.5 s: at rest M_mot = c_ref θ_mot = 1 Nm.
    r = sbw.simulate(start, "reference", "hands_off", "step", 6.0, c_ref=10.0, k_ref=0.5, sensors="ideal")
    want = 10.0 * r["measurement.theta_mot"] + 0.5 * r["plant.omega_mot"]
    np.testing.assert_allclose(r["command.m_mot"], want, rtol=1e-15, atol=1e-15)
    assert abs(r["plant.theta_mot"][-1] - 0.1) < 1e-6
    assert not r["controller.reference"].any()


def test_motor_off(start: Any) -> None:
    r = sbw.simulate(start, "none", "rigid", "sine", 1.0)
    assert not r["command.m_mot"].any() and r["plant.theta_mot"].any()


def test_delay_limit_and_quantisation(start: Any) -> None:
    r = sbw.simulate(start, "reference", "rigid", "sine", 2.0, c_ref=10.0, k_ref=0.5, delay_samples=1)
    applied, command = r["command.m_mot_applied"], r["command.m_mot"]
    assert applied[0] == 0.0
    np.testing.assert_array_equal(applied[1:], command[:-1])
    # The drive's own limit clips what reaches the motor, not the command.
    r = sbw.simulate(start, "reference", "rigid", "step", 1.0, c_ref=100.0, k_ref=0.0, drive_limit=0.5)
    assert r["command.m_mot"].max() > 0.5
    np.testing.assert_array_equal(r["command.m_mot_applied"], np.clip(r["command.m_mot"], -0.5, 0.5))
    # The controller's saturation and quantisation.
    r = sbw.simulate(start, "torque", "rigid", "sine", 2.0, m_max=0.6, quantum=0.03)
    m = r["command.m_mot"]
    assert np.abs(m).max() <= 0.6 and r["controller.saturated"].any()
    np.testing.assert_allclose(m / 0.03, np.round(m / 0.03), rtol=0, atol=1e-9)
    r = sbw.simulate(start, "torque", "rigid", "step", 1.0, rate_max=50.0)
    assert np.abs(np.diff(r["command.m_mot"])).max() <= 50.0 * start["ts"] * (1 + 1e-9)


def test_rig_sensors_quantise(start: Any) -> None:
    r = sbw.simulate(start, "position", "impedance", "multisine", 1.0)
    m = r["measurement.m_tb"]
    np.testing.assert_allclose(m / 0.01, np.round(m / 0.01), rtol=0, atol=1e-9)
    q = np.deg2rad(0.009)
    th = r["measurement.theta_mot"]
    np.testing.assert_allclose(th / q, np.round(th / q), rtol=0, atol=1e-6)
    assert np.abs(th - r["plant.theta_mot"]).max() <= q / 2 * (1 + 1e-9)


def test_float32_controller_tracks_float64() -> None:
    # The controller's arithmetic only; sbw's own tests bound it at 1e-4
    # RMS-normalised over 60 s, with K_p,M = 0.7 (observed here 1.4e-5 open
    # loop, 1.9e-5 torque, 1.7e-6 position over 10 s). At the start gains the
    # marginally stable ~150 Hz torque mode amplifies the float32 round-off
    # to ~8e-4.
    p = variant("kp0.7")
    for controller in ["open", "torque", "position"]:
        a = sbw.simulate(p, controller, "impedance", "chirp", 10.0, **ll.LINEAR)
        b = sbw.simulate(p, controller, "impedance", "chirp", 10.0, dtype="float32", **ll.LINEAR)
        assert b["command.m_mot"].dtype == np.float64
        assert_rel(b["command.m_mot"], a["command.m_mot"], 1e-4, controller)
        assert not np.array_equal(a["command.m_mot"], b["command.m_mot"])


# ------------------------------------------------------------ seeds, threads


@pytest.mark.parametrize("excitation", ["noise", "multisine"])
def test_deterministic_for_a_seed(start: Any, excitation: str) -> None:
    run = lambda seed: sbw.simulate(  # noqa: E731
        start, "torque", "impedance", excitation, 2.0, seed=seed, torque_noise=0.02
    )
    a, b, c = run(7), run(7), run(8)
    for key in KEYS:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert not np.array_equal(a["excitation.value"], c["excitation.value"])
    assert not np.array_equal(a["measurement.m_tb"], c["measurement.m_tb"])


def test_seed_range_and_numpy_integers(start: Any) -> None:
    a = sbw.simulate(start, "open", "impedance", "noise", 0.2, seed=2**64 - 1)
    b = sbw.simulate(start, "open", "impedance", "noise", 0.2, seed=np.uint64(2**64 - 1))
    np.testing.assert_array_equal(a["excitation.value"], b["excitation.value"])


def test_sensor_noise_is_seeded_apart_from_the_driver(start: Any) -> None:
    r = sbw.simulate(start, "open", "impedance", "step", 1.0, sensors="ideal", angle_noise=1e-4)
    e = r["measurement.theta_mot"] - r["plant.theta_mot"]
    assert 0.8e-4 < e.std() < 1.2e-4
    assert not r["excitation.value"][:400].any()


def test_threads_give_the_serial_results(start: Any) -> None:
    seeds = list(range(6))
    serial = [sbw.simulate(start, "torque", "impedance", "noise", 1.0, seed=s) for s in seeds]
    with ThreadPoolExecutor(max_workers=3) as pool:
        parallel = list(
            pool.map(lambda s: sbw.simulate(start, "torque", "impedance", "noise", 1.0, seed=s), seeds)
        )
    for a, b in zip(serial, parallel):
        for key in KEYS:
            np.testing.assert_array_equal(a[key], b[key])


def test_the_gil_is_released_during_the_run(start: Any) -> None:
    # While another thread simulates, this one keeps running Python code:
    # its longest stall is a GIL hand-over at a chunk boundary (a switch
    # interval, 5 ms), not the run (~0.3 s: 600 000 periods of 10 sub-steps).
    # Holding the GIL would stall it for (nearly) the whole run.
    done = threading.Event()
    elapsed = [0.0]

    def work() -> None:
        t0 = time.perf_counter()
        sbw.simulate(start, "torque", "impedance", "step", 600.0)
        elapsed[0] = time.perf_counter() - t0
        done.set()

    th = threading.Thread(target=work)
    last = time.perf_counter()
    th.start()
    stall = 0.0
    while not done.is_set():
        now = time.perf_counter()
        stall, last = max(stall, now - last), now
    th.join()
    assert stall < 0.25 * elapsed[0], (stall, elapsed[0])


# ------------------------------------------------------------ errors


def test_unknown_names(start: Any) -> None:
    with pytest.raises(ValueError, match=r"argument `controller`: unknown controller 'pid' \(expected 'open', "):
        sbw.simulate(start, "pid", "impedance", "step", 1.0)
    with pytest.raises(ValueError, match="argument `config`: unknown plant configuration 'arm'"):
        sbw.simulate(start, "open", "arm", "step", 1.0)
    with pytest.raises(ValueError, match="argument `excitation`: unknown excitation 'square'"):
        sbw.simulate(start, "open", "impedance", "square", 1.0)
    with pytest.raises(ValueError, match="argument `excitation`: unknown excitation 'ramp'"):
        sbw.simulate(start, "open", "impedance", {"kind": "ramp"}, 1.0)
    with pytest.raises(ValueError, match="argument `sensors`: unknown sensors 'perfect'"):
        sbw.simulate(start, "open", "impedance", "step", 1.0, sensors="perfect")
    with pytest.raises(ValueError, match="argument `dtype`: unknown dtype 'float16'"):
        sbw.simulate(start, "open", "impedance", "step", 1.0, dtype="float16")
    # The Kind name is an alias of "open".
    a = sbw.simulate(start, "open_loop", "hands-off", "step", 0.1)
    b = sbw.simulate(start, "open", "hands_off", "step", 0.1)
    np.testing.assert_array_equal(a["command.m_mot"], b["command.m_mot"])


def test_unknown_option_is_a_type_error(start: Any) -> None:
    with pytest.raises(TypeError, match="unexpected keyword argument 'oversample'"):
        sbw.simulate(start, "open", "impedance", "step", 1.0, oversample=2)  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        sbw.simulate(start, "open", "impedance", "step", 1.0, 0, 10)  # type: ignore[misc]


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"oversampling": 0}, r"argument `oversampling`: must be in \[1, 1000\], got 0"),
        ({"oversampling": 1001}, r"argument `oversampling`: must be in \[1, 1000\], got 1001"),
        ({"oversampling": 2**70}, "argument `oversampling`: must be in"),
        ({"delay_samples": 2}, r"argument `delay_samples`: must be in \[0, 1\], got 2"),
        ({"delay_samples": -1}, "argument `delay_samples`: must be in"),
        ({"drive_limit": 0.0}, "argument `drive_limit`: must be finite and > 0, got 0"),
        ({"drive_limit": float("inf")}, "argument `drive_limit`: must be finite and > 0, got inf"),
        ({"m_max": -1.0}, "argument `m_max`: must be finite and > 0"),
        ({"m_max": float("nan")}, "argument `m_max`: must be finite and > 0, got NaN"),
        ({"quantum": 0.0}, "argument `quantum`: must be finite and > 0"),
        ({"quantum": 8.0}, "argument `quantum`: must not exceed m_max = 7.5, got 8"),
        ({"quantum": 0.5, "m_max": 0.4}, "argument `quantum`: must not exceed m_max = 0.4"),
        ({"rate_max": 0.0}, "argument `rate_max`: must be finite and > 0"),
        ({"torque_noise": -0.1}, r"argument `torque_noise`: must be in \[0, 10\], got -0.1"),
        ({"angle_noise": 2.0}, r"argument `angle_noise`: must be in \[0, 1\], got 2"),
        ({"seed": -1}, r"argument `seed`: must be in \[0, 18446744073709551615\], got -1"),
        ({"seed": 2**64}, "argument `seed`: must be in"),
        ({"c_ref": 10.0}, "argument `c_ref`: is only used with controller 'reference'"),
        ({"k_ref": 0.1}, "argument `k_ref`: is only used with controller 'reference'"),
    ],
)
def test_bad_option_values(start: Any, options: Dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        sbw.simulate(start, "torque", "impedance", "step", 1.0, **options)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"oversampling": 2.0}, "argument `oversampling`: must be an int, got float"),
        ({"oversampling": True}, "argument `oversampling`: must be an int, got bool"),
        ({"oversampling": "10"}, "argument `oversampling`: must be an int, got str"),
        ({"seed": 1.0}, "argument `seed`: must be an int, got float"),
        ({"drive_limit": "7.5"}, "argument `drive_limit`: must be a real number, got str"),
        ({"m_max": True}, "argument `m_max`: must be a real number, got bool"),
        ({"quantum": [0.03]}, "argument `quantum`: must be a real number, got list"),
        ({"torque_noise": np.array([0.1])}, "argument `torque_noise`: must be a real number, got ndarray"),
        ({"sensors": 1}, "argument `sensors`: must be a str, got int"),
        ({"dtype": np.float32}, "argument `dtype`: must be a str, got type"),
    ],
)
def test_bad_option_types(start: Any, options: Dict[str, Any], message: str) -> None:
    with pytest.raises(TypeError, match=message):
        sbw.simulate(start, "torque", "impedance", "step", 1.0, **options)


def test_numpy_scalars_are_numbers(start: Any) -> None:
    a = sbw.simulate(start, "torque", "impedance", "step", np.float64(0.2), oversampling=np.int32(3), m_max=np.float32(5))
    b = sbw.simulate(start, "torque", "impedance", "step", 0.2, oversampling=3, m_max=5.0)
    np.testing.assert_array_equal(a["command.m_mot"], b["command.m_mot"])


def test_reference_law_needs_its_gains(start: Any) -> None:
    with pytest.raises(ValueError, match="argument `c_ref`: is required with controller 'reference'"):
        sbw.simulate(start, "reference", "hands_off", "step", 1.0)
    with pytest.raises(ValueError, match="argument `k_ref`: is required with controller 'reference'"):
        sbw.simulate(start, "reference", "hands_off", "step", 1.0, c_ref=10.0)
    with pytest.raises(ValueError, match=r"argument `c_ref`: must be in \[0, 10000\], got -1"):
        sbw.simulate(start, "reference", "hands_off", "step", 1.0, c_ref=-1.0, k_ref=0.5)
    with pytest.raises(ValueError, match=r"argument `k_ref`: must be in \[0, 1000\], got 2000"):
        sbw.simulate(start, "reference", "hands_off", "step", 1.0, c_ref=1.0, k_ref=2000.0)


def test_motor_test_is_hands_off(start: Any) -> None:
    with pytest.raises(ValueError, match="argument `config`: controller 'motor' is the hands-off"):
        sbw.simulate(start, "motor", "rigid", "step", 1.0)


@pytest.mark.parametrize(
    ("duration", "error", "message"),
    [
        (0.0, ValueError, r"argument `duration`: must be in \[0.001, 3600\], got 0"),
        (3601.0, ValueError, r"argument `duration`: must be in \[0.001, 3600\], got 3601"),
        (float("nan"), ValueError, "argument `duration`: must be in"),
        ("1", TypeError, "argument `duration`: must be a real number, got str"),
    ],
)
def test_bad_duration(start: Any, duration: Any, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        sbw.simulate(start, "open", "impedance", "step", duration)


def test_duration_shorter_than_a_period(start: Any) -> None:
    start["ts"] = 0.005
    with pytest.raises(ValueError, match="argument `duration`: 0.002 s is shorter than one controller period"):
        sbw.simulate(start, "open", "impedance", "step", 0.002)


@pytest.mark.parametrize(
    ("excitation", "error", "message"),
    [
        ({}, ValueError, "argument `excitation`: missing key 'kind'"),
        ({"kind": 1}, TypeError, r"argument `excitation\['kind'\]`: must be a str, got int"),
        (
            {"kind": "sine", "amp": 0.1},
            ValueError,
            r"argument `excitation`: unknown key 'amp' for kind 'sine' \(expected 'kind', 'amplitude', 'hz'\)",
        ),
        ({"kind": "sine", "rms": 0.1}, ValueError, "unknown key 'rms' for kind 'sine'"),
        ({"kind": "sine", 3: 0.1}, TypeError, "argument `excitation`: keys must be str, got int"),
        ({"kind": "sine", "hz": "2"}, TypeError, r"argument `excitation\['hz'\]`: must be a real number, got str"),
        ({"kind": "sine", "hz": 0.0}, ValueError, r"argument `excitation\['hz'\]`: must be in \[0.001, 200\], got 0"),
        ({"kind": "sine", "amplitude": 11.0}, ValueError, r"excitation\['amplitude'\]`: must be in \[-10, 10\]"),
        ({"kind": "step", "t0": -1.0}, ValueError, r"excitation\['t0'\]`: must be in \[0, 3600\]"),
        ({"kind": "chirp", "f0": 5.0, "f1": 1.0}, ValueError, r"argument `excitation`: f1 \(1 Hz\) must not be below f0 \(5 Hz\)"),
        ({"kind": "chirp", "duration": 0.0}, ValueError, r"excitation\['duration'\]`: must be in \[0.001, 3600\]"),
        ({"kind": "multisine", "tones": 65}, ValueError, r"excitation\['tones'\]`: must be in \[1, 64\], got 65"),
        ({"kind": "multisine", "tones": 4.0}, TypeError, r"excitation\['tones'\]`: must be an int, got float"),
        ({"kind": "noise", "cutoff_hz": 500.0}, ValueError, r"excitation\['cutoff_hz'\]`: must be in \[0.001, 200\]"),
        ({"kind": "noise", "rms": float("nan")}, ValueError, r"excitation\['rms'\]`: must be in"),
        (0.5, TypeError, "argument `excitation`: must be a str or a dict, got float"),
        (["sine"], TypeError, "argument `excitation`: must be a str or a dict, got list"),
    ],
)
def test_bad_excitations(start: Any, excitation: Any, error: type, message: str) -> None:
    with pytest.raises(error, match=message):
        sbw.simulate(start, "open", "impedance", excitation, 1.0)


def test_bad_params_and_argument_types(start: Any) -> None:
    start["j_mot"] = 0.0
    with pytest.raises(ValueError, match="parameter `j_mot` must be > 0"):
        sbw.simulate(start, "open", "impedance", "step", 1.0)
    del start["j_mot"]
    with pytest.raises(ValueError, match="params: missing key `j_mot`"):
        sbw.simulate(start, "open", "impedance", "step", 1.0)
    with pytest.raises(TypeError, match="params must be a dict"):
        sbw.simulate([], "open", "impedance", "step", 1.0)  # type: ignore[arg-type]
    p = sbw.preset("start")
    with pytest.raises(TypeError, match="argument `controller`: must be a str, got int"):
        sbw.simulate(p, 1, "impedance", "step", 1.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="argument `config`: must be a str, got NoneType"):
        sbw.simulate(p, "open", None, "step", 1.0)  # type: ignore[arg-type]


def test_the_delayed_open_loop_is_unstable(start: Any) -> None:
    # With a one-sample delay the open loop on the start reference is
    # unstable (|z| = 1.10 at 120 Hz, sbw_core::control::torque): the
    # oscillation grows until the command saturates, and stays finite.
    r = sbw.simulate(start, "open", "impedance", "step", 2.0, delay_samples=1, limit_cycle=False)
    late = slice(r["t"].size // 2, None)
    assert r["controller.saturated"][late].mean() > 0.3
    assert np.abs(r["command.m_mot"]).max() == 7.5
    assert all(np.isfinite(v).all() for v in r.values())
    # With the limit-cycle monitor (the default) the oscillation is latched
    # as a fault within 100 ms of the command first saturating, and the
    # command ramps to exactly 0 (100 Nm/s: at most 76 periods).
    g = sbw.simulate(start, "open", "impedance", "step", 2.0, delay_samples=1)
    first_sat = int(np.argmax(np.abs(r["command.m_mot"]) == 7.5))
    latched = int(np.argmax(g["controller.fault"] == 1.0))
    assert g["controller.fault"][-1] == 1.0 and 0 < latched - first_sat <= 100
    assert (g["command.m_mot"][latched + 76 :] == 0.0).all()


def test_an_implausible_measurement_faults_and_ramps_to_zero(start: Any) -> None:
    # A 10 rad step of the intended angle pulls 35 Nm through the torsion
    # bar (the plausibility limit is 30 Nm): a fault latches, the command
    # ramps to exactly 0 and stays there.
    r = sbw.simulate(start, "torque", "impedance", {"kind": "step", "amplitude": 10.0, "t0": 0.1}, 1.0)
    assert r["controller.fault"][-1] == 1.0 and not r["controller.fault"][:100].any()
    assert r["command.m_mot"][-1] == 0.0
    assert all(np.isfinite(v).all() for v in r.values())


@pytest.mark.parametrize(
    "filt",
    [
        {"kind": "lowpass", "omega": 110.0, "zeta": 1.49},
        {"kind": "notch", "omega": 430.0, "zeta_z": 0.05, "zeta_p": 0.5},
    ],
)
def test_torque_error_is_reference_minus_filtered_m_tb(filt: Any) -> None:
    """The controller's logged error is ``M_tb,ref − H M_tb`` with ``H``
    realised here by scipy: the bilinear transform pre-warped at ``ω``
    (``fs' = ω/(2 tan(ωT/2))``), stepped by ``lfilter`` over the measured
    ``M_tb`` — a second realisation of the firmware's state-variable filter."""
    import scipy.signal as sig

    p = sbw.preset("chugh2018")
    p["gains"]["torque"]["filter"] = filt
    r = sbw.simulate(p, "torque", "impedance", "multisine", 2.0)
    w, dt = filt["omega"], p["ts"]
    if filt["kind"] == "lowpass":
        num, den = [w * w], [1.0, 2.0 * filt["zeta"] * w, w * w]
    else:
        num, den = [1.0, 2.0 * filt["zeta_z"] * w, w * w], [1.0, 2.0 * filt["zeta_p"] * w, w * w]
    b, a = sig.bilinear(num, den, fs=w / (2.0 * np.tan(w * dt / 2.0)))
    h_m_tb = sig.lfilter(b, a, r["measurement.m_tb"])
    want = r["controller.reference"] - h_m_tb
    # f64 state-variable filter vs direct form: round-off only.
    assert np.max(np.abs(r["controller.error"] - want)) <= 1e-9 * np.max(np.abs(want))
