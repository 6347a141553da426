"""ASAM MDF 4 against asammdf, the reference nobody here wrote: MDF4 that
asammdf writes (units, linear conversions, ControlDesk-style names through
a channel map) identifies to the same J_mot, b_mot as the same data in
CSV; sbw's MDF4 read by asammdf equals the MCAP log of the same run; bad
files and a map naming a missing channel are errors naming the file and
the channel. CAN bus logging that asammdf writes (frames encoded with
sbw's DBC files by cantools) identifies like the same data in CSV, replays
frame for frame like the candump log of the same frames, decodes with the
DBC files exactly as cantools and asammdf's extract_bus_logging do; a
wrong DBC (no matching id, a length mismatch, no source, multiplexed) is
an error naming the file and the frame or line."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from asammdf import MDF, Signal
from mcap.reader import make_reader

SBW = os.environ.get("SBW_BIN", str(Path(__file__).resolve().parents[2] / "target" / "release" / "sbw"))

ID_RUN = ["--controller", "none", "--excitation", "noise", "--f1", "40", "--amplitude", "0.2", "--duration", "20"]


def sbw(*args: str, ok: bool = True) -> subprocess.CompletedProcess[str]:
    if not Path(SBW).exists():
        pytest.skip(f"sbw binary not built at {SBW}")
    res = subprocess.run([SBW, *args], capture_output=True, text=True, check=False)
    if ok:
        assert res.returncode == 0, f"sbw {' '.join(args)}: {res.stderr}"
    return res


def identify(log: Path, *extra: str) -> dict[str, float]:
    out = json.loads(sbw("identify", "--test", "passive", "--log", str(log), "--json", *extra).stdout)
    return {"j_mot": out["j_mot"], "b_mot": out["b_mot"]}


@pytest.fixture(scope="module")
def id_csv(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, np.ndarray]]:
    d = tmp_path_factory.mktemp("id")
    path = d / "id.csv"
    sbw("simulate", *ID_RUN, "--out", str(path))
    with open(path, newline="") as f:
        rows = list(csv.reader(line for line in f if not line.startswith("#")))
    header = rows[0]
    data = np.array([[float(x) if x else math.nan for x in r] for r in rows[1:]])
    cols = {name: data[:, i] for i, name in enumerate(header)}
    return path, cols


def write_asammdf(path: Path, signals: list[Signal], compression: int = 0) -> None:
    m = MDF(version="4.10")
    m.append(signals, comment="written by asammdf")
    m.save(str(path), overwrite=True, compression=compression)


def test_asammdf_mdf4_identifies_like_csv(id_csv: tuple[Path, dict[str, np.ndarray]], tmp_path: Path) -> None:
    csv_path, c = id_csv
    t = c["t"]
    ref = identify(csv_path)
    # sbw's names and SI units; theta stored as raw counts with a linear
    # conversion (phys = a * raw + b), as a rig's encoder channel is.
    a, b = 1e-5, 0.25
    plain = tmp_path / "sbw-names.mf4"
    write_asammdf(
        plain,
        [
            Signal((c["measurement.theta_mot"] - b) / a, t, name="theta_mot", unit="rad", conversion={"a": a, "b": b}),
            Signal(c["measurement.m_tb"], t, name="m_tb", unit="Nm"),
            Signal(c["command.m_mot"], t, name="m_mot", unit="Nm"),
        ],
    )
    got = identify(plain)
    # ControlDesk-style names, theta in degrees: a channel map.
    cd = tmp_path / "controldesk.mf4"
    write_asammdf(
        cd,
        [
            Signal(np.degrees(c["measurement.theta_mot"]), t, name="Model Root/Plant/theta_mot", unit="deg"),
            Signal(c["measurement.m_tb"] * 1000.0, t, name="Model Root/Sensors/M_tb", unit="mNm"),
            Signal(c["command.m_mot"], t, name="Model Root/Control/M_mot", unit="Nm"),
        ],
    )
    cmap = tmp_path / "map.toml"
    cmap.write_text(
        '[theta_mot]\nname = "Model Root/Plant/theta_mot"\nunit = "deg"\nfactor = 0.017453292519943295\n'
        '[m_tb]\nname = "Model Root/Sensors/M_tb"\nunit = "mNm"\nfactor = 0.001\n'
        '[m_mot]\nname = "Model Root/Control/M_mot"\nunit = "Nm"\n'
    )
    mapped = identify(cd, "--channel-map", str(cmap))
    print(f"identify CSV {ref}, asammdf {got}, asammdf+map {mapped}")
    for k in ref:
        assert got[k] == pytest.approx(ref[k], rel=1e-9), k
        assert mapped[k] == pytest.approx(ref[k], rel=1e-9), k


def mcap_values(path: Path) -> dict[str, dict[str, list[float]]]:
    out: dict[str, dict[str, list[float]]] = {}
    with open(path, "rb") as f:
        for _s, ch, msg in make_reader(f).iter_messages():
            d = json.loads(msg.data)
            topic = out.setdefault(ch.topic, {"t": []})
            topic["t"].append(msg.log_time / 1e9)
            for k, v in d.items():
                topic.setdefault(k, []).append(math.nan if v is None else float(v))
    return out


def test_sbw_mdf4_read_by_asammdf_equals_mcap(tmp_path: Path) -> None:
    run = ["simulate", "--controller", "torque", "--duration", "2", "--seed", "3"]
    sbw(*run, "--out", str(tmp_path / "run.mcap"))
    sbw(*run, "--out", str(tmp_path / "run.mf4"))
    ref = mcap_values(tmp_path / "run.mcap")
    m = MDF(str(tmp_path / "run.mf4"))
    assert m.version == "4.10"
    compared, worst_t = 0, 0.0
    groups = {g.channel_group.acq_name: gi for gi, g in enumerate(m.groups)}
    assert set(groups) == set(ref)
    for topic, fields in ref.items():
        gi = groups[topic]
        for field, values in fields.items():
            if field == "t":
                continue
            s = m.get(f"{topic.lstrip('/')}.{field}", group=gi)
            np.testing.assert_array_equal(s.samples, np.array(values))
            worst_t = max(worst_t, float(np.max(np.abs(s.timestamps - np.array(fields["t"])))))
            compared += len(values)
            if field.startswith("theta"):
                assert s.unit == "rad"
            elif field.startswith("m_"):
                assert s.unit == "Nm"
    print(f"asammdf vs MCAP: {compared} values equal, largest time difference {worst_t} s")
    # MCAP log times are integer nanoseconds; MDF4 keeps the f64 seconds.
    assert compared == 2000 * sum(len(f) - 1 for f in ref.values())
    assert worst_t <= 1e-9
    assert "controller" in m.header.comment


def test_bad_files_are_errors(id_csv: tuple[Path, dict[str, np.ndarray]], tmp_path: Path) -> None:
    csv_path, c = id_csv
    t = c["t"]
    good = tmp_path / "good.mf4"
    write_asammdf(
        good,
        [
            Signal(c["measurement.theta_mot"], t, name="theta_mot", unit="rad"),
            Signal(c["measurement.m_tb"], t, name="m_tb", unit="Nm"),
        ],
    )

    def fails(path: Path, *want: str, extra: tuple[str, ...] = ()) -> None:
        res = sbw("identify", "--test", "passive", "--log", str(path), *extra, ok=False)
        assert res.returncode != 0, res.stdout
        assert str(path) in res.stderr, res.stderr
        for w in want:
            assert w in res.stderr, res.stderr

    data = good.read_bytes()
    cut = tmp_path / "cut.mf4"
    cut.write_bytes(data[: len(data) * 2 // 3])
    fails(cut, "truncated")
    mislabelled = tmp_path / "csv.mf4"
    mislabelled.write_bytes(csv_path.read_bytes())
    fails(mislabelled, "not an MDF file")
    unitless = tmp_path / "unitless.mf4"
    write_asammdf(
        unitless,
        [Signal(c["measurement.theta_mot"], t, name="theta_mot"), Signal(c["measurement.m_tb"], t, name="m_tb", unit="Nm")],
    )
    fails(unitless, "channel `theta_mot`", "no unit")
    deg = tmp_path / "deg.mf4"
    write_asammdf(
        deg,
        [Signal(c["measurement.theta_mot"], t, name="theta_mot", unit="deg"), Signal(c["measurement.m_tb"], t, name="m_tb", unit="Nm")],
    )
    fails(deg, "unit `deg`, not rad")
    cmap = tmp_path / "map.toml"
    cmap.write_text('[theta_mot]\nname = "Model Root/theta"\n')
    fails(good, "Model Root/theta", "does not have", str(cmap), extra=("--channel-map", str(cmap)))
    packed = tmp_path / "packed.mf4"
    write_asammdf(
        packed,
        [
            Signal(c["measurement.theta_mot"], t, name="theta_mot", unit="rad"),
            Signal(c["measurement.m_tb"], t, name="m_tb", unit="Nm"),
        ],
        compression=2,
    )
    fails(packed, "compressed data")


def test_replay_lists_mdf4_signals_through_a_map(id_csv: tuple[Path, dict[str, np.ndarray]], tmp_path: Path) -> None:
    _, c = id_csv
    t = c["t"]
    path = tmp_path / "cd.mf4"
    write_asammdf(path, [Signal(np.degrees(c["measurement.theta_mot"]), t, name="Plant/theta", unit="deg")])
    cmap = tmp_path / "map.toml"
    cmap.write_text('[theta_mot]\nname = "Plant/theta"\nunit = "deg"\nfactor = 0.017453292519943295\n')
    out = tmp_path / "rows.csv"
    res = sbw("replay", str(path), "--channel-map", str(cmap), "--out", str(out))
    assert "/measurement: 20000 samples" in res.stdout and "theta_mot" in res.stdout, res.stdout
    with open(out, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["message"] == "/measurement" and r["signal"] == "theta_mot"]
    got = np.array([float(r["value"]) for r in rows])
    np.testing.assert_allclose(got, c["measurement.theta_mot"], rtol=1e-12, atol=1e-15)


# ----- CAN bus logging ------------------------------------------------------
#
# The frames of the identification run as a SENSO-Wheel bus carries them,
# encoded with sbw's DBC files by cantools (the reference nobody here
# wrote), the torque sensor's protected with autosar-e2e: per 1 ms period
# k, Feedback (0x211) at k ms + 100 us, TorqueSensor (0x0F0) at + 200 us,
# Command (0x201, M_mot = 0: the passive test) at + 500 us. asammdf writes
# them as CAN bus logging (CAN_DataFrame); the same frames as a candump
# log; the same data as sbw's bus-log rule gives it (one sample per
# Command frame, the latest Feedback and TorqueSensor values before it,
# decoded by cantools, in SI units) as CSV.

DBC_DIR = Path(__file__).resolve().parents[2] / "crates" / "sbw-can" / "dbc"
T0 = 1_700_000_000  # the logs' start, s since the epoch
BUS_REL = 1e-9  # identify: bus-logging MDF4 vs CSV, relative, stated before measuring


def bus_frames(c: dict[str, np.ndarray]) -> list[tuple[int, int, bytes]]:
    """(time in us from T0, id, data) of every frame, in time order."""
    import cantools
    from e2e.p11 import E2E_P11_DATAID_BOTH, e2e_p11_protect

    sw = cantools.database.load_file(str(DBC_DIR / "sensowheel.dbc"))
    ts = cantools.database.load_file(str(DBC_DIR / "torque_sensor.dbc"))
    fb, cmd, tsm = sw.get_message_by_name("Feedback"), sw.get_message_by_name("Command"), ts.get_message_by_name("TorqueSensor")
    out = []
    theta, m_tb = c["measurement.theta_mot"], c["measurement.m_tb"]
    for k in range(len(theta)):
        us = 1000 * k
        out.append((us + 100, fb.frame_id, fb.encode({"Position": math.degrees(theta[k]), "Rate": 0, "Torque": 0})))
        data = bytearray(
            tsm.encode(
                {"E2E_CRC": 0, "E2E_Counter": k % 15, "Status_Fault": 0, "Status_Saturated": 0, "Status_Reserved": 0, "M_tb": float(np.clip(m_tb[k], -32.767, 32.767))}
            )
        )
        e2e_p11_protect(data, 0x10F0, data_id_mode=E2E_P11_DATAID_BOTH, length=len(data), increment_counter=False)
        out.append((us + 200, tsm.frame_id, bytes(data)))
        out.append((us + 500, cmd.frame_id, cmd.encode({"Torque": 0, "Friction": 0, "Damping": 0, "Stiffness": 0})))
    return out


def write_bus_mdf4(path: Path, frames: list[tuple[int, int, bytes]]) -> None:
    from datetime import datetime, timezone

    from asammdf.blocks.v4_blocks import SourceInformation
    from asammdf.blocks.v4_constants import BUS_TYPE_CAN, SOURCE_BUS

    dt = np.dtype(
        [
            ("CAN_DataFrame.BusChannel", "<u1"),
            ("CAN_DataFrame.ID", "<u4"),
            ("CAN_DataFrame.IDE", "<u1"),
            ("CAN_DataFrame.DLC", "<u1"),
            ("CAN_DataFrame.DataLength", "<u1"),
            ("CAN_DataFrame.DataBytes", "(8,)u1"),
            ("CAN_DataFrame.Dir", "<u1"),
        ]
    )
    s = np.zeros(len(frames), dtype=dt)
    s["CAN_DataFrame.BusChannel"] = 1
    s["CAN_DataFrame.ID"] = [f[1] for f in frames]
    s["CAN_DataFrame.DLC"] = [len(f[2]) for f in frames]
    s["CAN_DataFrame.DataLength"] = [len(f[2]) for f in frames]
    s["CAN_DataFrame.DataBytes"] = [list(f[2].ljust(8, b"\0")) for f in frames]
    m = MDF(version="4.10")
    m.header.start_time = datetime.fromtimestamp(T0, tz=timezone.utc)
    src = SourceInformation(source_type=SOURCE_BUS, bus_type=BUS_TYPE_CAN)
    m.append(Signal(s, np.array([f[0] * 1e-6 for f in frames]), name="CAN_DataFrame", source=src), comment="CAN bus logging by asammdf")
    m.save(str(path), overwrite=True, compression=0)


def write_candump(path: Path, frames: list[tuple[int, int, bytes]]) -> None:
    with open(path, "w") as f:
        for us, fid, data in frames:
            f.write(f"({T0 + us // 1_000_000}.{us % 1_000_000:06d}) can0 {fid:03X}#{data.hex().upper()}\n")


@pytest.fixture(scope="module")
def bus_logs(id_csv: tuple[Path, dict[str, np.ndarray]], tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    import cantools

    _, c = id_csv
    d = tmp_path_factory.mktemp("bus")
    frames = bus_frames(c)
    paths = {"mf4": d / "bus.mf4", "log": d / "bus.log", "csv": d / "bus-data.csv"}
    write_bus_mdf4(paths["mf4"], frames)
    write_candump(paths["log"], frames)
    # The same data as CSV, by the documented rule (cantools decode, SI).
    db = cantools.database.load_file(str(DBC_DIR / "sensowheel.dbc"))
    db.add_dbc_file(str(DBC_DIR / "torque_sensor.dbc"))
    theta = m_tb = None
    first = frames[0][0]
    with open(paths["csv"], "w") as f:
        f.write("t,measurement.theta_mot,measurement.m_tb,command.m_mot\n")
        for us, fid, data in frames:
            msg = db.get_message_by_frame_id(fid)
            v = msg.decode(data, decode_choices=False)
            if msg.name == "Feedback":
                theta = v["Position"] * (math.pi / 180.0)
            elif msg.name == "TorqueSensor":
                m_tb = v["M_tb"]
            elif msg.name == "Command" and theta is not None and m_tb is not None:
                f.write(f"{(us - first) * 1e-6!r},{theta!r},{m_tb!r},{float(v['Torque'])!r}\n")
    paths["frames"] = frames  # type: ignore[assignment]
    return paths


def test_bus_logging_mdf4_identifies_like_csv(bus_logs: dict[str, Path]) -> None:
    ref = identify(bus_logs["csv"])
    got = identify(bus_logs["mf4"])
    dump = identify(bus_logs["log"])
    rel = {k: abs(got[k] - ref[k]) / abs(ref[k]) for k in ref}
    print(f"identify bus CSV {ref}, bus-logging MDF4 {got}, candump {dump}, relative difference {rel}")
    for k in ref:
        assert got[k] == pytest.approx(ref[k], rel=BUS_REL), k
        assert dump[k] == got[k], k


def test_bus_logging_mdf4_replays_like_candump(bus_logs: dict[str, Path], tmp_path: Path) -> None:
    outs = {}
    for kind in ("mf4", "log"):
        out = tmp_path / f"{kind}.csv"
        res = sbw("replay", str(bus_logs[kind]), "--out", str(out))
        outs[kind] = (res.stdout.splitlines(), out.read_text())
    (mf4_summary, mf4_rows), (log_summary, log_rows) = outs["mf4"], outs["log"]
    n = len(bus_logs["frames"])  # type: ignore[arg-type]
    assert f"{n} frames, 0 error frames" in mf4_summary[0], mf4_summary
    # Line 1 names the file and the interface (BusChannel 1 vs can0).
    assert mf4_summary[1:-1] == log_summary[1:-1], (mf4_summary, log_summary)
    assert f"decoded {n} frames, 0 decode errors, 0 unknown ids" in "\n".join(mf4_summary)
    assert f"torque sensor E2E: {n // 3} ok" in "\n".join(mf4_summary)
    assert mf4_rows == log_rows
    rows = mf4_rows.count("\n") - 1
    print(f"replay: {n} frames of the MDF4 and the candump log, {rows} signal rows identical")
    # --frames: the MDF4's frames as candump, equal to the candump log.
    conv = tmp_path / "conv.log"
    sbw("replay", str(bus_logs["mf4"]), "--frames", str(conv))
    got = [ln.split() for ln in conv.read_text().splitlines()]
    want = [ln.split() for ln in bus_logs["log"].read_text().splitlines()]
    assert [(g[0], g[2]) for g in got] == [(w[0], w[2]) for w in want]


def dbc_rows(path: Path, tmp_path: Path, *dbcs: Path) -> dict[tuple[str, str], list[float]]:
    out = tmp_path / "dbc-rows.csv"
    args = [a for d in dbcs for a in ("--dbc", str(d))]
    sbw("replay", str(path), *args, "--out", str(out))
    vals: dict[tuple[str, str], list[float]] = {}
    with open(out, newline="") as f:
        for r in csv.DictReader(f):
            vals.setdefault((r["message"], r["signal"]), []).append(float(r["value"]))
    return vals


def test_dbc_decode_equals_cantools_and_asammdf(bus_logs: dict[str, Path], tmp_path: Path) -> None:
    import cantools

    dbcs = (DBC_DIR / "sensowheel.dbc", DBC_DIR / "torque_sensor.dbc")
    ours = dbc_rows(bus_logs["mf4"], tmp_path, *dbcs)
    # cantools, frame by frame.
    db = cantools.database.load_file(str(dbcs[0]))
    db.add_dbc_file(str(dbcs[1]))
    ref: dict[tuple[str, str], list[float]] = {}
    for _us, fid, data in bus_logs["frames"]:  # type: ignore[attr-defined]
        msg = db.get_message_by_frame_id(fid)
        for k, v in msg.decode(data, decode_choices=False).items():
            ref.setdefault((msg.name, k), []).append(float(v))
    assert set(ours) == set(ref)
    worst_ct = max(float(np.max(np.abs(np.array(ours[k]) - np.array(ref[k])))) for k in ref)
    compared = sum(len(v) for v in ref.values())
    # asammdf's own bus-logging decode with the same DBC files.
    ext = MDF(str(bus_logs["mf4"])).extract_bus_logging({"CAN": [(str(d), 0) for d in dbcs]})
    # Its groups are one per message, the message named in the comment
    # ("CAN1 - message Feedback 0x211 EXT=False").
    groups = {g.channel_group.comment.split(" - message ")[1].split()[0]: gi for gi, g in enumerate(ext.groups)}
    worst_am, compared_am = 0.0, 0
    for (mname, sname), values in ours.items():
        s = ext.get(sname, group=groups[mname])
        worst_am = max(worst_am, float(np.max(np.abs(np.asarray(s.samples, dtype=float) - np.array(values)))))
        compared_am += len(values)
    print(f"DBC decode: {compared} values vs cantools, max |diff| {worst_ct}; {compared_am} vs asammdf extract_bus_logging, max |diff| {worst_am}")
    assert worst_ct == 0.0
    assert worst_am <= 1e-12


def test_wrong_dbc_is_an_error_naming_file_and_frame(bus_logs: dict[str, Path], tmp_path: Path) -> None:
    mf4 = bus_logs["mf4"]

    def fails(*args: str) -> str:
        res = sbw(*args, ok=False)
        assert res.returncode != 0, res.stdout
        assert str(mf4) in res.stderr, res.stderr
        assert "j_mot" not in res.stdout
        return res.stderr.strip()

    odrive = str(DBC_DIR / "odrive-cansimple.dbc")
    msgs = {}
    msgs["no message matches"] = fails("identify", "--test", "passive", "--log", str(mf4), "--dbc", odrive)
    assert "frame 0x211 (8 bytes): no message in " in msgs["no message matches"]
    assert "odrive-cansimple.dbc has this id; ids in the log: 0x0F0, 0x201, 0x211" in msgs["no message matches"]
    msgs["replay, no message matches"] = fails("replay", str(mf4), "--dbc", odrive)
    assert "ids in the log: 0x0F0, 0x201, 0x211" in msgs["replay, no message matches"]
    # The DBC's Feedback is 6 bytes long: a DLC mismatch.
    short = tmp_path / "short.dbc"
    text = (DBC_DIR / "sensowheel.dbc").read_text()
    text = text.replace("BO_ 529 Feedback: 8 WHEEL", "BO_ 529 Feedback: 6 WHEEL").replace(' SG_ Torque : 48|16@1- (0.001,0) [-32.768|32.767] "Nm" HOST\n', "")
    short.write_text(text)
    ts = str(DBC_DIR / "torque_sensor.dbc")
    msgs["DLC mismatch"] = fails("identify", "--test", "passive", "--log", str(mf4), "--dbc", str(short), "--dbc", ts)
    assert "frame 0x211 (8 bytes) at t = 0.000000 s: message Feedback of" in msgs["DLC mismatch"]
    assert "short.dbc has 6 bytes" in msgs["DLC mismatch"]
    # Only the torque sensor's DBC: frames match, but no θ_mot source.
    msgs["no source"] = fails("identify", "--test", "passive", "--log", str(mf4), "--dbc", ts)
    assert "no source of theta_mot: no message Feedback in" in msgs["no source"]
    # A channel map naming a signal the DBC's message does not have.
    cmap = tmp_path / "map.toml"
    cmap.write_text('[theta_mot]\nname = "Feedback.Angle"\n')
    msgs["map names a missing signal"] = fails("identify", "--test", "passive", "--log", str(mf4), "--channel-map", str(cmap))
    assert "message Feedback (0x211) of sensowheel.dbc has no signal Angle" in msgs["map names a missing signal"]
    # A DBC sbw cannot decode completely (multiplexed) names its file and line.
    mux = tmp_path / "mux.dbc"
    mux.write_text('VERSION ""\nBO_ 529 Feedback: 8 WHEEL\n SG_ Mux M : 0|8@1+ (1,0) [0|0] "" HOST\n')
    res = sbw("identify", "--test", "passive", "--log", str(mf4), "--dbc", str(mux), ok=False)
    assert res.returncode != 0 and f"{mux}:3: signal Mux of Feedback: multiplexed" in res.stderr, res.stderr
    msgs["multiplexed DBC"] = res.stderr.strip()
    for k, v in msgs.items():
        print(f"{k}: {v}")


def test_odrive_bus_logging_identifies_like_csv(id_csv: tuple[Path, dict[str, np.ndarray]], tmp_path: Path) -> None:
    """ODrive CANSimple, node 3: the vendor DBC (no units: sbw assumes
    CANSimple's turns and Nm) with ids N << 5 higher, Pos_Estimate a float32."""
    import cantools
    from e2e.p11 import E2E_P11_DATAID_BOTH, e2e_p11_protect

    _, c = id_csv
    od = cantools.database.load_file(str(DBC_DIR / "odrive-cansimple.dbc"))
    ts = cantools.database.load_file(str(DBC_DIR / "torque_sensor.dbc")).get_message_by_name("TorqueSensor")
    enc, cmd = od.get_message_by_name("Get_Encoder_Estimates"), od.get_message_by_name("Set_Input_Torque")
    node = 3 << 5
    frames, rows = [], []
    n = 12000
    for k in range(n):
        us = 1000 * k
        turns = c["measurement.theta_mot"][k] / (2 * math.pi)
        e = enc.encode({"Pos_Estimate": turns, "Vel_Estimate": 0.0})
        frames.append((us + 100, enc.frame_id + node, e))
        data = bytearray(ts.encode({"E2E_CRC": 0, "E2E_Counter": k % 15, "Status_Fault": 0, "Status_Saturated": 0, "Status_Reserved": 0, "M_tb": float(c["measurement.m_tb"][k])}))
        e2e_p11_protect(data, 0x10F0, data_id_mode=E2E_P11_DATAID_BOTH, length=len(data), increment_counter=False)
        frames.append((us + 200, ts.frame_id, bytes(data)))
        frames.append((us + 500, cmd.frame_id + node, cmd.encode({"Input_Torque": 0.0})))
        theta = enc.decode(e)["Pos_Estimate"] * (2 * math.pi)
        m_tb = ts.decode(bytes(data))["M_tb"]
        rows.append(f"{(us + 400) * 1e-6!r},{theta!r},{m_tb!r},0.0\n")
    mf4, ref_csv = tmp_path / "odrive.mf4", tmp_path / "odrive.csv"
    write_bus_mdf4(mf4, frames)
    ref_csv.write_text("t,measurement.theta_mot,measurement.m_tb,command.m_mot\n" + "".join(rows))
    ref = identify(ref_csv)
    got = identify(mf4, "--motor", "odrive", "--node-id", "3")
    print(f"identify ODrive bus CSV {ref}, bus-logging MDF4 {got}")
    for k in ref:
        assert got[k] == pytest.approx(ref[k], rel=BUS_REL), k
    # Without --node-id 3 the default DBC (node 0) has no command frame.
    res = sbw("identify", "--test", "passive", "--log", str(mf4), "--motor", "odrive", ok=False)
    assert res.returncode != 0 and str(mf4) in res.stderr
    assert "no frame of the drive command Set_Input_Torque.Input_Torque (0x00E) of odrive-cansimple.dbc" in res.stderr, res.stderr
    assert "ids in the log: 0x069, 0x06E, 0x0F0" in res.stderr, res.stderr
    print(res.stderr.strip())


def test_bus_logging_through_a_channel_map(bus_logs: dict[str, Path], tmp_path: Path) -> None:
    # MESSAGE.SIGNAL sources with their units and scaling: the same fit.
    cmap = tmp_path / "map.toml"
    cmap.write_text(
        '[theta_mot]\nname = "Feedback.Position"\nunit = "deg"\nfactor = 0.017453292519943295\n'
        '[m_tb]\nname = "TorqueSensor.M_tb"\nunit = "Nm"\n'
        '[m_mot]\nname = "Command.Torque"\nunit = "Nm"\n'
    )
    assert identify(bus_logs["mf4"], "--channel-map", str(cmap)) == identify(bus_logs["mf4"])
