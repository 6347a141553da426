"""The loops of SPEC §5 assembled independently in python-control.

Only the plant comes from sbw (``sbw.plant_state_space``, itself checked
against the equations in ``test_plant.py``); every controller and reference
part is written here from its formula in SPEC §3-§5 and the paper, and the
loops are interconnected with python-control's ``series`` / ``append`` /
``feedback``, not with sbw's Rust interconnection code.

Continuous (the design):

- ``G_ref = (b2 s² + b1 s + b0)/(a4 s⁴ + … + a0)`` (7) from ``params["reference"]``;
- ``F = ω_f²/(s² + 2 D_f ω_f s + ω_f²)`` (8), ``G_ref⁻¹F = F · den/num``;
- ``C_M = K_p,M + K_i,M/s`` (13), ``C_θ = K_p,θ + K_i,θ/s + F (K_d,θ s + K_d2,θ s²)``
  (29) and ``G_Fb,θ = −C_θ``;
- ``H`` the optional filter on the measured ``M_tb`` of torque control
  (``gains.torque.filter``, beyond the paper; ``H = 1`` without one):
  ``ω²/(s² + 2ζω s + ω²)`` or ``(s² + 2ζ_z ω s + ω²)/(s² + 2ζ_p ω s + ω²)``;
- ``L_O = −G_ref⁻¹F P_θ``, ``L_in_M = C_M H P_tb``, ``L_o_M = C_M (H P_tb − G_ref⁻¹F P_θ)``,
  ``L_in_theta = −C_θ P_θ``, ``L_o_theta = −C_θ (P_θ − G_ref P_tb)``.

Discrete (the implementation at ``T_s``): the plant by ZOH
(``scipy.signal.cont2discrete``); ``G_ref`` and the reference part of
``G_ref⁻¹F`` by the bilinear transform at ``fs = 1/T_s``
(``scipy.signal.bilinear``), ``F`` bilinear pre-warped at ``ω_f``; the
derivative terms ``F·s``, ``F·s²`` with ``s → (2/T_s)(z − 1)/(z + 1)`` in the
numerator and F's pre-warped denominator; ``H`` bilinear pre-warped at its
``ω``; the integrators forward Euler
``K_i T_s/(z − 1)``; a command delay ``z⁻ⁿ``.

``P_tb`` alone: the absolute angle does not load the torsion bar, so
``M_tb/M_mot`` of the 4-state plant has a pole-zero cancellation at ``s = 0``
(``z = 1``); ``p_tb_tf`` removes it from the transfer function explicitly.
"""

from __future__ import annotations

from typing import Any

import control
import numpy as np
import scipy.signal as sig

import sbw


def _plant_config(arm: str) -> str:
    return {"none": "hands_off", "rigid": "rigid"}[arm]


def plant_ss(p: Any, arm: str, dt: float | None) -> control.StateSpace:
    """``M_mot → [M_tb, θ_mot]`` of ``sbw.plant_state_space`` (ZOH if ``dt``)."""
    A, B, C, D = sbw.plant_state_space(p, _plant_config(arm))
    b, c, d = B[:, [1]], C[[0, 1], :], D[[0, 1], :][:, [1]]
    if dt is None:
        return control.ss(A, b, c, d)
    Ad, Bd, Cd, Dd, _ = sig.cont2discrete((A, b, c, d), dt, method="zoh")
    return control.ss(Ad, Bd, Cd, Dd, dt)


def p_tb_tf(p: Any, arm: str, dt: float | None) -> control.TransferFunction:
    """``P_tb = M_tb/M_mot`` with the cancelled absolute-angle mode removed."""
    pl = plant_ss(p, arm, dt)
    num, den = sig.ss2tf(pl.A, pl.B, pl.C[[0], :], pl.D[[0], :])
    num, den = np.trim_zeros(num[0], "f"), np.asarray(den)
    root = 0.0 if dt is None else 1.0
    # Both polynomials vanish at the root (up to rounding): divide it out.
    assert abs(np.polyval(num, root)) <= 1e-8 * np.sum(np.abs(num)) * max(1.0, abs(root))
    assert abs(np.polyval(den, root)) <= 1e-8 * np.sum(np.abs(den)) * max(1.0, abs(root))
    num = np.polydiv(num, [1.0, -root])[0]
    den = np.polydiv(den, [1.0, -root])[0]
    return control.tf(num, den) if dt is None else control.tf(num, den, dt)


def _tf(num: Any, den: Any, dt: float | None) -> control.TransferFunction:
    return control.tf(num, den) if dt is None else control.tf(num, den, dt)


def _ss(num: Any, den: Any, dt: float | None) -> control.StateSpace:
    return control.tf2ss(_tf(num, den, dt))


def feedback_filter(p: Any, dt: float | None) -> control.StateSpace:
    """``H`` of torque control from its formula (module docs)."""
    h = p["gains"]["torque"].get("filter")
    if h is None:
        return _gain(1.0, dt)
    w = h["omega"]
    if h["kind"] == "lowpass":
        num, den = [w * w], [1.0, 2.0 * h["zeta"] * w, w * w]
    else:
        num = [1.0, 2.0 * h["zeta_z"] * w, w * w]
        den = [1.0, 2.0 * h["zeta_p"] * w, w * w]
    if dt is None:
        return _ss(num, den, None)
    fs_w = w / (2.0 * np.tan(w * dt / 2.0))
    return _ss(*sig.bilinear(num, den, fs=fs_w), dt)


