#!/usr/bin/env python3
"""Golden reference data for the sbw integration tests (tests/golden.rs).

Run from the repository root:

    python tests/data/gen_golden.py

and commit the files it writes to tests/data/golden/. The output is
deterministic (fixed numpy seed, no clock or host data).

Independence: nothing here imports or reads sbw. Every model is built from
the equations of SPEC §2 / §3 and computed with numpy / scipy:

* the plant (1)-(4) is assembled in second-order (mass / damping /
  stiffness) form and converted to the state space of SPEC §2 by a state
  permutation, then discretised with ``scipy.signal.cont2discrete``;
* filters are discretised with ``scipy.signal.bilinear`` /
  ``scipy.signal.bilinear_zpk`` and run with ``scipy.signal.lfilter`` /
  ``scipy.signal.sosfilt``; frequency responses come from
  ``scipy.signal.freqz_zpk``.

Floats are written with ``repr`` (shortest round-trip representation, i.e.
exact binary64), so the Rust side reads back bit-identical parameters.
"""

from __future__ import annotations

import json
import math
import pathlib
import sys

import numpy as np
import scipy
import scipy.signal as sig

SEED = 20180601  # ITSC 2018
OUT = pathlib.Path(__file__).resolve().parent / "golden"

# ---------------------------------------------------------------------------
# Parameters (SPEC §7)
# ---------------------------------------------------------------------------

START_PLANT = dict(j_s=0.04, b_s=0.015, c_tb=1000.0, k_tb=0.5, j_mot=0.0045, b_mot=0.09)
START_ARM = dict(j_arm=0.07, c_arm=50.0, k_arm=2.0)
START_MODES = dict(
    j_ref=0.06, c_ref=12.0, yaw_hz=1.2, yaw_zeta=0.5, pinion_hz=2.5, pinion_zeta=0.35, zeta_z=0.6
)
OMEGA_F, D_F, TS = 200.0, 1.0, 1e-3

# SPEC §7 physical ranges.
PLANT_RANGES = dict(
    j_s=(0.02, 0.06),
    b_s=(0.005, 0.5),
    c_tb=(50.0, 2000.0),
    k_tb=(0.01, 1.0),
    j_mot=(0.002, 0.03),
    b_mot=(0.01, 0.5),
)
ARM_RANGES = dict(j_arm=(0.0, 0.15), c_arm=(0.0, 100.0), k_arm=(0.5, 5.0))
# SPEC §3 / §7: yaw 1-2 Hz, pinion 2-3 Hz, J_ref >= 5 J_mot (5 * 0.0045).
MODE_RANGES = dict(
    j_ref=(0.03, 0.15),
    c_ref=(5.0, 30.0),
    yaw_hz=(1.0, 2.0),
    yaw_zeta=(0.3, 0.8),
    pinion_hz=(2.0, 3.0),
    pinion_zeta=(0.3, 0.8),
    zeta_z=(0.3, 0.8),
)

N_RANDOM_PLANTS = 20
N_RANDOM_REFERENCES = 3
N_SAMPLES = 2000
PREWARP_PLANT = 200.0  # rad/s

# Discretisations of the plant checked against sbw.
PLANT_METHODS = [
    dict(name="zoh_1e-3", kind="zoh", dt=1e-3, prewarp=None),
    dict(name="zoh_1e-4", kind="zoh", dt=1e-4, prewarp=None),
    dict(name="bilinear_1e-3", kind="tustin", dt=1e-3, prewarp=None),
    dict(name="tustin_prewarp200_1e-3", kind="tustin", dt=1e-3, prewarp=PREWARP_PLANT),
]


def sample(rng: np.random.Generator, ranges: dict) -> dict:
    return {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in ranges.items()}


# ---------------------------------------------------------------------------
# Plant, SPEC §2
# ---------------------------------------------------------------------------


