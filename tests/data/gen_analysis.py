#!/usr/bin/env python3
"""Golden reference data for the linear-analysis tests (tests/analysis.rs).

Run from the repository root:

    python tests/data/gen_analysis.py

and commit the file it writes, tests/data/golden_analysis/loops.json. The
output is deterministic (fixed numpy seed, no clock or host data).

Independence: nothing here imports or reads sbw. Every loop is assembled with
python-control from the equations of SPEC §2-§5 and the paper:

* the plant (1)-(3) in second-order form, state [θ_s, θ_mot, ω_s, ω_mot]
  (not sbw's ordering or coordinates); P_tb for the torque inner loop from its
  transfer function (k s + c)(J_w s + b_s) / (s (J_w s + b_s)(J_mot s + b_mot)
  + (k s + c)((J_w + J_mot) s + b_s + b_mot));
* G_ref (7) and G_ref^-1 F (8) as transfer functions of the published
  coefficient form, the laws (13), (29) as sums of transfer functions (terms
  with zero gain left out);
* discrete: plant by ``control.sample_system(..., 'zoh')``; G_ref by
  ``scipy.signal.bilinear`` (K = 2/T); G_ref^-1 F by the bilinear map written
  out as polynomials in z^-1, the reference factors with K = 2/T and F's
  denominator with K_f = ω_f / tan(ω_f T/2) (SPEC §4); F·s, F·s² with the
  numerator at K = 2/T and the denominator at K_f; integrators by forward
  Euler K_i T z^-1/(1 - z^-1); the command delay z^-n;
* loops by ``series`` / ``*`` and a hand-written combiner [1, -G] acting on
  the plant's two outputs (one plant, not two copies).

Golden values:

* stability: poles of ``control.feedback(L, 1)``;
* margins: ``control.stability_margins(L, returnall=True)`` (method 'poly',
  also for discrete loops: 'best' falls back to coarse FRD interpolation);
  the phase margin of a crossover is |PM| of python-control's
  ``(∠L mod 360) - 180`` = SPEC's 180 - |∠L|, the loop's PM the smallest;
  python-control's gm is the gain margin closest to 0 dB;
* bandwidth: ``control.bandwidth(feedback(L, 1), dbdrop=20 log10(1/√2))``
  for continuous loops (SPEC: |T(0)|/√2). python-control 0.10's bandwidth
  evaluates a discrete system at z = jω when refining (a bug), so discrete
  bandwidths come from the state-space response at z = e^{jωT} on a dense
  grid refined with ``scipy.optimize.brentq``;
* frequency responses: L evaluated from its state space by python-control
  (``sys(x)``: a linear solve of (xI - A) X = B per point).

Every case is cross-checked against an independent dense-grid evaluation
(brentq on |L| - 1 and on Im L / |L|); a case where python-control's
polynomial margins disagree with it by more than 0.05° / 0.2 % is not kept
(the count is printed).

Floats are written with ``repr`` (shortest round-trip form), so the Rust side
reads bit-identical parameters.
"""

from __future__ import annotations

import json
import math
import pathlib
import sys
import warnings

import control as ct
import numpy as np
import scipy
import scipy.optimize as opt
import scipy.signal as sig

SEED = 20181104  # ITSC 2018, Maui
OUT = pathlib.Path(__file__).resolve().parent / "golden_analysis"
N_RANDOM = 24
TS = 1e-3

START = dict(
    plant=dict(j_s=0.04, b_s=0.015, c_tb=1000.0, k_tb=0.5, j_mot=0.0045, b_mot=0.09),
    arm=dict(j_arm=0.07, c_arm=50.0, k_arm=2.0),
    modes=dict(j_ref=0.06, c_ref=12.0, yaw_hz=1.2, yaw_zeta=0.5, pinion_hz=2.5,
               pinion_zeta=0.35, zeta_z=0.6),
    omega_f=200.0,
    d_f=1.0,
    gains=dict(torque=dict(kp=1.0, ki=110.0),
               position=dict(kp=30.0, kd=2.0, ki=0.0, kd2=0.0)),
)

PLANT_RANGES = dict(j_s=(0.02, 0.06), b_s=(0.005, 0.5), c_tb=(50.0, 2000.0),
                    k_tb=(0.01, 1.0), j_mot=(0.002, 0.03), b_mot=(0.01, 0.5))