def parts(p: Any, dt: float | None) -> dict[str, control.StateSpace]:
    """``G_ref``, ``G_ref⁻¹F``, ``C_M``, ``C_θ`` as state spaces."""
    r = p["reference"]
    num, den = np.asarray(r["num"], float), np.asarray(r["den"], float)
    wf, df = r["omega_f"], r["d_f"]
    fden = np.array([1.0, 2.0 * df * wf, wf * wf])
    tq, ps = p["gains"]["torque"], p["gains"]["position"]
    if dt is None:
        g_ref = (num, den)
        g_inv_f = (wf * wf * den, np.polymul(num, fden))
        # A zero integral gain adds no state (a cancelled pole at s = 0
        # would be an uncontrollable mode of the loop).
        c_m = ([tq["kp"], tq["ki"]], [1.0, 0.0]) if tq["ki"] else ([tq["kp"]], [1.0])
        der = [wf * wf * ps["kd2"], wf * wf * ps["kd"], 0.0]
        if ps["ki"]:
            # kp + ki/s + ω_f² (kd2 s² + kd s)/fden over the common s·fden
            c_th_num = np.polyadd(np.polymul([ps["kp"], ps["ki"]], fden), np.polymul(der, [1.0, 0.0]))
            c_th = (c_th_num, np.polymul([1.0, 0.0], fden))
        else:
            c_th = (np.polyadd(np.polymul([ps["kp"]], fden), der), fden)
        return {
            "g_ref": _ss(*g_ref, None),
            "g_inv_f": _ss(*g_inv_f, None),
            "c_m": _ss(*c_m, None),
            "c_th": _ss(*c_th, None),
        }
    fs = 1.0 / dt
    k = 2.0 * fs
    g_ref_d = sig.bilinear(num, den, fs=fs)
    ginv_d = sig.bilinear(den, num, fs=fs)  # G_ref⁻¹ alone is improper; its z-form is not
    # F pre-warped at ω_f: bilinear with K' = ω_f / tan(ω_f T/2).
    fs_w = wf / (2.0 * np.tan(wf * dt / 2.0))
    f_d = sig.bilinear([wf * wf], fden, fs=fs_w)
    # F's denominator in z (times (z + 1)²), and the derivative numerators
    # ω_f² s → ω_f² K (z − 1)(z + 1), ω_f² s² → ω_f² K² (z − 1)².
    kw = 2.0 * fs_w
    fden_z = (
        fden[0] * kw**2 * np.polymul([1, -1], [1, -1])
        + fden[1] * kw * np.polymul([1, -1], [1, 1])
        + fden[2] * np.polymul([1, 1], [1, 1])
    )
    d1 = wf * wf * k * np.polymul([1, -1], [1, 1])
    d2 = wf * wf * k**2 * np.polymul([1, -1], [1, -1])
    der = (ps["kd"] * d1 + ps["kd2"] * d2, fden_z)
    g_inv_f = control.series(_ss(*ginv_d, dt), _ss(*f_d, dt))

    def pi(kp: float, ki: float) -> control.StateSpace:
        # kp + ki T/(z − 1) (forward Euler); no state when ki = 0
        if not ki:
            return _gain(kp, dt)
        return _ss(np.polyadd(np.polymul([kp], [1.0, -1.0]), [ki * dt]), [1.0, -1.0], dt)

    c_m = pi(tq["kp"], tq["ki"])
    c_th = pi(ps["kp"], ps["ki"])
    if ps["kd"] or ps["kd2"]:
        c_th = control.parallel(c_th, _ss(*der, dt))
    return {"g_ref": _ss(*g_ref_d, dt), "g_inv_f": g_inv_f, "c_m": c_m, "c_th": c_th}


def _gain(k: Any, dt: float | None) -> control.StateSpace:
    k = np.atleast_2d(np.asarray(k, float))
    n_out, n_in = k.shape
    if dt is None:
        return control.ss(np.zeros((0, 0)), np.zeros((0, n_in)), np.zeros((n_out, 0)), k)
    return control.ss(np.zeros((0, 0)), np.zeros((0, n_in)), np.zeros((n_out, 0)), k, dt)


def loop(
    p: Any, name: str, arm: str, domain: str = "continuous", delay_samples: int = 0
) -> control.LTI:
    """The return ratio ``L`` of loop ``name`` (module docs)."""
    dt = None if domain == "continuous" else p["ts"]
    b = parts(p, dt)
    pl = plant_ss(p, arm, dt)
    p_th = pl[1, 0]
    if name == "L_O":
        lp = control.series(p_th, b["g_inv_f"], _gain(-1.0, dt))
    elif name == "L_in_M":
        h = control.ss2tf(feedback_filter(p, dt))
        lp = control.series(p_tb_tf(p, arm, dt), h, control.ss2tf(b["c_m"]))
    elif name == "L_o_M":
        # [M_tb, θ_mot] → H M_tb − G_ref⁻¹F θ_mot on the one plant
        comb = control.series(
            control.append(feedback_filter(p, dt), b["g_inv_f"]), _gain([[1.0, -1.0]], dt)
        )
        lp = control.series(pl, comb, b["c_m"])
    elif name == "L_in_theta":
        lp = control.series(p_th, b["c_th"], _gain(-1.0, dt))
    elif name == "L_o_theta":
        # [M_tb, θ_mot] → θ_mot − G_ref M_tb
        comb = control.series(control.append(b["g_ref"], _gain(1.0, dt)), _gain([[-1.0, 1.0]], dt))
        lp = control.series(pl, comb, b["c_th"], _gain(-1.0, dt))
    else:
        raise ValueError(name)
    if dt is not None and delay_samples:
        lp = control.series(_tf([1.0], [1.0] + [0.0] * delay_samples, dt), lp)
    return lp
