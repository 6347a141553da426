"""Gains that hold for a population (issue 19): :func:`robust_tune`.

The requirement: every loop of the controller (inner and outer; with
``pm_loops="inner"`` only the inner loop, as ``sbw tune`` asks) has at
least ``pm_deg`` of phase margin, the inner loop's closed loop (``L_in_M``
(20) for torque, ``L_in_theta`` (35) for position) at least
``bandwidth_hz`` of bandwidth (SPEC §5 definitions), with and without the
arm, and every loop is stable (closed-loop eigenvalues) -- here
not at one parameter set but for a stated fraction ``probability`` of the
spec's population, in one domain (``"c"``, ``"d0"`` or ``"d1"``).

Method: the two gains the tuner searches (torque ``K_p,M`` and the PI
corner ``ω_i = K_i,M/K_p,M``; position ``K_p,θ`` and ``K_d,θ``; the others
and any feedback filter stay at the base set's values) are scanned on a
log grid of factors around the base gains (default 7 x 7 over 0.25-4),
then on ``refine`` finer 5 x 5 grids around the best so far. Every candidate is evaluated on
the same training sweep (``train_seed``); its score is the smaller relative
slack of the ``(1 − probability)`` quantiles of PM and bandwidth over the
training samples (an unstable sample counts as −∞), and the candidate with
the largest score is kept -- the most central design, feasible when the
score is ≥ 0. It is then verified, with the base design, on an independent
sweep (``verify_seed``, a different Sobol scramble / LHS / MC stream), and
the verified fraction is reported with its 95 % Clopper-Pearson interval.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from . import _sbw

__all__ = ["robust_tune"]

_INNER = {"torque": "L_in_M", "position": "L_in_theta"}


def _holds(
    df: Any, controller: str, dom: str, pm_deg: float, bw_hz: float, pm_loops: str = "all"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per sample: requirement met, PM (worst arm and loop, -inf if unstable), bandwidth (worst arm)."""
    inner = _INNER[controller]
    st = df[f"{controller}.{dom}.stable"].to_numpy().astype(bool) & (df["error"].to_numpy() == "")
    if pm_loops == "all":
        pm = df[f"{controller}.{dom}.pm"].to_numpy()
    else:
        pm = np.minimum(df[f"{inner}.none.{dom}.pm"].to_numpy(), df[f"{inner}.rigid.{dom}.pm"].to_numpy())
    bw = np.minimum(df[f"bw.{controller}.none.{dom}"].to_numpy(), df[f"bw.{controller}.rigid.{dom}"].to_numpy())
    pm = np.where(st, pm, -np.inf)
    bw = np.where(st, bw, -np.inf)
    ok = (pm >= pm_deg) & (bw >= bw_hz)
    return ok, pm, bw


def _with_gains(base: Mapping[str, Any], controller: str, a: float, b: float) -> dict[str, Any]:
    """Base params with the two searched gains scaled by ``a`` and ``b``."""
    p: dict[str, Any] = {k: v for k, v in base.items()}
    g = {k: dict(v) for k, v in base["gains"].items()}
    if controller == "torque":
        kp0, ki0 = g["torque"]["kp"], g["torque"]["ki"]
        kp = kp0 * a
        wi = (ki0 / kp0) * b
        g["torque"]["kp"], g["torque"]["ki"] = kp, kp * wi
    else:
        g["position"]["kp"] = g["position"]["kp"] * a
        g["position"]["kd"] = g["position"]["kd"] * b
    p["gains"] = g
    return p


def _gains(p: Mapping[str, Any], controller: str) -> dict[str, float]:
    g = p["gains"][controller]
    return {k: float(v) for k, v in g.items() if k != "filter"}


