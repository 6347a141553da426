#!/usr/bin/env python3
"""Generate docs/reliability.md from the figures the reliability runs write.

Inputs (all optional; a missing one is reported as not run):
  target/reliability/properties.json       tests/reliability.rs (normal run)
  target/reliability/properties_long.json  the same, long run (--ignored)
  target/reliability/soak.json             60 s soak (normal run)
  target/reliability/soak_long.json        one-hour soak (--ignored)
  target/reliability/fuzz-<target>.json    scripts/fuzz.sh (and its .log, for exec/s)
  target/reliability/bad_inputs.json       tests/bad_inputs.rs
  target/reliability/crash_log.json        tests/crash_log.rs
  target/tmp/fault_reactions.md            crates/sbw-can/tests/fault_matrix/
  target/reliability/limit_cycle.json       tests/limit_cycle.rs (detection of delayed-loop limit cycles)
  target/reliability/limit_cycle_healthy.json  tests/limit_cycle.rs (the healthy catalogue)
  target/reliability/soft_start.json        crates/sbw-can/tests/soft_start.rs
  target/socketcan-vm/results/socketcan.md scripts/socketcan_vm.sh (the guest's results)

    python3 scripts/reliability_report.py [--out docs/reliability.md]
"""
import argparse
import datetime
import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
REL = ROOT / "target" / "reliability"


# The cargo-fuzz targets of fuzz/ (fuzz/Cargo.toml) and what each exercises.
FUZZ_TARGETS = {
    "sensowheel": "SENSO-Wheel decoders (decode → encode → decode)",
    "odrive": "ODrive CANSimple decoders (decode → encode → decode)",
    "torque_sensor_e2e": "E2E-protected torque-sensor receiver on frame sequences",
    "candump": "`candump -L` parser (line and file reader agree; format → parse round trip) and the "
               "`sbw replay` decoding of its frames",
    "params_toml": "parameter-file loader (valid; TOML round trip)",
    "log_reader": "log reader of `sbw identify` (MCAP bytes, CSV text)",
    "mdf4": "MDF4 reader of `sbw identify` / `sbw replay` (signals and CAN bus logging)",
    "dbc": "DBC reader (`--dbc`) and the decoding of a frame by every message it accepts",
}


def fuzz_exec_per_sec(target):
    """libFuzzer's `stat::average_exec_per_sec` from fuzz-<target>.log (figure files written before
    scripts/fuzz.sh recorded it)."""
    p = REL / f"fuzz-{target}.log"
    if not p.exists():
        return None
    for line in reversed(p.read_text(errors="replace").splitlines()):
        if line.startswith("stat::average_exec_per_sec:"):
            return int(line.rsplit(":", 1)[1])
    return None


def load(name):
    p = REL / name
    return json.loads(p.read_text()) if p.exists() else None


def cell(s):
    return str(s).replace("|", "\\|").replace("\n", " ")


def runs_table(out, data, title, intro, header, row):
    """A `### title` section: `intro(data)`, then a table with the column headings `header` and the
    cells `row(r)` of each run `r`; "Not run." without data."""
    out.append(f"### {title}\n")
    if data is None:
        out.append("Not run.\n")
        return
    out.append(intro(data))
    out.append("| " + " | ".join(header) + " |")
    out.append("|" + "---|" * len(header))
    for r in data["runs"]:
        out.append("| " + " | ".join(row(r)) + " |")
    out.append("")


def properties(out, data, title):
    runs_table(
        out, data, title,
        lambda d: f"{d['steps_per_controller_and_type']:,} adversarial periods per controller and float type; "
                  "every command finite, within ±M_max and within the rate limit (plus one quantum) — asserted.\n",
        ["controller", "type", "periods", "faults latched and reset", "switches", "max \\|M_mot\\| [Nm]",
         "max \\|ΔM_mot\\| / rate step", "time [s]"],
        lambda r: [r["controller"], r["type"], f"{r['steps']:,}", f"{r['faults']:,}", f"{r['switches']:,}",
                   f"{r['max_abs_nm']:.3f}", f"{r['max_rate_ratio']:.3f}", f"{r['seconds']:.1f}"])


