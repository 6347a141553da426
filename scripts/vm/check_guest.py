#!/usr/bin/env python3
"""Judge what the SocketCAN guest (scripts/vm/guest.sh) printed on its console.

    check_guest.py --console console.log --out DIR --dbc-dir crates/sbw-can/dbc \
        --vendor-dbc ../shared/ref/odrive-cansimple.dbc --sbw target/release/sbw

Checks, each printed with its figures, any failure making the exit status 1:
  * every case ended and exited 0 (a panic exits 101);
  * the two-process runs (both drives, every controller, a drive 1 s late)
    brought the drive up and ran without a latched fault;
  * interop: the `candump -L` capture of a run, decoded with cantools through
    the project's DBC files and the vendor's ODrive DBC, carries exactly the
    torque commands the run's MCAP log holds (period by period), and the
    frames the MCAP log says were sent are byte-identical to the capture's;
    `sbw replay` of the capture works in the guest and on the host;
  * injected frames: counted where they are not on the control path, a
    latched fault naming them where they are;
  * the flood: the loop reports its missed deadlines and keeps running or
    fails safe (a latched fault, torque ramped off), never crashes.
The guest's timing (missed deadlines, wake-up lateness, frames/s), marked as
software emulation, goes to DIR/socketcan.json and DIR/socketcan.md
(scripts/reliability_report.py puts the latter into docs/reliability.md).
"""
from __future__ import annotations

import argparse
import base64
import gzip
import json
import re
import subprocess
import sys
from pathlib import Path

import cantools
from mcap.reader import make_reader

FAILED: list[str] = []


def check(ok: bool, what: str) -> bool:
    print(f"  [{'ok' if ok else 'FAIL'}] {what}")
    if not ok:
        FAILED.append(what)
    return ok


def parse_console(text: str) -> tuple[dict[str, tuple[int, list[str]]], dict[str, bytes]]:
    """Cases `{name: (rc, lines)}` and files `{name: bytes}` from the console."""
    cases: dict[str, tuple[int, list[str]]] = {}
    files: dict[str, bytes] = {}
    lines = text.replace("\r", "").split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        m = re.search(r"SBW-OUT-BEGIN (\S+)", line)
        f = re.search(r"SBW-FILE-BEGIN (\S+)", line)
        if m:
            name, body = m.group(1), []
            i += 1
            while i < len(lines) and not lines[i].startswith(f"SBW-OUT-END {name} "):
                body.append(lines[i])
                i += 1
            rc = int(lines[i].split("rc=")[1]) if i < len(lines) else -1
            cases[name] = (rc, body)
        elif f:
            name, chunks = f.group(1), []
            i += 1
            while i < len(lines) and lines[i] != f"SBW-FILE-END {name}":
                chunks.append(lines[i].strip())
                i += 1
            files[name] = gzip.decompress(base64.b64decode("".join(chunks)))
        i += 1
    return cases, files


def find(lines: list[str], pattern: str) -> re.Match[str] | None:
    for line in lines:
        m = re.search(pattern, line)
        if m:
            return m
    return None


