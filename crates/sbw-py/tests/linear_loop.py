"""The linear closed loop of ``sbw.simulate``, built independently.

Used by ``test_simulate.py`` and ``bench/bench_simulate.py``, twice:
:func:`closed_loop` assembles the interconnection by hand in NumPy (for
``scipy.signal.dlsim``), :func:`control_closed_loop` from python-control
blocks with ``control.interconnect`` (for ``control.forced_response``). The discrete
interconnection is the one ``sbw_core::sim::ClosedLoop::step`` runs when
nothing is limited, quantised or delayed (``oversampling=1``,
``sensors="ideal"``, huge ``m_max`` and ``drive_limit``, ``delay_samples=0``):

* plant: the SPEC §2 impedance configuration (eqs. (1)-(4)) written out here
  from the parameters, input ``[θ_s,req, ω_s,req, M_mot]``, discretised by
  ``scipy.signal.cont2discrete`` (ZOH at ``T_s``); the measurements
  ``θ_mot``, ``M_tb`` have no feed-through, so period ``k`` reads
  ``C x[k]``;
* controller: measurement ``[θ_mot, M_tb]`` of period ``k`` → ``M_mot[k]``
  with its feed-through; the reference filters from
  ``sbw.sos_reference`` / ``sbw.sos_filter`` realised section by section
  with ``scipy.signal.tf2ss`` (a single ``sos2tf`` polynomial would lose
  ~1e-8 of the DC gain to the yaw poles at ``|z − 1| ≈ 0.0075``); the
  integrals by forward Euler, ``i[k+1] = i[k] + K_i T_s e[k]``,
  ``u[k] = K_p e[k] + i[k]`` (``control/integrator.rs``, ``torque.rs``,
  ``position.rs``);
* exogenous input ``w[k] = [θ_s,req(k T_s), ω_s,req(k T_s)]``.

``controller.integrator`` is logged after the period's update, i.e. it is
``i[k+1] = i[k] + K_i T_s e[k]`` (the term the *next* command uses), so its
output row is the integrator's state-update row.

A state-space system is a tuple ``(A, B, C, D)`` of 2-D arrays.
"""

from __future__ import annotations

from typing import Any, Dict, List, Tuple

import control as ct
import numpy as np
from scipy import signal

import sbw

Ss = Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]

#: Closed-loop outputs, as ``sbw.simulate`` keys, in the order of
#: :func:`closed_loop`'s ``C`` rows.
OUTPUTS: List[str] = [
    "plant.theta_s",
    "plant.omega_s",
    "plant.theta_mot",
    "plant.omega_mot",
    "plant.m_tb",
    "excitation.m_arm",
    "command.m_mot",
    "controller.reference",
    "controller.error",
    "controller.integrator",
]

#: ``sbw.simulate`` options that make the closed loop linear.
LINEAR: Dict[str, Any] = dict(
    oversampling=1,
    sensors="ideal",
    m_max=1e6,
    drive_limit=1e6,
    delay_samples=0,
    # The limit-cycle monitor would latch the marginal start torque loop's
    # growing ~150 Hz mode: a linear comparison runs without it.
    limit_cycle=False,
)


def impedance_plant(p: Any) -> Ss:
    """Continuous plant (1)-(4) with the arm impedance, from the parameters.

    State ``[θ_s, ω_s, θ_mot, ω_mot]``, input ``[θ_s,req, ω_s,req, M_mot]``,
    output ``[M_tb, θ_mot, ω_mot, θ_s, ω_s, M_arm]`` with
    ``M_tb = c_tb (θ_s − θ_mot) + k_tb (ω_s − ω_mot)`` (3),
    ``M_arm = c_arm (θ_s,req − θ_s) + k_arm (ω_s,req − ω_s)`` (4),
    ``J_w ω̇_s = M_arm − b_s ω_s − M_tb`` (1), ``J_w = J_s + J_arm``, and
    ``J_mot ω̇_mot = M_tb − b_mot ω_mot − M_mot`` (2).
    """
    jw, jm = p["j_s"] + p["j_arm"], p["j_mot"]
    c, k = p["c_tb"], p["k_tb"]
    ca, ka = p["c_arm"], p["k_arm"]
    # M_tb and M_arm as rows over [x, u].
    m_tb_x = np.array([c, k, -c, -k])
    m_arm_x, m_arm_u = np.array([-ca, -ka, 0.0, 0.0]), np.array([ca, ka, 0.0])
    a = np.zeros((4, 4))
    b = np.zeros((4, 3))
    a[0, 1] = a[2, 3] = 1.0
    a[1] = (m_arm_x - m_tb_x) / jw
    a[1, 1] -= p["b_s"] / jw
    b[1] = m_arm_u / jw
    a[3] = m_tb_x / jm
    a[3, 3] -= p["b_mot"] / jm
    b[3, 2] = -1.0 / jm
    cm = np.vstack([m_tb_x, np.eye(4)[[2, 3, 0, 1]], m_arm_x])
    d = np.zeros((6, 3))
    d[5] = m_arm_u
    return a, b, cm, d