ARM_RANGES = dict(j_arm=(0.0, 0.15), c_arm=(0.0, 100.0), k_arm=(0.5, 5.0))
MODE_RANGES = dict(c_ref=(5.0, 30.0), yaw_hz=(1.0, 2.0), yaw_zeta=(0.3, 0.8),
                   pinion_hz=(2.0, 3.0), pinion_zeta=(0.3, 0.8), zeta_z=(0.3, 0.8))

LOOPS = ["L_O", "L_in_M", "L_o_M", "L_in_theta", "L_o_theta"]
SETTINGS = [("continuous", 0), ("discrete", 0), ("discrete", 1)]
ARMS = ["none", "rigid"]
RESP_POINTS = 12
DENSE_POINTS = 20000
EPSW = 1e-6  # rad/s: crossings below are static gain (python-control's epsw)


# ---------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------

def reference_from_modes(j_ref, c_ref, yaw_hz, yaw_zeta, pinion_hz, pinion_zeta, zeta_z):
    """SPEC §3: G_ref = (1/J_ref)(s² + 2ζ_z ω_z s + ω_z²)/((s² + 2ζ1ω1 s + ω1²)(s² + 2ζ2ω2 s + ω2²))."""
    w1, w2 = 2 * math.pi * yaw_hz, 2 * math.pi * pinion_hz
    wz2 = j_ref * w1 ** 2 * w2 ** 2 / c_ref
    wz = math.sqrt(wz2)
    num = [1.0 / j_ref, 2.0 * zeta_z * wz / j_ref, wz2 / j_ref]
    den = list(np.polymul([1.0, 2 * yaw_zeta * w1, w1 ** 2], [1.0, 2 * pinion_zeta * w2, w2 ** 2]))
    return [float(x) for x in num], [float(x) for x in den]


def params_start():
    num, den = reference_from_modes(**START["modes"])
    return dict(plant=dict(START["plant"]), arm=dict(START["arm"]),
                reference=dict(num=num, den=den, omega_f=START["omega_f"], d_f=START["d_f"]),
                gains=json.loads(json.dumps(START["gains"])), ts=TS)


def params_random(rng):
    u = lambda lo, hi: float(rng.uniform(lo, hi))
    plant = {k: u(*v) for k, v in PLANT_RANGES.items()}
    arm = {k: u(*v) for k, v in ARM_RANGES.items()}
    modes = {k: u(*v) for k, v in MODE_RANGES.items()}
    # SPEC §7: J_ref >= 5 J_mot.
    jr_lo = max(0.03, 5.0 * plant["j_mot"])
    modes["j_ref"] = u(jr_lo, max(0.15, 1.5 * jr_lo))
    num, den = reference_from_modes(**modes)
    gains = dict(
        torque=dict(kp=u(0.5, 2.0), ki=u(50.0, 200.0)),
        position=dict(kp=u(15.0, 60.0), kd=u(1.0, 3.0),
                      ki=u(0.0, 40.0) if rng.uniform() < 0.5 else 0.0,
                      kd2=u(0.0, 0.01) if rng.uniform() < 0.5 else 0.0),
    )
    return dict(plant=plant, arm=arm,
                reference=dict(num=num, den=den, omega_f=u(150.0, 300.0), d_f=u(0.7, 1.0)),
                gains=gains, ts=TS)


# ---------------------------------------------------------------------------
# Blocks (SPEC §2-§4), continuous or discrete
# ---------------------------------------------------------------------------

def j_w(p, arm):
    return p["plant"]["j_s"] + (p["arm"]["j_arm"] if arm == "rigid" else 0.0)


def plant_tb_theta(p, arm):
    """M_mot -> [M_tb, θ_mot], second-order form, state [θ_s, θ_mot, ω_s, ω_mot]."""
    pl = p["plant"]
    jw, jm, c, k = j_w(p, arm), pl["j_mot"], pl["c_tb"], pl["k_tb"]
    M = np.diag([jw, jm])
    D = np.array([[pl["b_s"] + k, -k], [-k, pl["b_mot"] + k]])
    K = np.array([[c, -c], [-c, c]])
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ D]])
    B = np.vstack([np.zeros((2, 1)), Minv @ np.array([[0.0], [-1.0]])])  # -M_mot on the motor (2)
    C = np.array([[c, -c, k, -k], [0.0, 1.0, 0.0, 0.0]])
    return ct.ss(A, B, C, np.zeros((2, 1)))


