"""``python -m sbw.sweep SPEC.toml --samples N --out DIR``."""

from __future__ import annotations

import argparse
import sys

from . import load_spec, run, write_report
from ._spec import RANGES, SpecError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sbw.sweep", description=__doc__)
    ap.add_argument("spec", help="TOML uncertainty spec (see sbw.sweep._spec)")
    ap.add_argument("--samples", type=int, default=None, help="number of samples (default: the spec's)")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--seed", type=int, default=None, help="override the spec's seed")
    ap.add_argument("--workers", type=int, default=None, help="local threads (default: CPU count)")
    ap.add_argument("--chunk-size", type=int, default=None)
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address, e.g. tcp://host:8786")
    ap.add_argument("--map", default=None, help="two parameters of the stability map, e.g. j_arm,c_arm")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    try:
        spec = load_spec(a.spec)
        xy = None
        if a.map is not None:
            parts = a.map.split(",")
            if len(parts) != 2 or any(p not in RANGES for p in parts):
                raise SpecError(f"--map: two of {', '.join(RANGES)} separated by a comma, got {a.map!r}")
            xy = (parts[0], parts[1])
        df = run(
            spec,
            a.samples,
            seed=a.seed,
            workers=a.workers,
            chunk_size=a.chunk_size,
            scheduler=a.scheduler,
            progress=False if a.no_progress else True,
        )
    except SpecError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    paths = write_report(df, spec if a.seed is None else spec.with_seed(a.seed), a.out, xy)
    for k, p in paths.items():
        print(f"{k}: {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
