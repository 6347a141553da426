"""Summaries of a sweep table: probabilities, worst cases, a stability map,
margin histograms and a Markdown note."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ._spec import RANGES, Spec


def clopper_pearson(k: int, n: int, conf: float = 0.95) -> tuple[float, float]:
    """Exact two-sided binomial confidence interval of ``k`` successes in ``n``."""
    from scipy.stats import beta  # type: ignore[import-untyped,unused-ignore]

    a = (1.0 - conf) / 2.0
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1.0 - a, k + 1, n - k))
    return lo, hi


def summarize(df: Any, spec: Spec, pm_deg: float | None = None) -> dict[str, Any]:
    """Per controller and domain: P(stable), P(stable and PM >= pm_deg) with
    95 % Clopper-Pearson intervals, the worst-case and 1st-percentile PM and
    upper GM (over the stable samples), the bandwidth's worst case and 1st
    percentile; per controller the contact loop. Invalid samples (``error``
    set) are counted and excluded."""
    thr = spec.summary_pm_deg if pm_deg is None else pm_deg
    ok = df["error"].to_numpy() == ""
    n = int(ok.sum())
    out: dict[str, Any] = {"samples": int(len(df)), "valid": n, "invalid": int(len(df) - n), "pm_deg": thr, "rows": []}
    m = spec.metrics
    for ctrl in m.controllers:
        for dom in m.domains:
            st = df[f"{ctrl}.{dom}.stable"].to_numpy()[ok].astype(bool)
            pm = df[f"{ctrl}.{dom}.pm"].to_numpy()[ok]
            gm = df[f"{ctrl}.{dom}.gm"].to_numpy()[ok]
            good = st & (pm >= thr)
            row: dict[str, Any] = {
                "controller": ctrl,
                "domain": dom,
                "p_stable": float(st.mean()) if n else math.nan,
                "p_stable_ci": clopper_pearson(int(st.sum()), n) if n else (math.nan, math.nan),
                "p_pm": float(good.mean()) if n else math.nan,
                "p_pm_ci": clopper_pearson(int(good.sum()), n) if n else (math.nan, math.nan),
                "pm_min": float(np.min(pm[st])) if st.any() else math.nan,
                "pm_p1": float(np.percentile(pm[st], 1, method="inverted_cdf")) if st.any() else math.nan,
                "gm_min": float(np.min(gm[st])) if st.any() else math.nan,
                "gm_p1": float(np.percentile(gm[st], 1, method="inverted_cdf")) if st.any() else math.nan,
            }
            if m.bandwidth and ctrl != "open_loop":
                bw = np.minimum(df[f"bw.{ctrl}.none.{dom}"].to_numpy(), df[f"bw.{ctrl}.rigid.{dom}"].to_numpy())[ok]
                row["bw_min"] = float(np.min(bw[st])) if st.any() else math.nan
                row["bw_p1"] = float(np.percentile(bw[st], 1, method="inverted_cdf")) if st.any() else math.nan
            out["rows"].append(row)
    if m.contact:
        out["contact"] = []
        for ctrl in m.controllers:
            st = df[f"L_d_{ctrl}.stable"].to_numpy()[ok].astype(bool)
            pm = df[f"L_d_{ctrl}.pm"].to_numpy()[ok]
            out["contact"].append(
                {
                    "controller": ctrl,
                    "p_stable": float(st.mean()) if n else math.nan,
                    "pm_min": float(np.min(pm[st])) if st.any() else math.nan,
                    "pm_p1": float(np.percentile(pm[st], 1, method="inverted_cdf")) if st.any() else math.nan,
                }
            )
    return out


def _default_map(spec: Spec) -> tuple[str, str]:
    if spec.summary_map is not None:
        return spec.summary_map
    names = [p.name for p in spec.sampled]
    if "j_arm" in names and "c_arm" in names:
        return ("j_arm", "c_arm")
    if len(names) >= 2:
        return (names[0], names[1])
    raise ValueError("map: a stability map needs two sampled parameters")


def stability_map(
    df: Any, spec: Spec, path: Path, xy: tuple[str, str] | None = None, dom: str | None = None, bins: int | None = None
) -> Path:
    """Two rows of panels over two parameters, one column per controller:
    the fraction of stable samples (every loop of the controller in domain
    ``dom``, default the last of the spec's) and the fraction stable with
    PM >= the summary's ``pm_deg``, in ``bins x bins`` cells (default about
    8 samples a cell, 4-24 bins; log-spaced for log-uniform parameters).
    Empty cells are white."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x, y = xy if xy is not None else _default_map(spec)
    dom = dom if dom is not None else spec.metrics.domains[-1]
    ctrls = spec.metrics.controllers
    ok = df["error"].to_numpy() == ""
    xv, yv = df[x].to_numpy()[ok], df[y].to_numpy()[ok]
    nb = bins if bins is not None else int(np.clip(np.sqrt(len(xv) / 8.0), 4, 24))
    dists = {p.name: p.dist for p in spec.params}

    def edges(v: np.ndarray, name: str) -> np.ndarray:
        if dists.get(name) == "loguniform" and v.min() > 0:
            return np.geomspace(v.min(), v.max(), nb + 1)
        return np.linspace(v.min(), v.max(), nb + 1)

    xe = edges(xv, x)
    ye = edges(yv, y)
    thr = spec.summary_pm_deg
    fig, axes = plt.subplots(2, len(ctrls), figsize=(4.2 * len(ctrls), 7.0), squeeze=False)
    cnt, _, _ = np.histogram2d(xv, yv, bins=[xe, ye])
    for j, ctrl in enumerate(ctrls):
        st = df[f"{ctrl}.{dom}.stable"].to_numpy()[ok].astype(bool)
        pm = df[f"{ctrl}.{dom}.pm"].to_numpy()[ok]
        for i, (w, what) in enumerate(((st, "stable"), (st & (pm >= thr), f"stable, PM >= {thr:g}"))):
            ax = axes[i][j]
            s, _, _ = np.histogram2d(xv, yv, bins=[xe, ye], weights=w.astype(float))
            frac = np.where(cnt > 0, s / np.maximum(cnt, 1), np.nan)
            im = ax.pcolormesh(xe, ye, frac.T, vmin=0.0, vmax=1.0, cmap="RdYlGn", shading="flat")
            if dists.get(x) == "loguniform":
                ax.set_xscale("log")
            if dists.get(y) == "loguniform":
                ax.set_yscale("log")
            ax.set_xlabel(x)
            ax.set_ylabel(y)
            ax.set_title(f"{ctrl}, {dom}: P({what}) = {w.mean():.3f}", fontsize=9)
            fig.colorbar(im, ax=ax, label="fraction")
    fig.suptitle(f"{len(xv)} samples, {nb} x {nb} cells", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def margin_histograms(df: Any, spec: Spec, path: Path, pm_deg: float = 30.0) -> Path:
    """Histograms of each controller's smallest PM per domain (stable samples)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ctrls = spec.metrics.controllers
    ok = df["error"].to_numpy() == ""
    fig, axes = plt.subplots(1, len(ctrls), figsize=(4.2 * len(ctrls), 3.4), squeeze=False)
    for ax, ctrl in zip(axes[0], ctrls):
        for dom in spec.metrics.domains:
            st = df[f"{ctrl}.{dom}.stable"].to_numpy()[ok].astype(bool)
            pm = df[f"{ctrl}.{dom}.pm"].to_numpy()[ok][st]
            pm = pm[np.isfinite(pm)]
            if len(pm):
                ax.hist(pm, bins=40, histtype="step", label=f"{dom} ({len(pm)} stable)")
        ax.axvline(pm_deg, color="k", ls="--", lw=0.8)
        ax.set_xlabel("smallest PM over the loops [deg]")
        ax.set_ylabel("samples")
        ax.set_title(ctrl)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _fmt(x: float, f: str = ".1f") -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, f)


def markdown(s: dict[str, Any], spec: Spec, info: dict[str, Any], figures: list[str]) -> str:
    lines = [
        "# sbw sweep",
        "",
        f"{s['samples']} samples ({spec.sampler}, seed {spec.seed}, base `{spec.base_name}`), "
        f"{s['invalid']} invalid; {info.get('executor', '?')} executor, {info.get('workers', '?')} workers, "
        f"{info.get('chunks', '?')} chunks of {info.get('chunk_size', '?')}, {info.get('elapsed_s', math.nan):.1f} s.",
        "",
        "Uncertain parameters: "
        + ", ".join(
            f"`{p.name}` {p.dist} "
            + (f"[{p.low:g}, {p.high:g}]" if p.dist != "normal" else f"N({p.mean:g}, {p.std:g}) in [{p.low:g}, {p.high:g}]")
            for p in spec.sampled
        )
        + ".",
        "",
        f"Probabilities with 95 % Clopper-Pearson intervals; PM/GM worst case and 1st percentile over the stable samples; "
        f"`c` continuous, `d0`/`d1` discrete with 0/1 sample of command delay.",
        "",
        f"| controller | domain | P(stable) | P(stable, PM ≥ {s['pm_deg']:g}°) | PM min | PM p1 | GM min [dB] | GM p1 | BW min [Hz] | BW p1 |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in s["rows"]:
        lo, hi = r["p_stable_ci"]
        lo2, hi2 = r["p_pm_ci"]
        lines.append(
            f"| {r['controller']} | {r['domain']} | {r['p_stable']:.4f} [{lo:.4f}, {hi:.4f}] | {r['p_pm']:.4f} [{lo2:.4f}, {hi2:.4f}] "
            f"| {_fmt(r['pm_min'])} | {_fmt(r['pm_p1'])} | {_fmt(r['gm_min'])} | {_fmt(r['gm_p1'])} "
            f"| {_fmt(r.get('bw_min', math.nan), '.2f')} | {_fmt(r.get('bw_p1', math.nan), '.2f')} |"
        )
    if "contact" in s:
        lines += ["", "Contact loop L_d (24), arm on, at the sample's c_arm:", "", "| controller | P(stable) | PM min | PM p1 |", "|---|---|---|---|"]
        for r in s["contact"]:
            lines.append(f"| {r['controller']} | {r['p_stable']:.4f} | {_fmt(r['pm_min'])} | {_fmt(r['pm_p1'])} |")
    lines += [""] + [f"![{f}]({f})" for f in figures] + [""]
    return "\n".join(lines)


def write_report(df: Any, spec: Spec, out: str | Path, xy: tuple[str, str] | None = None) -> dict[str, Path]:
    """Write ``sweep.parquet``, ``stability_map.png`` (if two parameters are
    sampled), ``margins_hist.png`` and ``summary.md`` into ``out``."""
    from . import write_parquet

    o = Path(out)
    o.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {"table": o / "sweep.parquet"}
    write_parquet(df, paths["table"])
    s = summarize(df, spec)
    figs = []
    if len(spec.sampled) >= 2 or xy is not None:
        paths["map"] = stability_map(df, spec, o / "stability_map.png", xy)
        figs.append("stability_map.png")
    paths["hist"] = margin_histograms(df, spec, o / "margins_hist.png", s["pm_deg"])
    figs.append("margins_hist.png")
    paths["summary"] = o / "summary.md"
    paths["summary"].write_text(markdown(s, spec, df.attrs.get("sbw_sweep", {}), figs))
    return paths


__all__ = ["RANGES", "clopper_pearson", "margin_histograms", "markdown", "stability_map", "summarize", "write_report"]