def plant_theta(p, arm):
    return plant_tb_theta(p, arm)[1, 0]


def plant_tb(p, arm):
    """P_tb = M_tb/M_mot as its (minimal, third-order) transfer function."""
    pl = p["plant"]
    jw, jm, c, k, bs, bm = j_w(p, arm), pl["j_mot"], pl["c_tb"], pl["k_tb"], pl["b_s"], pl["b_mot"]
    ksc = np.array([k, c])
    zw, zm = np.array([jw, bs]), np.array([jm, bm])
    num = np.polymul(ksc, zw)
    den = np.polyadd(np.polymul([1.0, 0.0], np.polymul(zw, zm)), np.polymul(ksc, np.polyadd(zw, zm)))
    return ct.ss(ct.tf(num, den))


def zoh(sys_c, dt):
    return ct.sample_system(sys_c, dt, "zoh")


def lowpass_den(p):
    wf, df = p["reference"]["omega_f"], p["reference"]["d_f"]
    return [1.0, 2.0 * df * wf, wf * wf]


def bilin_poly(coeffs, k):
    """p(s)(1 + z^-1)^n at s = k (1 - z^-1)/(1 + z^-1), as z^-1 coefficients."""
    n = len(coeffs) - 1
    out = np.zeros(n + 1)
    for i, a in enumerate(coeffs):  # a multiplies s^(n - i)
        m = n - i
        term = np.array([1.0])
        for _ in range(m):
            term = np.polymul(term, [1.0, -1.0])
        for _ in range(i):
            term = np.polymul(term, [1.0, 1.0])
        out += a * k ** m * term
    return out


def k_warp(p):
    wf = p["reference"]["omega_f"]
    return wf / math.tan(wf * p["ts"] / 2.0)


def reference_factors(p):
    """den = a4 · q_lo · q_hi (monic real quadratics, by np.roots, conjugate
    pairs kept together, ordered by natural frequency); num = b2 · q_z."""
    r = p["reference"]
    roots = np.roots(r["den"])
    upper = sorted([z for z in roots if z.imag > 0], key=abs)
    if len(upper) != 2:
        raise ValueError("reference poles are not two complex pairs")
    quads = [np.real(np.poly([z, np.conj(z)])) for z in upper]
    b2 = r["num"][0]
    qz = np.array(r["num"]) / b2
    return r["den"][0], quads[0], quads[1], b2, qz


def series_tf(sections, gain, dt):
    sys_ = ct.ss(ct.tf([gain], [1.0], dt))
    for num, den in sections:
        sys_ = ct.ss(ct.tf(num, den, dt)) * sys_
    return sys_


def g_ref(p, dom):
    """G_ref (7); discrete: bilinear K = 2/T (scipy.signal.bilinear) of the two
    second-order sections [q_z/q_lo] and [1/q_hi] (a companion form of the
    quartic in z loses ~1e-8 to its clustered roots near z = 1)."""
    r = p["reference"]
    if dom == "continuous":
        return ct.ss(ct.tf(r["num"], r["den"]))
    a4, qlo, qhi, b2, qz = reference_factors(p)
    fs = 1.0 / p["ts"]
    s1 = sig.bilinear(qz, qlo, fs=fs)
    s2 = sig.bilinear([1.0], qhi, fs=fs)
    return series_tf([s1, s2], b2 / a4, p["ts"])


def g_ref_inv_f(p, dom):
    """G_ref^-1 F (8); discrete: sections [q_lo/q_z] (K = 2/T) and
    [q_hi ω_f²/(s² + 2D_f ω_f s + ω_f²)] (numerator K = 2/T, denominator K_f),
    the bilinear map written out as polynomials in z^-1."""
    r = p["reference"]
    wf2 = r["omega_f"] ** 2
    if dom == "continuous":
        return ct.ss(ct.tf(wf2 * np.array(r["den"]), np.polymul(r["num"], lowpass_den(p))))
    a4, qlo, qhi, b2, qz = reference_factors(p)
    k = 2.0 / p["ts"]
    s1 = (bilin_poly(qlo, k), bilin_poly(qz, k))
    s2 = (wf2 * bilin_poly(qhi, k), bilin_poly(lowpass_den(p), k_warp(p)))
    return series_tf([s1, s2], a4 / b2, p["ts"])