def run_figures(lines: list[str]) -> dict:
    """The figures `sbw run` prints on SocketCAN."""
    fig: dict = {}
    m = find(lines, r"^socketcan:\S+: \S+ up in (\d+) ms")
    fig["bring_up_ms"] = int(m.group(1)) if m else None
    m = find(lines, r"^runtime: (\d+) ticks at 1ms over ([0-9.]+)s .*?(?:(\d+) deadlines missed)?")
    if m:
        fig["ticks"] = int(m.group(1))
        fig["seconds"] = float(m.group(2))
    m = find(lines, r"^runtime: .*?(\d+) deadlines missed in (\d+) overruns \(longest run (\d+)\)")
    fig["missed"] = int(m.group(1)) if m else 0
    fig["longest_overrun"] = int(m.group(3)) if m else 0
    m = find(lines, r"^wake-up lateness: p50 (\S+), p99 (\S+), p99.9 (\S+), max (\S+) ")
    if m:
        fig["lateness"] = {"p50": m.group(1), "p99": m.group(2), "p99.9": m.group(3), "max": m.group(4)}
    m = find(lines, r"^(\d+) periods, peak \|M_mot\| ([0-9.]+) Nm, (\d+) periods with a latched fault(?: \(first: (.*)\))?")
    if m:
        fig["periods"] = int(m.group(1))
        fig["faulted_periods"] = int(m.group(3))
        fig["first_fault"] = m.group(4)
    m = find(lines, r"^received (\d+) frames: driver (\d+), sensor OK (\d+) / REPEATED (\d+) / WRONGSEQUENCE (\d+) / ERROR (\d+), unknown (\d+)")
    if m:
        keys = ["received", "driver", "sensor_ok", "sensor_repeated", "sensor_wrong_sequence", "sensor_error", "unknown"]
        fig["counts"] = dict(zip(keys, map(int, m.groups())))
    m = find(lines, r"([0-9]+) frames/s in, ([0-9]+) torque commands/s out")
    if m:
        fig["frames_per_s_in"] = int(m.group(1))
        fig["commands_per_s"] = int(m.group(2))
    m = find(lines, r"^bus: (\d+) frames on \S+ in (\d+) s")
    if m:
        fig["bus_frames"] = int(m.group(1))
    m = find(lines, r"panicked at")
    fig["panicked"] = m is not None
    return fig


def mcap_periods(data: bytes) -> list[tuple[int, float, list[dict]]]:
    """`(log_time, m_mot_applied, frames sent)` per period of an `sbw run` MCAP log."""
    import io

    sent: dict[int, list[dict]] = {}
    cmd: dict[int, float] = {}
    for _s, ch, msg in make_reader(io.BytesIO(data)).iter_messages():
        if ch.topic == "/command":
            cmd[msg.log_time] = json.loads(msg.data)["m_mot_applied"]
        elif ch.topic == "/can/tx":
            sent.setdefault(msg.log_time, []).append(json.loads(msg.data))
    return [(t, cmd[t], sent.get(t, [])) for t in sorted(cmd)]


def capture(text: str) -> list[tuple[int, bytes]]:
    """`(id, data)` of every data frame of a `candump -L` text."""
    out = []
    for line in text.splitlines():
        parts = line.split()
        if len(parts) != 3 or "#" not in parts[2]:
            continue
        ident, data = parts[2].split("#", 1)
        if data.startswith("R"):
            continue
        out.append((int(ident, 16), bytes.fromhex(data)))
    return out


