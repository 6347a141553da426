"""Monte-Carlo / quasi-Monte-Carlo parameter sweeps of the linear analysis
(and optionally the closed-loop simulation) over a population of drivers,
motors and torsion bars (issue 19).

>>> import sbw.sweep as sw
>>> spec = {"base": "rig", "sampler": "sobol", "seed": 1,
...         "params": {"c_tb": {"dist": "uniform", "low": 500, "high": 1500}}}
>>> df = sw.run(spec, 64)                      # local threads
>>> df = sw.run(spec, 64, scheduler="tcp://host:8786")   # a Dask cluster
>>> s = sw.summarize(df, spec)

The spec format is documented in :mod:`sbw.sweep._spec`, the columns in
:mod:`sbw.sweep._eval`. Sample ``i`` is row ``i`` of the sampler's design
(Sobol / Latin hypercube drawn once on the caller, plain MC from
``SeedSequence(seed, spawn_key=(i,))``); its simulation seed is derived
from the sweep seed and ``i`` the same way. A chunk is a pure function of
its rows, so the table is identical for any worker count, chunk size or
executor. The bindings release the GIL around the Rust analysis, so the
local executor is a thread pool.

``python -m sbw.sweep SPEC.toml --samples N --out DIR`` writes
``sweep.parquet``, the figures and ``summary.md``.
"""

from __future__ import annotations

import math
import os
import time
import uuid
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ._eval import chunk_bounds, eval_chunk, evaluate, hf_rms, metric_columns
from ._spec import (
    CONTROLLER_LOOPS,
    DOMAINS,
    RANGES,
    ParamDist,
    Spec,
    SpecError,
    load_spec,
    parse_spec,
    point_params,
    sample_seed,
    sample_values,
    unit_points,
)
from ._summary import summarize, write_report

__all__ = [
    "CONTROLLER_LOOPS",
    "DOMAINS",
    "RANGES",
    "ParamDist",
    "Spec",
    "SpecError",
    "evaluate",
    "hf_rms",
    "load_spec",
    "metric_columns",
    "parse_spec",
    "point_params",
    "run",
    "sample_seed",
    "sample_values",
    "summarize",
    "unit_points",
    "write_report",
]

#: Below this many samples no progress bar is shown by default.
PROGRESS_MIN_SAMPLES = 2000


def _as_spec(spec: Spec | Mapping[str, Any] | str | Path) -> Spec:
    if isinstance(spec, (str, Path)):
        return load_spec(spec)
    return parse_spec(spec)


#: Smallest automatic chunk on Dask. Measured (bench_sweep.py dask, loopback
#: TCP, loaded 2-core machine): ~6 ms of scheduler overhead per task in bulk,
#: 21 ms for a serial round trip; one evaluation costs 18-65 ms of CPU, so 16
#: samples (>= 0.3 s) keep the overhead under 2 % (measured 0.3 % at 16).
DASK_MIN_CHUNK = 16


def _auto_chunk(n: int, workers: int, dask: bool = False) -> int:
    # About 8 chunks per worker (load balance); at most 256 samples a chunk
    # on Dask, 16 on threads (no per-task cost worth saving there, and the
    # progress bar moves once a chunk).
    c = max(1, math.ceil(n / (8 * max(1, workers))))
    return max(min(c, 256), min(n, DASK_MIN_CHUNK)) if dask else min(c, 16)


