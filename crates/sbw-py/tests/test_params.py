"""Params dict parsing: strict keys, types, and validation naming the field."""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np
import pytest

import sbw

Mutation = Callable[[Any], None]


def test_valid_params_pass_everywhere(start: sbw.ParamsDict) -> None:
    sbw.validate(start)
    sbw.plant_state_space(start, "rigid")
    sbw.sos_reference(start)
    sbw.sos_filter("lowpass", start)


def test_ints_numpy_scalars_and_arrays_are_accepted(start: Any) -> None:
    start["c_tb"] = 1000  # int
    start["j_s"] = np.float32(0.04)
    start["k_tb"] = np.int64(1)
    start["reference"]["num"] = np.asarray(start["reference"]["num"])
    start["reference"]["den"] = tuple(start["reference"]["den"])
    start["ts"] = np.array(0.001)  # 0-d array
    sbw.validate(start)


@pytest.mark.parametrize(
    ("mutate", "key"),
    [
        (lambda p: p.update(j_motor=1.0), "`j_motor`"),
        (lambda p: p["reference"].update(zeta=1.0), "`reference.zeta`"),
        (lambda p: p["gains"].update(open_loop={}), "`gains.open_loop`"),
        (lambda p: p["gains"]["torque"].update(kd=1.0), "`gains.torque.kd`"),
        (lambda p: p["gains"]["position"].update(KP=1.0), "`gains.position.KP`"),
    ],
)
def test_unknown_keys_are_rejected(start: Any, mutate: Mutation, key: str) -> None:
    mutate(start)
    with pytest.raises(ValueError, match=f"unknown key {key}"):
        sbw.validate(start)


@pytest.mark.parametrize(
    ("path", "key"),
    [
        (("j_mot",), "`j_mot`"),
        (("ts",), "`ts`"),
        (("reference",), "`reference`"),
        (("reference", "d_f"), "`reference.d_f`"),
        (("gains", "position"), "`gains.position`"),
        (("gains", "torque", "ki"), "`gains.torque.ki`"),
        (("gains", "position", "kd2"), "`gains.position.kd2`"),
    ],
)
def test_missing_keys_are_rejected(start: Any, path: tuple[str, ...], key: str) -> None:
    d = start
    for k in path[:-1]:
        d = d[k]
    del d[path[-1]]
    with pytest.raises(ValueError, match=f"missing key {key}"):
        sbw.validate(start)


@pytest.mark.parametrize(
    ("mutate", "key"),
    [
        (lambda p: p.update(j_mot="0.0045"), "`j_mot`"),
        (lambda p: p.update(b_s=True), "`b_s`"),
        (lambda p: p.update(ts=None), "`ts`"),
        (lambda p: p.update(c_tb=[1000.0]), "`c_tb`"),
        (lambda p: p.update(k_arm=1j), "`k_arm`"),
        (lambda p: p.update(reference=[1, 2]), "`reference`"),
        (lambda p: p["reference"].update(num=1.0), "`reference.num`"),
        (lambda p: p["reference"].update(num="abc"), "`reference.num`"),
        (lambda p: p["reference"].update(den=[1, 2, 3, 4, "5"]), r"`reference.den\[4\]`"),
        (lambda p: p["gains"].update(torque=None), "`gains.torque`"),
        (lambda p: p["gains"]["torque"].update(kp={}), "`gains.torque.kp`"),
        (lambda p: p.update(j_s=np.array([0.04])), "`j_s`"),
        (lambda p: p["reference"].update(num=np.ones((3, 1))), r"`reference.num\[0\]`"),
    ],
)
def test_wrong_types_raise_type_error_naming_the_key(
    start: Any, mutate: Mutation, key: str
) -> None:
    mutate(start)
    with pytest.raises(TypeError, match=key):
        sbw.validate(start)


@pytest.mark.parametrize("obj", [None, [], "start", 1.0])
def test_params_must_be_a_dict(obj: Any) -> None:
    with pytest.raises(TypeError, match="params must be a dict"):
        sbw.validate(obj)


def test_non_str_keys_are_a_type_error(start: Any) -> None:
    start[1] = 2.0
    with pytest.raises(TypeError, match="keys must be str"):
        sbw.validate(start)


@pytest.mark.parametrize(("key", "n"), [("num", 3), ("den", 5)])
def test_coefficient_lists_must_have_the_right_length(start: Any, key: str, n: int) -> None:
    start["reference"][key] = start["reference"][key][:-1]
    with pytest.raises(ValueError, match=f"`reference.{key}` must have {n} coefficients, got"):
        sbw.validate(start)
    start["reference"][key] = [1.0] * (n + 1)
    with pytest.raises(ValueError, match=f"got {n + 1}"):
        sbw.validate(start)