def plant_ss(plant: dict, arm: dict, config: str):
    """Continuous (A, B, C, D) of one configuration, from eqs. (1)-(4).

    Second-order form in q = [theta_s, theta_mot]:
        Mass q'' + Damp q' + Stiff q = Fin u
    with M_tb = c_tb (theta_s - theta_mot) + k_tb (omega_s - omega_mot) acting
    +on the motor and -on the wheel, and M_mot entering the motor side with a
    minus sign (eq. 2). For `impedance`, eq. (4)
        M_arm = k_arm (omega_req - omega_s) + c_arm (theta_req - theta_s)
    puts c_arm / k_arm on the wheel's diagonal and the requests into Fin.
    """
    c, k = plant["c_tb"], plant["k_tb"]
    hands_on = config != "hands_off"
    j_w = plant["j_s"] + (arm["j_arm"] if hands_on else 0.0)
    mass = np.diag([j_w, plant["j_mot"]])
    stiff = np.array([[c, -c], [-c, c]])
    damp = np.array([[plant["b_s"] + k, -k], [-k, plant["b_mot"] + k]])
    if config == "impedance":
        ca, ka = arm["c_arm"], arm["k_arm"]
        stiff[0, 0] += ca
        damp[0, 0] += ka
        # u = [theta_req, omega_req, M_mot]; theta_req enters like a spring
        # deflection, omega_req like a damper velocity.
        fin_pos = np.array([[ca, 0.0, 0.0], [0.0, 0.0, 0.0]])
        fin_vel = np.array([[0.0, ka, 0.0], [0.0, 0.0, 0.0]])
        fin_tau = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
        fin = fin_pos + fin_vel + fin_tau
    else:
        # u = [M_ext (or M_arm), M_mot]
        fin = np.array([[1.0, 0.0], [0.0, -1.0]])
    minv = np.linalg.inv(mass)
    n_in = fin.shape[1]
    # z = [theta_s, theta_mot, omega_s, omega_mot]
    a_z = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ stiff, -minv @ damp]])
    b_z = np.vstack([np.zeros((2, n_in)), minv @ fin])
    # SPEC state x = [theta_s, omega_s, theta_mot, omega_mot] = z[perm]
    perm = [0, 2, 1, 3]
    a = a_z[np.ix_(perm, perm)]
    b = b_z[perm, :]
    # Outputs y = [M_tb, theta_mot, omega_mot, theta_s, omega_s] (+ M_arm), in x.
    rows = [
        [c, k, -c, -k],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
    ]
    d = np.zeros((5, n_in))
    if config == "impedance":
        rows.append([-arm["c_arm"], -arm["k_arm"], 0.0, 0.0])
        d = np.vstack([d, [[arm["c_arm"], arm["k_arm"], 0.0]]])
    return a, b, np.array(rows), d


def discretise(ss, method: dict):
    dt = method["dt"]
    if method["kind"] == "zoh":
        ad, bd, cd, dd, _ = sig.cont2discrete(ss, dt, method="zoh")
    else:
        w0 = method["prewarp"]
        # scipy has no pre-warp for state space. Tustin maps
        #   s = (1/k) (z - 1)/(z + 1),  k = T/2   (plain),
        #                               k = tan(w0 T/2)/w0   (pre-warped at w0),
        # and in cont2discrete(method="bilinear") the step enters only as
        # k = dt/2 (I - k A, I + k A, 2 k B, D + C Bd / 2). Pre-warped Tustin
        # at T is therefore exactly bilinear at dt_eff = 2 tan(w0 T/2)/w0.
        dt_eff = dt if w0 is None else 2.0 * math.tan(w0 * dt / 2.0) / w0
        ad, bd, cd, dd, _ = sig.cont2discrete(ss, dt_eff, method="bilinear")
    return ad, bd, cd, dd


def mats(ss) -> dict:
    return {name: np.asarray(m, dtype=float).tolist() for name, m in zip("abcd", ss)}


def plant_case(name: str, plant: dict, arm: dict) -> dict:
    configs = {}
    for config in ("hands_off", "rigid", "impedance"):
        ss = plant_ss(plant, arm, config)
        configs[config] = {
            "continuous": mats(ss),
            "discrete": {m["name"]: mats(discretise(ss, m)) for m in PLANT_METHODS},
        }
    return {"name": name, "plant": plant, "arm": arm, "configs": configs}


