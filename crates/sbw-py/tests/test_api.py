"""Package surface: version, presets, docstrings agree with the stubs."""

from __future__ import annotations

import ast
import importlib.metadata
import inspect
import pathlib

import pytest

import sbw
import sbw._sbw as native


def test_version_matches_the_distribution() -> None:
    assert sbw.version() == sbw.__version__ == native.__version__
    assert sbw.__version__ == importlib.metadata.version("sbw")


def test_presets_are_valid_and_fresh() -> None:
    names = sbw.presets()
    assert "start" in names
    for name in names:
        a, b = sbw.preset(name), sbw.preset(name)
        sbw.validate(a)
        assert a == b
        a["reference"]["num"][0] = -1.0  # a new dict each call: nothing leaks
        assert b["reference"]["num"][0] > 0.0


def test_start_preset_is_spec_section_7() -> None:
    p = sbw.preset("start")
    assert (p["j_s"], p["b_s"], p["c_tb"], p["k_tb"]) == (0.04, 0.015, 1000.0, 0.5)
    assert (p["j_mot"], p["b_mot"]) == (0.0045, 0.09)
    assert (p["j_arm"], p["c_arm"], p["k_arm"]) == (0.07, 50.0, 2.0)
    assert p["gains"] == {
        "torque": {"kp": 1.0, "ki": 110.0},
        "position": {"kp": 30.0, "kd": 2.0, "ki": 0.0, "kd2": 0.0},
    }
    assert p["ts"] == 0.001
    ref = p["reference"]
    # SPEC §7 start coefficients (rounded there to 4 decimals).
    for got, want in zip(ref["num"], [16.6667, 167.4927, 1168.9091]):
        assert abs(got - want) < 1e-4
    for got, want in zip(ref["den"], [1.0, 18.5354, 386.4937, 2485.4631, 14026.9091]):
        assert abs(got - want) < 1e-4
    assert (ref["omega_f"], ref["d_f"]) == (200.0, 1.0)


def test_unknown_preset() -> None:
    with pytest.raises(ValueError, match="unknown preset 'nope'"):
        sbw.preset("nope")


def _stub_functions() -> dict[str, ast.FunctionDef]:
    stub = pathlib.Path(native.__file__).with_name("_sbw.pyi")
    tree = ast.parse(stub.read_text(encoding="utf-8"))
    out: dict[str, ast.FunctionDef] = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name not in out:
            out[node.name] = node  # the first overload carries the docstring
    return out


def test_runtime_docstrings_are_the_stub_docstrings() -> None:
    stubs = _stub_functions()
    assert set(stubs) == set(native.__all__) - {"__version__"}
    for name, node in stubs.items():
        assert inspect.getdoc(getattr(native, name)) == ast.get_docstring(node), name


def test_runtime_signatures_have_the_stub_defaults() -> None:
    sig = inspect.signature(sbw.discretize)
    assert sig.parameters["method"].default == "zoh"
    assert sig.parameters["prewarp"].default is None
    assert inspect.signature(sbw.sos_reference).parameters["which"].default == "g_ref"
    params = inspect.signature(sbw.sosfilt).parameters
    assert (params["realisation"].default, params["dtype"].default) == ("df2t", "float64")


def test_all_is_complete() -> None:
    for name in sbw.__all__:
        assert hasattr(sbw, name), name
    assert set(native.__all__) <= set(sbw.__all__)