def test_negative_motor_inertia_names_j_mot(start: Any) -> None:
    start["j_mot"] = -0.0045
    with pytest.raises(ValueError, match=r"^parameter `j_mot` must be > 0$"):
        sbw.validate(start)
    # Every function taking params validates them.
    with pytest.raises(ValueError, match="`j_mot`"):
        sbw.plant_state_space(start, "hands_off")
    with pytest.raises(ValueError, match="`j_mot`"):
        sbw.sos_reference(start, "g_ref")
    with pytest.raises(ValueError, match="`j_mot`"):
        sbw.sos_filter("lowpass", start)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("key", ["j_s", "b_mot", "c_arm", "ts"])
def test_non_finite_values_name_the_field(start: Any, key: str, bad: float) -> None:
    start[key] = bad
    with pytest.raises(ValueError, match=f"parameter `{key}` is not finite"):
        sbw.validate(start)


def test_non_finite_coefficient_names_the_list(start: Any) -> None:
    start["reference"]["den"][2] = math.nan
    with pytest.raises(ValueError, match="parameter `reference.den` is not finite"):
        sbw.validate(start)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda p: p.update(j_s=0.0), "`j_s` must be > 0"),
        (lambda p: p.update(b_s=-0.1), "`b_s` must be >= 0"),
        (lambda p: p.update(j_arm=-0.01), "`j_arm` must be >= 0"),
        (lambda p: p.update(ts=0.0), "`ts` must be > 0"),
        (lambda p: p["reference"]["den"].__setitem__(3, -1.0), "`reference.den`.*not Hurwitz"),
        (lambda p: p["reference"]["num"].__setitem__(1, -1.0), "`reference.num`.*zero with Re >= 0"),
        (lambda p: p["reference"].update(d_f=0.0), "`reference.d_f` must be > 0"),
        (lambda p: p["reference"].update(omega_f=4000.0), "`reference.omega_f`.*Nyquist"),
        (lambda p: p["gains"]["torque"].update(ki=-1.0), "`gains.torque.ki` must be >= 0"),
        (lambda p: p["gains"]["position"].update(kd2=-1.0), "`gains.position.kd2`"),
    ],
)
def test_range_errors_name_the_field(start: Any, mutate: Mutation, message: str) -> None:
    mutate(start)
    with pytest.raises(ValueError, match=message):
        sbw.validate(start)


def test_huge_int_is_a_value_error_not_a_crash(start: Any) -> None:
    start["c_tb"] = 10**400
    with pytest.raises(ValueError, match="`c_tb`"):
        sbw.validate(start)


# ---- the optional torque feedback filter H (gains.torque.filter) ----------


def test_rig_preset_carries_a_feedback_lowpass_and_round_trips() -> None:
    p = sbw.preset("rig")
    h = p["gains"]["torque"]["filter"]
    assert h["kind"] == "lowpass" and set(h) == {"kind", "omega", "zeta"}
    sbw.validate(p)
    assert sbw.params_from_toml(sbw_toml(p)) == p
    # Without one, the dict has no `filter` key (the paper's H = 1).
    assert "filter" not in sbw.preset("chugh2018")["gains"]["torque"]


def sbw_toml(p: Any) -> str:
    """The TOML of ``p`` written here (independent of sbw's writer)."""
    import json

    def val(v: Any) -> str:
        return json.dumps(v) if not isinstance(v, list) else "[" + ", ".join(map(repr, v)) + "]"

    top = [f"{k} = {val(v)}" for k, v in p.items() if not isinstance(v, dict)]
    out = top + ["[reference]"] + [f"{k} = {val(v)}" for k, v in p["reference"].items()]
    t = p["gains"]["torque"]
    out += ["[gains.torque]"] + [f"{k} = {val(v)}" for k, v in t.items() if k != "filter"]
    if "filter" in t:
        out += ["[gains.torque.filter]"] + [f"{k} = {val(v)}" for k, v in t["filter"].items()]
    out += ["[gains.position]"] + [f"{k} = {val(v)}" for k, v in p["gains"]["position"].items()]
    return "\n".join(out) + "\n"


@pytest.mark.parametrize(
    ("filt", "exc", "match"),
    [
        ({"kind": "bandstop", "omega": 300.0}, ValueError, "unknown kind \"bandstop\""),
        ({"kind": "lowpass", "omega": 300.0}, ValueError, "missing key `gains.torque.filter.zeta`"),
        ({"kind": "lowpass", "omega": 300.0, "zeta": 0.7, "zeta_p": 0.5}, ValueError, "does not belong"),
        ({"kind": "notch", "omega": 300.0, "zeta_z": 0.1, "zeta_p": 0.5, "q": 1}, ValueError, "unknown key"),
        ({"kind": "lowpass", "omega": 4000.0, "zeta": 0.7}, ValueError, "gains.torque.filter.omega"),
        ({"kind": "notch", "omega": 300.0, "zeta_z": 0.1, "zeta_p": 0.0}, ValueError, "zeta_p"),
        ({"kind": 3, "omega": 300.0, "zeta": 0.7}, TypeError, "must be a str"),
    ],
)
def test_bad_feedback_filters_name_the_key(filt: Any, exc: type, match: str) -> None:
    p = sbw.preset("chugh2018")
    p["gains"]["torque"]["filter"] = filt
    with pytest.raises(exc, match=match):
        sbw.validate(p)