def soak(out, data, title):
    runs_table(
        out, data, title,
        lambda d: f"{d['seconds']:g} s of simulated time per controller (f32, rig sensors), hands on/off every 5 s, "
                  "then 10 s at rest; no fault, no non-finite value — asserted.\n",
        ["controller", "periods", "transitions", "max \\|M_mot\\| [Nm]", "max \\|integrator\\| [Nm]",
         "mean reference at rest", "mean M_mot at rest [Nm]", "dither \\|M_mot\\| at rest [Nm]", "time [s]"],
        lambda r: [r["controller"], f"{r['periods']:,}", str(r["transitions"]), f"{r['max_abs_nm']:.3f}",
                   f"{r['max_abs_integrator_nm']:.3f}", f"{r['rest_reference']:.2e}", f"{r['rest_command_nm']:.2e}",
                   f"{r['dither_command_nm']:.2e}", f"{r['seconds']:.1f}"])


def socketcan(out):
    """Section 7: what runs on a real Linux CAN stack (vcan0 in a qemu guest) and what stays on the
    virtual bus, with the guest's figures where scripts/socketcan_vm.sh ran."""
    out.append("## 8. SocketCAN on a real kernel (vcan0 in a qemu guest)\n")
    out.append("`scripts/socketcan_vm.sh` (a step of `scripts/test.sh`) boots Debian's kernel under qemu in "
               "software emulation with the modules can, can-raw, can-dev and vcan, and runs there: the "
               "`vcan_tests` feature tests of sbw-can; `sbw virtual-wheel` and `sbw run` as two processes on "
               "vcan0 for both drives and every controller, and with the drive started 1 s after the host; a "
               "`candump -L` capture of a run per drive, decoded on the host with cantools through the DBC "
               "files and compared with the run's MCAP log, and read by `sbw replay`; frames injected with "
               "`cansend`; a `cangen` flood. Its checks are in `scripts/vm/check_guest.py`.\n")
    out.append("| case | where it is tested | why |")
    out.append("|---|---|---|")
    for case, where, why in [
        ("bring-up, steady state, stop (both drives, every controller)", "vcan0 in the guest", ""),
        ("drive answering late (started 1 s after the host)", "vcan0 in the guest; never-answering drive: "
         "virtual bus (section 3)", ""),
        ("wrong DLC, unknown ids, corrupted E2E CRC / counter, stale feedback", "vcan0 in the guest "
         "(`cansend`) and the virtual bus (section 3)", ""),
        ("bus flood", "vcan0 in the guest (`cangen`)", ""),
        ("error frames (error-passive, warning, controller problems), bus-off, restart",
         "virtual bus (section 3) and the error-frame mapping's unit tests", "vcan has no controller: it "
         "never sends error frames"),
        ("arbitration loss, lost acknowledgement, transmit timeout", "virtual bus",
         "vcan delivers every frame at once: no arbitration, no ACK slot"),
        ("kernel transmit queue full (`ENOBUFS`)", "unit test of the mapping; seen under the flood", ""),
    ]:
        out.append(f"| {case} | {where} | {why or '—'} |")
    out.append("")
    out.append("Found here: a stale 0x211 feedback frame that the wheel's own answer followed within the host's "
               "period was never judged. The supervisor's plausibility check saw only the period's latest "
               "sample, and the real answer overwrote the stale one (a CI run: \"stale-211 → no fault\"). "
               "**Fixed**: every feedback frame is judged as it arrives (`Supervisor::feedback_frame`, called by "
               "the session per frame) against the last period's good sample, with regression tests in "
               "`crates/sbw-can/tests/feedback_frames.rs` that fail without the fix. The injected position is "
               "now 90000° (it was 720°, which a 25 ms guest stall at `--max-rate 500` made plausible), and "
               "frames are injected a fixed time after the host reports its drive up, not after the host "
               "process starts (its start took up to 1 s in a loaded guest, and the frames then came before "
               "its socket was open).\n")
    vm = ROOT / "target" / "socketcan-vm" / "results" / "socketcan.md"
    if vm.exists():
        out.append(vm.read_text().strip())
        out.append("")
    else:
        out.append("The guest's figures: not run (`scripts/socketcan_vm.sh`).\n")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "docs" / "reliability.md"))
    a = ap.parse_args()
    out = ["# Reliability and safety figures", "",
           "<!-- GENERATED by scripts/reliability_report.py from the runs' figures; do not edit by hand. -->", "",
           f"Generated {datetime.date.today().isoformat()}. Every figure below comes from a test or run that "
           "asserts its bound; re-run them and this script to refresh.", ""]

    out.append("## 1. Properties at scale\n")
    out.append("`tests/reliability.rs`: measurements drawn from NaN, ±inf, huge (up to f64::MAX), denormal, "
               "out-of-range, sign-alternating extremes and plausible values; random controller switches; a "
               "latched fault reset at random. `crates/sbw-can/tests/supervisor_properties.rs` runs the same kind "
               "of feedback through the supervisor and the controller it guards (10⁶ periods per controller).\n")
    properties(out, load("properties.json"), "Normal test run")
    properties(out, load("properties_long.json"),
               "Long run (`SBW_PROPERTY_STEPS=100000000 cargo test --release --test reliability -- --ignored`)")

    out.append("## 2. Fuzzing\n")
    fz = [json.loads(p.read_text()) for p in sorted(REL.glob("fuzz-*.json"))] or None
    if fz is None:
        out.append("Not run (`scripts/fuzz.sh`).\n")
    else:
        out.append("`scripts/fuzz.sh RUNS` (cargo-fuzz, libFuzzer + AddressSanitizer, seed corpus `fuzz/corpus/`). "
                   "Wall time includes building the target; exec/s is libFuzzer's own average.\n")
        out.append("| target | what it fuzzes | runs requested | runs done | wall time [s] | exec/s | result | "
                   "coverage | corpus |")
        out.append("|---|---|---|---|---|---|---|---|---|")
        for r in fz:
            res = "ok" if r["exit_code"] == 0 else "**crash / OOM found** (see below)"
            if r["exit_code"] == 0 and r["runs"] < r["runs_requested"]:
                res = "stopped early"
            eps = r.get("exec_per_sec", fuzz_exec_per_sec(r["target"]))
            out.append(f"| {r['target']} | {FUZZ_TARGETS.get(r['target'], '')} | {r['runs_requested']:,} | "
                       f"{r['runs']:,} | {float(r['wall_seconds']):.0f} | "
                       f"{'' if eps is None else f'{eps:,}'} | {res} | {r['coverage']} | {r['corpus']} |")
        out.append("")
        clean = [r["target"] for r in fz if r["exit_code"] == 0 and r["runs"] >= r["runs_requested"]]
        if clean:
            out.append("No finding: " + ", ".join(f"`{t}`" for t in clean) + ".\n")
        missing = sorted(set(FUZZ_TARGETS) - {r["target"] for r in fz})
        if missing:
            out.append("Not run: " + ", ".join(f"`{t}`" for t in missing) + ".\n")
    out.append("Found so far (`log_reader`): two corrupted MCAP logs made the `mcap` crate (0.26) allocate a "
               "record field of its declared size — a 3 GiB name and a 4 GB map key, both in the `sbw` Metadata "
               "record (the first was at first described as a chunk's) — before checking that the bytes exist: "
               "an out-of-memory abort, not an error. **Fixed**: "
               "`sbw_can::log::guard` checks every length prefix of every record (top level and inside "
               "chunks, each chunk decompressed only up to its declared size, at most 256 MiB) before the "
               "crate parses it, for the log reader and for `sbw log recover`; both inputs are regression "
               "tests in `crates/sbw-can/tests/fuzz_regressions.rs` (refused with an error naming the record "
               "and its offset, the largest allocation asserted below 8 MiB), with a unit test per record "
               "kind with a lying length. A third input was found by 4·10⁶ runs with the guard in place "
               "(the `log_reader` row marked as a finding): a chunk whose records hold a Footer and, after it, "
               "a record claiming 8·10¹⁸ bytes — the guard stopped its walk at the Footer inside the chunk, "
               "the crate read on. **Fixed** (the walk stops only at a top-level Footer) and a regression "
               "test; the other `log_reader` row is the run after that fix.\n")

    out.append("## 3. Fault reactions (hardware-in-the-loop on the virtual bus)\n")
    fr = ROOT / "target" / "tmp" / "fault_reactions.md"
    if fr.exists():
        out.append("From `crates/sbw-can/tests/fault_matrix/` (`cargo test -p sbw-can --release --test "
                   "fault_matrix`): every fault at every moment, each cell asserted against its bound; "
                   "one line per run in `target/tmp/fault_reactions_runs.md`.\n")
        out.append(fr.read_text().strip())
        out.append("")
    else:
        out.append("Not run.\n")

    out.append("## 4. Soak\n")
    soak(out, load("soak.json"), "Normal test run")
    soak(out, load("soak_long.json"), "One hour per controller (`--ignored`, release)")

    out.append("## 5. Crash-safe logs\n")
    out.append("`sbw run` writes MCAP through the logging thread, which closes the chunk and flushes the file "
               "every `--flush-interval-ms` (default 1000) of wall-clock time; chunks are built in memory and "
               "written whole, so a `kill -9` leaves complete records up to the last flush and no summary. "
               "`sbw log recover FILE` reads such a file front to back (no seeking, every length checked) and "
               "writes a complete one. No `fsync` by default (`--fsync`): a flushed log survives the process, "
               "not a power cut.\n")
    cl = load("crash_log.json")
    if cl is None:
        out.append("Kill test not run (`cargo test --test crash_log`).\n")
    else:
        out.append("`tests/crash_log.rs`: `sbw run --realtime` (1 kHz) killed with SIGKILL after several flushes, "
                   "then `sbw log recover`; the recovered file read back with one message per period and every "
                   "channel (asserted), and the killed file cut at "
                   f"{cl['cuts']} offsets, each recovered to whole chunks only "
                   "(`tests/python/test_crash_log.py` reads the killed file with the Python `mcap` "
                   "StreamReader and the recovered one with `make_reader`: the same messages).\n")
        out.append("The kill comes 70 % of an interval after a flush was seen. *Lost* is how far the recovered log "
                   "ends behind the wall clock at the kill, less the start offset (the least lag of the file behind "
                   "the wall clock at the flushes seen: bring-up and the runtime's start).\n")
        out.append("| flush interval [ms] | ran [s] | periods recovered | start offset [ms] | lost at the kill [ms] | "
                   "messages recovered | file [bytes] | trailing bytes dropped | longest flush [ms] |")
        out.append("|---|---|---|---|---|---|---|---|---|")
        out.append(f"| {cl['flush_interval_ms']} | {cl['ran_s']:.3f} | {cl['periods']:,} | "
                   f"{cl['start_offset_ms']:.0f} | {cl['lost_ms']:.0f} | "
                   f"{cl['messages']:,} | {cl['file_bytes']:,} | {cl['dropped_bytes']:,} | "
                   f"{cl['flush_max_ms']:.2f} (mean {cl['flush_mean_ms']:.2f}, {cl['flushes_in_3_s']} in a 3 s run) |")
        out.append("")

    out.append("## 6. Bad-input catalogue\n")
    bi = load("bad_inputs.json")
    if bi is None:
        out.append("Not run.\n")
    else:
        out.append("`tests/bad_inputs.rs`: one row per wrong input; the exit code and the message are asserted, "
                   "and no panic or backtrace reaches the user (RUST_BACKTRACE=1 is set).\n")
        out.append("| area | what is wrong | command | exit | what the user sees |")
        out.append("|---|---|---|---|---|")
        for r in bi:
            out.append(f"| {cell(r['area'])} | {cell(r['wrong'])} | `{cell(r['command'])}` | {r['exit_code']} | "
                       f"{cell(r['message'])} |")
        out.append("")
    out.append("## 7. Runtime safety: limit cycles and the soft start\n")
    out.append("`sbw_core::control::LimitCycleMonitor` (in every guarded controller: `sbw simulate`, `sbw demo`, "
               "`sbw run`, firmware through `Guarded`): the energy of `M_mot` and of `M_tb` above 60 Hz (2nd-order "
               "Butterworth high-pass, exponential average τ = 10 ms) against 3.0 and 4.5 Nm RMS, held for 30 ms, "
               "latches `FaultReason::LimitCycle` and takes the fault ramp (100 Nm/s) to zero. Settings: the "
               "optional `[safety.limit_cycle]` section of a parameter file.\n")
    lc = load("limit_cycle.json")
    if lc is None:
        out.append("Detection not run (`cargo test --test limit_cycle`).\n")
    else:
        out.append("`tests/limit_cycle.rs`, closed-loop simulation (impedance, multisine 0.2–10 Hz, the rig's "
                   "0.03 Nm quantum) with one sample of command delay. Onset: the first period in which the "
                   "unguarded run's command moves by more than 1 Nm; saturated: its first period at M_max. "
                   "Asserted: latched ≤ 100 ms after the onset (the torque and open-loop cases) and after "
                   "saturating (all), the applied torque exactly 0 within the ramp.\n")
        out.append("| case | onset [ms] | saturated [ms] | latched [ms] | latched after the onset [ms] | "
                   "applied torque 0 from [ms] |")
        out.append("|---|---|---|---|---|---|")
        for r in lc["detections"]:
            out.append(f"| {r['case']} | {r['onset_ms']} | {r['saturated_ms']} | {r['latched_ms']} | "
                       f"{r['detect_ms']} | {r['zero_ms']} |")
        out.append("")
    h = load("limit_cycle_healthy.json")
    if h is not None:
        out.append(f"Healthy catalogue (both presets × three controllers × hands off / rigid / impedance with "
                   f"rest, multisines to 10 Hz, a chirp to 10 Hz, fast steps, steering into saturation, noise; "
                   f"{h['seconds']:g} s each, no delay): **{h['trips']} trips in {h['runs']} runs**; the largest "
                   f"RMS above the corner {h['worst_rms_command_nm']:.3f} Nm (M_mot) and "
                   f"{h['worst_rms_m_tb_nm']:.3f} Nm (M_tb) against the 3.0 / 4.5 Nm thresholds; the largest "
                   f"per-period command step {h['worst_step_nm']:.3f} Nm. The soaks of section 4 run with the "
                   "monitor on (their no-fault assertion covers it).\n")
    ss = load("soft_start.json")
    if ss is not None:
        out.append("Soft start (`crates/sbw-can/tests/soft_start.rs`): over the virtual bus, encoder offsets "
                   f"{ss['offsets']} random in ±π (and 0, ±π), the driver on the wheel (multisine with the arm "
                   "impedance, or 2 Nm pushed rigidly from the first period). Asserted: |M_mot| ≤ 1 Nm in the "
                   "first 50 ms, still running after 400 ms. Unguarded: the same starts without the soft "
                   "start.\n")
        out.append("| drive | controller | peak \\|M_mot\\| in the first 50 ms [Nm] | unguarded [Nm] | "
                   "no offset, guarded / unguarded [Nm] |")
        out.append("|---|---|---|---|---|")
        for r in ss["runs"]:
            out.append(f"| {r['drive']} | {r['controller']} | {r['peak_nm']:.3f} | {r['unguarded_nm']:.3f} | "
                       f"{r['zero_offset_nm']:.3f} / {r['zero_offset_unguarded_nm']:.3f} |")
        out.append("")

    socketcan(out)
    p = pathlib.Path(a.out)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text("\n".join(out) + "\n")
    print(f"wrote {p}")


if __name__ == "__main__":
    main()