def zoh(sys: Ss, ts: float) -> Ss:
    a, b, c, d, _ = signal.cont2discrete(sys, ts, method="zoh")
    return a, b, c, d


def sos_ss(sos: np.ndarray) -> Ss:
    """A cascade of ``sos`` rows as one SISO state space, section by section."""
    out = None
    for row in np.atleast_2d(sos):
        sec = signal.tf2ss(row[:3], row[3:])
        out = sec if out is None else series(out, sec)
    assert out is not None
    return out


def series(first: Ss, second: Ss) -> Ss:
    """``second ∘ first`` (``first``'s output feeds ``second``)."""
    a1, b1, c1, d1 = first
    a2, b2, c2, d2 = second
    n1, n2 = a1.shape[0], a2.shape[0]
    a = np.block([[a1, np.zeros((n1, n2))], [b2 @ c1, a2]])
    b = np.vstack([b1, b2 @ d1])
    c = np.hstack([d2 @ c1, c2])
    return a, b, c, d2 @ d1


def controller(p: Any, kind: str, sos: Dict[str, np.ndarray]) -> Ss:
    """The haptic law as ``[θ_mot, M_tb] → [M_mot, reference, error, integrator]``.

    ``sos`` holds ``"g_ref"``, ``"g_ref_inv_f"`` and ``"derivative"`` (the
    single section ``K_d F·s + K_d2 F·s²``).
    """
    ts = p["ts"]
    if kind in ("open", "torque"):
        ag, bg, cg, dg = sos_ss(sos["g_ref_inv_f"])
        n = ag.shape[0]
        # e = M_ref − M_tb with M_ref = G_ref⁻¹F θ_mot (9).
        ref_c, ref_d = cg, np.hstack([dg, [[0.0]]])
        err_c, err_d = cg, np.hstack([dg, [[-1.0]]])
        b_g = np.hstack([bg, np.zeros((n, 1))])
        if kind == "open":  # M_mot = M_tb,ref
            z = np.zeros((1, n))
            return ag, b_g, np.vstack([ref_c, ref_c, err_c, z]), np.vstack(
                [ref_d, ref_d, err_d, [[0.0, 0.0]]]
            )
        kp, ki = p["gains"]["torque"]["kp"], p["gains"]["torque"]["ki"]
        # States [x_g, i]: i[k+1] = i[k] + K_i T_s e[k]; u = K_p e + i (13).
        a = np.block([[ag, np.zeros((n, 1))], [ki * ts * err_c, np.ones((1, 1))]])
        b = np.vstack([b_g, ki * ts * err_d])
        zc = np.zeros((1, 1))
        c = np.vstack(
            [
                np.hstack([kp * err_c, [[1.0]]]),
                np.hstack([ref_c, zc]),
                np.hstack([err_c, zc]),
                a[-1:],  # the logged integrator is i[k+1] (module docs)
            ]
        )
        d = np.vstack([kp * err_d, ref_d, err_d, b[-1:]])
        return a, b, c, d
    assert kind == "position"
    g = p["gains"]["position"]
    kp, ki = g["kp"], g["ki"]
    ar, br, cr, dr = sos_ss(sos["g_ref"])
    av, bv, cv, dv = sos_ss(sos["derivative"])
    nr, nv = ar.shape[0], av.shape[0]
    # θ_ref = G_ref M_tb; e = θ_mot − θ_ref = e_c x + e_d [θ_mot, M_tb] (25).
    e_c = np.hstack([-cr, np.zeros((1, nv + 1))])
    e_d = np.array([[1.0, -dr[0, 0]]])
    # States [x_r, x_v, i].
    a = np.zeros((nr + nv + 1,) * 2)
    b = np.zeros((nr + nv + 1, 2))
    a[:nr, :nr] = ar
    b[:nr, 1:] = br
    a[nr : nr + nv] += bv @ e_c
    a[nr : nr + nv, nr : nr + nv] += av
    b[nr : nr + nv] = bv @ e_d
    a[-1] += ki * ts * e_c[0]
    a[-1, -1] += 1.0
    b[-1] = ki * ts * e_d[0]
    # u = K_p e + i + (K_d F s + K_d2 F s²) e (29).
    u_c = (kp + dv[0, 0]) * e_c
    u_c[0, nr : nr + nv] += cv[0]
    u_c[0, -1] += 1.0
    u_d = (kp + dv[0, 0]) * e_d
    ref_c = np.hstack([cr, np.zeros((1, nv + 1))])
    ref_d = np.array([[0.0, dr[0, 0]]])
    c = np.vstack([u_c, ref_c, e_c, a[-1:]])
    d = np.vstack([u_d, ref_d, e_d, b[-1:]])
    return a, b, c, d