def robust_tune(
    spec: Any,
    controller: str = "torque",
    pm_deg: float = 30.0,
    bandwidth_hz: float = 10.0,
    probability: float = 0.99,
    domain: str = "d1",
    *,
    pm_loops: str = "all",
    n_train: int = 128,
    n_verify: int = 1024,
    train_seed: int | None = None,
    verify_seed: int | None = None,
    factors: Any = None,
    refine: int = 2,
    workers: int | None = None,
    client: Any = None,
    progress: bool | None = None,
) -> dict[str, Any]:
    """Tune gains so that ``pm_deg`` and ``bandwidth_hz`` hold for
    ``probability`` of the spec's population (see the module docstring).

    Returns
    -------
    result
        dict: ``params`` (the tuned set), ``gains`` and ``nominal_gains`` of
        the controller, ``feasible`` (training score ≥ 0), ``train`` (the
        training fraction of both designs, the score), ``verify`` (per
        design ``"robust"`` / ``"nominal"``: ``p``, ``ci``, ``n``, ``k``,
        PM and bandwidth quantiles), ``seeds`` and ``candidates`` (a
        DataFrame of every candidate's factors, training fraction and score).

    Raises
    ------
    ValueError
        A bad argument, naming it, or a bad spec (:class:`sbw.sweep.SpecError`).
    """
    import dataclasses

    import pandas as pd  # type: ignore[import-untyped,unused-ignore]

    from . import sweep as sw
    from .sweep._spec import DOMAINS, Metrics
    from .sweep._summary import clopper_pearson

    if pm_loops not in ("all", "inner"):
        raise ValueError(f"pm_loops: must be 'all' or 'inner', got {pm_loops!r}")
    if controller not in _INNER:
        raise ValueError(f"controller: must be 'torque' or 'position', got {controller!r}")
    if domain not in DOMAINS:
        raise ValueError(f"domain: must be one of {', '.join(DOMAINS)}, got {domain!r}")
    if not 0.0 < probability < 1.0:
        raise ValueError(f"probability: must be in (0, 1), got {probability!r}")
    if not (math.isfinite(pm_deg) and 0.0 < pm_deg < 180.0):
        raise ValueError(f"pm_deg: must be in (0, 180), got {pm_deg!r}")
    if isinstance(refine, bool) or not isinstance(refine, int) or refine < 0:
        raise ValueError(f"refine: must be an integer >= 0, got {refine!r}")
    if not (math.isfinite(bandwidth_hz) and bandwidth_hz > 0.0):
        raise ValueError(f"bandwidth_hz: must be > 0, got {bandwidth_hz!r}")
    for name, v in (("n_train", n_train), ("n_verify", n_verify)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{name}: must be an integer >= 1, got {v!r}")
    sp = sw.parse_spec(spec) if not isinstance(spec, (str,)) else sw.load_spec(spec)
    sp = dataclasses.replace(sp, metrics=Metrics(domains=(domain,), controllers=(controller,), bandwidth=True, contact=False))
    ts = sp.seed if train_seed is None else train_seed
    vs = sp.seed + 1 if verify_seed is None else verify_seed
    if ts == vs:
        raise ValueError(f"verify_seed: must differ from train_seed ({ts}) for an independent check")
    f = np.asarray(factors if factors is not None else np.geomspace(0.25, 4.0, 7), dtype=float)
    if f.ndim != 1 or len(f) < 1 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ValueError("factors: must be a 1-D array of finite factors > 0")
    q = 1.0 - probability
    train_spec = sp.with_seed(ts)
    base = dict(sp.base)
    rows: list[dict[str, Any]] = []
    best: tuple[float, float, float] | None = None
    kw = dict(workers=workers, client=client, progress=False)
    seen: set[tuple[float, float]] = set()

    def scan(fa: np.ndarray, fb: np.ndarray, rnd: int) -> None:
        nonlocal best
        for a in fa:
            for b in fb:
                key = (round(float(a), 12), round(float(b), 12))
                if key in seen:
                    continue
                seen.add(key)
                p = _with_gains(base, controller, float(a), float(b))
                try:
                    _sbw.validate(p)  # type: ignore[arg-type]
                except ValueError:
                    continue
                df = sw.run(train_spec.with_base(p, "candidate"), n_train, **kw)  # type: ignore[arg-type]
                ok, pm, bw = _holds(df, controller, domain, pm_deg, bandwidth_hz, pm_loops)
                qpm = float(np.quantile(pm, q, method="inverted_cdf"))
                qbw = float(np.quantile(bw, q, method="inverted_cdf"))
                score = min((qpm - pm_deg) / pm_deg, (qbw - bandwidth_hz) / bandwidth_hz)
                rows.append(
                    {"round": rnd, "a": float(a), "b": float(b), **_gains(p, controller), "p_train": float(ok.mean()), "pm_q": qpm, "bw_q": qbw, "score": score}
                )
                if best is None or score > best[0]:
                    best = (score, float(a), float(b))

    scan(f, f, 0)
    # Refinement: a 5 x 5 grid around the best, spanning one coarse step
    # either side, then half that, ... (``refine`` rounds).
    step = float(np.exp(np.median(np.diff(np.log(f))))) if len(f) > 1 else 2.0
    for rnd in range(1, refine + 1):
        if best is None:
            break
        _, a0, b0 = best
        g = np.geomspace(1.0 / step, step, 5)
        scan(a0 * g, b0 * g, rnd)
        step = float(np.sqrt(step))
    if best is None:
        raise ValueError("factors: no candidate is a valid parameter set")
    score, a, b = best
    tuned = _with_gains(base, controller, a, b)
    verify_spec = sp.with_seed(vs)
    out: dict[str, Any] = {
        "controller": controller,
        "domain": domain,
        "pm_deg": pm_deg,
        "pm_loops": pm_loops,
        "bandwidth_hz": bandwidth_hz,
        "probability": probability,
        "params": tuned,
        "gains": _gains(tuned, controller),
        "nominal_gains": _gains(base, controller),
        "feasible": score >= 0.0,
        "seeds": {"train": ts, "verify": vs},
        "candidates": pd.DataFrame(rows),
        "train": {"n": n_train, "score": score},
        "verify": {},
    }
    cand = out["candidates"]
    hit = cand[(cand["a"] == 1.0) & (cand["b"] == 1.0)]
    out["train"]["p_robust"] = float(cand.loc[cand["score"].idxmax(), "p_train"])
    out["train"]["p_nominal"] = float(hit["p_train"].iloc[0]) if len(hit) else None
    for name, p in (("robust", tuned), ("nominal", base)):
        df = sw.run(verify_spec.with_base(p, name), n_verify, progress=progress, workers=workers, client=client)
        ok, pm, bw = _holds(df, controller, domain, pm_deg, bandwidth_hz, pm_loops)
        k = int(ok.sum())
        out["verify"][name] = {
            "n": n_verify,
            "k": k,
            "p": k / n_verify,
            "ci": clopper_pearson(k, n_verify),
            "pm_q": float(np.quantile(pm, q, method="inverted_cdf")),
            "bw_q": float(np.quantile(bw, q, method="inverted_cdf")),
            "pm_min": float(pm.min()),
            "bw_min": float(bw.min()),
        }
    return out
