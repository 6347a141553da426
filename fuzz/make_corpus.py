#!/usr/bin/env python3
"""Seed corpus for the cargo-fuzz targets, from inputs the
repository already holds: the cantools/E2E vectors of
crates/sbw-can/tests/data/can_vectors.json (frames every decoder accepts)
and the parameter files of the built-in presets (`sbw params show`),
short MDF4 logs of `sbw simulate` and `sbw run` (signals and CAN bus
logging) and sbw's DBC files. The
candump target takes text: `candump -L` logs of those frames and single
lines of every form the parser accepts or refuses.

The byte layout follows the `arbitrary` crate's decoding of each target's
input type: integers little-endian, the last slice taking the rest.

    python3 fuzz/make_corpus.py [--sbw target/debug/sbw]
"""
import argparse
import hashlib
import json
import pathlib
import struct
import subprocess

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent


def put(target: str, data: bytes) -> None:
    d = HERE / "corpus" / target
    d.mkdir(parents=True, exist_ok=True)
    (d / hashlib.sha1(data).hexdigest()).write_bytes(data)


def candump_line(us: int, iface: str, ident: int, data: str) -> str:
    """A `candump -L` line at `us` microseconds, standard id."""
    return f"({us // 1_000_000}.{us % 1_000_000:06d}) {iface} {ident:03X}#{data.upper()}"


# One seed per line: what the parser accepts (data, remote, extended, error
# frames, directions, `.` separators, lower case, 1..9 fraction digits,
# comments and blank lines) and what it refuses with an error (CAN FD,
# CAN XL, raw DLC, ids out of range, malformed fields).
CANDUMP_LINES = [
    "(1700000000.123456) can0 211#0011223344556677",
    "(1700000000.123789) can0 12345678#R8",
    "(1700000000.124000) can0 069#00000000 T",
    "(1700000000.124001) vcan0 201#0102 R",
    "(0.000000001) can0 7FF#11.22.aa",
    "(1.0) can0 123#",
    "(1.0) can0 123#R",
    "(1.0) can0 123#r3",
    "(1.0) can0 00000123#01",
    "(1.0) can0 1FFFFFFF#DEADBEEF",
    "(1.0) can0 1fffffff#r",
    "(1.0) can0 20000004#0004000000000000",
    "(1.0) can0 20000080#",
    "(1.0) can0 3FFFFFFF#0102030405060708",
    "(1.0) can0 123##1AB",
    "(1.0) can0 123##0112233",
    "(1.0) can0 12345678##F00112233445566778899AABBCCDDEEFF",
    "(1.0) can0 123###0112233",
    "(1.0) can0 123#1122334455667788_9",
    "(1.0) can0 123#R8_F",
    "(1.0) can0 800#00",
    "(1.0) can0 C0000000#00",
    "(1.0) can0 40000000#00",
    "(1.0) can0 1234#00",
    "(1.0) can0 12G#00",
    "(1.0) can0 123#001",
    "(1.0) can0 123#0x",
    "(1.0) can0 123#001122334455667788",
    "(1.0) can0 123#R9",
    "(1.0) can0 123",
    "(1.0) can0",
    "(1.0)",
    "1.0 can0 123#00",
    "(1) can0 123#00",
    "(1.0000000001) can0 123#00",
    "(-1.0) can0 123#00",
    "(18446744073709551616.0) can0 123#00",
    "(18446744073709551615.999999999) can0 123#00",
    "(1.0) can0 123#00 X",
    "(1.0) can0 123#00 R extra",
    "# a comment",
    "",
    "   ",
    "(1.0)\tcan0\t123#00\r",
]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sbw", default=None, help="sbw binary for the preset TOML seeds")
    a = ap.parse_args()
    v = json.loads((ROOT / "crates/sbw-can/tests/data/can_vectors.json").read_text())
    for kind, rows in v["sensowheel"].items():
        for r in rows[:8]:
            put("sensowheel", struct.pack("<I", r["id"]) + bytes.fromhex(r["data"]))
    for kind, rows in v["odrive"].items():
        for r in rows[:8]:
            put("odrive", struct.pack("<BI", r["node"], r["id"]) + bytes.fromhex(r["data"]))
    # torque_sensor_e2e takes Vec<(bool, u32, Vec<u8>)>: one seed per frame,
    # the receiver's first (always accepted) frame.
    for r in v["torque_sensor"]["frames"][:8]:
        data = bytes.fromhex(r["data"])
        put("torque_sensor_e2e", b"\x01" + struct.pack("<I", r["id"]) + bytes([len(data)]) + data)
    # candump: single lines, then logs of the decoders' frames as
    # `sbw replay` reads them (the torque sensor's in counter order, so the
    # E2E receiver accepts them).
    for line in CANDUMP_LINES:
        put("candump", (line + "\n").encode())
    put("candump", "(1.0) can0 123#00\r\n(2.0) can0 123#\xff\n".encode("latin-1"))
    t = 1_700_000_000_000_000
    log = ["# sensowheel"]
    for kind, rows in v["sensowheel"].items():
        for r in rows[:4]:
            t += 1000
            log.append(candump_line(t, "can0", r["id"], r["data"]))
    put("candump", ("\n".join(log) + "\n").encode())
    log = []
    for kind, rows in v["odrive"].items():
        for r in rows[:4]:
            t += 1000
            log.append(candump_line(t, "can1", r["id"], r["data"]) + " R")
    put("candump", ("\n".join(log) + "\n").encode())
    log = []
    for r in v["torque_sensor"]["frames"][:16]:
        t += 1000
        log.append(candump_line(t, "can0", r["id"], r["data"]))
    put("candump", ("\n".join(log) + "\n").encode())
    if a.sbw:
        # Short logs of `sbw simulate`, MCAP and CSV, for the log reader.
        import tempfile
        with tempfile.TemporaryDirectory() as tmp:
            for ext in ["mcap", "csv"]:
                out = pathlib.Path(tmp) / f"seed.{ext}"
                subprocess.run([a.sbw, "simulate", "--controller", "torque", "--config", "rigid",
                                "--excitation", "sine", "--duration", "0.05", "--out", str(out)],
                               check=True, capture_output=True)
                put("log_reader", out.read_bytes())
            # MDF4: signals (simulate) and CAN bus logging beside signals
            # (a short `sbw run` on the virtual bus: data and remote frames).
            out = pathlib.Path(tmp) / "seed.mf4"
            subprocess.run([a.sbw, "simulate", "--controller", "torque", "--config", "rigid",
                            "--excitation", "sine", "--duration", "0.02", "--out", str(out)],
                           check=True, capture_output=True)
            put("mdf4", out.read_bytes())
            for motor in ["sensowheel", "odrive"]:
                out = pathlib.Path(tmp) / f"run-{motor}.mf4"
                subprocess.run([a.sbw, "run", "--bus", "virtual", "--motor", motor, "--duration", "0.01",
                                "--out", str(out)], check=True, capture_output=True)
                put("mdf4", out.read_bytes())
        # DBC: sbw's three files, as the reader's seeds.
        for dbc in sorted((ROOT / "crates/sbw-can/dbc").glob("*.dbc")):
            put("dbc", dbc.read_bytes())
        for preset in ["start", "chugh2018"]:
            text = subprocess.run([a.sbw, "params", "show", "--preset", preset],
                                  check=True, capture_output=True).stdout
            put("params_toml", text)
    print("corpus:", {p.name: len(list(p.iterdir())) for p in sorted((HERE / "corpus").iterdir())})


if __name__ == "__main__":
    main()