def derivative_sos(p: Any) -> np.ndarray:
    """``K_d F·s + K_d2 F·s²`` as one ``sos`` row (one shared denominator)."""
    g = p["gains"]["position"]
    d1 = sbw.sos_filter("lowpass_derivative", p)[0]
    d2 = sbw.sos_filter("lowpass_second_derivative", p)[0]
    assert np.array_equal(d1[3:], d2[3:])
    return np.concatenate([g["kd"] * d1[:3] + g["kd2"] * d2[:3], d1[3:]])[None, :]


def closed_loop(plant_d: Ss, ctrl: Ss) -> Ss:
    """Close the discrete plant with the controller: input ``w``, outputs
    :data:`OUTPUTS`."""
    a, b, c, d = plant_d
    ak, bk, ck, dk = ctrl
    bw, bu = b[:, :2], b[:, 2:]
    cm = c[[1, 0]]  # [θ_mot, M_tb]
    assert not d[[1, 0]].any(), "the measurements have no feed-through"
    n, nk = a.shape[0], ak.shape[0]
    acl = np.block([[a + bu @ dk[:1] @ cm, bu @ ck[:1]], [bk @ cm, ak]])
    bcl = np.vstack([bw, np.zeros((nk, 2))])
    plant_rows = np.hstack([c[[3, 4, 1, 2, 0, 5]], np.zeros((6, nk))])
    ctrl_rows = np.hstack([dk @ cm, ck])
    ccl = np.vstack([plant_rows, ctrl_rows])
    dcl = np.vstack([d[[3, 4, 1, 2, 0, 5], :2], np.zeros((4, 2))])
    assert ccl.shape == (len(OUTPUTS), n + nk)
    return acl, bcl, ccl, dcl


def designs(p: Any) -> Dict[str, np.ndarray]:
    """The ``sos`` designs :func:`controller` takes, from sbw."""
    return {
        "g_ref": sbw.sos_reference(p, "g_ref"),
        "g_ref_inv_f": sbw.sos_reference(p, "g_ref_inv_f"),
        "derivative": derivative_sos(p),
    }


def dlsim_closed_loop(p: Any, kind: str) -> Tuple[Any, ...]:
    """``(A, B, C, D, dt)`` of the closed loop for ``scipy.signal.dlsim``:
    input ``w``, outputs :data:`OUTPUTS`."""
    plant = zoh(impedance_plant(p), p["ts"])
    return closed_loop(plant, controller(p, kind, designs(p))) + (p["ts"],)


def control_closed_loop(p: Any, controller: str) -> Any:
    """The same interconnection from python-control blocks (``dt = T_s``):
    input ``[th_req, om_req]``, outputs :data:`OUTPUTS` but the integrator."""
    ts = p["ts"]
    plant = ct.ss(
        *zoh(impedance_plant(p), ts),
        ts,
        inputs=["th_req", "om_req", "u"],
        outputs=["m_tb", "th_mot", "om_mot", "th_s", "om_s", "m_arm"],
        name="plant",
    )

    def cascade(sos: np.ndarray, inp: str, out: str) -> Any:
        # Section by section in state space (not one tf polynomial: see linear_loop).
        sys = None
        for row in sos:
            sec = ct.ss(ct.tf(row[:3], row[3:], ts))
            sys = sec if sys is None else sec * sys
        return ct.ss(sys, inputs=[inp], outputs=[out], name=f"{inp}_to_{out}")

    def integral(ki: float) -> Any:  # i[k+1] = i[k] + K_i T_s e[k]
        return ct.ss([[1.0]], [[ki * ts]], [[1.0]], [[0.0]], ts)

    d = designs(p)
    blocks = [plant]
    if controller in ("open", "torque"):
        blocks.append(cascade(d["g_ref_inv_f"], "th_mot", "ref"))
        blocks.append(ct.summing_junction(["ref", "-m_tb"], "e", dt=ts))
        if controller == "open":
            law = ct.ss([], [], [], [[1.0]], ts, inputs=["ref"], outputs=["u"], name="law")
        else:
            g = p["gains"]["torque"]
            law = ct.ss(integral(g["ki"]) + g["kp"], inputs=["e"], outputs=["u"], name="law")
    else:
        g = p["gains"]["position"]
        blocks.append(cascade(d["g_ref"], "m_tb", "ref"))
        blocks.append(ct.summing_junction(["th_mot", "-ref"], "e", dt=ts))
        deriv = ct.ss(ct.tf(d["derivative"][0, :3], d["derivative"][0, 3:], ts))
        law = ct.ss(integral(g["ki"]) + g["kp"] + deriv, inputs=["e"], outputs=["u"], name="law")
    blocks.append(law)
    return ct.interconnect(
        blocks,
        inplist=["th_req", "om_req"],
        outlist=["th_s", "om_s", "th_mot", "om_mot", "m_tb", "m_arm", "u", "ref", "e"],
        dt=ts,
    )
