#!/usr/bin/env python3
"""The loop's period histogram with and without a stalled live-view client
(issue 20's "done when"), from the per-period `/latency` records of the log
itself, for `sbw run --bus virtual --realtime --live` and
`sbw simulate --realtime --live`.

Each case runs REPEAT times for DURATION s at 1 kHz, logging to MCAP:

- "no client": the live server is on, nobody connects;
- "subscriber": a `websockets` client (subprotocol `foxglove.sdk.v1`)
  subscribed to /measurement, reading everything (its delivery ratio is
  reported: received over the 1 kHz messages in the span it saw);
- "stalled": a client subscribed to every channel that reads nothing for
  STALL s, then reads the rest.

The histogram is of `wake_late_us` (wake-up minus the period's deadline),
in buckets of the table's header, plus the deadlines skipped (`skipped`)
and the ring drops the run reports. Printed as a Markdown table.

    .venv/bin/python scripts/live_histogram.py [--sbw target/release/sbw]
        [--duration 2] [--repeat 2] [--stall 1]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import re
import socket
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import websockets
from mcap.reader import make_reader

BUCKETS = [0, 25, 50, 100, 200, 500, 1000]  # µs; the last is "≥ 1000"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


async def client(port: int, topics: set[str] | None, stall: float) -> list[int]:
    """Subscribe to `topics` (None: all), sleep `stall` s, then read until
    the server closes; returns the log times of /measurement messages."""
    for _ in range(500):
        try:
            ws = await websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"],
                                          max_size=None)
            break
        except OSError:
            await asyncio.sleep(0.01)
    else:
        raise SystemExit("no live server")
    channels: dict[str, int] = {}
    while not channels or (topics is not None and not topics <= set(channels)):
        msg = await asyncio.wait_for(ws.recv(), 5)
        if isinstance(msg, str):
            j = json.loads(msg)
            if j.get("op") == "advertise":
                channels.update({c["topic"]: c["id"] for c in j["channels"]})
    wanted = [(t, c) for t, c in channels.items() if topics is None or t in topics]
    subs = {i: t for i, (t, _) in enumerate(wanted)}
    await ws.send(json.dumps({"op": "subscribe",
                              "subscriptions": [{"id": i, "channelId": c} for i, (_, c) in enumerate(wanted)]}))
    await asyncio.sleep(stall)
    got: list[int] = []
    try:
        while True:
            msg = await asyncio.wait_for(ws.recv(), 3)
            if isinstance(msg, bytes) and msg[0] == 1:
                sub, log_time = struct.unpack_from("<IQ", msg, 1)
                if subs.get(sub) == "/measurement":
                    got.append(log_time)
    except (asyncio.TimeoutError, websockets.ConnectionClosed):
        pass
    await ws.close()
    return got


def latency(path: Path) -> list[tuple[float, float]]:
    out = []
    with open(path, "rb") as f:
        for _s, ch, msg in make_reader(f).iter_messages(topics=["/latency"]):
            d = json.loads(msg.data)
            out.append((d["wake_late_us"], d["skipped"]))
    return out


def one(sbw: str, kind: str, case: str, duration: float, stall: float) -> dict[str, object]:
    port = free_port()
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "run.mcap"
        if kind == "run":
            cmd = [sbw, "run", "--bus", "virtual", "--realtime"]
        else:
            cmd = [sbw, "simulate", "--realtime", "--controller", "torque"]
        cmd += ["--duration", str(duration), "--live", f"127.0.0.1:{port}", "--out", str(log)]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        got: list[int] = []
        if case == "subscriber":
            got = asyncio.run(client(port, {"/measurement"}, 0.0))
        elif case == "stalled":
            got = asyncio.run(client(port, None, stall))
        out, err = proc.communicate(timeout=120)
        if proc.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)}: {err}")
        rows = latency(log)
    late = [w for w, _ in rows if w == w]
    hist = [0] * len(BUCKETS)
    for w in late:
        k = max(i for i, b in enumerate(BUCKETS) if w >= b) if w >= 0 else 0
        hist[k] += 1
    drops = re.search(r"(\d+) dropped \(ring full\)", out + err)
    delivered = ""
    if got:
        span_ms = (got[-1] - got[0]) / 1e6
        expected = round(span_ms) + 1
        delivered = f"{len(got)}/{expected} ({100 * len(got) / expected:.1f} %)"
    late.sort()
    p = lambda q: late[min(len(late) - 1, int(q * len(late)))] if late else float("nan")  # noqa: E731
    return {"hist": hist, "skipped": int(sum(s for _, s in rows)), "periods": len(rows),
            "p50": p(0.5), "p99": p(0.99), "max": late[-1] if late else float("nan"),
            "drops": drops.group(1) if drops else "?", "delivered": delivered}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sbw", default=str(Path(__file__).resolve().parents[1] / "target" / "release" / "sbw"))
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--stall", type=float, default=1.0)
    a = ap.parse_args()
    head = [f"{b}–{BUCKETS[i + 1]}" if i + 1 < len(BUCKETS) else f"≥ {b}" for i, b in enumerate(BUCKETS)]
    print(f"{a.duration:g} s at 1 kHz per run; wake-up lateness [µs] per period, from the log's /latency; "
          f"stalled = reads nothing for {a.stall:g} s\n")
    print("| command | client | run | periods | " + " | ".join(head)
          + " | p50 / p99 / max [µs] | skipped | ring drops | delivered |")
    print("|" + "---|" * (len(head) + 8))
    for kind in ["run", "simulate"]:
        for case in ["no client", "subscriber", "stalled"]:
            for r in range(a.repeat):
                x = one(a.sbw, kind, case, a.duration, a.stall)
                hist = " | ".join(str(n) for n in x["hist"])  # type: ignore[union-attr]
                print(f"| {kind} | {case} | {r + 1} | {x['periods']} | {hist} | "
                      f"{x['p50']:.0f} / {x['p99']:.0f} / {x['max']:.0f} | {x['skipped']} | {x['drops']} | "
                      f"{x['delivered'] or '—'} |")
                sys.stdout.flush()


if __name__ == "__main__":
    main()
