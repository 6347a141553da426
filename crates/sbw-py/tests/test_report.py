"""``python -m sbw.report`` on the defaults: every figure is a real PNG.

The run is the command a user types (a subprocess of this interpreter), on
the default parameter set; a second run takes ``--params`` with a JSON file
and skips the identification simulations.
"""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

import pytest

import sbw

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MIN_PNG_BYTES = 10_000  # a drawn figure, not an empty canvas (those are ~5 KB)

LOOPS = ["L_O", "L_in_M", "L_o_M", "L_in_theta", "L_o_theta", "L_d_open_loop", "L_d_torque", "L_d_position"]
FIGURES = [
    "fig4b_bandwidth_vs_j_arm.png",
    "fig4c_contact_pm_vs_c_arm.png",
    "fig5_position_gain_grid.png",
    "fig6_tracking.png",
    *[f"bode_{name}.png" for name in LOOPS],
]
IDENTIFICATION = ["fig2_passive.png", "fig2_reference.png", "fig2_motor.png"]


def run_report(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "sbw.report", *args],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def check_png(path: pathlib.Path) -> None:
    assert path.is_file(), path
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, path
    assert len(data) > MIN_PNG_BYTES, (path, len(data))
    # IHDR: a real image size.
    width = int.from_bytes(data[16:20], "big")
    height = int.from_bytes(data[20:24], "big")
    assert width >= 400 and height >= 300, (path, width, height)


def test_report_on_the_defaults_writes_every_figure_and_the_table(tmp_path: pathlib.Path) -> None:
    out = tmp_path / "report"
    r = run_report("--out", str(out))
    assert r.returncode == 0, r.stderr
    for name in FIGURES + IDENTIFICATION:
        check_png(out / name)
    md = (out / "reproduction.md").read_text(encoding="utf-8")
    assert md.startswith("# Reproduction")
    for t in sbw.targets(sbw.preset("chugh2018")):
        assert f"| {t['id']} |" in md
    for name in LOOPS:
        assert f"| {name} | none |" in md and f"| {name} | rigid |" in md
    assert "## Identification" in md and "| passive |" in md and "| motor |" in md
    # Nothing else was written.
    assert sorted(p.name for p in out.iterdir()) == sorted(FIGURES + IDENTIFICATION + ["reproduction.md"])


def test_report_takes_a_params_file(tmp_path: pathlib.Path) -> None:
    p = sbw.preset("start")
    p["j_arm"] = 0.05
    f = tmp_path / "p.json"
    f.write_text(json.dumps(p), encoding="utf-8")
    out = tmp_path / "r"
    r = run_report("--out", str(out), "--params", str(f), "--no-identification")
    assert r.returncode == 0, r.stderr
    for name in FIGURES:
        check_png(out / name)
    assert not (out / "fig2_passive.png").exists()
    md = (out / "reproduction.md").read_text(encoding="utf-8")
    assert '"j_arm": 0.05' in md


def test_report_rejects_bad_params(tmp_path: pathlib.Path) -> None:
    f = tmp_path / "bad.json"
    f.write_text(json.dumps({"j_s": 1.0}), encoding="utf-8")
    r = run_report("--out", str(tmp_path / "x"), "--params", str(f))
    assert r.returncode == 2
    assert "missing key" in r.stderr
