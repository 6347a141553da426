#!/usr/bin/env python3
"""Golden reference data for the system-identification tests (tests/sysid.rs).

Run from the repository root:

    python tests/data/gen_sysid.py

and commit the files it writes to tests/data/golden_sysid/. The output is
deterministic (fixed numpy seed, no clock or host data).

Independence: nothing here imports or reads sbw. The spectra come from
``scipy.signal.csd`` / ``welch`` / ``coherence`` with the arguments of each
case, the Student-t quantiles from ``scipy.stats.t.ppf``.

Signals: seeded Gaussian noise ``x`` with an offset and a ramp (so that the
detrending choice matters), and ``y`` = a first-order IIR filter of ``x``
plus independent noise, an offset and a different ramp (so that the
cross-spectrum has phase and the coherence lies between 0 and 1).

Floats are written with ``repr`` (shortest round-trip representation, i.e.
exact binary64), so the Rust side reads back bit-identical inputs.
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import scipy
import scipy.signal as sig
import scipy.stats as st

SEED = 20180602
OUT = pathlib.Path(__file__).resolve().parent / "golden_sysid"

# Each case: signal length n and the scipy arguments. detrend None stands
# for detrend=False. Odd and even lengths, segment lengths and FFT lengths;
# default and explicit overlaps (including none); all detrend and scaling
# options; zero padding (nfft > nperseg); a single segment; both windows.
CASES = [
    dict(name="even_default", n=2048, fs=1000.0, nperseg=256, noverlap=None, nfft=None,
         window="hann", detrend="constant", scaling="density"),
    dict(name="odd_linear_overlap100", n=3001, fs=200.0, nperseg=500, noverlap=100, nfft=None,
         window="hann", detrend="linear", scaling="density"),
    dict(name="odd_segment_no_detrend_spectrum", n=2047, fs=1.0, nperseg=255, noverlap=None,
         nfft=None, window="hann", detrend=None, scaling="spectrum"),
    dict(name="zero_padded", n=1250, fs=1000.0, nperseg=300, noverlap=200, nfft=512,
         window="hann", detrend="constant", scaling="density"),
    dict(name="odd_nfft_no_overlap_linear_spectrum", n=1999, fs=50.0, nperseg=128, noverlap=0,
         nfft=129, window="hann", detrend="linear", scaling="spectrum"),
    dict(name="boxcar", n=600, fs=10.0, nperseg=100, noverlap=50, nfft=None,
         window="boxcar", detrend="constant", scaling="density"),
    dict(name="single_segment", n=1000, fs=1000.0, nperseg=1000, noverlap=None, nfft=None,
         window="hann", detrend="linear", scaling="density"),
    dict(name="trailing_samples_unused", n=1234, fs=1000.0, nperseg=400, noverlap=150, nfft=None,
         window="hann", detrend="constant", scaling="density"),
]

T_DOFS = [1.0, 1.5, 2.0, 3.0, 5.0, 7.3, 10.0, 20.0, 50.5, 100.0, 1000.0, 1e5]


def signals(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n) / n
    x = rng.standard_normal(n) + 0.7 + 1.3 * t
    y = sig.lfilter([0.2, 0.3], [1.0, -0.5], x) + 0.5 * rng.standard_normal(n) - 0.4 + 2.1 * t
    return x, y


def floats(a) -> list[float]:
    return [float(v) for v in np.asarray(a, dtype=float).ravel()]


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(SEED)
    cases = []
    for c in CASES:
        x, y = signals(rng, c["n"])
        kw = dict(
            fs=c["fs"],
            window=c["window"],
            nperseg=c["nperseg"],
            noverlap=c["noverlap"],
            nfft=c["nfft"],
            detrend=c["detrend"] if c["detrend"] is not None else False,
        )
        f, pxy = sig.csd(x, y, scaling=c["scaling"], **kw)
        _, pxx = sig.welch(x, scaling=c["scaling"], **kw)
        _, pyy = sig.welch(y, scaling=c["scaling"], **kw)
        _, cxy = sig.coherence(x, y, **kw)
        cases.append(
            dict(
                name=c["name"],
                fs=c["fs"],
                nperseg=c["nperseg"],
                noverlap=c["noverlap"],
                nfft=c["nfft"],
                window=c["window"],
                detrend=c["detrend"] if c["detrend"] is not None else "none",
                scaling=c["scaling"],
                x=floats(x),
                y=floats(y),
                f=floats(f),
                pxx=floats(pxx),
                pyy=floats(pyy),
                pxy_re=floats(pxy.real),
                pxy_im=floats(pxy.imag),
                cxy=floats(cxy),
            )
        )
    meta = dict(
        generator="tests/data/gen_sysid.py",
        numpy=np.__version__,
        scipy=scipy.__version__,
        seed=SEED,
        convention="pxy = scipy.signal.csd(x, y) = mean(conj(X) * Y)",
    )
    (OUT / "welch.json").write_text(json.dumps(dict(meta=meta, cases=cases)) + "\n")

    tq = [dict(p=0.975, nu=nu, t=float(st.t.ppf(0.975, nu))) for nu in T_DOFS]
    tq += [dict(p=p, nu=8.0, t=float(st.t.ppf(p, 8.0))) for p in (0.5, 0.8, 0.9, 0.99, 0.999)]
    (OUT / "t_quantile.json").write_text(json.dumps(dict(meta=meta, quantiles=tq), indent=1) + "\n")
    for p in sorted(OUT.glob("*.json")):
        print(f"{p.relative_to(OUT.parent.parent.parent)}: {p.stat().st_size} bytes")


if __name__ == "__main__":
    main()
