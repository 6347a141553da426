"""One scenario, two front ends: `sbw simulate … --out run.csv` and the
Python binding `sbw.simulate` with the same settings give bit-identical
traces, for every controller × excitation, on the defaults and with the
options that change the loop (delay, quantisation, sensor noise,
oversampling, the reference-law gains).

Needs the `sbw` binary (`SBW_BIN`, as `scripts/test.sh` sets it; skipped if
it is not built) and the `sbw` Python package (installed from
`crates/sbw-py` by `scripts/test.sh` before this suite; skipped if absent).
The CSV log writes every value in Rust's shortest round-trip form, so
`float()` reads back the exact double."""

from __future__ import annotations

import csv
import os
import subprocess
from pathlib import Path
from typing import Any, Dict, List, Tuple

import numpy as np
import pytest

sbw = pytest.importorskip("sbw")

SBW = os.environ.get("SBW_BIN", str(Path(__file__).resolve().parents[2] / "target" / "release" / "sbw"))

CONTROLLERS = ["open", "torque", "position", "none", "reference", "motor"]
EXCITATIONS = ["step", "sine", "chirp", "multisine", "noise"]
DURATION = 0.8  # the step comes at 0.5 s

# (CLI options, the same as Python keyword options)
OPTIONS: Dict[str, Tuple[List[str], Dict[str, Any]]] = {
    "defaults": ([], {}),
    "options": (
        ["--seed", "7", "--delay", "1", "--quantise", "--torque-noise", "0.01", "--oversampling", "4"],
        {"seed": 7, "delay_samples": 1, "quantum": 0.03, "torque_noise": 0.01, "oversampling": 4},
    ),
}


def cli_trace(out: Path, controller: str, excitation: str, cli_options: List[str]) -> Dict[str, np.ndarray]:
    if not Path(SBW).exists():
        pytest.skip(f"sbw binary not built at {SBW}")
    config = "hands-off" if controller == "motor" else "impedance"
    cmd = [SBW, "simulate", "--controller", controller, "--config", config, "--excitation", excitation,
           "--duration", str(DURATION), *cli_options, "--out", str(out)]
    if controller == "reference":
        cmd += ["--c-ref", "20", "--k-ref", "0.25"]
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr
    with out.open() as f:
        rows = list(csv.reader(line for line in f if not line.startswith("#")))
    header, values = rows[0], np.array([[float(x) for x in r] for r in rows[1:]], dtype=np.float64)
    return {name: values[:, i] for i, name in enumerate(header)}


@pytest.mark.parametrize("options", sorted(OPTIONS))
@pytest.mark.parametrize("excitation", EXCITATIONS)
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_cli_and_python_run_the_same_scenario(tmp_path: Path, controller: str, excitation: str, options: str) -> None:
    cli_options, py_options = OPTIONS[options]
    cli = cli_trace(tmp_path / "run.csv", controller, excitation, cli_options)
    kwargs = dict(py_options)
    if controller == "reference":
        kwargs.update(c_ref=20.0, k_ref=0.25)
    seed = kwargs.pop("seed", 0)
    config = "hands_off" if controller == "motor" else "impedance"
    py = sbw.simulate(sbw.preset("chugh2018"), controller, config, excitation, DURATION, seed, **kwargs)
    assert set(cli) == set(py)
    assert len(py["t"]) == round(DURATION / 1e-3)
    for name, column in py.items():
        # Bit for bit: the same doubles, signed zeros included.
        np.testing.assert_array_equal(cli[name].view(np.uint64), column.view(np.uint64), err_msg=name)
    # Not vacuous: the excitation moved the wheel.
    assert np.any(py["plant.theta_s"] != 0.0)