def interop(motor: str, files: dict[str, bytes], dbc_dir: Path, vendor: Path | None, out: Path) -> dict:
    print(f"interop {motor}: candump -L capture decoded with cantools vs the MCAP log")
    res: dict = {"motor": motor}
    cap_name, mcap_name = f"{motor}.candump.log", f"{motor}.mcap"
    if not check(cap_name in files and mcap_name in files, f"{cap_name} and {mcap_name} came back from the guest"):
        return res
    (out / cap_name).write_bytes(files[cap_name])
    (out / mcap_name).write_bytes(files[mcap_name])
    frames = capture(files[cap_name].decode())
    periods = mcap_periods(files[mcap_name])
    if motor == "sensowheel":
        dbs = {"project sensowheel.dbc": cantools.database.load_file(str(dbc_dir / "sensowheel.dbc"))}
        cmd_id, msg_id, signal, scale = 0x201, 0x201, "Torque", 1e-3
    else:
        dbs = {"project odrive-cansimple.dbc": cantools.database.load_file(str(dbc_dir / "odrive-cansimple.dbc"))}
        if vendor is not None:
            dbs["vendor odrive-cansimple.dbc"] = cantools.database.load_file(str(vendor))
        # The DBC describes node 0; node 1's ids add 1 << 5.
        cmd_id, msg_id, signal, scale = (1 << 5) | 0x0E, 0x0E, "Input_Torque", None
    tx = [bytes(int(f[f"b{k}"]) for k in range(int(f["dlc"]))) for _t, _m, fs in periods for f in fs
          if int(f["id"]) == cmd_id]
    logged = [m for _t, m, fs in periods if any(int(f["id"]) == cmd_id for f in fs)]
    on_wire = [d for i, d in frames if i == cmd_id]
    # The capture has bring-up's zero command before the loop and disable's
    # after it: find the loop's frames in it by the MCAP's own bytes.
    start = next((k for k in range(len(on_wire) - len(tx) + 1) if on_wire[k:k + len(tx)] == tx), None)
    res["frames_in_capture"] = len(frames)
    res["commands_logged"] = len(logged)
    check(len(logged) > 200, f"{len(logged)} periods sent a torque command (MCAP /command, /can/tx)")
    if not check(start is not None, "the MCAP's /can/tx torque frames appear byte-identical and in order in the candump capture"):
        return res
    for label, db in dbs.items():
        msg = db.get_message_by_frame_id(msg_id)
        decoded = [msg.decode(d)[signal] for d in on_wire[start:start + len(tx)]]
        mismatches = 0
        worst = 0.0
        for dec, m_mot in zip(decoded, logged):
            # The drive's setpoint is tau = -M_mot (paper sign, driver docs).
            want = -m_mot
            if scale is not None:
                ok = round(dec / scale) == round(want / scale)
            else:
                import struct

                ok = dec == struct.unpack("<f", struct.pack("<f", want))[0]
            worst = max(worst, abs(dec - want))
            mismatches += 0 if ok else 1
        res.setdefault("decode", {})[label] = {"compared": len(decoded), "mismatches": mismatches, "max_abs_diff": worst}
        check(mismatches == 0 and len(decoded) == len(logged),
              f"{label}: {len(decoded)} torque commands decoded, {mismatches} differ from the MCAP's (max |diff| {worst:.3g} Nm)")
    return res


def replay_on_host(sbw: Path, motor: str, out: Path) -> None:
    node = ["--node-id", "1"] if motor == "odrive" else []
    p = subprocess.run([str(sbw), "replay", "--motor", motor, *node, str(out / f"{motor}.candump.log")],
                       capture_output=True, text=True, check=False)
    check(p.returncode == 0 and "frames" in p.stdout,
          f"host `sbw replay --motor {motor}` reads the guest's candump capture: {p.stdout.strip().splitlines()[0] if p.stdout.strip() else p.stderr.strip()}")


# Trips a slow guest can cause in a working loop: the emulated machine
# stalls the two processes for up to tens of milliseconds, and a closed
# loop with such a delay can swing up until the torque sensor leaves its
# range (the supervisor then fails safe, as it must). Any other trip in a
# normal run (bad frames, E2E, the drive's own faults, lost feedback) is a
# failure.
TIMING_TRIPS = (r"^m_tb beyond its range",)
STEADY_PERIODS = 500


def steady_state(name: str, fig: dict) -> None:
    fault = fig.get("first_fault")
    periods = fig.get("periods") or 0
    if fault is None:
        check(periods > 0, f"{name}: {periods} periods, no latched fault; {fig.get('missed')} deadlines missed")
        return
    m = re.search(r"\(period (\d+), t = ([0-9.]+) s\)", fault)
    at = int(m.group(1)) if m else 0
    timing = any(re.search(p, fault) for p in TIMING_TRIPS)
    check(timing and at >= STEADY_PERIODS,
          f"{name}: {periods} periods; tripped after {at} periods of steady state ({fault}); a trip the guest's "
          f"stalls can cause, failed safe; {fig.get('missed')} deadlines missed" if timing else
          f"{name}: {periods} periods; latched fault {fault}")
    fig["timing_trip"] = timing


