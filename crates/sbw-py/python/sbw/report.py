"""The figure report: ``python -m sbw.report --out DIR``.

Draws, with matplotlib (Agg backend, PNG), the equivalents of the paper's

- Fig. 2: identification of the feedback motor — measured FRF (H1),
  coherence and fitted model for the passive (a), reference (b) and motor
  (c) tests, on data simulated with :func:`sbw.simulate` (the rig's sensors);
- Fig. 4b: controller bandwidth against ``J_arm`` (torque and position);
- Fig. 4c: contact-stability (admittance) phase margin of ``L_d`` against
  ``c_arm``, with and without ``J_arm``;
- Fig. 5: position-control bandwidth and phase margin over a
  ``K_p,θ × K_d,θ`` grid, with and without ``J_arm``;
- Fig. 6: ``θ_mot/M_tb``, ``ω_mot/M_tb`` and the reference haptic function
  of the three controllers against the reference;
- a Bode plot of every loop of SPEC §5 (continuous and discrete);

and writes ``reproduction.md``: the targets R1-R8, the margins of every
loop, the controller bandwidths and the identified motor parameters.

Options: ``--preset NAME`` (default ``chugh2018``, the calibrated set) or
``--params FILE`` (TOML as ``sbw --params``, or JSON with the params-dict
keys).
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
import time
from typing import TYPE_CHECKING, Any, Literal, Sequence

import numpy as np

import sbw

if TYPE_CHECKING:  # names for the type checker only
    _Loop = Literal[
        "L_O", "L_in_M", "L_o_M", "L_in_theta", "L_o_theta", "L_d_open_loop", "L_d_torque", "L_d_position"
    ]
    _Arm = Literal["none", "rigid"]
    _Domain = Literal["continuous", "discrete"]
    _Test = Literal["passive", "reference", "motor"]

LOOPS: list[_Loop] = ["L_O", "L_in_M", "L_o_M", "L_in_theta", "L_o_theta"]
CONTACT: list[_Loop] = ["L_d_open_loop", "L_d_torque", "L_d_position"]
ARMS: list[_Arm] = ["none", "rigid"]
KINDS = ["open_loop", "torque", "position"]
SETTINGS: list[tuple[_Domain, int]] = [("continuous", 0), ("discrete", 0), ("discrete", 1)]
CONTINUOUS: list[tuple[_Domain, int]] = [("continuous", 0)]
FS = 1000.0


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _db(h: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.abs(h))


def _deg(h: np.ndarray) -> np.ndarray:
    return np.degrees(np.unwrap(np.angle(h)))


def _save(fig: Any, path: pathlib.Path, written: list[pathlib.Path]) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    written.append(path)


def fig4b(p: Any, out: pathlib.Path, written: list[pathlib.Path]) -> dict[str, Any]:
    d = sbw.fig4b(p)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(d["j_arm"], d["torque_bw_hz"], "o-", label="torque control (L_in_M)")
    ax.plot(d["j_arm"], d["position_bw_hz"], "s-", label="position control (L_in_theta)")
    ax.axvline(p["j_arm"], color="0.6", ls=":", label=f"J_arm of the set ({p['j_arm']:g})")
    ax.set_xlabel("J_arm [kg m²]")
    ax.set_ylabel("closed-loop bandwidth [Hz]")
    ax.set_title("Fig. 4b: bandwidth vs arm inertia (continuous)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    _save(fig, out / "fig4b_bandwidth_vs_j_arm.png", written)
    return d


def fig4c(p: Any, out: pathlib.Path, written: list[pathlib.Path]) -> dict[str, Any]:
    d = sbw.fig4c(p)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    for k, color in zip(KINDS, ["C0", "C1", "C2"]):
        ax.plot(d["c_arm"], d[f"{k}_pm_rigid_deg"], "-", color=color, label=f"{k}, with J_arm")
        ax.plot(d["c_arm"], d[f"{k}_pm_none_deg"], "--", color=color, label=f"{k}, J_arm = 0")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("c_arm [Nm/rad]")
    ax.set_ylabel("phase margin of L_d [deg]")
    ax.set_title("Fig. 4c: contact stability (admittance PM)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, out / "fig4c_contact_pm_vs_c_arm.png", written)
    return d


def fig5(p: Any, out: pathlib.Path, written: list[pathlib.Path]) -> dict[str, Any]:
    d = sbw.fig5(p)
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(9, 7), sharex=True, sharey=True)
    kd, kp = np.meshgrid(d["kd"], d["kp"])
    for col, arm in enumerate(["none", "rigid"]):
        for row, (key, unit) in enumerate([("bw", "Hz"), ("pm", "deg")]):
            ax = axes[row, col]
            z = d[f"{key}_{arm}_{'hz' if key == 'bw' else 'deg'}"]
            z = np.where(np.isfinite(z), z, np.nan)
            cs = ax.contourf(kd, kp, z, levels=14, cmap="viridis")
            lines = ax.contour(kd, kp, z, levels=7, colors="w", linewidths=0.6)
            ax.clabel(lines, fontsize=7, fmt="%.0f")
            fig.colorbar(cs, ax=ax, label=f"{'bandwidth' if key == 'bw' else 'PM'} [{unit}]")
            what = "with J_arm" if arm == "rigid" else "J_arm = 0"
            ax.set_title(f"{'bandwidth' if key == 'bw' else 'phase margin'}, {what}", fontsize=10)
            if row == 1:
                ax.set_xlabel("K_d,θ [Nms/rad]")
            if col == 0:
                ax.set_ylabel("K_p,θ [Nm/rad]")
    fig.suptitle("Fig. 5: L_in_theta over the gain grid (K_i = K_d2 = 0)")
    _save(fig, out / "fig5_position_gain_grid.png", written)
    return d


def fig6(p: Any, out: pathlib.Path, written: list[pathlib.Path]) -> dict[str, Any]:
    d = sbw.fig6(p)
    plt = _plt()
    hz = d["hz"]
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
    panels = [
        ("theta_per_m_tb", "g_ref", "(a) θ_mot / M_tb", "G_ref"),
        ("omega_per_m_tb", "s_g_ref", "(b) ω_mot / M_tb", "s G_ref"),
        ("haptic", None, "(c) reference haptic function", "1"),
    ]
    for col, (key, ref, title, ref_label) in enumerate(panels):
        for k in KINDS:
            h = d[k][key]
            axes[0, col].semilogx(hz, _db(h), label=k)
            axes[1, col].semilogx(hz, _deg(h), label=k)
        r = d[ref] if ref else np.ones_like(hz, dtype=complex)
        axes[0, col].semilogx(hz, _db(r), "k--", label=f"reference {ref_label}")
        axes[1, col].semilogx(hz, _deg(r), "k--")
        axes[0, col].set_title(title)
        axes[1, col].set_xlabel("frequency [Hz]")
        for ax in axes[:, col]:
            ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].set_ylabel("magnitude [dB]")
    axes[1, 0].set_ylabel("phase [deg]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Fig. 6: tracking of the three controllers (continuous, arm rigid)")
    _save(fig, out / "fig6_tracking.png", written)
    return d


def bode(p: Any, out: pathlib.Path, written: list[pathlib.Path]) -> None:
    plt = _plt()
    nyq = math.pi / p["ts"]
    w = np.logspace(-1, math.log10(nyq) - 1e-3, 600)
    for name in LOOPS + CONTACT:
        fig, (a_mag, a_ph) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        settings = SETTINGS if name in LOOPS else CONTINUOUS
        for arm, ls in zip(ARMS, ["-", "--"]):
            for (domain, delay), color in zip(settings, ["C0", "C1", "C2"]):
                h = sbw.loop_freqresp(p, name, arm, w, domain, delay)
                m = sbw.margins(p, name, arm, domain, delay)
                pm = "-" if m["pm_deg"] is None else f"{m['pm_deg']:.1f}°"
                tag = domain if domain == "continuous" else f"discrete d{delay}"
                label = f"arm {arm}, {tag}: PM {pm}{'' if m['stable'] else ' UNSTABLE'}"
                a_mag.semilogx(w / (2 * math.pi), _db(h), ls, color=color, label=label)
                a_ph.semilogx(w / (2 * math.pi), _deg(h), ls, color=color)
        a_mag.axhline(0.0, color="k", lw=0.8)
        a_mag.set_ylabel("|L| [dB]")
        a_ph.set_ylabel("∠L [deg]")
        a_ph.set_xlabel("frequency [Hz]")
        a_mag.set_title(f"{name}: Bode plot of the loop (1 + L = 0)")
        a_mag.legend(fontsize=7)
        for ax in (a_mag, a_ph):
            ax.grid(True, which="both", alpha=0.3)
        _save(fig, out / f"bode_{name}.png", written)


def identification(p: Any, out: pathlib.Path, written: list[pathlib.Path]) -> list[dict[str, Any]]:
    """Fig. 2: the three tests simulated with the rig's sensors (quantised,
    noisy) on the parameter set's own plant, identified with
    :func:`sbw.identify`."""
    plt = _plt()
    noise: dict[str, Any] = {"sensors": "rig", "torque_noise": 5e-3, "angle_noise": 1e-4}
    wheel = {k: p[k] for k in ("j_s", "b_s", "c_tb", "k_tb")}
    c_ref, k_ref = 12.0, 0.2
    tests: list[tuple[_Test, str, Any, tuple[str, str], dict[str, Any]]] = [
        ("passive", "(a) passive, M_mot = 0: θ_mot / M_tb",
         lambda: sbw.simulate(p, "none", "impedance", {"kind": "noise", "rms": 0.2, "cutoff_hz": 8.0},
                              60.0, seed=1, **noise),
         ("measurement.m_tb", "measurement.theta_mot"), {"f_min": 2.5, "f_max": 60.0}),
        ("reference", f"(b) M_mot = {c_ref:g} θ_mot + {k_ref:g} ω_mot: M_tb / M_mot",
         lambda: sbw.simulate(p, "reference", "impedance", {"kind": "noise", "rms": 0.1, "cutoff_hz": 8.0},
                              60.0, seed=2, c_ref=c_ref, k_ref=k_ref, **noise),
         ("command.m_mot", "measurement.m_tb"),
         {"c_ref": c_ref, "k_ref": k_ref, "k_tb": p["k_tb"], "f_min": 1.0, "f_max": 30.0}),
        ("motor", "(c) hands off, motor excitation: θ_mot / M_mot",
         lambda: sbw.simulate(p, "motor", "hands_off", {"kind": "noise", "rms": 0.3, "cutoff_hz": 20.0},
                              60.0, seed=3, **noise),
         ("command.m_mot", "measurement.theta_mot"), {"wheel": wheel, "f_min": 2.5, "f_max": 60.0}),
    ]
    rows = []
    for test, title, run, (u_key, y_key), opts in tests:
        r = run()
        fit = sbw.identify(r[u_key], r[y_key], test, FS, 8192, **opts)
        f, h, used = fit["freqs"], fit["h"], fit["used"]
        k = (f > 0.3) & (f < 200.0)
        fig, (a_mag, a_ph, a_coh) = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
        a_mag.semilogx(f[k], _db(h[k]), ".", ms=2, color="0.6", label="H1 (all bins)")
        a_mag.semilogx(f[used], _db(h[used]), ".", ms=3, color="C0", label="H1, bins fitted")
        a_mag.semilogx(f[k], _db(fit["model"][k]), "C3-", label="fitted model")
        a_ph.semilogx(f[k], np.degrees(np.angle(h[k])), ".", ms=2, color="0.6")
        a_ph.semilogx(f[used], np.degrees(np.angle(h[used])), ".", ms=3, color="C0")
        a_ph.semilogx(f[k], np.degrees(np.angle(fit["model"][k])), "C3-")
        a_coh.semilogx(f[k], fit["coherence"][k], "C0-", lw=0.8)
        a_coh.axhline(0.95, color="C3", ls="--", label="gate γ² = 0.95")
        a_coh.set_ylim(0, 1.05)
        a_mag.set_ylabel("magnitude [dB]")
        a_ph.set_ylabel("phase [deg]")
        a_coh.set_ylabel("coherence γ²")
        a_coh.set_xlabel("frequency [Hz]")
        lo_j, hi_j = fit["j_mot_ci"]
        lo_b, hi_b = fit["b_mot_ci"]
        a_mag.set_title(f"Fig. 2 {title}\nJ_mot = {fit['j_mot']:.5f} [{lo_j:.5f}, {hi_j:.5f}], "
                        f"b_mot = {fit['b_mot']:.4f} [{lo_b:.4f}, {hi_b:.4f}]\n(true {p['j_mot']:.5f}, "
                        f"{p['b_mot']:.4f}; {fit['bins_used']} bins fitted, 95 % intervals)", fontsize=9)
        a_mag.legend(fontsize=8)
        a_coh.legend(fontsize=8)
        for ax in (a_mag, a_ph, a_coh):
            ax.grid(True, which="both", alpha=0.3)
        _save(fig, out / f"fig2_{test}.png", written)
        rows.append({"test": test, **{k: fit[k] for k in ("j_mot", "b_mot", "j_mot_ci", "b_mot_ci",
                                                           "bins_used")}})
    return rows


def _fmt(v: Any, prec: int = 1) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and not math.isfinite(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{prec}f}"


def markdown(p: Any, source: str, ident: list[dict[str, Any]]) -> str:
    lines = [
        "# Reproduction of Chugh et al. (2018): figures and table",
        "",
        f"<!-- GENERATED by `python -m sbw.report {source}`; do not edit by hand. -->",
        "",
    ]
    targets = sbw.targets(p)
    count = {st: sum(t["status"] == st for t in targets) for st in ("met", "partly met", "not met")}
    lines += [f"## Targets ({count['met']} met, {count['partly met']} partly met, "
              f"{count['not met']} not met of {len(targets)})", "",
              "| target | paper | criterion | tolerance | reproduced | status | not met (residuals) |",
              "|---|---|---|---|---|---|---|"]
    cell = lambda s: str(s).replace("|", "\\|")  # noqa: E731
    for t in targets:
        lines.append(f"| {t['id']} | {cell(t['paper'])} | {cell(t['criterion'])} | "
                     f"{cell(t['tolerance'])} | {cell(t['reproduced'])} | "
                     f"{t['status']} ({t['passed']} of {t['checks']}) | {cell(t['why_not'])} |")
    lines += ["", "## Loop margins", "",
              "PM: smallest over all gain crossovers (SPEC §5); GM `-`: no phase crossover (infinite).",
              "",
              "| loop | arm | setting | PM [deg] | GM up [dB] | GM low [dB] | crossover [Hz] | stable |",
              "|---|---|---|---|---|---|---|---|"]
    for name in LOOPS + CONTACT:
        for arm in ARMS:
            for domain, delay in SETTINGS if name in LOOPS else CONTINUOUS:
                m = sbw.margins(p, name, arm, domain, delay)
                tag = domain if domain == "continuous" else f"discrete d{delay}"
                lines.append(f"| {name} | {arm} | {tag} | {_fmt(m['pm_deg'])} | {_fmt(m['gm_upper_db'])} | "
                             f"{_fmt(m['gm_lower_db'])} | {_fmt(m['crossover_hz'], 2)} | "
                             f"{'yes' if m['stable'] else '**no**'} |")
    lines += ["", "## Controller bandwidth [Hz]", "",
              "| controller | arm | continuous | discrete d0 | discrete d1 |", "|---|---|---|---|---|"]
    controllers: list[Literal["torque", "position"]] = ["torque", "position"]
    for c in controllers:
        for arm in ARMS:
            vals = [_fmt(sbw.bandwidth(p, c, arm, dom, d), 2) for dom, d in SETTINGS]
            lines.append(f"| {c} | {arm} | " + " | ".join(vals) + " |")
    if ident:
        lines += ["", "## Identification (Fig. 2, R9)", "",
                  "Simulated with `sbw.simulate` on this parameter set's plant, rig sensors "
                  "(0.009° encoder, 0.01 Nm torque resolution, white noise 1e-4 rad / 5e-3 Nm); "
                  "60 s per test, H1 with 8192-sample Hann segments, coherence gate 0.95.", "",
                  "| test | J_mot true | J_mot identified [95 % CI] | b_mot true | b_mot identified [95 % CI] | bins |",
                  "|---|---|---|---|---|---|"]
        for r in ident:
            lines.append(
                f"| {r['test']} | {p['j_mot']:.5f} | {r['j_mot']:.5f} [{r['j_mot_ci'][0]:.5f}, "
                f"{r['j_mot_ci'][1]:.5f}] | {p['b_mot']:.4f} | {r['b_mot']:.4f} [{r['b_mot_ci'][0]:.4f}, "
                f"{r['b_mot_ci'][1]:.4f}] | {r['bins_used']} |")
    lines += ["", "## Parameters", "", "```json", json.dumps(p, indent=2), "```", ""]
    return "\n".join(lines)


def load_params(preset: str | None, params_file: str | None) -> tuple[Any, str]:
    if params_file is not None:
        path = pathlib.Path(params_file)
        text = path.read_text(encoding="utf-8")
        if path.suffix.lower() == ".json":
            p = json.loads(text)
            sbw.validate(p)
        else:
            p = sbw.params_from_toml(text)
        return p, f"--params {params_file}"
    name = preset or "chugh2018"
    return sbw.preset(name), f"--preset {name}"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sbw.report", description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="output directory (created)")
    src = ap.add_mutually_exclusive_group()
    src.add_argument("--preset", help=f"built-in parameter set ({', '.join(sbw.presets())}; default chugh2018)")
    src.add_argument("--params", help="parameter file: TOML (as `sbw --params`) or .json")
    ap.add_argument("--no-identification", action="store_true",
                    help="skip the Fig. 2 simulations (the slowest part)")
    a = ap.parse_args(argv)
    try:
        p, source = load_params(a.preset, a.params)
    except (OSError, ValueError, TypeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    written: list[pathlib.Path] = []
    fig4b(p, out, written)
    fig4c(p, out, written)
    fig5(p, out, written)
    fig6(p, out, written)
    bode(p, out, written)
    ident = [] if a.no_identification else identification(p, out, written)
    md = out / "reproduction.md"
    md.write_text(markdown(p, f"{source} --out {a.out}", ident), encoding="utf-8")
    written.append(md)
    for f in written:
        print(f"wrote {f}")
    print(f"{len(written)} files in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
