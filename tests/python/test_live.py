"""`sbw run --live` against a client nobody here wrote (`websockets`,
subprotocol `foxglove.sdk.v1`): a subscriber during a 2 s run at
1 kHz receives >= 95 % of the /measurement messages over the span it was
subscribed, and a client that subscribes to everything and then reads
nothing does not make the loop miss deadlines."""

from __future__ import annotations

import asyncio
import json
import os
import re
import socket
import struct
import subprocess
from pathlib import Path

import pytest

websockets = pytest.importorskip("websockets")

SBW = os.environ.get("SBW_BIN", str(Path(__file__).resolve().parents[2] / "target" / "release" / "sbw"))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_run(port: int | None, duration: float = 2.0) -> subprocess.Popen[str]:
    if not Path(SBW).exists():
        pytest.skip(f"sbw binary not built at {SBW}")
    cmd = [SBW, "run", "--bus", "virtual", "--realtime", "--duration", str(duration)]
    if port is not None:
        cmd += ["--live", f"127.0.0.1:{port}"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


async def subscribe(port: int, topics: set[str] | None) -> tuple[object, dict[int, str]]:
    for _ in range(200):
        try:
            ws = await websockets.connect(
                f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], max_size=None
            )
            break
        except OSError:
            await asyncio.sleep(0.01)
    else:
        raise AssertionError("no live server")
    assert ws.subprotocol == "foxglove.sdk.v1"
    channels: dict[str, int] = {}
    while not channels or (topics is not None and not topics <= set(channels)):
        msg = await asyncio.wait_for(ws.recv(), 5)
        if isinstance(msg, str):
            j = json.loads(msg)
            if j.get("op") == "advertise":
                channels.update({c["topic"]: c["id"] for c in j["channels"]})
    wanted = [(t, c) for t, c in channels.items() if topics is None or t in topics]
    subs = [{"id": i, "channelId": c} for i, (_, c) in enumerate(wanted)]
    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
    return ws, {i: t for i, (t, _) in enumerate(wanted)}


async def receive(port: int) -> list[tuple[int, dict[str, float]]]:
    ws, subs = await subscribe(port, {"/measurement"})
    got: list[tuple[int, dict[str, float]]] = []
    try:
        while True:
            msg = await asyncio.wait_for(ws.recv(), 3)
            if isinstance(msg, bytes) and msg[0] == 1:
                sub, log_time = struct.unpack_from("<IQ", msg, 1)
                assert subs[sub] == "/measurement"
                got.append((log_time, json.loads(msg[13:])))
    except (asyncio.TimeoutError, websockets.ConnectionClosed):
        pass
    return got


def missed_and_p99(stdout: str) -> tuple[int, float]:
    missed = int(re.search(r"(\d+) deadlines missed", stdout).group(1))
    p99 = re.search(r"wake-up lateness: .*p99 ([\d.]+)(µs|ms)", stdout)
    us = float(p99.group(1)) * (1000.0 if p99.group(2) == "ms" else 1.0)
    return missed, us


def test_subscriber_receives_the_measurements() -> None:
    port = free_port()
    proc = start_run(port)
    got = asyncio.run(receive(port))
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert got, out
    times = [t for t, _ in got]
    assert times == sorted(times)
    span_ms = (times[-1] - times[0]) / 1e6
    expected = round(span_ms) + 1
    ratio = len(got) / expected
    print(f"live: {len(got)} of {expected} /measurement messages over {span_ms:.0f} ms ({100 * ratio:.1f} %)")
    assert span_ms >= 1500, span_ms
    assert ratio >= 0.95
    assert set(got[0][1]) == {"theta_mot", "m_tb"}
    assert "0 dropped (ring full)" in out, out


def test_a_stalled_client_does_not_disturb_the_loop() -> None:
    base = start_run(None)
    base_out, err = base.communicate(timeout=60)
    assert base.returncode == 0, err
    port = free_port()
    proc = start_run(port)

    async def stall() -> None:
        ws, _ = await subscribe(port, None)
        await asyncio.sleep(2.5)  # reads nothing while the run goes on
        await ws.close()

    asyncio.run(stall())
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    (m0, p0), (m1, p1) = missed_and_p99(base_out), missed_and_p99(out)
    print(f"no client: {m0} deadlines missed, lateness p99 {p0} us; stalled client: {m1} missed, p99 {p1} us")
    # The loop never waits for the server: a stalled client costs no
    # deadline (slack for a loaded shared machine: what the run alone
    # missed, plus 2).
    assert m1 <= m0 + 2, (base_out, out)
    assert "0 dropped (ring full)" in out, out
