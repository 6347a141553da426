"""Vector ASC and BLF bus logs against python-can, the reference nobody here
wrote: files python-can writes decode in `sbw replay` frame for frame like
the candump file of the same frames; files `sbw run --canlog` writes read
back in python-can equal to its candump log; round trips through
`sbw replay --frames` are exact; damaged and mislabelled files are errors
that name the file and the line or byte offset. python-can's MDF4 (CAN bus
logging through asammdf) decodes like its candump log too; a cut, a
compressed or a CAN FD one is an error naming the file and the group.

The frames are those of an `sbw run` over the virtual bus (the codecs'
frames, decoded by replay) plus a hand-picked set python-can must carry
and candump syntax can express: extended ids, remote frames with a DLC,
empty frames, transmitted frames, an error frame.
"""

from __future__ import annotations

import csv
import os
import subprocess
from pathlib import Path

import can
import pytest

SBW = os.environ.get("SBW_BIN", str(Path(__file__).resolve().parents[2] / "target" / "release" / "sbw"))

# A wall-clock origin (2001-09-09, a date by BLF's rule) on a whole
# millisecond, so python-can's BLF start (milliseconds) is exact.
T0 = 1_000_000_000.0
# python-can's BLF timestamps are floats of ~1e9 s (ULP 0.12 us) truncated
# to whole ns, and candump/ASC print microseconds: 2 us bounds both.
TIME_TOL = 2e-6


def sbw(*args: str, ok: bool = True) -> subprocess.CompletedProcess[str]:
    if not Path(SBW).exists():
        pytest.skip(f"sbw binary not built at {SBW}")
    res = subprocess.run([SBW, *args], capture_output=True, text=True, check=False)
    if ok:
        assert res.returncode == 0, f"sbw {' '.join(args)}: {res.stderr}"
    return res


def key(m: can.Message, remote_dlc: bool = True) -> tuple[object, ...]:
    """Everything a classic frame carries except the time and channel
    (without a remote frame's DLC when `remote_dlc` is false)."""
    if m.is_error_frame:
        return ("error",)
    return (
        m.arbitration_id,
        m.is_extended_id,
        m.is_remote_frame,
        m.dlc if remote_dlc or not m.is_remote_frame else None,
        bytes(m.data) if not m.is_remote_frame else b"",
        m.is_rx,
    )


def read(path: Path) -> list[can.Message]:
    return list(can.LogReader(str(path)))


def assert_same_frames(
    a: list[can.Message], b: list[can.Message], *, rel: bool, remote_dlc: bool = True
) -> None:
    """Frame for frame: payloads exactly, times (relative to the first
    frame when `rel`) within TIME_TOL."""
    assert len(a) == len(b) > 0
    a0 = a[0].timestamp if rel else 0.0
    b0 = b[0].timestamp if rel else 0.0
    worst = 0.0
    for i, (x, y) in enumerate(zip(a, b)):
        assert key(x, remote_dlc) == key(y, remote_dlc), f"frame {i}: {x} != {y}"
        worst = max(worst, abs((x.timestamp - a0) - (y.timestamp - b0)))
    print(f"{len(a)} frames equal, largest time difference {worst:.3g} s")
    assert worst <= TIME_TOL, f"largest time difference {worst} s"


@pytest.fixture(scope="module")
def frames(tmp_path_factory: pytest.TempPathFactory) -> list[can.Message]:
    """The run's frames (python-can reading sbw's candump) at T0, plus the
    extra ones."""
    d = tmp_path_factory.mktemp("run")
    sbw("run", "--bus", "virtual", "--duration", "1", "--seed", "4", "--canlog", str(d / "run.log"))
    run = read(d / "run.log")
    assert len(run) > 3000
    msgs = [
        can.Message(
            timestamp=T0 + m.timestamp,
            arbitration_id=m.arbitration_id,
            is_extended_id=m.is_extended_id,
            is_remote_frame=m.is_remote_frame,
            dlc=m.dlc,
            data=m.data,
            is_rx=m.is_rx,
            channel=0,
        )
        for m in run
    ]
    t = msgs[-1].timestamp
    extra = [
        can.Message(arbitration_id=0x1ABCDEF0 & 0x1FFFFFFF, is_extended_id=True, data=b"\x01\x02\x03", is_rx=False),
        can.Message(arbitration_id=0x7FF, is_extended_id=False, is_remote_frame=True, dlc=5),
        can.Message(arbitration_id=0x1FFFFFFF, is_extended_id=True, is_remote_frame=True, dlc=8, is_rx=False),
        can.Message(arbitration_id=0x000, is_extended_id=False, data=b""),
        can.Message(arbitration_id=0x123, is_extended_id=False, data=bytes(range(0xF8, 0x100))),
        can.Message(is_error_frame=True),
        can.Message(arbitration_id=0x00000123, is_extended_id=True, data=b"\xff"),
    ]
    for i, m in enumerate(extra):
        m.timestamp = t + 0.000_250 * (i + 1)
        m.channel = 0
    return msgs + extra