def run(
    spec: Spec | Mapping[str, Any] | str | Path,
    samples: int | None = None,
    *,
    seed: int | None = None,
    workers: int | None = None,
    chunk_size: int | None = None,
    client: Any = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    on_chunk: Callable[[int, int], None] | None = None,
) -> Any:
    """Run a sweep; returns a pandas DataFrame, one row per sample, sorted by ``index``.

    Parameters
    ----------
    spec
        A spec dict, a checked :class:`Spec` or the path of a TOML spec.
    samples
        Number of samples (``>= 1``); default the spec's ``samples``.
    seed
        Overrides the spec's seed.
    workers
        Threads of the local executor (default ``os.cpu_count()``).
    chunk_size
        Samples per task (default: about 8 tasks per worker; at most 16 on
        threads; on Dask 16-256, at least :data:`DASK_MIN_CHUNK`).
    client, scheduler
        A ``dask.distributed.Client``, or a scheduler address
        (``"tcp://host:8786"``): run the chunks on that cluster. A chunk lost
        with a worker is recomputed by the scheduler; the result is checked to
        hold every index exactly once.
    progress
        Show a tqdm progress bar (default: for ``>= 2000`` samples).
    on_chunk
        Called as ``on_chunk(done, total)`` (chunks) after each chunk.

    Raises
    ------
    SpecError
        A bad spec or sample count, naming the field.
    """
    import pandas as pd  # type: ignore[import-untyped,unused-ignore]

    sp = _as_spec(spec)
    if seed is not None:
        sp = sp.with_seed(seed)
    n = samples if samples is not None else sp.samples
    if n is None:
        raise SpecError("samples: not given (pass samples= or set samples in the spec)")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise SpecError(f"samples: must be an integer >= 1, got {n!r}")
    n = int(n)
    if chunk_size is not None and (isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1):
        raise SpecError(f"chunk_size: must be an integer >= 1, got {chunk_size!r}")
    values = sample_values(sp, n)
    dask = client is not None or scheduler is not None
    own_client = None
    if dask:
        if client is None:
            from distributed import Client

            own_client = client = Client(scheduler)
        nw = max(1, sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values()))
    else:
        nw = workers if workers is not None else (os.cpu_count() or 1)
        if isinstance(nw, bool) or not isinstance(nw, int) or nw < 1:
            raise SpecError(f"workers: must be an integer >= 1, got {nw!r}")
    cs = chunk_size if chunk_size is not None else _auto_chunk(n, nw, dask)
    bounds = chunk_bounds(n, cs)
    show = progress if progress is not None else n >= PROGRESS_MIN_SAMPLES
    bar = None
    if show:
        from tqdm.auto import tqdm  # type: ignore[import-untyped,unused-ignore]

        bar = tqdm(total=n, unit="sample", desc="sbw.sweep", smoothing=0.05)
    parts: dict[int, dict[str, Any]] = {}

    def collect(start: int, res: dict[str, Any]) -> None:
        if start in parts:
            raise RuntimeError(f"sweep: chunk at index {start} returned twice")
        parts[start] = res
        if bar is not None:
            bar.update(len(res["error"]))
        if on_chunk is not None:
            on_chunk(len(parts), len(bounds))

    t0 = time.perf_counter()
    try:
        if dask:
            from distributed import as_completed

            token = uuid.uuid4().hex[:12]
            # The spec (~2 kB) travels with every task rather than scattered
            # once: a scattered copy can be lost with the workers holding it.
            futs = [
                client.submit(eval_chunk, sp, a, values[a:b], key=f"sbw-sweep-{token}-{a}", pure=False)
                for a, b in bounds
            ]
            for fut in as_completed(futs):
                start, res = fut.result()
                collect(start, res)
                fut.release()
        else:
            with ThreadPoolExecutor(max_workers=nw) as ex:
                pending = {ex.submit(eval_chunk, sp, a, values[a:b]) for a, b in bounds}
                while pending:
                    done, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for f in done:
                        collect(*f.result())
    finally:
        if bar is not None:
            bar.close()
        if own_client is not None:
            own_client.close()
    elapsed = time.perf_counter() - t0
    # Every index exactly once.
    got = sorted(parts)
    expect = [a for a, _ in bounds]
    if got != expect:
        raise RuntimeError(f"sweep: chunks missing or extra: got {len(got)} of {len(expect)}")
    cols: dict[str, Any] = {"index": np.arange(n, dtype=np.int64)}
    for k, name in enumerate(RANGES):
        cols[name] = values[:, k]
    for name, _ in metric_columns(sp):
        cols[name] = np.concatenate([parts[a][name] for a, _ in bounds])
    cols["error"] = [e for a, _ in bounds for e in parts[a]["error"]]
    df = pd.DataFrame(cols)
    if len(df) != n or not np.array_equal(df["index"].to_numpy(), np.arange(n)):
        raise RuntimeError("sweep: the assembled table does not hold every index exactly once")
    df.attrs["sbw_sweep"] = {
        "spec": spec_to_dict(sp),
        "samples": n,
        "chunk_size": cs,
        "chunks": len(bounds),
        "workers": nw,
        "executor": "dask" if dask else "threads",
        "elapsed_s": elapsed,
    }
    return df


def spec_to_dict(sp: Spec) -> dict[str, Any]:
    """A JSON/TOML-able dict of a checked spec (the base as a preset name or dict)."""
    m = sp.metrics
    d: dict[str, Any] = {
        "base": sp.base_name if sp.base_name != "custom" else sp.base,
        "sampler": sp.sampler,
        "seed": sp.seed,
        "params": {p.name: p.to_dict() for p in sp.params if not p.fixed},
        "metrics": {
            "domains": list(m.domains),
            "controllers": list(m.controllers),
            "bandwidth": m.bandwidth,
            "contact": m.contact,
            "c_arm_grid": list(m.c_arm_grid),
        },
    }
    if sp.samples is not None:
        d["samples"] = sp.samples
    if sp.simulate is not None:
        s = sp.simulate
        d["simulate"] = {
            "controllers": list(s.controllers),
            "config": s.config,
            "excitation": s.excitation,
            "duration": s.duration,
            "delay_samples": s.delay_samples,
            "sensors": s.sensors,
            "oversampling": s.oversampling,
            "hf_hz": s.hf_hz,
        }
        if s.quantum is not None:
            d["simulate"]["quantum"] = s.quantum
    return d


def write_parquet(df: Any, path: str | Path) -> None:
    """Write the table (the spec and run info go into the Parquet metadata as JSON)."""
    import json

    import pyarrow as pa  # type: ignore[import-untyped,unused-ignore]
    import pyarrow.parquet as pq  # type: ignore[import-untyped,unused-ignore]

    t = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(t.schema.metadata or {})
    meta[b"sbw_sweep"] = json.dumps(df.attrs.get("sbw_sweep", {}), default=str).encode()
    pq.write_table(t.replace_schema_metadata(meta), str(path))
