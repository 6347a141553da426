"""A `sbw run` killed with SIGKILL mid-log, read by the independent Python
`mcap` package: the cut-off file with the non-seeking StreamReader (which
reads records until the file ends inside one), the file `sbw log recover`
made from it with the seeking make_reader (summary, statistics, index);
both must hold the same messages, channel by channel."""

from __future__ import annotations

import os
import re
import signal
import struct
import subprocess
import time
from collections import Counter
from pathlib import Path

import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader

SBW = os.environ.get("SBW_BIN", str(Path(__file__).resolve().parents[2] / "target" / "release" / "sbw"))

TOPICS = {"/can/rx", "/can/tx", "/measurement", "/command", "/controller", "/excitation", "/plant",
          "/latency", "/supervisor"}
FLUSH_MS = 100


def run_and_kill(out: Path, growths: int = 5) -> float:
    """`sbw run --realtime` logging to `out`, SIGKILLed once the file has
    grown `growths` times after its first bytes; seconds from the first
    bytes to the kill."""
    if not Path(SBW).exists():
        pytest.skip(f"sbw binary not built at {SBW}")
    # --force: the defaults fail the preflight at one sample of delay (issue 15).
    cmd = [SBW, "run", "--bus", "virtual", "--realtime", "--duration", "120",
           "--flush-interval-ms", str(FLUSH_MS), "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        sizes: list[int] = []
        appeared = None
        deadline = time.monotonic() + 60
        while len(sizes) <= growths:
            s = out.stat().st_size if out.exists() else 0
            if s > 0 and (not sizes or sizes[-1] != s):
                appeared = appeared or time.monotonic()
                sizes.append(s)
            assert proc.poll() is None, f"sbw run ended early: {proc.returncode}"
            assert time.monotonic() < deadline, f"the log did not grow: {sizes}"
            time.sleep(0.002)
        time.sleep(FLUSH_MS * 0.7e-3)  # into the next interval, not just after a flush
        proc.send_signal(signal.SIGKILL)
        ran = time.monotonic() - appeared
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    return ran


def stream_counts(path: Path) -> tuple[Counter[str], bool]:
    """Messages per topic read by the non-seeking StreamReader, and whether
    it stopped at the end of a cut-off file. Only running out of bytes is
    accepted as the end: EndOfFile (the file ends at a record boundary or
    inside a record's body), or a struct.error from a length field cut
    short — the latter only when the reader is at the end of the file."""
    counts: Counter[str] = Counter()
    topics: dict[int, str] = {}
    size = path.stat().st_size
    cut_off = False
    with open(path, "rb") as f:
        try:
            for r in StreamReader(f).records:
                if isinstance(r, Channel):
                    topics[r.id] = r.topic
                elif isinstance(r, Message):
                    counts[topics[r.channel_id]] += 1
        except EndOfFile:
            cut_off = True
        except struct.error:
            if f.tell() != size:
                raise
            cut_off = True
    return counts, cut_off


def test_killed_log_streams_and_recovers_to_the_same_messages(tmp_path: Path) -> None:
    killed = tmp_path / "killed.mcap"
    ran = run_and_kill(killed)

    streamed, cut_off = stream_counts(killed)
    assert cut_off, "the killed file read to its footer: it was not cut off"
    assert set(streamed) == TOPICS

    # The seeking reader finds no summary in the cut-off file: it reads the
    # last bytes as a footer, which they are not (what it raises depends on
    # those bytes, so any exception counts, as does "no summary").
    with open(killed, "rb") as f:
        try:
            summary = make_reader(f).get_summary()
        except Exception:  # noqa: BLE001 - see above
            summary = None
    assert summary is None

    fixed = tmp_path / "fixed.mcap"
    res = subprocess.run([SBW, "log", "recover", str(killed), "--out", str(fixed)],
                         capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr
    assert f"recovered {sum(streamed.values())} messages" in res.stdout, res.stdout

    with open(fixed, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        by_id = {c.id: c.topic for c in summary.channels.values()}
        stats = Counter({by_id[i]: n for i, n in summary.statistics.channel_message_counts.items()})
        read_back: Counter[str] = Counter()
        times: list[int] = []
        for _schema, channel, message in reader.iter_messages():
            read_back[channel.topic] += 1
            if channel.topic == "/measurement":
                times.append(message.log_time)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert read_back == streamed == stats
    assert summary.statistics.message_count == sum(streamed.values())
    assert meta["sbw"]["bus"] == "virtual"
    # One /measurement message per 1 ms period, in order, from 0.
    assert times == [k * 1_000_000 for k in range(len(times))]
    logged = len(times) * 1e-3
    assert logged <= ran + 0.02
    assert ran - logged <= FLUSH_MS * 1e-3 + 0.4, (ran, logged)


def seeking_counts(path: Path) -> Counter[str]:
    with open(path, "rb") as f:
        return Counter(channel.topic for _s, channel, _m in make_reader(f).iter_messages())


def test_cut_anywhere_both_readers_agree(tmp_path: Path) -> None:
    """The killed file cut inside records (a chunk's data, a record's
    length field): the StreamReader stops at the cut, and the recovered
    file holds exactly the messages it streamed."""
    killed = tmp_path / "killed.mcap"
    run_and_kill(killed)
    data = killed.read_bytes()
    for cut in [len(data) // 3, len(data) // 2 + 7, len(data) - 5, len(data) - 1]:
        part = tmp_path / f"cut{cut}.mcap"
        part.write_bytes(data[:cut])
        streamed, cut_off = stream_counts(part)
        assert cut_off, cut
        fixed = tmp_path / f"cut{cut}.fixed.mcap"
        res = subprocess.run([SBW, "log", "recover", str(part), "--out", str(fixed)],
                             capture_output=True, text=True, check=False)
        assert res.returncode == 0, res.stderr
        assert seeking_counts(fixed) == streamed, (cut, res.stdout)
        assert f"recovered {sum(streamed.values())} messages" in res.stdout, res.stdout


def test_recover_refuses_what_is_not_mcap(tmp_path: Path) -> None:
    if not Path(SBW).exists():
        pytest.skip("sbw binary not built")
    for name, data, says in [("empty.mcap", b"", "empty file"),
                             ("text.mcap", b"hello, this is text", "not an MCAP file")]:
        p = tmp_path / name
        p.write_bytes(data)
        res = subprocess.run([SBW, "log", "recover", str(p)], capture_output=True, text=True)
        assert res.returncode == 1 and says in res.stderr and "panicked" not in res.stderr, res.stderr
        assert not (tmp_path / name.replace(".mcap", ".recovered.mcap")).exists()


def test_killed_mdf4_log_is_complete_in_asammdf_and_sbw(tmp_path: Path) -> None:
    """The MDF4 log streams (`sbw_can::log::mdf4`: a complete file after
    every flush): killed with SIGKILL, it needs no recovery. asammdf (the
    reference nobody here wrote) and `sbw replay` read the same records per
    channel group, one /measurement record per 1 ms period from 0, and at
    most one flush interval (plus the kill's scheduling slack) is lost."""
    from asammdf import MDF

    killed = tmp_path / "killed.mf4"
    ran = run_and_kill(killed)

    m = MDF(str(killed))
    assert m.version == "4.10"
    by_asammdf: Counter[str] = Counter()
    frames = 0
    times = None
    for gi, g in enumerate(m.groups):
        if g.channel_group.flags & 0x2:
            # The raw frames: ASAM CAN bus logging (data and remote frames).
            frames += int(g.channel_group.cycles_nr)
            continue
        topic = g.channel_group.acq_name
        by_asammdf[topic] = int(g.channel_group.cycles_nr)
        if topic == "/measurement":
            s = m.get("measurement.theta_mot", group=gi)
            assert len(s.samples) == by_asammdf[topic]
            times = s.timestamps
    m.close()
    assert set(by_asammdf) == TOPICS - {"/can/rx", "/can/tx"}
    assert frames > 0
    assert times is not None and len(times) > 0
    # One record per period, in order, from 0 (the writer keeps f64 seconds).
    assert max(abs(t - k * 1e-3) for k, t in enumerate(times)) <= 1e-9

    res = subprocess.run([SBW, "replay", str(killed)], capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr
    first = res.stdout.splitlines()[0]
    assert f": {frames} frames, 0 error frames" in first, (first, frames)
    beside = [line for line in res.stdout.splitlines() if line.startswith("signal groups beside")]
    assert len(beside) == 1, res.stdout
    by_sbw: Counter[str] = Counter()
    for topic, n in re.findall(r"(/[a-z_/]+) \((\d+) samples\)", beside[0]):
        by_sbw[topic] = int(n)
    assert by_sbw == by_asammdf, (by_sbw, by_asammdf)

    logged = len(times) * 1e-3
    print(f"killed MDF4 after {ran:.3f} s: {len(times)} /measurement records ({logged:.3f} s) "
          f"in asammdf and sbw; {sum(by_asammdf.values())} signal records, {frames} frames")
    assert logged <= ran + 0.02
    assert ran - logged <= FLUSH_MS * 1e-3 + 0.4, (ran, logged)