def integrator(ki, dom, ts):
    if dom == "continuous":
        return ct.tf([ki], [1.0, 0.0])
    return ct.tf([ki * ts], [1.0, -1.0], ts)  # forward Euler: K_i T z^-1 / (1 - z^-1)


def torque_law(p, dom):
    g = p["gains"]["torque"]
    ts = None if dom == "continuous" else p["ts"]
    law = ct.tf([g["kp"]], [1.0]) if ts is None else ct.tf([g["kp"]], [1.0], ts)
    if g["ki"] != 0.0:
        law = law + integrator(g["ki"], dom, p["ts"])
    return ct.ss(law)


def position_law(p, dom):
    """C_θ = K_p + K_i/s + F(K_d s + K_d2 s²) = -G_Fb,θ."""
    g = p["gains"]["position"]
    wf2 = p["reference"]["omega_f"] ** 2
    ts = None if dom == "continuous" else p["ts"]
    terms = [ct.tf([g["kp"]], [1.0]) if ts is None else ct.tf([g["kp"]], [1.0], ts)]
    if g["ki"] != 0.0:
        terms.append(integrator(g["ki"], dom, p["ts"]))
    if g["kd"] != 0.0 or g["kd2"] != 0.0:
        dnum = [g["kd2"] * wf2, g["kd"] * wf2, 0.0]
        if ts is None:
            terms.append(ct.tf(dnum, lowpass_den(p)))
        else:
            terms.append(ct.tf(bilin_poly(dnum, 2.0 / ts), bilin_poly(lowpass_den(p), k_warp(p)), ts))
    law = terms[0]
    for t in terms[1:]:
        law = law + t
    return ct.ss(law)


def delay(n, ts):
    d = ct.tf([1.0], [1.0], ts)
    for _ in range(n):
        d = d * ct.tf([1.0], [1.0, 0.0], ts)
    return ct.ss(d)


def combiner(g, swap):
    """[u0, u1] -> u0 - G u1 (swap: u1 - G u0), one copy of G's states."""
    A, B, C, D = g.A, g.B, g.C, g.D
    n = A.shape[0]
    if swap:
        Bc = np.hstack([B, np.zeros((n, 1))])
        Dc = np.array([[-D[0, 0], 1.0]])
    else:
        Bc = np.hstack([np.zeros((n, 1)), B])
        Dc = np.array([[1.0, -D[0, 0]]])
    return ct.ss(A, Bc, -C, Dc, g.dt)


def build_loop(p, name, arm, dom, d):
    ts = p["ts"]
    disc = dom == "discrete"
    P2 = zoh(plant_tb_theta(p, arm), ts) if disc else plant_tb_theta(p, arm)
    Pth = P2[1, 0]
    if name == "L_O":
        L = -1.0 * (g_ref_inv_f(p, dom) * Pth)
    elif name == "L_in_M":
        Ptb = zoh(plant_tb(p, arm), ts) if disc else plant_tb(p, arm)
        L = torque_law(p, dom) * Ptb
    elif name == "L_o_M":
        L = torque_law(p, dom) * combiner(g_ref_inv_f(p, dom), False) * P2
    elif name == "L_in_theta":
        L = -1.0 * (position_law(p, dom) * Pth)
    elif name == "L_o_theta":
        L = -1.0 * (position_law(p, dom) * combiner(g_ref(p, dom), True) * P2)
    else:
        raise ValueError(name)
    if disc and d:
        L = L * delay(d, ts)
    return L


# ---------------------------------------------------------------------------
# Golden values
# ---------------------------------------------------------------------------

def point(L, w):
    return np.exp(1j * w * L.dt) if L.isdtime() else 1j * w


def evalf(L, w):
    return complex(np.squeeze(L(point(L, w))))


def closed_stable(L):
    T = ct.feedback(L, 1)
    poles = T.poles()
    if L.isdtime():
        return bool(np.max(np.abs(poles)) < 1.0 - 1e-9), T
    scale = max(1.0, float(np.max(np.abs(poles))))
    return bool(np.max(poles.real) < -1e-9 * scale), T


