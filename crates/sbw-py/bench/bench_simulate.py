"""Time ``sbw.simulate`` of the linear closed loop against scipy and python-control.

The system is the one ``tests/test_simulate.py`` verifies: the start preset,
arm impedance, 60 s at T_s = 1 ms (60 000 periods), ``oversampling=1``,
ideal sensors, no limits, no delay, for each haptic controller. Timed:

* ``sbw.simulate`` — the whole run: the driver's excitation (band-limited
  noise, cheap to generate; the 40-tone multisine is also shown, its
  per-tone ``sin``/``cos`` dominate), sensors, controller, plant, 17 logged
  signals;
* ``scipy.signal.dlsim`` of the hand-assembled closed loop (matrices built
  beforehand, not timed) with the same input sequence;
* ``control.forced_response`` of the ``control.interconnect`` closed loop
  (built beforehand).

Each is the median of ``--repeat`` runs (default 7) after one warm-up; the
ratios are reference time / sbw time. Not a test: run it by hand,

    python crates/sbw-py/bench/bench_simulate.py
"""

from __future__ import annotations

import argparse
import pathlib
import platform
import statistics
import sys
import time
from typing import Any, Callable

import control as ct
import numpy as np
import scipy
from scipy import signal

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))

import linear_loop as ll  # noqa: E402

import sbw  # noqa: E402


def median_time(fn: Callable[[], Any], repeat: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def rel_err(got: np.ndarray, want: np.ndarray) -> float:
    return float(np.linalg.norm(got - want) / np.linalg.norm(want))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()

    p = sbw.preset("start")
    n = round(args.duration / p["ts"])
    print(
        f"sbw {sbw.__version__}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"python-control {ct.__version__}, Python {platform.python_version()} "
        f"on {platform.machine()}"
    )
    print(f"{args.duration:g} s at T_s = {p['ts'] * 1e3:g} ms ({n} periods), median of {args.repeat}\n")
    header = (
        f"{'controller':<10} {'sbw noise':>10} {'multisine':>10} {'dlsim':>9} {'forced_r':>9}"
        f" {'dlsim/sbw':>10} {'fr/sbw':>8}  max rel err dlsim / forced_response"
    )
    print(header)
    print("-" * len(header))
    for controller in ["open", "torque", "position"]:

        def run(excitation: str, c: str = controller) -> dict[str, np.ndarray]:
            return sbw.simulate(p, c, "impedance", excitation, args.duration, seed=1, **ll.LINEAR)

        r = run("noise")
        w = np.column_stack([r["excitation.value"], r["excitation.rate"]])
        dl = ll.dlsim_closed_loop(p, controller)
        cl = ll.control_closed_loop(p, controller)
        t_sbw = median_time(lambda: run("noise"), args.repeat)
        t_multi = median_time(lambda: run("multisine"), args.repeat)
        t_dlsim = median_time(lambda: signal.dlsim(dl, w), args.repeat)
        t_fr = median_time(lambda: ct.forced_response(cl, r["t"], w.T), args.repeat)
        # Agreement on the plant outputs and the command (the tests' 1e-9).
        y_dl = signal.dlsim(dl, w)[1]
        y_fr = np.asarray(ct.forced_response(cl, r["t"], w.T).outputs)
        keys = ll.OUTPUTS[:7]
        e_dl = max(rel_err(r[k], y_dl[:, i]) for i, k in enumerate(keys))
        e_fr = max(rel_err(r[k], y_fr[i]) for i, k in enumerate(keys))
        print(
            f"{controller:<10} {t_sbw * 1e3:8.2f}ms {t_multi * 1e3:8.2f}ms {t_dlsim * 1e3:7.1f}ms"
            f" {t_fr * 1e3:7.1f}ms {t_dlsim / t_sbw:9.1f}x {t_fr / t_sbw:7.1f}x  {e_dl:.1e} / {e_fr:.1e}"
        )


if __name__ == "__main__":
    main()