def write_python_can(frames: list[can.Message], d: Path) -> dict[str, Path]:
    """The frames as python-can writes them: candump, ASC, BLF (zlib, and
    uncompressed in small containers so objects span containers)."""
    paths = {
        "log": d / "pc.log",
        "asc": d / "pc.asc",
        "blf": d / "pc.blf",
        "blf-plain": d / "pc-plain.blf",
        # ASAM MDF4 CAN bus logging through asammdf (CAN_DataFrame,
        # CAN_RemoteFrame, CAN_ErrorFrame groups, 64-byte DataBytes);
        # uncompressed, and asammdf's default transposed deflate.
        "mf4": d / "pc.mf4",
        "mf4-packed": d / "pc-packed.mf4",
    }
    writers = [
        can.CanutilsLogWriter(str(paths["log"]), channel="can0"),
        can.ASCWriter(str(paths["asc"])),
        can.BLFWriter(str(paths["blf"])),
        can.BLFWriter(str(paths["blf-plain"]), compression_level=0, max_container_size=4099),
        can.io.MF4Writer(str(paths["mf4"]), compression_level=0),
        can.io.MF4Writer(str(paths["mf4-packed"])),
    ]
    for w in writers:
        for m in frames:
            w.on_message_received(m)
        w.stop()
    return paths