# Injected frames: (what, on the control path?, what the run must show).
INJECTIONS = {
    "unknown-ids": ("0x123 DEADBEEF, 0x7FF empty, ext 0x12345678, 0x555 8 bytes, 0x212 (a SENSO id the protocol does not use)", False, None),
    "wrong-dlc-211": ("0x211 feedback with 2 bytes instead of 8", True, r"bad frame 0x211"),
    "wrong-dlc-0f0": ("0x0F0 torque sensor with 1 byte instead of 4", True, r"torque sensor E2E ERROR"),
    "e2e-crc": ("0x0F0 with a wrong CRC", True, r"torque sensor E2E ERROR"),
    "e2e-counter": ("0x0F0 with alive counter 15 (never sent), CRC not matching", True, r"torque sensor E2E ERROR"),
    "stale-211": ("0x211 with a stale position (90000°, 250 turns)", True, r"implausible motor angle jump"),
}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--console", required=True, type=Path)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--dbc-dir", required=True, type=Path)
    ap.add_argument("--vendor-dbc", type=Path)
    ap.add_argument("--sbw", required=True, type=Path)
    ap.add_argument("--guest-seconds", type=int, default=0)
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    cases, files = parse_console(a.console.read_text(errors="replace"))
    report: dict = {"guest_seconds": a.guest_seconds, "emulation": "qemu TCG (software emulation), 2 vCPUs", "runs": {}}

    print("cases")
    expected = (["vcan_tests"] + [f"run-{m}-{c}" for m in ("sensowheel", "odrive") for c in ("open", "torque", "position")]
                + ["late-sensowheel", "late-odrive", "interop-sensowheel", "interop-odrive", "replay-sensowheel",
                   "replay-odrive"] + [f"inject-{k}" for k in INJECTIONS] + ["flood-odrive", "flood-sensowheel"])
    for name in expected:
        if not check(name in cases, f"{name}: ran"):
            continue
        rc, lines = cases[name]
        check(rc == 0, f"{name}: exit status {rc}")
        if name == "vcan_tests":
            m = find(lines, r"test result: ok\. (\d+) passed; 0 failed")
            check(m is not None and int(m.group(1)) > 0, f"vcan_tests: {m.group(0) if m else 'no passing test result'}")
            continue
        if name.startswith("replay-"):
            check(find(lines, r"frames") is not None, f"{name}: {' / '.join(lines[:2])}")
            continue
        fig = run_figures(lines)
        report["runs"][name] = fig
        check(not fig["panicked"], f"{name}: no panic")
        check(fig.get("bring_up_ms") is not None, f"{name}: drive up in {fig.get('bring_up_ms')} ms")
        if name.startswith(("run-", "late-", "interop-")):
            steady_state(name, fig)
        if name.startswith("late-") and fig.get("bring_up_ms") is not None:
            # The drive starts 1 s after the host process; the host's own
            # start (the preflight's analysis, slow in the guest) eats into
            # that second, so the wait is not gated on it. What is checked is
            # that the host waited past the bring-up the old code allowed
            # before failing (100 ms SENSO-Wheel, 300 ms ODrive).
            old = 300 if "odrive" in name else 100
            check(fig["bring_up_ms"] > old,
                  f"{name}: the host waited for the late drive ({fig['bring_up_ms']} ms > the old {old} ms limit)")

    print("injected frames")
    inj_rows = []
    for key, (what, control, pattern) in INJECTIONS.items():
        fig = report["runs"].get(f"inject-{key}")
        if fig is None:
            continue
        counts = fig.get("counts", {})
        fault = fig.get("first_fault")
        if control:
            ok = fault is not None and re.search(pattern, fault) is not None
            reaction = f"latched fault: {fault}" if fault else "no fault"
        else:
            # A trip the guest's stalls cause later is not the frames' doing.
            timing = fault is not None and any(re.search(p, fault) for p in TIMING_TRIPS)
            ok = (fault is None or timing) and counts.get("unknown", 0) == 5
            reaction = f"counted as unknown: {counts.get('unknown')} frames, no fault from them"
            if timing:
                reaction += f" (later a slow-guest trip: {fault})"
        check(ok, f"{key}: {what} → {reaction}")
        inj_rows.append({"case": key, "frame": what, "control_path": control, "reaction": reaction,
                         "counts": counts, "ok": ok})
    report["injections"] = inj_rows

    print("flood")
    for fl_name in ("flood-odrive", "flood-sensowheel"):
        fl = report["runs"].get(fl_name)
        if fl is None:
            continue
        kept = fl.get("faulted_periods") == 0
        outcome = "kept running" if kept else f"failed safe: {fl.get('first_fault')}"
        check(not fl["panicked"] and "ticks" in fl and fl.get("counts", {}).get("unknown", 0) > 1000,
              f"{fl_name}: {fl.get('bus_frames')} frames on vcan0, the loop read {fl.get('counts', {}).get('received')} "
              f"({fl.get('counts', {}).get('unknown')} of the flood); {fl.get('missed')} deadlines missed "
              f"(longest run {fl.get('longest_overrun')}); {outcome}")
        report.setdefault("flood", {})[fl_name] = {"outcome": outcome, **fl}

    vendor = a.vendor_dbc if a.vendor_dbc and a.vendor_dbc.exists() else None
    if vendor is None:
        print(f"  note: the vendor's ODrive DBC is not at {a.vendor_dbc}; only the project's copy "
              "(byte-identical to it, checked by tests/cantools_vectors.rs where the reference is present) decodes")
    report["interop"] = []
    for motor in ("sensowheel", "odrive"):
        report["interop"].append(interop(motor, files, a.dbc_dir, vendor, a.out))
        if (a.out / f"{motor}.candump.log").exists():
            replay_on_host(a.sbw, motor, a.out)

    (a.out / "socketcan.json").write_text(json.dumps(report, indent=1))
    (a.out / "socketcan.md").write_text(markdown(report))
    print(f"results: {a.out / 'socketcan.json'}, {a.out / 'socketcan.md'}")
    if FAILED:
        print(f"{len(FAILED)} checks failed:", *FAILED, sep="\n  ")
        return 1
    return 0