# ---------------------------------------------------------------------------
# Filters, SPEC §3 / §4
# ---------------------------------------------------------------------------


def k_bilinear(ts: float, prewarp: float | None) -> float:
    """Bilinear constant K of s = K (1 - z^-1)/(1 + z^-1)."""
    return 2.0 / ts if prewarp is None else prewarp / math.tan(prewarp * ts / 2.0)


def lowpass_den(w: float, d: float) -> list:
    return [1.0, 2.0 * d * w, w * w]


def poly_zpk(p, k: float, invert: bool):
    """Bilinear transform of one s-polynomial factor with its own K.

    ``scipy.signal.bilinear_zpk`` (fs = K/2) maps each root r to
    (K + r)/(K - r) and puts the factor's degree in zeros (or poles) at
    z = -1; multiplying the numerator's and the denominator's results
    cancels the common z = -1 terms. A factor may therefore be mapped with a
    different K from the other factors, which is how sbw pre-warps only F.
    """
    p = np.trim_zeros(np.asarray(p, dtype=float), "f")
    roots = np.roots(p)
    # bilinear_zpk needs a proper factor, so map 1/p(s) and invert for a
    # numerator factor.
    z, pl, g = sig.bilinear_zpk([], roots, 1.0 / p[0], k / 2.0)
    if invert:  # a denominator factor
        return list(z), list(pl), float(g)
    return list(pl), list(z), 1.0 / float(g)


def zpk_of(nums, dens):
    """Product of numerator factors (poly, K) over denominator factors (poly, K)."""
    zs, ps, gain = [], [], 1.0
    for poly, k in nums:
        z, p, g = poly_zpk(poly, k, invert=False)
        zs += z
        ps += p
        gain *= g
    for poly, k in dens:
        z, p, g = poly_zpk(poly, k, invert=True)
        zs += z
        ps += p
        gain *= g
    # Cancel the z = -1 zero/pole pairs introduced per factor.
    zs = list(zs)
    ps_out = []
    for p in ps:
        hit = next((i for i, z in enumerate(zs) if z == -1.0 and p == -1.0), None)
        if hit is None:
            ps_out.append(p)
        else:
            zs.pop(hit)
    return np.array(zs, dtype=complex), np.array(ps_out, dtype=complex), gain


def from_modes(m: dict, omega_f: float, d_f: float) -> dict:
    """SPEC §3: G_ref = (1/J_ref)(s^2 + 2 z_z w_z s + w_z^2)/(q_yaw q_pin),
    w_z^2 = J_ref w_1^2 w_2^2 / c_ref so that G_ref(0) = 1/c_ref."""
    w1 = 2.0 * math.pi * m["yaw_hz"]
    w2 = 2.0 * math.pi * m["pinion_hz"]
    wz2 = m["j_ref"] * w1**2 * w2**2 / m["c_ref"]
    wz = math.sqrt(wz2)
    num = np.array([1.0, 2.0 * m["zeta_z"] * wz, wz2]) / m["j_ref"]
    den = np.polymul([1.0, 2.0 * m["yaw_zeta"] * w1, w1**2], [1.0, 2.0 * m["pinion_zeta"] * w2, w2**2])
    return dict(modes=m, num=num.tolist(), den=den.tolist(), omega_f=omega_f, d_f=d_f)


def sos_filter_case(z, p, k, x, theta) -> dict:
    sos = sig.zpk2sos(z, p, k)
    b, a = sig.zpk2tf(z, p, k)
    _, h = sig.freqz_zpk(z, p, k, worN=theta)
    return {
        "sos": sos.tolist(),
        "tf": {"b": np.real(b).tolist(), "a": np.real(a).tolist()},
        "y": sig.sosfilt(sos, x).tolist(),
        "response": {"re": h.real.tolist(), "im": h.imag.tolist()},
    }


