#!/usr/bin/env python3
"""Turn a ``cargo bench --bench core`` run into ``docs/performance.md``.

Reads, and never invents, every number it writes:

* criterion's ``target/criterion/**/new/estimates.json`` (the **median**
  point estimate and its 95 % confidence interval, ns per iteration) with
  the benchmark id from the ``benchmark.json`` beside it;
* ``target/criterion/sbw/meta.json`` written by the bench binary itself:
  ``core::mem::size_of`` of each controller's and the plant's state, and the
  load average at the start and the end of the run;
* optionally the JSON of ``crates/sbw-py/bench/bench_simulate.py --json``
  (``sbw.simulate`` against scipy's ``dlsim`` and python-control's
  ``forced_response``);
* the firmware example's ELF (``examples/firmware``, built for
  ``thumbv7em-none-eabihf``): section sizes and the size of the control
  period's function, parsed from the ELF headers here (no binutils needed).

The timing targets are evaluated from the data: met / not met.

    python3 scripts/bench_report.py                      # write docs/performance.md
    python3 scripts/bench_report.py --python py.json     # with the Python comparison
    python3 scripts/bench_report.py --firmware-only      # print the firmware sizes
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import pathlib
import platform
import struct
import subprocess
import sys
from dataclasses import dataclass
from typing import Any

ROOT = pathlib.Path(__file__).resolve().parents[1]
BUDGET_NS = 1e6  # T_s = 1 ms
FIRMWARE = ROOT / "examples" / "firmware"
FIRMWARE_TARGET = "thumbv7em-none-eabihf"
FIRMWARE_ELF = FIRMWARE / "target" / FIRMWARE_TARGET / "release" / "sbw-firmware"


@dataclass
class Est:
    id: str
    median: float
    lo: float
    hi: float


def read_estimates(crit: pathlib.Path) -> dict[str, Est]:
    out: dict[str, Est] = {}
    for est in sorted(crit.glob("**/new/estimates.json")):
        bench = est.parent / "benchmark.json"
        if not bench.exists():
            continue
        full_id = json.loads(bench.read_text())["full_id"]
        e = json.loads(est.read_text())["median"]
        ci = e["confidence_interval"]
        out[full_id] = Est(full_id, e["point_estimate"], ci["lower_bound"], ci["upper_bound"])
    return out


def fmt_ns(ns: float) -> str:
    if ns < 1e3:
        return f"{ns:.1f} ns"
    if ns < 1e6:
        return f"{ns / 1e3:.2f} µs"
    if ns < 1e9:
        return f"{ns / 1e6:.2f} ms"
    return f"{ns / 1e9:.2f} s"


def pct_budget(ns: float) -> str:
    p = 100.0 * ns / BUDGET_NS
    return f"{p:.4f} %" if p < 0.01 else f"{p:.3f} %" if p < 1 else f"{p:.1f} %"


def machine() -> dict[str, str]:
    cpu = "unknown"
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        nproc = subprocess.run(["nproc"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        nproc = str(os.cpu_count())
    try:
        rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        rustc = "rustc ?"
    return {"cpu": cpu, "nproc": nproc, "os": f"{platform.system()} {platform.release()}", "rustc": rustc}


# ---------------------------------------------------------------- ELF ----


def elf_sizes(path: pathlib.Path) -> dict[str, Any]:
    """Section sizes and symbol sizes of a 32-bit little-endian ELF."""
    data = path.read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 1 or data[5] != 1:
        raise ValueError(f"{path}: not a 32-bit little-endian ELF")
    (e_shoff,) = struct.unpack_from("<I", data, 0x20)
    e_shentsize, e_shnum, e_shstrndx = struct.unpack_from("<HHH", data, 0x2E)
    shdrs = [struct.unpack_from("<IIIIIIIIII", data, e_shoff + i * e_shentsize) for i in range(e_shnum)]
    strtab = shdrs[e_shstrndx]

    def name(off: int, tab: tuple[int, ...]) -> str:
        start = tab[4] + off
        return data[start : data.index(b"\0", start)].decode()

    sections = {name(s[0], strtab): s for s in shdrs}
    sizes = {n: s[5] for n, s in sections.items() if n in (".text", ".rodata", ".data", ".bss")}
    symbols: dict[str, int] = {}
    if ".symtab" in sections and ".strtab" in sections:
        sym, sstr = sections[".symtab"], sections[".strtab"]
        for i in range(sym[5] // 16):
            st_name, _value, st_size, _info, _other, _shndx = struct.unpack_from("<IIIBBH", data, sym[4] + 16 * i)
            if st_size:
                symbols[name(st_name, sstr)] = st_size
    return {"sections": sizes, "symbols": symbols}


def firmware(build: bool) -> dict[str, Any] | None:
    if build or not FIRMWARE_ELF.exists():
        cmd = [
            "cargo",
            "build",
            "--release",
            "--quiet",
            "--manifest-path",
            str(FIRMWARE / "Cargo.toml"),
            "--target",
            FIRMWARE_TARGET,
        ]
        r = subprocess.run(cmd)
        if r.returncode != 0:
            print("firmware example did not build; left out of the report", file=sys.stderr)
            return None
    info = elf_sizes(FIRMWARE_ELF)
    period = {k: v for k, v in info["symbols"].items() if "control_period" in k}
    step = {k: v for k, v in info["symbols"].items() if "TorqueControl" in k and "step" in k}
    info["control_period"] = sum(period.values()) if period else None
    supervised = [v for k, v in info["symbols"].items() if "supervised_period" in k]
    info["supervised_period"] = sum(supervised) if supervised else None
    info["torque_step_symbols"] = step
    return info


# ------------------------------------------------------------- report ----


def ratio_rows(est: dict[str, Est]) -> dict[str, tuple[str, float]]:
    """For each sbw biquad, (fastest comparison id, sbw / fastest)."""
    out = {}
    for form in ("df2t", "df1"):
        for ty in ("f64", "f32"):
            ours = est.get(f"biquad/{form}/{ty}/sbw")
            others = [est[k] for k in (f"biquad/{form}/{ty}/biquad", f"biquad/{form}/{ty}/idsp") if k in est]
            if ours and others:
                best = min(others, key=lambda e: e.median)
                out[ours.id] = (best.id, ours.median / best.median)
    return out


def verdict(ok: bool) -> str:
    return "**met**" if ok else "**not met**"


def targets(est: dict[str, Est], ratios: dict[str, tuple[str, float]], py: dict[str, Any] | None) -> list[str]:
    rows = ["| target | measured | verdict |", "|---|---|---|"]

    def add(label: str, value: str, ok: bool) -> None:
        rows.append(f"| {label} | {value} | {verdict(ok)} |")

    for c in ("open_loop", "torque", "position"):
        e = est.get(f"controller/{c}/f64")
        if e:
            add(f"controller `{c}` step (f64) ≤ 50 ns", fmt_ns(e.median), e.median <= 50.0)
    # The closed-loop targets name "plant sub-steps + controller + sensors":
    # they are judged on the default world (10 ZOH sub-steps, as `sbw
    # simulate`) driven by the step, whose driver costs next to nothing. The
    # other excitations add the simulated driver's own cost (a 40-tone
    # multisine is 400 phasor rotations per period); they are listed,
    # marked informational, with the driver's share in "Where a
    # closed-loop period goes".
    def judged(prefix: str, key: str, label: str, bound: float) -> None:
        for k in sorted(k for k in est if k.startswith(prefix)):
            e = est[k]
            if k == key:
                add(f"{label}: `{k}`", fmt_ns(e.median), e.median <= bound)
            else:
                rows.append(f"| {label}: `{k}` (informational: driver or sub-step count differs) | {fmt_ns(e.median)} | – |")

    judged("closed_loop/step", "closed_loop/step/torque/f64/step", "full closed-loop step ≤ 150 ns", 150.0)
    for k, (best, r) in ratios.items():
        add(f"`{k}` ≤ 1.2 × fastest comparison (`{best}`)", f"{r:.2f} ×", r <= 1.2)
    judged("simulation/60s", "simulation/60s/torque/f64/step", "60 s simulation ≤ 15 ms", 15e6)
    if py:
        # Issue 18: >= 100 x dlsim and forced_response, at least parity with the numba loop.
        for r in py["rows"]:
            for ref in ("dlsim", "forced_response"):
                ratio = r[f"t_{ref}"] / r["t_sbw"]
                add(
                    f"Python: `sbw.simulate` ({r['controller']}, {py['excitation']}) ≥ 100 × `{ref}`",
                    f"{ratio:.1f} ×",
                    ratio >= 100.0,
                )
            if "t_numba" in r:
                ratio = r["t_numba"] / r["t_sbw"]
                add(
                    f"Python: `sbw.simulate` ({r['controller']}, {py['excitation']}) ≥ 1 × the numba loop (parity)",
                    f"{ratio:.2f} ×",
                    ratio >= 1.0,
                )
    return rows


GROUP_TITLES = {
    "biquad": "Biquad section, one sample (same design and input in all three implementations)",
    "sos": "Reference cascades, one sample: `G_ref` and `G_ref⁻¹F` (7)–(9), two SVF sections each",
    "plant": "Plant, exact ZOH (1)–(4)",
    "driver": "Virtual driver, one sub-step sample (the simulated world, not firmware)",
    "sensors": "Sensor models, one period",
    "controller": "Controller `step`, one period (seeded measurements)",
    "closed_loop": "Closed loop `sim::ClosedLoop::step`, one period (sensors + controller + 10 ZOH sub-steps + driver; `step_oversampling1`: one sub-step)",
    "simulation": "60 s at 1 kHz through `sim::run` (trace of 17 signals included; `60s_oversampling1`: one sub-step)",
    "analysis": "Linear analysis (host)",
    "analyze": "`sbw analyze` reproduction (library calls, no text formatting)",
}


def timing_tables(est: dict[str, Est], ratios: dict[str, tuple[str, float]]) -> list[str]:
    out: list[str] = []
    groups: dict[str, list[Est]] = {}
    for e in est.values():
        groups.setdefault(e.id.split("/", 1)[0], []).append(e)
    order = list(GROUP_TITLES) + sorted(set(groups) - set(GROUP_TITLES))
    for g in order:
        if g not in groups:
            continue
        out.append(f"\n### {GROUP_TITLES.get(g, g)}\n")
        out.append("| benchmark | median | 95 % CI of the median | % of the 1 ms budget | ratio |")
        out.append("|---|---:|---:|---:|---|")
        for e in sorted(groups[g], key=lambda e: e.id):
            ratio = ""
            if e.id in ratios:
                best, r = ratios[e.id]
                ratio = f"{r:.2f} × `{best.rsplit('/', 1)[1]}` (fastest comparison)"
            elif e.id == "plant/period_map_10_varying/impedance/f64" and "plant/substeps_10_varying/impedance/f64" in est:
                sub = est["plant/substeps_10_varying/impedance/f64"]
                ratio = f"`substeps_10_varying` / this = {sub.median / e.median:.2f}"
            elif e.id.startswith("biquad/") and not e.id.endswith("/sbw"):
                ours = est.get(e.id.rsplit("/", 1)[0] + "/sbw")
                if ours:
                    ratio = f"sbw / this = {ours.median / e.median:.2f}"
            out.append(
                f"| `{e.id}` | {fmt_ns(e.median)} | {fmt_ns(e.lo)} – {fmt_ns(e.hi)} | {pct_budget(e.median)} | {ratio} |"
            )
    return out


def breakdown(est: dict[str, Est]) -> list[str]:
    """The closed-loop period against the sum of its parts, per excitation."""
    parts = [
        ("sensors (`sensors/measure/rig`)", "sensors/measure/rig", 1),
        ("controller (`controller/haptic_torque/f64`: active torque + two tracking)", "controller/haptic_torque/f64", 1),
        ("plant, 10 ZOH sub-steps by the period map (`plant/period_map_10_varying/impedance/f64`)", "plant/period_map_10_varying/impedance/f64", 1),
    ]
    excitations = sorted(k.rsplit("/", 1)[1] for k in est if k.startswith("closed_loop/step/torque/f64/"))
    if not excitations or any(k not in est for _, k, _ in parts):
        return []
    out = [
        "\n### Where a closed-loop period goes\n",
        "Medians of the separately timed parts next to the measured period "
        "(`closed_loop/step/torque/f64/<excitation>`); the driver is sampled at the 10 sub-steps in one "
        "`VirtualDriver::sample_many` call. "
        "The rest is the loop's own bookkeeping (the logged `Sample`, the drive limit, `World::state`).\n",
        "| part | " + " | ".join(excitations) + " |",
        "|---|" + "---:|" * len(excitations),
    ]
    for label, k, n in parts:
        out.append(f"| {label} | " + " | ".join(fmt_ns(n * est[k].median) for _ in excitations) + " |")
    drv = [est.get(f"driver/sample_many_10/{x}") for x in excitations]
    out.append(
        "| driver, `driver/sample_many_10/<excitation>` | "
        + " | ".join(fmt_ns(d.median) if d else "–" for d in drv)
        + " |"
    )
    sums = []
    for x, d in zip(excitations, drv):
        base = sum(n * est[k].median for _, k, n in parts)
        sums.append(base + (d.median if d else 0.0))
    out.append("| **sum of the parts** | " + " | ".join(f"**{fmt_ns(v)}**" for v in sums) + " |")
    out.append(
        "| **measured period** | "
        + " | ".join(f"**{fmt_ns(est[f'closed_loop/step/torque/f64/{x}'].median)}**" for x in excitations)
        + " |"
    )
    return out


def python_section(py: dict[str, Any]) -> list[str]:
    out = [
        "\n## Python: `sbw.simulate` against scipy, python-control and numba\n",
        f"`crates/sbw-py/bench/bench_simulate.py`: {py['system']}. "
        f"Median of {py['repeat']} runs after a warm-up; versions: {py['versions']}.\n",
    ]
    if all("t_numba" in r for r in py["rows"]):
        # Targets (issue 18): >= 100 x dlsim and forced_response, >= 1 x the numba loop.
        def mark(ratio: float, target: float) -> str:
            return f"{ratio:.2f} ×" + ("" if ratio >= target else " (not met)")

        out += [
            "The numba loop is the same closed loop as `dlsim`, hand-written and `@numba.njit`-compiled "
            "(checked against `dlsim` before timing, compile time excluded); the runs are timed alternately. "
            "Targets: `dlsim / sbw` and `forced_response / sbw` >= 100, `numba / sbw` >= 1 (parity).\n",
            "| controller | excitation | sbw.simulate | dlsim | forced_response | numba loop | dlsim / sbw | forced_response / sbw | numba / sbw | max rel. error vs dlsim / forced_response; numba vs dlsim |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---|",
        ]
        for r in py["rows"]:
            out.append(
                f"| {r['controller']} | {py['excitation']} | {r['t_sbw'] * 1e3:.2f} ms | {r['t_dlsim'] * 1e3:.1f} ms | "
                f"{r['t_forced_response'] * 1e3:.1f} ms | {r['t_numba'] * 1e3:.2f} ms | "
                f"{mark(r['t_dlsim'] / r['t_sbw'], 100)} | {mark(r['t_forced_response'] / r['t_sbw'], 100)} | "
                f"{mark(r['t_numba'] / r['t_sbw'], 1)} | "
                f"{r['err_dlsim']:.1e} / {r['err_forced_response']:.1e}; {r['err_numba_dlsim']:.1e} |"
            )
    else:
        out += [
            "| controller | excitation | sbw.simulate | dlsim | forced_response | dlsim / sbw | forced_response / sbw | max rel. error vs dlsim / forced_response |",
            "|---|---|---:|---:|---:|---:|---:|---|",
        ]
        for r in py["rows"]:
            out.append(
                f"| {r['controller']} | {py['excitation']} | {r['t_sbw'] * 1e3:.2f} ms | {r['t_dlsim'] * 1e3:.1f} ms | "
                f"{r['t_forced_response'] * 1e3:.1f} ms | {r['t_dlsim'] / r['t_sbw']:.1f} × | "
                f"{r['t_forced_response'] / r['t_sbw']:.1f} × | {r['err_dlsim']:.1e} / {r['err_forced_response']:.1e} |"
            )
    if any("t_sbw_multisine" in r for r in py["rows"]):
        out.append("\n`sbw.simulate` with the 40-tone multisine instead of noise (same loop):\n")
        out.append("| controller | multisine run |")
        out.append("|---|---:|")
        for r in py["rows"]:
            if "t_sbw_multisine" in r:
                out.append(f"| {r['controller']} | {r['t_sbw_multisine'] * 1e3:.2f} ms |")
    if all("best_sbw" in r for r in py["rows"]):
        nb = all("best_numba" in r for r in py["rows"])
        out.append("\nFastest of the runs (the least disturbed on a shared machine), next to the medians above:\n")
        out.append(
            "| controller | sbw.simulate | dlsim | forced_response |"
            + (" numba loop |" if nb else "")
            + " dlsim / sbw | forced_response / sbw |"
            + (" numba / sbw |" if nb else "")
        )
        out.append("|---|---:|---:|---:|---:|---:|" + ("---:|---:|" if nb else ""))
        for r in py["rows"]:
            out.append(
                f"| {r['controller']} | {r['best_sbw'] * 1e3:.2f} ms | {r['best_dlsim'] * 1e3:.1f} ms | "
                f"{r['best_forced_response'] * 1e3:.1f} ms |"
                + (f" {r['best_numba'] * 1e3:.2f} ms |" if nb else "")
                + f" {r['best_dlsim'] / r['best_sbw']:.1f} × | {r['best_forced_response'] / r['best_sbw']:.1f} × |"
                + (f" {r['best_numba'] / r['best_sbw']:.2f} × |" if nb else "")
            )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--criterion", type=pathlib.Path, default=None, help="criterion output directory")
    ap.add_argument("--python", type=pathlib.Path, default=None, help="JSON of bench_simulate.py --json")
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "docs" / "performance.md")
    ap.add_argument("--no-firmware", action="store_true", help="leave the firmware size out")
    ap.add_argument("--firmware-only", action="store_true", help="build the firmware and print its sizes")
    args = ap.parse_args()

    if args.firmware_only:
        fw = firmware(build=True)
        if fw is None:
            sys.exit(1)
        s = fw["sections"]
        print(
            f"firmware ({FIRMWARE_TARGET}, release): .text {s.get('.text', 0)} B, "
            f".rodata {s.get('.rodata', 0)} B, .data {s.get('.data', 0)} B, .bss {s.get('.bss', 0)} B; "
            f"control_period {fw['control_period']} B; supervised_period {fw['supervised_period']} B"
        )
        return

    crit = args.criterion
    if crit is None:
        crit = pathlib.Path(os.environ.get("CRITERION_HOME", "")) if os.environ.get("CRITERION_HOME") else None
    if crit is None:
        crit = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "criterion"
    est = read_estimates(crit)
    if not est:
        sys.exit(f"no criterion estimates under {crit}: run `cargo bench --bench core` first")
    meta_path = crit / "sbw" / "meta.json"
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    py_path = args.python or (crit / "sbw" / "python_bench.json")
    py = json.loads(py_path.read_text()) if py_path.exists() else None
    fw = None if args.no_firmware else firmware(build=False)
    ratios = ratio_rows(est)
    m = machine()

    newest = max(p.stat().st_mtime for p in crit.glob("**/new/estimates.json"))
    run_date = dt.datetime.fromtimestamp(newest, dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# Performance: the 1 kHz loop budget",
        "",
        "<!-- GENERATED by `python3 scripts/bench_report.py` from `cargo bench --bench core`; do not edit by hand. -->",
        "",
        f"- machine: {m['cpu']}, `nproc` = {m['nproc']}, {m['os']}; {m['rustc']}",
        f"- run finished: {run_date}; report written {dt.datetime.now(dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}",
    ]
    if "loadavg_start" in meta:
        lines.append(
            f"- load average (1/5/15 min, runnable/total) at the start: `{meta['loadavg_start']}`, "
            f"at the end: `{meta.get('loadavg_end', '?')}` — the machine is shared, so medians are quoted "
            "and the CIs show the spread"
        )
    lines += [
        "- every figure: criterion's median point estimate per iteration (ns), the budget is `T_s` = 1 ms",
        "- reproduce: `cargo bench --bench core && python3 scripts/bench_report.py`",
        "",
        "## Targets",
        "",
    ]
    lines += targets(est, ratios, py)
    lines += ["", "## Timings"]
    lines += timing_tables(est, ratios)
    lines += breakdown(est)
    if "size_of" in meta:
        lines += [
            "",
            "## State size (`core::mem::size_of`, computed by the bench binary)",
            "",
            "Coefficients and state together: what one instance occupies on the stack or in a `static`.",
            "",
            "| type | bytes |",
            "|---|---:|",
        ]
        lines += [f"| `{s['type']}` | {s['bytes']} |" for s in meta["size_of"]]
    if fw:
        s = fw["sections"]
        lines += [
            "",
            f"## Firmware example (`examples/firmware`, `{FIRMWARE_TARGET}`, release: opt-level s, fat LTO, panic=abort)",
            "",
            "Builds the torque controller (f32) from the start parameters and the safety supervisor at start-up",
            "and steps both in a loop (the torque sensor's E2E check, the supervisor, the controller);",
            "sizes from the ELF section headers:",
            "",
            "| section | bytes |",
            "|---|---:|",
        ]
        lines += [f"| `{k}` | {s[k]} |" for k in (".text", ".rodata", ".data", ".bss") if k in s]
        if fw["control_period"] is not None:
            lines.append(f"| `control_period` (one `TorqueControl::<f32>::step`, in `.text`) | {fw['control_period']} |")
        if fw.get("supervised_period") is not None:
            lines.append(
                f"| `supervised_period` (E2E check, supervisor and the controller's period, in `.text`) | {fw['supervised_period']} |"
            )
        lines.append(
            "\nMost of `.text` is start-up code: the `f64` design of the reference and the filters "
            "(bilinear transform, factoring, SVF mapping) in software double precision on a single-precision FPU."
        )
    # The Cortex-M4F section, generated by scripts/firmware_c.sh --docs.
    m4f = ROOT / "docs" / "cortex-m4f.md"
    if m4f.exists():
        lines += ["", m4f.read_text().rstrip("\n")]
    if py:
        lines += python_section(py)
    args.out.write_text("\n".join(lines) + "\n")
    print(f"wrote {args.out} ({len(est)} benchmarks)")


if __name__ == "__main__":
    main()