@pytest.fixture(scope="module")
def pc_files(frames: list[can.Message], tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return write_python_can(frames, tmp_path_factory.mktemp("pc"))


def replay_csv(path: Path, out: Path) -> tuple[list[str], list[list[str]]]:
    """`sbw replay`'s summary (after its first line, which names the file
    and interface) and its decoded signal rows without the line column."""
    res = sbw("replay", str(path), "--out", str(out))
    summary = [line for line in res.stdout.splitlines()[1:] if not line.startswith("wrote ")]
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["t", "line", "id", "message", "signal", "value"]
    return summary, [[r[0], *r[2:]] for r in rows[1:]]


@pytest.mark.parametrize("fmt", ["asc", "blf", "blf-plain", "mf4"])
def test_python_can_files_decode_like_candump(
    frames: list[can.Message], pc_files: dict[str, Path], fmt: str, tmp_path: Path
) -> None:
    ref_summary, ref_rows = replay_csv(pc_files["log"], tmp_path / "ref.csv")
    summary, rows = replay_csv(pc_files[fmt], tmp_path / "x.csv")
    assert summary == ref_summary
    assert len(rows) == len(ref_rows) > 10_000
    worst = 0.0
    for i, (a, b) in enumerate(zip(rows, ref_rows)):
        assert a[1:] == b[1:], f"row {i}: {a} != {b}"
        worst = max(worst, abs(float(a[0]) - float(b[0])))
    print(f"{fmt}: summary equal, {len(rows)} decoded signal rows equal, largest t difference {worst:.3g} s")
    assert worst <= TIME_TOL
    # And frame for frame: sbw's conversion to candump, read by python-can,
    # is what python-can wrote as candump (whose writer drops a remote
    # frame's DLC: `R`, not `R5`) and is exactly the frames python-can
    # was given.
    sbw("replay", str(pc_files[fmt]), "--frames", str(tmp_path / "conv.log"))
    conv = read(tmp_path / "conv.log")
    assert_same_frames(conv, read(pc_files["log"]), rel=fmt == "asc", remote_dlc=False)
    assert_same_frames(conv, frames, rel=fmt == "asc")


@pytest.mark.parametrize("fmt", ["asc", "blf", "blf-plain"])
def test_round_trips_are_exact(pc_files: dict[str, Path], fmt: str, tmp_path: Path) -> None:
    """python-can file -> sbw -> same format -> python-can: identical
    messages, timestamps included (ASC's microsecond text, BLF's
    nanosecond integers)."""
    ext = "blf" if fmt.startswith("blf") else fmt
    out = tmp_path / f"again.{ext}"
    sbw("replay", str(pc_files[fmt]), "--frames", str(out))
    a, b = read(pc_files[fmt]), read(out)
    assert len(a) == len(b)
    for i, (x, y) in enumerate(zip(a, b)):
        assert key(x) == key(y) and x.timestamp == y.timestamp, f"frame {i}: {x} != {y}"
        assert x.channel == y.channel
    print(f"{fmt}: round trip of {len(a)} frames exact")
    # And a second pass through sbw changes nothing.
    out2 = tmp_path / f"again2.{ext}"
    sbw("replay", str(out), "--frames", str(out2))
    c = read(out2)
    assert len(c) == len(b)
    assert all(key(x) == key(y) and x.timestamp == y.timestamp for x, y in zip(b, c))


def test_sbw_run_logs_read_by_python_can(tmp_path: Path) -> None:
    """`sbw run --canlog` in the three formats: python-can reads ASC and
    BLF equal to the candump log of the same (deterministic) run."""
    logs = {}
    for ext in ["log", "asc", "blf"]:
        p = tmp_path / f"run.{ext}"
        sbw("run", "--bus", "virtual", "--duration", "1", "--seed", "4", "--canlog", str(p))
        logs[ext] = read(p)
    ref = logs["log"]
    assert len(ref) > 3000
    for ext in ["asc", "blf"]:
        assert_same_frames(logs[ext], ref, rel=False)
        assert {m.channel for m in logs[ext]} == {0}


def test_damaged_and_mislabelled_files_are_errors(pc_files: dict[str, Path], tmp_path: Path) -> None:
    def fails(path: Path, *want: str) -> None:
        res = sbw("replay", str(path), ok=False)
        assert res.returncode != 0, res.stdout
        assert str(path) in res.stderr, res.stderr
        for w in want:
            assert w in res.stderr, res.stderr

    blf = pc_files["blf"].read_bytes()
    cut = tmp_path / "cut.blf"
    cut.write_bytes(blf[: len(blf) // 2])
    fails(cut, "byte offset", "truncated")
    head = tmp_path / "head.blf"
    head.write_bytes(blf[:100])
    fails(head, "byte offset 0", "file header")
    plain = pc_files["blf-plain"].read_bytes()
    cut = tmp_path / "cut-plain.blf"
    cut.write_bytes(plain[: len(plain) - 10])
    fails(cut, "byte offset", "truncated")
    flipped = bytearray(blf)
    for i in range(200, 260):
        flipped[i] ^= 0xA5
    bad = tmp_path / "flipped.blf"
    bad.write_bytes(bytes(flipped))
    fails(bad, "byte offset 144")

    asc = pc_files["asc"].read_text().splitlines(keepends=True)
    cut = tmp_path / "cut.asc"
    cut.write_text("".join(asc[:20]) + asc[20][:-12])
    fails(cut, "line 21")

    (tmp_path / "candump.asc").write_bytes(pc_files["log"].read_bytes())
    fails(tmp_path / "candump.asc", "line 1", "not a Vector ASC line")
    (tmp_path / "asc.blf").write_bytes(pc_files["asc"].read_bytes())
    fails(tmp_path / "asc.blf", "byte offset 0", "not a Vector BLF file")
    (tmp_path / "blf.log").write_bytes(blf)
    fails(tmp_path / "blf.log", "line 1")
    (tmp_path / "x.trc").write_text("")
    fails(tmp_path / "x.trc", "unknown bus-log format")

    mf4 = pc_files["mf4"].read_bytes()
    cut = tmp_path / "cut.mf4"
    cut.write_bytes(mf4[: len(mf4) * 2 // 3])
    fails(cut, "truncated")
    fails(pc_files["mf4-packed"], "data group 0", "compressed data")
    fd = tmp_path / "fd.mf4"
    w = can.io.MF4Writer(str(fd), compression_level=0)
    w.on_message_received(can.Message(arbitration_id=0x123, is_extended_id=False, is_fd=True, data=bytes(12)))
    w.stop()
    fails(fd, "data group 0 (CAN_DataFrame), record 0", "CAN FD")


def test_sbw_run_mf4_is_can_bus_logging(tmp_path: Path) -> None:
    """`sbw run --out run.mf4` stores the raw frames as ASAM CAN bus
    logging (`sbw_can::log::mdf4`): python-can's MF4Reader reads the same
    frames as the candump log of the same run, `sbw replay` decodes the
    MDF4 like that candump log, and asammdf's `extract_bus_logging` with
    sbw's DBC files gives exactly what cantools decodes from the candump
    frames, message by message."""
    import re

    import cantools
    import numpy as np
    from asammdf import MDF

    mf4, log = tmp_path / "run.mf4", tmp_path / "run.log"
    sbw("run", "--bus", "virtual", "--duration", "1", "--seed", "4",
        "--out", str(mf4), "--canlog", str(log))
    ref = read(log)
    assert len(ref) > 3000
    # MDF4 times are the header's start plus the loop's clock; the candump
    # log of a virtual run starts at 0: compare relative to the first frame.
    assert_same_frames(list(can.io.MF4Reader(str(mf4))), ref, rel=True)

    ref_summary, ref_rows = replay_csv(log, tmp_path / "ref.csv")
    summary, rows = replay_csv(mf4, tmp_path / "mf4.csv")
    # The MDF4 also holds the signals: replay names their groups last.
    assert summary[-1].startswith("signal groups beside the frames") and "/measurement (1000 samples)" in summary[-1]
    assert summary[:-1] == ref_summary
    assert len(rows) == len(ref_rows) > 10_000
    worst = max(abs(float(a[0]) - float(b[0])) for a, b in zip(rows, ref_rows))
    assert all(a[1:] == b[1:] for a, b in zip(rows, ref_rows))
    print(f"sbw replay: MDF4 {len(rows)} rows equal to the candump log's, largest t difference {worst:.3g} s")
    assert worst <= TIME_TOL

    dbc_dir = Path(__file__).resolve().parents[2] / "crates" / "sbw-can" / "dbc"
    dbcs = [dbc_dir / "sensowheel.dbc", dbc_dir / "torque_sensor.dbc"]
    db = cantools.database.Database()
    for d in dbcs:
        db.add_dbc_file(str(d))
    m = MDF(str(mf4))
    ex = m.extract_bus_logging({"CAN": [(str(d), 0) for d in dbcs]}, ignore_value2text_conversion=True)
    compared, ids = 0, set()
    for gi, g in enumerate(ex.groups):
        found = re.search(r"ID=0x([0-9A-Fa-f]+)", g.channel_group.acq_name)
        assert found, g.channel_group.acq_name
        fid = int(found.group(1), 16)
        ids.add(fid)
        msg = db.get_message_by_frame_id(fid)
        data = [bytes(f.data) for f in ref if f.arbitration_id == fid and not f.is_remote_frame]
        raw = [msg.decode(d, decode_choices=False, scaling=False) for d in data]
        phys = [msg.decode(d, decode_choices=False, scaling=True) for d in data]
        for sig in msg.signals:
            # Raw values for every signal; physical ones too where the DBC
            # has no value table (asammdf then gives the table's texts).
            s = ex.get(sig.name, group=gi, raw=True)
            np.testing.assert_array_equal(s.samples.astype(float), np.array([w[sig.name] for w in raw], float),
                                          err_msg=f"0x{fid:03X} {sig.name} raw")
            if not sig.choices:
                s = ex.get(sig.name, group=gi)
                np.testing.assert_array_equal(s.samples.astype(float),
                                              np.array([w[sig.name] for w in phys], float),
                                              err_msg=f"0x{fid:03X} {sig.name}")
            compared += len(data)
    m.close()
    print(f"asammdf extract_bus_logging of sbw's MDF4: {compared} values of ids "
          f"{sorted(hex(i) for i in ids)} equal to cantools on the candump log")
    assert ids == {0x0F0, 0x200, 0x201, 0x210, 0x211}
