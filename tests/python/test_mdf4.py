"""ASAM MDF 4 against asammdf, the reference nobody here wrote: MDF4 that
asammdf writes (units, linear conversions, ControlDesk-style names through
a channel map) identifies to the same J_mot, b_mot as the same data in
CSV; sbw's MDF4 read by asammdf equals the MCAP log of the same run; bad
files and a map naming a missing channel are errors naming the file and
the channel."""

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