def reference_case(name: str, ref: dict, ts: float, x, theta) -> dict:
    num, den, wf, df = ref["num"], ref["den"], ref["omega_f"], ref["d_f"]
    k = k_bilinear(ts, None)
    kf = k_bilinear(ts, wf)
    # G_ref: every factor at K = 2/T (SPEC §3, reference.rs).
    g = zpk_of([(num, k)], [(den, k)])
    # G_ref^-1 F: reference factors at K = 2/T, the filter denominator
    # pre-warped at omega_f.
    gi = zpk_of([(den, k), ([wf * wf], k)], [(num, k), (lowpass_den(wf, df), kf)])
    # Self-check against the whole-TF bilinear (all K equal): G_ref.
    b_all, a_all = sig.bilinear(num, den, fs=1.0 / ts)
    b_z, a_z = sig.zpk2tf(*g)
    assert np.allclose(np.real(b_z) / np.real(a_z[0]), b_all, rtol=1e-9, atol=1e-15)
    assert np.allclose(np.real(a_z) / np.real(a_z[0]), a_all, rtol=1e-9, atol=1e-15)
    out = dict(ref)
    out["name"] = name
    out["ts"] = ts
    out["g_ref"] = sos_filter_case(*g, x, theta)
    out["g_ref_inv_f"] = sos_filter_case(*gi, x, theta)
    return out


def section_case(name: str, kind: str, params: dict, num_factor, den_factor, x) -> dict:
    """One biquad N(s)/D(s), N mapped with K_n and D with K_d."""
    (num, kn), (den, kd) = num_factor, den_factor
    z, p, g = zpk_of([(num, kn)], [(den, kd)])
    b, a = sig.zpk2tf(z, p, g)
    b, a = np.real(b), np.real(a)
    b = np.concatenate([b, np.zeros(3 - len(b))]) / a[0]
    a = a / a[0]
    return {
        "name": name,
        "kind": kind,
        "params": params,
        "b": b.tolist(),
        "a": a.tolist(),
        "y": sig.lfilter(b, a, x).tolist(),
    }


def filter_sections(x) -> list:
    w, d, ts = OMEGA_F, D_F, TS
    kf = k_bilinear(ts, w)
    k = k_bilinear(ts, None)
    den = lowpass_den(w, d)
    prm = dict(omega_f=w, d_f=d, ts=ts)
    out = [
        section_case("lowpass", "lowpass", prm, ([w * w], kf), (den, kf), x),
        # F s and F s^2: numerator at K = 2/T, denominator pre-warped at omega_f
        # (filter/design.rs: exact low-frequency slope, F exact at its corner).
        section_case("lowpass_derivative", "lowpass_derivative", prm, ([w * w, 0.0], k), (den, kf), x),
        section_case(
            "lowpass_second_derivative", "lowpass_second_derivative", prm,
            ([w * w, 0.0, 0.0], k), (den, kf), x,
        ),
    ]
    # The lowpass the way the brief states it: scipy.signal.bilinear at
    # fs = K/2 (K pre-warped at omega_f); must agree with the zpk route.
    b_l, a_l = sig.bilinear([w * w], den, fs=kf / 2.0)
    assert np.allclose(b_l, out[0]["b"], rtol=1e-12) and np.allclose(a_l, out[0]["a"], rtol=1e-12)
    # Generic sections by scipy.signal.bilinear, plain and pre-warped.
    generic = [
        ("generic_bilinear", dict(num=[0.5, 3.0, 50.0], den=[1.0, 5.0, 40.0], ts=1e-2, prewarp=None)),
        ("generic_bilinear_prewarp", dict(num=[0.5, 3.0, 50.0], den=[1.0, 5.0, 40.0], ts=1e-2, prewarp=20.0)),
        ("generic_bilinear_notch", dict(num=[1.0, 0.0, 400.0], den=[1.0, 20.0, 400.0], ts=1e-3, prewarp=20.0)),
    ]
    for name, prm in generic:
        fs = k_bilinear(prm["ts"], prm["prewarp"]) / 2.0
        b, a = sig.bilinear(prm["num"], prm["den"], fs=fs)
        out.append(
            {
                "name": name,
                "kind": "bilinear",
                "params": prm,
                "b": b.tolist(),
                "a": a.tolist(),
                "y": sig.lfilter(b, a, x).tolist(),
            }
        )
    return out