def dense_grid(L):
    hi = math.pi / L.dt if L.isdtime() else 1e6
    w = np.logspace(-3, math.log10(hi), DENSE_POINTS)
    if L.isdtime():
        w[-1] = hi
    return w


def dense_margins(L):
    """Independent check: all |L| = 1 and ∠L = 180° crossings by brentq."""
    w = dense_grid(L)
    g = np.squeeze(L(point(L, w)))
    lg = np.log(np.abs(g))
    wc = []
    for i in np.nonzero(np.sign(lg[:-1]) != np.sign(lg[1:]))[0]:
        f = lambda u: math.log(abs(evalf(L, math.exp(u))))
        wc.append(math.exp(opt.brentq(f, math.log(w[i]), math.log(w[i + 1]), xtol=1e-14)))
    pm = [180.0 - abs(math.degrees(np.angle(evalf(L, x)))) for x in wc]
    wp, gm = [], []
    im = g.imag
    last = len(w) - 1 if L.isdtime() else len(w)
    for i in np.nonzero(np.sign(im[:last - 1]) != np.sign(im[1:last]))[0]:
        if g[i].real >= 0 and g[i + 1].real >= 0:
            continue
        f = lambda u: evalf(L, math.exp(u)).imag / abs(evalf(L, math.exp(u)))
        x = math.exp(opt.brentq(f, math.log(w[i]), math.log(w[i + 1]), xtol=1e-14))
        v = evalf(L, x)
        if v.real < 0:
            wp.append(x)
            gm.append(-20 * math.log10(abs(v)))
    if L.isdtime() and g[-1].real < 0:
        wp.append(w[-1])
        gm.append(-20 * math.log10(abs(g[-1].real)))
    return wc, pm, wp, gm


