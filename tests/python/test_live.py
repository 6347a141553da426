"""`sbw run --live` and `sbw simulate --realtime --live` against a client
nobody here wrote (`websockets`, subprotocol `foxglove.sdk.v1`): a
subscriber during a 2 s run at 1 kHz receives >= 95 % of the /measurement
messages over the span it was subscribed (the criterion, fixed before
measuring), the /supervisor and /latency channels carry plausible values,
a client that subscribes to everything and then reads nothing does not
make the loop miss deadlines (slack: what the run alone missed, plus 2),
and the subprotocol negotiation is that of the Foxglove SDK: a client
offering `foxglove.websocket.v1` and `foxglove.sdk.v1` (as Lichtblick and
the Foxglove app do) connects, one offering only `foxglove.websocket.v1`
is refused with HTTP 400."""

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


def start_run(port: int | None, duration: float = 2.0, kind: str = "run") -> subprocess.Popen[str]:
    """`kind` "run": `sbw run --bus virtual --realtime`; "simulate": `sbw
    simulate --realtime` (the closed loop without the bus)."""
    if not Path(SBW).exists():
        pytest.skip(f"sbw binary not built at {SBW}")
    if kind == "run":
        cmd = [SBW, "run", "--bus", "virtual", "--realtime", "--duration", str(duration)]
    else:
        cmd = [SBW, "simulate", "--realtime", "--duration", str(duration)]
    if port is not None:
        cmd += ["--live", f"127.0.0.1:{port}"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


async def connect(port: int, subprotocols: list[str]) -> object:
    for _ in range(500):
        try:
            return await websockets.connect(
                f"ws://127.0.0.1:{port}", subprotocols=subprotocols, max_size=None
            )
        except OSError:
            await asyncio.sleep(0.01)
    raise AssertionError("no live server")


async def subscribe(
    port: int, topics: set[str] | None, subprotocols: list[str] | None = None
) -> tuple[object, dict[int, str]]:
    ws = await connect(port, subprotocols or ["foxglove.sdk.v1"])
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


async def receive_all(
    port: int, topics: set[str], subprotocols: list[str] | None = None
) -> dict[str, list[tuple[int, dict[str, float]]]]:
    """Every message of `topics` until the server goes quiet or closes."""
    ws, subs = await subscribe(port, topics, subprotocols)
    got: dict[str, list[tuple[int, dict[str, float]]]] = {t: [] for t in topics}
    try:
        while True:
            msg = await asyncio.wait_for(ws.recv(), 3)
            if isinstance(msg, bytes) and msg[0] == 1:
                sub, log_time = struct.unpack_from("<IQ", msg, 1)
                got[subs[sub]].append((log_time, json.loads(msg[13:])))
    except (asyncio.TimeoutError, websockets.ConnectionClosed):
        pass
    return got


async def receive(port: int) -> list[tuple[int, dict[str, float]]]:
    return (await receive_all(port, {"/measurement"}))["/measurement"]


def delivery(got: list[tuple[int, dict[str, float]]]) -> tuple[float, float, int]:
    """(ratio, span ms, expected): messages received over those a 1 kHz
    topic has in the span from the first to the last received."""
    times = [t for t, _ in got]
    assert times == sorted(times)
    span_ms = (times[-1] - times[0]) / 1e6
    expected = round(span_ms) + 1
    return len(got) / expected, span_ms, expected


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


def test_simulated_run_serves_the_measurements_without_hardware() -> None:
    """`sbw simulate --realtime --live`: >= 95 % of /measurement over the
    span subscribed, and /latency (no /supervisor: no CAN supervisor in
    the simulator) with a lateness >= 0 and no skipped deadline to speak of."""
    port = free_port()
    proc = start_run(port, kind="simulate")
    got = asyncio.run(receive_all(port, {"/measurement", "/latency"}))
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    meas, lat = got["/measurement"], got["/latency"]
    assert meas and lat, out
    ratio, span_ms, expected = delivery(meas)
    print(f"simulate --live: {len(meas)} of {expected} /measurement messages over {span_ms:.0f} ms ({100 * ratio:.1f} %)")
    print(out)
    assert span_ms >= 1500, span_ms
    assert ratio >= 0.95
    assert set(meas[0][1]) == {"theta_mot", "m_tb"}
    assert set(lat[0][1]) == {"wake_late_us", "compute_us", "skipped", "drive_ms"}
    assert all(v["wake_late_us"] >= 0 and v["compute_us"] >= 0 for _, v in lat)
    assert all(v["drive_ms"] is None for _, v in lat)
    assert "0 dropped (ring full)" in out, out
    assert "deadlines missed" in out


def test_supervisor_and_latency_channels_are_plausible() -> None:
    """`sbw run --bus virtual --realtime --live`: both channels advertised,
    no fault and all counters below their limits on a healthy run, the
    lateness >= 0 and the drive's measured latency 0 < d <= 10 ms once
    there is one. Offered as Lichtblick and the Foxglove app offer the
    subprotocols."""
    port = free_port()
    proc = start_run(port)
    got = asyncio.run(
        receive_all(port, {"/supervisor", "/latency"}, ["foxglove.websocket.v1", "foxglove.sdk.v1"])
    )
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    sup, lat = got["/supervisor"], got["/latency"]
    assert len(sup) > 1000 and len(lat) > 1000, (len(sup), len(lat))
    assert set(sup[0][1]) == {"fault", "state", "safe", "missed_feedback", "stale_sensor", "e2e_errors"}
    assert all(v["fault"] == 0 and v["state"] == 0 and v["safe"] == 0 for _, v in sup)
    assert all(v["missed_feedback"] < 3 and v["stale_sensor"] < 3 and v["e2e_errors"] == 0 for _, v in sup)
    assert all(v["wake_late_us"] >= 0 and v["compute_us"] >= 0 for _, v in lat)
    drive = [v["drive_ms"] for _, v in lat if v["drive_ms"] is not None]
    assert len(drive) > len(lat) // 2
    assert all(0 < d <= 10 for d in drive), sorted(set(drive))


def test_a_stalled_client_does_not_disturb_the_simulated_loop() -> None:
    """A client that subscribes to everything and reads nothing for 1 s
    (then reads the rest): the simulated loop's missed deadlines stay
    within the slack of the run test (what the run alone missed, plus 2),
    no ring drop; what the SDK's per-client queue dropped shows as a gap in
    the stalled client's /measurement (reported, not judged: the SDK keeps
    the newest 1024 messages per client)."""
    base = start_run(None, kind="simulate")
    base_out, err = base.communicate(timeout=60)
    assert base.returncode == 0, err
    port = free_port()
    proc = start_run(port, kind="simulate")

    async def stall() -> list[tuple[int, dict[str, float]]]:
        ws, subs = await subscribe(port, None)
        await asyncio.sleep(1.0)  # reads nothing while the run goes on
        got: list[tuple[int, dict[str, float]]] = []
        try:
            while True:
                msg = await asyncio.wait_for(ws.recv(), 3)
                if isinstance(msg, bytes) and msg[0] == 1:
                    sub, log_time = struct.unpack_from("<IQ", msg, 1)
                    if subs[sub] == "/measurement":
                        got.append((log_time, json.loads(msg[13:])))
        except (asyncio.TimeoutError, websockets.ConnectionClosed):
            pass
        return got

    got = asyncio.run(stall())
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    (m0, p0), (m1, p1) = missed_and_p99(base_out), missed_and_p99(out)
    ratio, span_ms, expected = delivery(got) if got else (0.0, 0.0, 0)
    print(
        f"simulate, no client: {m0} deadlines missed, lateness p99 {p0} us; stalled client: {m1} missed, "
        f"p99 {p1} us; the stalled client got {len(got)} of {expected} /measurement ({100 * ratio:.1f} %)"
    )
    assert m1 <= m0 + 2, (base_out, out)
    assert "0 dropped (ring full)" in out, out


def test_lichtblick_subprotocol_offer_connects() -> None:
    """Offering `foxglove.websocket.v1` first and `foxglove.sdk.v1` second:
    the SDK picks `foxglove.sdk.v1` and serves the channels."""
    port = free_port()
    proc = start_run(port, duration=1.0, kind="simulate")

    async def offer() -> list[str]:
        ws, subs = await subscribe(port, {"/measurement"}, ["foxglove.websocket.v1", "foxglove.sdk.v1"])
        await ws.close()
        return list(subs.values())

    topics = asyncio.run(offer())
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert topics == ["/measurement"]


def test_only_the_legacy_subprotocol_is_refused_with_400() -> None:
    """Offering only `foxglove.websocket.v1`: the SDK's handshake answers
    HTTP 400 (it speaks `foxglove.sdk.v1` only)."""
    port = free_port()
    proc = start_run(port, duration=1.0, kind="simulate")

    async def offer() -> int:
        for _ in range(500):
            try:
                ws = await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.websocket.v1"])
            except OSError:
                await asyncio.sleep(0.01)
                continue
            except websockets.exceptions.InvalidStatus as e:
                return int(e.response.status_code)
            await ws.close()
            raise AssertionError(f"connected with {ws.subprotocol}")
        raise AssertionError("no live server")

    status = asyncio.run(offer())
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert status == 400