# ---------------------------------------------------------------------------
# Output
# ---------------------------------------------------------------------------


def dump(obj, indent: int = 0) -> str:
    """JSON with dicts indented and lists of numbers kept on one line."""
    pad = " " * indent
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [f'{pad} {json.dumps(k)}: {dump(v, indent + 1)}' for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list) and obj and isinstance(obj[0], (dict, list)):
        if all(isinstance(v, list) and all(not isinstance(e, (dict, list)) for e in v) for v in obj):
            return "[" + ", ".join(dump(v) for v in obj) + "]"  # a matrix: one line
        items = [pad + " " + dump(v, indent + 1) for v in obj]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    if isinstance(obj, float):
        if not math.isfinite(obj):
            raise ValueError("non-finite value in golden data")
        return repr(obj)  # shortest round-trip: exact binary64
    return json.dumps(obj)


def write(name: str, obj: dict) -> None:
    path = OUT / name
    path.write_text(dump(obj) + "\n")
    print(f"wrote {path.relative_to(OUT.parent.parent.parent)} ({path.stat().st_size} bytes)")


def meta(what: str) -> dict:
    return {
        "generator": "tests/data/gen_golden.py",
        "what": what,
        "seed": SEED,
        "numpy": np.__version__,
        "scipy": scipy.__version__,
    }


def main() -> int:
    rng = np.random.default_rng(SEED)
    OUT.mkdir(parents=True, exist_ok=True)

    # 1. Plant discretisations.
    cases = [plant_case("start", START_PLANT, START_ARM)]
    # Corners of the SPEC §7 ranges: the stiffest / lightest and the softest / heaviest.
    cases.append(
        plant_case(
            "corner_stiff",
            {k: (lo if k.startswith("j_") else hi) for k, (lo, hi) in PLANT_RANGES.items()},
            {"j_arm": 0.0, "c_arm": 100.0, "k_arm": 5.0},
        )
    )
    cases.append(
        plant_case(
            "corner_soft",
            {k: (hi if k.startswith("j_") else lo) for k, (lo, hi) in PLANT_RANGES.items()},
            {"j_arm": 0.15, "c_arm": 0.0, "k_arm": 0.5},
        )
    )
    for i in range(N_RANDOM_PLANTS):
        cases.append(plant_case(f"random_{i:02}", sample(rng, PLANT_RANGES), sample(rng, ARM_RANGES)))
    write(
        "plant.json",
        {
            "meta": meta("scipy.signal.cont2discrete of the SPEC §2 plant configurations"),
            "methods": PLANT_METHODS,
            "cases": cases,
        },
    )

    # 2./3. Filters and the reference cascades on one fixed input.
    t = np.arange(N_SAMPLES) * TS
    x = 0.5 * np.sin(2.0 * math.pi * 0.8 * t) + rng.uniform(-0.5, 0.5, N_SAMPLES)
    x[N_SAMPLES // 2 :] += 0.3  # a step half way
    hz = np.logspace(-2, math.log10(400.0), 200)
    theta = 2.0 * math.pi * hz * TS
    refs = [reference_case("start", from_modes(START_MODES, OMEGA_F, D_F), TS, x, theta)]
    for i in range(N_RANDOM_REFERENCES):
        refs.append(reference_case(f"random_{i:02}", from_modes(sample(rng, MODE_RANGES), OMEGA_F, D_F), TS, x, theta))
    write(
        "filters.json",
        {
            "meta": meta("bilinear filter designs run by scipy.signal.lfilter / sosfilt, freqz_zpk"),
            "ts": TS,
            "input": x.tolist(),
            "sections": filter_sections(x),
            "freq_hz": hz.tolist(),
            "theta": theta.tolist(),
            "references": refs,
        },
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
