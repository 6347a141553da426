"""Metrics of one sample, and of a chunk of samples (the unit of work).

Column names (``<dom>`` is ``c``, ``d0`` or ``d1``: continuous, discrete
with 0 or 1 sample of command delay; ``<arm>`` is ``none`` or ``rigid``):

- ``<loop>.<arm>.<dom>.pm`` / ``.gm_up`` / ``.gm_lo`` / ``.stable``: the
  margins of :func:`sbw.margins` (PM [deg], upper / lower GM [dB]; a margin
  that does not exist is ``inf`` (PM, upper GM) or ``-inf`` (lower GM));
  stability from the closed-loop eigenvalues;
- ``<controller>.<dom>.stable``: every loop of the controller stable with
  and without the arm; ``<controller>.<dom>.pm``: the smallest PM over them;
  ``<controller>.<dom>.gm``: the smallest upper GM;
- ``bw.<controller>.<arm>.<dom>``: :func:`sbw.bandwidth` [Hz] (``inf``
  where ``|T|`` never drops by 3 dB);
- ``L_d_<controller>.pm`` / ``.stable``: the contact loop (24) with the
  arm at the sample's ``c_arm``; with a ``c_arm_grid`` also
  ``L_d_<controller>.grid_pm`` (smallest) and ``.grid_stable`` (all);
- with ``[simulate]``: ``sim.<controller>.peak`` (max ``|M_mot|`` [Nm]),
  ``.hf_rms`` (RMS of ``M_mot`` above ``hf_hz``, from the FFT of the last
  80 % of the run), ``.track_rms`` (RMS of ``controller.error``) and
  ``.fault`` (a fault latched);
- ``error``: empty, or the message of the ``ValueError`` that the sample
  raised (its metrics are then NaN / False).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from .. import _sbw
from ._spec import CONTROLLER_LOOPS, DOMAINS, RANGES, Spec, point_params, sample_seed

ARMS = ("none", "rigid")


def _f(x: Any, none: float) -> float:
    return none if x is None else float(x)


def metric_columns(spec: Spec) -> list[tuple[str, str]]:
    """``(name, kind)`` of every metric column; kind ``"f"`` float, ``"b"`` bool."""
    m = spec.metrics
    cols: list[tuple[str, str]] = []
    for ctrl in m.controllers:
        for dom in m.domains:
            for lp in CONTROLLER_LOOPS[ctrl]:
                for arm in ARMS:
                    k = f"{lp}.{arm}.{dom}"
                    cols += [(k + ".pm", "f"), (k + ".gm_up", "f"), (k + ".gm_lo", "f"), (k + ".stable", "b")]
            cols += [(f"{ctrl}.{dom}.stable", "b"), (f"{ctrl}.{dom}.pm", "f"), (f"{ctrl}.{dom}.gm", "f")]
    if m.bandwidth:
        for ctrl in m.controllers:
            if ctrl == "open_loop":
                continue
            for arm in ARMS:
                for dom in m.domains:
                    cols.append((f"bw.{ctrl}.{arm}.{dom}", "f"))
    if m.contact:
        for ctrl in m.controllers:
            cols += [(f"L_d_{ctrl}.pm", "f"), (f"L_d_{ctrl}.stable", "b")]
            if m.c_arm_grid:
                cols += [(f"L_d_{ctrl}.grid_pm", "f"), (f"L_d_{ctrl}.grid_stable", "b")]
    if spec.simulate is not None:
        for ctrl in spec.simulate.controllers:
            k = f"sim.{ctrl}"
            cols += [(k + ".peak", "f"), (k + ".hf_rms", "f"), (k + ".track_rms", "f"), (k + ".fault", "b")]
    return cols


def hf_rms(x: np.ndarray, fs: float, f_hz: float) -> float:
    """RMS of the part of ``x`` above ``f_hz`` (mean removed; Parseval on the rFFT)."""
    n = len(x)
    if n < 4:
        return 0.0
    X = np.fft.rfft(x - np.mean(x))
    f = np.fft.rfftfreq(n, 1.0 / fs)
    w = np.full(len(X), 2.0)
    w[0] = 1.0
    if n % 2 == 0:
        w[-1] = 1.0
    keep = f > f_hz
    return float(math.sqrt(np.sum(w[keep] * np.abs(X[keep]) ** 2) / n**2))


def evaluate(spec: Spec, params: dict[str, Any], index: int) -> dict[str, Any]:
    """Every metric of one parameter set (see the module docstring)."""
    m = spec.metrics
    out: dict[str, Any] = {}
    for ctrl in m.controllers:
        for dom in m.domains:
            domain, d = DOMAINS[dom]
            st = True
            pm = math.inf
            gm = math.inf
            for lp in CONTROLLER_LOOPS[ctrl]:
                for arm in ARMS:
                    r = _sbw.margins(params, lp, arm, domain, d)  # type: ignore[arg-type]
                    k = f"{lp}.{arm}.{dom}"
                    out[k + ".pm"] = _f(r["pm_deg"], math.inf)
                    out[k + ".gm_up"] = _f(r["gm_upper_db"], math.inf)
                    out[k + ".gm_lo"] = _f(r["gm_lower_db"], -math.inf)
                    out[k + ".stable"] = bool(r["stable"])
                    st = st and bool(r["stable"])
                    pm = min(pm, out[k + ".pm"])
                    gm = min(gm, out[k + ".gm_up"])
            out[f"{ctrl}.{dom}.stable"] = st
            out[f"{ctrl}.{dom}.pm"] = pm
            out[f"{ctrl}.{dom}.gm"] = gm
    if m.bandwidth:
        for ctrl in m.controllers:
            if ctrl == "open_loop":
                continue
            for arm in ARMS:
                for dom in m.domains:
                    domain, d = DOMAINS[dom]
                    b = _sbw.bandwidth(params, ctrl, arm, domain, d)  # type: ignore[arg-type]
                    out[f"bw.{ctrl}.{arm}.{dom}"] = _f(b, math.inf)
    if m.contact:
        for ctrl in m.controllers:
            r = _sbw.margins(params, f"L_d_{ctrl}", "rigid")  # type: ignore[arg-type]
            out[f"L_d_{ctrl}.pm"] = _f(r["pm_deg"], math.inf)
            out[f"L_d_{ctrl}.stable"] = bool(r["stable"])
            if m.c_arm_grid:
                gpm, gst = math.inf, True
                for c in m.c_arm_grid:
                    q = dict(params)
                    q["c_arm"] = c
                    r = _sbw.margins(q, f"L_d_{ctrl}", "rigid")  # type: ignore[arg-type]
                    gpm = min(gpm, _f(r["pm_deg"], math.inf))
                    gst = gst and bool(r["stable"])
                out[f"L_d_{ctrl}.grid_pm"] = gpm
                out[f"L_d_{ctrl}.grid_stable"] = gst
    s = spec.simulate
    if s is not None:
        seed = sample_seed(spec.seed, index)
        for ctrl in s.controllers:
            tr = _sbw.simulate(
                params,  # type: ignore[arg-type]
                "open" if ctrl == "open_loop" else ctrl,  # type: ignore[arg-type]
                s.config,  # type: ignore[arg-type]
                s.excitation,
                s.duration,
                seed,
                delay_samples=s.delay_samples,
                sensors=s.sensors,  # type: ignore[arg-type]
                quantum=s.quantum,
                oversampling=s.oversampling,
            )
            u = tr["command.m_mot"]
            k = f"sim.{ctrl}"
            out[k + ".peak"] = float(np.max(np.abs(u)))
            n0 = len(u) // 5
            out[k + ".hf_rms"] = hf_rms(u[n0:], 1.0 / float(params["ts"]), s.hf_hz)
            e = tr["controller.error"]
            out[k + ".track_rms"] = float(np.sqrt(np.mean(e * e)))
            out[k + ".fault"] = bool(np.any(tr["controller.fault"] > 0.5))
    return out


def eval_chunk(spec: Spec, start: int, values: np.ndarray) -> tuple[int, dict[str, np.ndarray | list[str]]]:
    """Evaluate samples ``start .. start + len(values)``; columns as arrays.

    The unit of work of every executor: a pure function of its arguments
    (no global state), so any worker, any chunking gives the same numbers.
    """
    cols = metric_columns(spec)
    n = len(values)
    res: dict[str, Any] = {}
    for name, kind in cols:
        res[name] = np.full(n, np.nan) if kind == "f" else np.zeros(n, dtype=bool)
    errors = [""] * n
    names = list(RANGES)
    for i in range(n):
        p = point_params(spec, dict(zip(names, values[i].tolist())))
        try:
            r = evaluate(spec, p, start + i)
        except ValueError as e:  # invalid sample: recorded, never dropped
            errors[i] = str(e)
            continue
        for name, _ in cols:
            res[name][i] = r[name]
    res["error"] = errors
    return start, res


def chunk_bounds(n: int, chunk_size: int) -> Sequence[tuple[int, int]]:
    return [(a, min(a + chunk_size, n)) for a in range(0, n, chunk_size)]
