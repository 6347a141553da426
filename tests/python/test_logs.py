"""`sbw simulate --out` logs read back by the independent Python `mcap`
reader (and the CSV twin by the csv module): message counts, timestamps,
values, metadata."""

from __future__ import annotations

import csv
import json
import os
import subprocess
from pathlib import Path

import pytest
from mcap.reader import make_reader

SBW = os.environ.get("SBW_BIN", str(Path(__file__).resolve().parents[2] / "target" / "release" / "sbw"))

TOPICS = {
    "/measurement": ["theta_mot", "m_tb"],
    "/command": ["m_mot", "m_mot_applied"],
    "/controller": ["reference", "error", "integrator", "saturated", "fault"],
    "/excitation": ["value", "rate", "m_arm"],
    "/plant": ["theta_s", "omega_s", "theta_mot", "omega_mot", "m_tb"],
}


def simulate(out: Path, *extra: str) -> str:
    if not Path(SBW).exists():
        pytest.skip(f"sbw binary not built at {SBW}")
    cmd = [SBW, "simulate", "--controller", "torque", "--duration", "2", "--seed", "3", "--out", str(out), *extra]
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr
    return res.stdout


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("logs")
    simulate(d / "run.mcap")
    simulate(d / "run.csv")
    return d / "run.mcap", d / "run.csv"


def test_mcap_counts_times_and_schema(logs: tuple[Path, Path]) -> None:
    path, _ = logs
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == 5 * 2000
        channels = {c.topic: c for c in summary.channels.values()}
        assert set(channels) == set(TOPICS)
        for topic, fields in TOPICS.items():
            ch = channels[topic]
            assert ch.message_encoding == "json"
            schema = summary.schemas[ch.schema_id]
            assert schema.encoding == "jsonschema"
            assert json.loads(schema.data)["required"] == fields
        times: dict[str, list[int]] = {t: [] for t in TOPICS}
        for _schema, channel, message in reader.iter_messages():
            times[channel.topic].append(message.log_time)
            body = json.loads(message.data)
            assert list(body) == TOPICS[channel.topic]
        for topic, ts in times.items():
            assert len(ts) == 2000, topic
            assert ts == [k * 1_000_000 for k in range(2000)], topic


def test_mcap_metadata(logs: tuple[Path, Path]) -> None:
    path, _ = logs
    with open(path, "rb") as f:
        reader = make_reader(f)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert meta["sbw"]["controller"] == "torque"
    assert meta["sbw"]["seed"] == "3"
    assert "j_mot = " in meta["sbw"]["params_toml"]


def test_mcap_and_csv_carry_the_same_values(logs: tuple[Path, Path]) -> None:
    mcap_path, csv_path = logs
    rows = [r for r in csv.reader(l for l in csv_path.open() if not l.startswith("#"))]
    header, data = rows[0], rows[1:]
    assert header[0] == "t" and len(data) == 2000
    col = {name: i for i, name in enumerate(header)}
    with open(mcap_path, "rb") as f:
        for _s, channel, message in make_reader(f).iter_messages(topics=["/plant", "/command"]):
            k = message.log_time // 1_000_000
            body = json.loads(message.data)
            prefix = channel.topic.strip("/")
            for field, value in body.items():
                assert float(data[k][col[f"{prefix}.{field}"]]) == value


def test_non_seeking_reader_reads_everything(logs: tuple[Path, Path]) -> None:
    """The streaming reader (no index, no summary use) sees every message."""
    from mcap.stream_reader import StreamReader
    from mcap.records import Message

    path, _ = logs
    with open(path, "rb") as f:
        n = sum(1 for r in StreamReader(f).records if isinstance(r, Message))
    assert n == 5 * 2000


def test_bad_output_name_is_a_clear_error(tmp_path: Path) -> None:
    if not Path(SBW).exists():
        pytest.skip("sbw binary not built")
    res = subprocess.run(
        [SBW, "simulate", "--duration", "0.1", "--out", str(tmp_path / "x.txt")], capture_output=True, text=True
    )
    assert res.returncode == 1
    assert "unknown log format" in res.stderr and "panicked" not in res.stderr


def test_realtime_log_has_the_same_values(tmp_path: Path) -> None:
    """`sbw simulate --realtime` (paced, logged through the logger thread)
    writes the same messages on every signal topic as the run as fast as it
    can, byte for byte (same seed); it adds `/latency` (and the empty
    frame topics of a logger-thread log)."""
    fast, paced = tmp_path / "fast.mcap", tmp_path / "paced.mcap"
    simulate(fast)
    out = simulate(paced, "--realtime")
    assert "deadlines missed" in out and "0 dropped (ring full)" in out, out

    def messages(path: Path) -> dict[str, list[tuple[int, bytes]]]:
        got: dict[str, list[tuple[int, bytes]]] = {}
        with open(path, "rb") as f:
            for _s, channel, message in make_reader(f).iter_messages():
                got.setdefault(channel.topic, []).append((message.log_time, message.data))
        return got

    a, b = messages(fast), messages(paced)
    assert set(a) == set(TOPICS)
    assert set(b) == set(TOPICS) | {"/latency"}
    for topic in TOPICS:
        assert len(a[topic]) == 2000
        assert a[topic] == b[topic], topic
    assert len(b["/latency"]) == 2000
