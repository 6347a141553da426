"""Scale figures of sbw.sweep (issue 19 note; not run in CI).

    python crates/sbw-py/bench/bench_sweep.py rate      [N]      # evals/s/core, 1 -> 2 threads
    python crates/sbw-py/bench/bench_sweep.py sim       [N]      # with a 10 s simulation per controller
    python crates/sbw-py/bench/bench_sweep.py gil       [CALLS]  # 2 threads inside Rust at once?
    python crates/sbw-py/bench/bench_sweep.py dask      [N]      # per-task overhead, scheduler over loopback TCP
    python crates/sbw-py/bench/bench_sweep.py large N [full|d1] OUT   # one large sweep, wall time

Every figure printed is measured here; the machine's load average is
printed with it (the numbers are only comparable at equal load).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from typing import Any

import numpy as np

import sbw.sweep as sw

POP = os.environ.get("SBW_SWEEP_SPEC", os.path.join(os.path.dirname(__file__), "..", "..", "..", "examples", "sweep", "population.toml"))


def spec(kind: str) -> Any:
    import dataclasses

    from sbw.sweep._spec import Metrics, Simulate

    s = sw.load_spec(POP)
    if kind == "full":
        return s
    if kind == "d1":  # torque + position at one sample of delay, bandwidths
        return dataclasses.replace(s, metrics=Metrics(domains=("d1",), controllers=("torque", "position"), bandwidth=True, contact=False))
    if kind == "sim":
        return dataclasses.replace(
            s,
            metrics=Metrics(domains=(), controllers=(), bandwidth=False, contact=False),
            simulate=Simulate(controllers=("torque", "position"), duration=10.0, delay_samples=1),
        )
    raise SystemExit(f"unknown kind {kind}")


def load() -> str:
    return "load average %.2f %.2f %.2f" % os.getloadavg()


CPU: list[float] = []


def timed(sp: Any, n: int, **kw: Any) -> tuple[float, Any]:
    c = time.process_time()
    t = time.perf_counter()
    df = sw.run(sp, n, progress=False, **kw)
    el = time.perf_counter() - t
    CPU.append(time.process_time() - c)
    return el, df


def rate(kind: str, n: int) -> dict[str, Any]:
    sp = spec(kind)
    timed(sp, 4, workers=1)  # warm-up
    t1, d1 = timed(sp, n, workers=1, chunk_size=max(1, n // 16))
    c1 = CPU[-1]
    t2, d2 = timed(sp, n, workers=2, chunk_size=max(1, n // 16))
    c2 = CPU[-1]
    same = d1.drop(columns=[]).equals(d2)
    r = {
        "kind": kind,
        "n": n,
        "t_1thread_s": t1,
        "t_2threads_s": t2,
        "evals_per_s_per_core": n / t1,
        "ms_per_eval": 1e3 * t1 / n,
        "speedup_1_to_2": t1 / t2,
        # CPU seconds of this process per wall second: ~2 with 2 threads
        # means the threads ran in parallel (the GIL released) even when
        # other processes on the machine keep the wall speed-up down.
        "cpu_per_wall_1thread": c1 / t1,
        "cpu_per_wall_2threads": c2 / t2,
        "cpu_ms_per_eval_2threads": 1e3 * c2 / n,
        "tables_identical": bool(same),
        "load": load(),
    }
    print(json.dumps(r), flush=True)
    return r


def gil(calls: int = 200) -> dict[str, Any]:
    """Direct check that the bindings release the GIL, independent of the
    machine's load: two threads call ``sbw.margins`` in a loop and record
    each call's (start, end). With the GIL held through the Rust analysis
    no two calls could overlap in time; the overlapped time is measured."""
    import threading

    import sbw

    p = sbw.preset("rig")
    iv: list[list[tuple[float, float]]] = [[], []]
    bar = threading.Barrier(2)

    def work(k: int) -> None:
        bar.wait()
        for _ in range(calls):
            t0 = time.perf_counter()
            sbw.margins(p, "L_o_theta", "rigid", "discrete", 1)
            iv[k].append((t0, time.perf_counter()))

    th = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    t = time.perf_counter()
    for x in th:
        x.start()
    for x in th:
        x.join()
    wall = time.perf_counter() - t
    # Overlap of the two interval sets (each sorted, disjoint within a thread).
    a, b = iv
    i = j = 0
    ov = 0.0
    while i < len(a) and j < len(b):
        lo, hi = max(a[i][0], b[j][0]), min(a[i][1], b[j][1])
        ov += max(0.0, hi - lo)
        if a[i][1] < b[j][1]:
            i += 1
        else:
            j += 1
    busy = sum(e - s for s, e in a)
    r = {"calls_per_thread": calls, "wall_s": wall, "thread0_in_call_s": busy, "overlap_s": ov, "overlap_fraction_of_wall": ov / wall, "load": load()}
    print(json.dumps(r), flush=True)
    return r


def _noop(x: int) -> int:
    return x


def dask_overhead(n: int) -> dict[str, Any]:
    """A scheduler and one single-threaded worker as separate processes on
    127.0.0.1 (``dask scheduler`` / ``dask worker``), as on a cluster."""
    from distributed import Client

    bindir = os.path.dirname(sys.executable)
    port = 8786 + (os.getpid() % 1000)
    sched = subprocess.Popen([os.path.join(bindir, "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], stderr=subprocess.DEVNULL)
    addr = f"tcp://127.0.0.1:{port}"
    work = subprocess.Popen([os.path.join(bindir, "dask"), "worker", addr, "--nthreads", "1", "--nworkers", "1", "--no-dashboard"], stderr=subprocess.DEVNULL)
    try:
        c = Client(addr, timeout=60)
        c.wait_for_workers(1, timeout=60)
        # Round trip of a no-op task, serial and in bulk.
        c.submit(_noop, -1, pure=False).result()
        t = time.perf_counter()
        for i in range(200):
            c.submit(_noop, i, pure=False).result()
        serial_ms = (time.perf_counter() - t) / 200 * 1e3
        t = time.perf_counter()
        futs = c.map(_noop, range(2000), pure=False)
        c.gather(futs)
        bulk_ms = (time.perf_counter() - t) / 2000 * 1e3
        del futs
        # A sweep: the same chunks locally (1 thread) and through the scheduler.
        sp = spec("d1")
        res = {}
        for cs in (1, 4, 16):
            tl, dl = timed(sp, n, workers=1, chunk_size=cs)
            td, dd = timed(sp, n, client=c, chunk_size=cs)
            tasks = -(-n // cs)
            res[cs] = {
                "tasks": tasks,
                "t_threads_s": tl,
                "t_dask_s": td,
                "overhead_per_task_ms": (td - tl) / tasks * 1e3,
                "overhead_fraction": (td - tl) / tl,
                "identical": bool(dl.equals(dd)),
            }
        r = {"noop_roundtrip_serial_ms": serial_ms, "noop_bulk_ms_per_task": bulk_ms, "sweep_d1": res, "n": n, "load": load()}
        print(json.dumps(r), flush=True)
        c.close()
        return r
    finally:
        work.terminate()
        sched.terminate()
        work.wait(30)
        sched.wait(30)


def large(n: int, kind: str, out: str) -> None:
    sp = spec(kind)
    t = time.perf_counter()
    df = sw.run(sp, n, workers=2, progress=True)
    el = time.perf_counter() - t
    os.makedirs(out, exist_ok=True)
    paths = sw.write_report(df, sp, out)
    r = {"kind": kind, "n": n, "wall_s": el, "evals_per_s": n / el, "invalid": int((df["error"] != "").sum()), "load": load(), "paths": {k: str(v) for k, v in paths.items()}}
    print(json.dumps(r), flush=True)
    with open(os.path.join(out, "bench.json"), "w") as f:
        json.dump(r, f, indent=1)


if __name__ == "__main__":
    mode = sys.argv[1] if len(sys.argv) > 1 else "rate"
    if mode == "rate":
        n = int(sys.argv[2]) if len(sys.argv) > 2 else 64
        rate("full", n)
        rate("d1", 4 * n)
    elif mode == "sim":
        rate("sim", int(sys.argv[2]) if len(sys.argv) > 2 else 32)
    elif mode == "gil":
        gil(int(sys.argv[2]) if len(sys.argv) > 2 else 200)
    elif mode == "dask":
        dask_overhead(int(sys.argv[2]) if len(sys.argv) > 2 else 256)
    elif mode == "large":
        large(int(sys.argv[2]), sys.argv[3] if len(sys.argv) > 3 else "full", sys.argv[4] if len(sys.argv) > 4 else "out/sweep_large")
    else:
        raise SystemExit(__doc__)
    _ = np
