#!/usr/bin/env python3
"""Seed corpus for the cargo-fuzz targets (issue 9 §2), from inputs the
repository already holds: the cantools/E2E vectors of
crates/sbw-can/tests/data/can_vectors.json (frames every decoder accepts)
and the parameter files of the built-in presets (`sbw params show`).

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
        for preset in ["start", "chugh2018"]:
            text = subprocess.run([a.sbw, "params", "show", "--preset", preset],
                                  check=True, capture_output=True).stdout
            put("params_toml", text)
    print("corpus:", {p.name: len(list(p.iterdir())) for p in sorted((HERE / "corpus").iterdir())})


if __name__ == "__main__":
    main()