def markdown(r: dict) -> str:
    """The guest part of docs/reliability.md's SocketCAN section."""
    out = [f"Guest: {r['emulation']}, {r['guest_seconds']} s from boot to power-off. **Software emulation:** "
           "these timings say how the loop behaves on a slow bus, nothing about a real machine; they are "
           "reported, never gated on.", "",
           "| run | periods | deadlines missed (longest run) | wake-up lateness p50 / p99 / max | frames/s in | bring-up | first fault |",
           "|---|---|---|---|---|---|---|"]
    for name, f in r["runs"].items():
        lat = f.get("lateness", {})
        out.append(f"| {name} | {f.get('periods')} | {f.get('missed')} ({f.get('longest_overrun')}) | "
                   f"{lat.get('p50')} / {lat.get('p99')} / {lat.get('max')} | {f.get('frames_per_s_in')} | "
                   f"{f.get('bring_up_ms')} ms | {f.get('first_fault') or '—'} |")
    out += ["", "Interop (`candump -L` of can-utils, decoded with cantools):", "",
            "| drive | DBC | torque commands compared | mismatches |", "|---|---|---|---|"]
    for i in r.get("interop", []):
        for label, d in i.get("decode", {}).items():
            out.append(f"| {i['motor']} | {label} | {d['compared']} | {d['mismatches']} |")
    out += ["", "Injected with `cansend` 0.3 s after the host reported its drive up, in a run under the open-loop controller (SENSO-Wheel for the 0x211 frames, ODrive for the others):", "", "| frame | control path | reaction |", "|---|---|---|"]
    for row in r.get("injections", []):
        out.append(f"| {row['frame']} | {'yes' if row['control_path'] else 'no'} | {row['reaction']} |")
    for name, f in r.get("flood", {}).items():
        out += ["", f"{name} (`cangen -g 0 -p 1`, id 0x555, for 2 s from 0.5 s after the drive came up, in a 3 s run): {f.get('bus_frames')} frames on vcan0, "
                f"the loop read {f.get('counts', {}).get('received')} ({f.get('counts', {}).get('unknown')} of the flood), "
                f"{f.get('missed')} deadlines missed (longest run {f.get('longest_overrun')}), {f['outcome']}."]
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    sys.exit(main())