def pc_margins(L):
    """python-control's margins, all crossings at ω > 0: continuous by the
    'poly' method (static crossings below EPSW dropped), discrete as an FRD of
    L on DENSE_POINTS frequencies up to (not including) π/T."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if L.isdtime():
            w = np.geomspace(1e-3, math.pi / L.dt, DENSE_POINTS)[:-1]
            gm, pm, sm, wpc, wgc, wms = ct.stability_margins(ct.frd(L, w), returnall=True)
        else:
            gm, pm, sm, wpc, wgc, wms = ct.stability_margins(L, returnall=True, method="poly",
                                                             epsw=EPSW)
    pm = np.abs(np.atleast_1d(pm))
    wgc = np.atleast_1d(wgc)
    gm = np.atleast_1d(gm)
    wpc = np.atleast_1d(wpc)
    # Phase crossings where |L| < 1e-10 (gm > 200 dB) are round-off roots of
    # the 'poly' method far above every pole: dropped.
    keep = np.isfinite(gm) & (gm > 0) & (wpc > EPSW) & (gm < 1e10)
    gm_db, wpc = 20 * np.log10(gm[keep]), wpc[keep]
    return wgc, pm, wpc, gm_db


def bandwidth(T):
    drop = 20 * math.log10(1 / math.sqrt(2))
    if T.isctime():
        bw = ct.bandwidth(T, dbdrop=drop)
        return None if not np.isfinite(bw) else float(bw)
    t0 = abs(complex(np.squeeze(T(1.0))))
    w = dense_grid(T)
    m = np.abs(np.squeeze(T(point(T, w))))
    idx = np.nonzero(m < t0 / math.sqrt(2))[0]
    if len(idx) == 0:
        return None
    i = idx[0]
    f = lambda x: abs(evalf(T, x)) - t0 / math.sqrt(2)
    return float(opt.brentq(f, w[i - 1], w[i], xtol=1e-13))


def case(p, name, arm, dom, d, label):
    L = build_loop(p, name, arm, dom, d)
    stable, T = closed_stable(L)
    wgc, pm, wpc, gm_db = pc_margins(L)
    dwc, dpm, dwp, dgm = dense_margins(L)
    # Cross-check python-control's margins against the dense grid: the loop's
    # PM (smallest) and its crossover, and the gain margin closest to 0 dB
    # (the dense grid also has the Nyquist point ω = π/T, which
    # python-control leaves out: compared without it).
    dgm_pc = [x for x, f in zip(dgm, dwp) if not (L.isdtime() and f == math.pi / L.dt)]
    why = []
    if (len(pm) == 0) != (len(dpm) == 0):
        why.append(f"crossover count {len(pm)} vs {len(dpm)}")
    elif len(pm):
        if abs(min(pm) - min(dpm)) >= 0.05:
            why.append(f"pm {min(pm)} vs {min(dpm)}")
        if abs(wgc[np.argmin(pm)] / dwc[int(np.argmin(dpm))] - 1) >= 2e-3:
            why.append(f"wc {wgc[np.argmin(pm)]} vs {dwc[int(np.argmin(dpm))]}")
    if (len(gm_db) == 0) != (len(dgm_pc) == 0):
        why.append(f"gm count {list(gm_db)} vs {dgm_pc}")
    elif len(gm_db) and abs(np.min(np.abs(gm_db)) - np.min(np.abs(dgm_pc))) >= 0.02:
        why.append(f"gm {list(gm_db)} vs {dgm_pc}")
    agree = not why
    if why:
        print(f"  {label}: " + "; ".join(why), file=sys.stderr)
    i = int(np.argmin(pm)) if len(pm) else None
    j = int(np.argmin(np.abs(gm_db))) if len(gm_db) else None
    top = math.pi / p["ts"] * 0.95 if dom == "discrete" else 3000.0
    ws = np.logspace(0.0, math.log10(top), RESP_POINTS)
    resp = [evalf(L, x) for x in ws]
    bw = bandwidth(T)
    out = dict(
        id=label, loop=name, arm=arm, domain=dom, delay_samples=d, params=p,
        stable=stable, nstates=int(L.nstates),
        pm_deg=float(pm[i]) if i is not None else None,
        crossover_hz=float(wgc[i] / (2 * math.pi)) if i is not None else None,
        pm_all_deg=[float(x) for x in pm],
        crossover_all_hz=[float(x / (2 * math.pi)) for x in wgc],
        gm_db=float(gm_db[j]) if j is not None else None,
        gm_hz=float(wpc[j] / (2 * math.pi)) if j is not None else None,
        gm_all_db=[float(x) for x in gm_db],
        phase_crossover_all_hz=[float(x / (2 * math.pi)) for x in wpc],
        # The dense-grid check, Nyquist point ω = π/T included: the gain
        # margin closest to 0 dB over every phase crossover.
        gm_dense_db=float(min(dgm, key=abs)) if dgm else None,
        bandwidth_hz=None if bw is None else bw / (2 * math.pi),
        response=dict(omega=[float(x) for x in ws], re=[r.real for r in resp],
                      im=[r.imag for r in resp]),
    )
    return out, agree


def main():
    rng = np.random.default_rng(SEED)
    cases, skipped = [], 0

    def keep(c, agree):
        """Keep case `c` unless python-control disagrees with the dense grid (counted)."""
        nonlocal skipped
        if not agree:
            print(f"warning: python-control margins disagree with the dense grid: {c['id']}",
                  file=sys.stderr)
            skipped += 1
            return False
        cases.append(c)
        return True

    p = params_start()
    for name in LOOPS:
        for arm in ARMS:
            for dom, d in SETTINGS:
                keep(*case(p, name, arm, dom, d, f"start/{name}/{arm}/{dom}/{d}"))
    kept, tries = 0, 0
    while kept < N_RANDOM:
        tries += 1
        p = params_random(rng)
        name = LOOPS[int(rng.integers(len(LOOPS)))]
        arm = ARMS[int(rng.integers(2))]
        dom, d = SETTINGS[int(rng.integers(3))]
        c, agree = case(p, name, arm, dom, d, f"random{tries}/{name}/{arm}/{dom}/{d}")
        if c["stable"] and keep(c, agree):
            kept += 1
    OUT.mkdir(parents=True, exist_ok=True)
    doc = dict(
        generator="tests/data/gen_analysis.py",
        seed=SEED,
        versions=dict(python_control=ct.__version__, scipy=scipy.__version__, numpy=np.__version__),
        skipped_disagreeing=skipped,
        random_tries=tries,
        cases=cases,
    )
    path = OUT / "loops.json"
    path.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {path}: {len(cases)} cases ({kept} random of {tries} tries, {skipped} skipped)")


if __name__ == "__main__":
    main()
