#!/usr/bin/env python3
"""Cross-check vectors for the sbw-can codecs, from cantools and autosar-e2e.

Writes ``can_vectors.json`` beside this file; ``tests/cantools_vectors.rs``
decodes every frame with the Rust codecs and compares the values, then
encodes the values and compares the bytes.

* SENSO-Wheel and the torque sensor: random in-range raw values encoded
  with our DBCs (``crates/sbw-can/dbc/``) by cantools.
* ODrive CANSimple: the same with the **vendor** DBC
  (``dbc/odrive-cansimple.dbc``, a byte-identical copy of
  ``shared/ref/odrive-cansimple.dbc``), random node ids 0..63.
* E2E: CRC-8 SAE J1850 from ``e2e.crc.calculate_crc8``, Profile 11
  (DATAID BOTH and NIBBLE) and Profile 01 frames from ``e2e_p11_protect`` /
  ``e2e_p01_protect``; the torque-sensor frames are protected with
  ``e2e_p11_protect`` too.

SI values are derived here, independently of the Rust code, from the
protocol units the DBCs declare (deg, rpm, mNm, mNm/rpm, mNm/deg, %, rev).

Deterministic: a fixed seed, sorted keys; re-running it gives the same file.

    python crates/sbw-can/tests/data/gen_can_vectors.py

Needs: cantools, autosar-e2e (PyPI).
"""

from __future__ import annotations

import json
import math
import random
import struct
from pathlib import Path

import cantools
from e2e.crc import calculate_crc8
from e2e.p01 import E2E_P01_DATAID_BOTH, e2e_p01_check, e2e_p01_protect
from e2e.p11 import (
    E2E_P11_DATAID_BOTH,
    E2E_P11_DATAID_NIBBLE,
    e2e_p11_check,
    e2e_p11_protect,
)

HERE = Path(__file__).resolve().parent
DBC = HERE.parent.parent / "dbc"
OUT = HERE / "can_vectors.json"
SEED = 20180601
N = 64  # vectors per message

TORQUE_SENSOR_DATA_ID = 0x10F0


def f32(x: float) -> float:
    """Round to the nearest IEEE single (what an f32 signal carries)."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def check_round_trip(msg, raw: dict, data: bytes) -> None:
    """cantools must decode what it encoded, raw and scaled alike."""
    back = msg.decode(data, decode_choices=False, scaling=False)
    for k, v in raw.items():
        assert back[k] == v, (msg.name, k, v, back[k])
    phys = msg.decode(data, decode_choices=False)
    again = msg.encode(phys, strict=False)
    assert again == data, (msg.name, raw, data.hex(), again.hex())


def encode_raw(msg, raw: dict) -> tuple[bytes, dict]:
    data = msg.encode(raw, scaling=False, strict=False, padding=False)
    check_round_trip(msg, raw, data)
    phys = msg.decode(data, decode_choices=False)
    return data, dict(phys)


def sensowheel(rng: random.Random) -> dict:
    db = cantools.database.load_file(DBC / "sensowheel.dbc", strict=True)
    out: dict = {"control": [], "status": [], "command": [], "feedback": []}

    msg = db.get_message_by_name("Control")
    for _ in range(N):
        raw = {
            "Transition": rng.choice([0, 2, 4, 15]),
            "Mode": 1,
            "Aux_WatchdogOff": rng.randint(0, 1),
            "Aux_Reserved": 0,
            "EndStop": rng.randint(0, 32767),
            "Reserved": 0,
            "TorqueLimit": rng.randint(0, 255),
            "TorqueLimitBeyond": rng.randint(0, 255),
        }
        data, phys = encode_raw(msg, raw)
        out["control"].append(
            {
                "id": msg.frame_id,
                "data": data.hex(),
                "dbc": phys,
                "si": {
                    "transition": raw["Transition"],
                    "can_watchdog_off": bool(raw["Aux_WatchdogOff"]),
                    "end_stop": phys["EndStop"] * math.pi / 180.0,
                    "torque_limit": phys["TorqueLimit"] / 100.0,
                    "torque_limit_beyond": phys["TorqueLimitBeyond"] / 100.0,
                },
            }
        )

    msg = db.get_message_by_name("Status")
    names = [
        "Error_Overcurrent",
        "Error_Overvoltage",
        "Error_Undervoltage",
        "Error_Overtemperature",
        "Error_Encoder",
        "Error_EmergencyStop",
        "Error_InvalidCommand",
        "Error_CanWatchdog",
    ]
    for i in range(N):
        # A third with no error at all, a third with single named bits, the
        # rest fully random words (unassigned bits included).
        if i % 3 == 0:
            word = 0
        elif i % 3 == 1:
            word = 1 << rng.randint(0, 7)
        else:
            word = rng.randint(0, 0xFFFF)
        raw = {
            "State": rng.choice([0, 2, 4, 8]),
            "Mode": 1 if i % 4 else rng.randint(0, 15),
            "Aux_WatchdogOff": rng.randint(0, 1),
            "Aux_Reserved": 0,
            "Error_Unassigned": word >> 8,
            "Reserved": 0,
        }
        for bit, name in enumerate(names):
            raw[name] = (word >> bit) & 1
        data, phys = encode_raw(msg, raw)
        out["status"].append(
            {
                "id": msg.frame_id,
                "data": data.hex(),
                "dbc": phys,
                "si": {
                    "state": raw["State"],
                    "mode": raw["Mode"],
                    "can_watchdog_off": bool(raw["Aux_WatchdogOff"]),
                    "errors": word,
                },
            }
        )

    msg = db.get_message_by_name("Command")
    for _ in range(N):
        raw = {
            "Torque": rng.randint(-32768, 32767),
            "Friction": rng.randint(0, 32767),
            "Damping": rng.randint(0, 32767),
            "Stiffness": rng.randint(0, 32767),
        }
        data, phys = encode_raw(msg, raw)
        out["command"].append(
            {
                "id": msg.frame_id,
                "data": data.hex(),
                "dbc": phys,
                "si": {
                    "torque": phys["Torque"],  # Nm (the DBC scales mNm)
                    "friction": phys["Friction"],
                    # mNm/rpm -> Nms/rad: 1e-3 Nm / (2 pi / 60 rad/s)
                    "damping": phys["Damping"] * 1e-3 * 60.0 / (2.0 * math.pi),
                    # mNm/deg -> Nm/rad: 1e-3 Nm / (pi / 180 rad)
                    "stiffness": phys["Stiffness"] * 1e-3 * 180.0 / math.pi,
                },
            }
        )

    msg = db.get_message_by_name("Feedback")
    for _ in range(N):
        raw = {
            "Position": rng.randint(-(2**31), 2**31 - 1),
            "Rate": rng.randint(-32768, 32767),
            "Torque": rng.randint(-32768, 32767),
        }
        data, phys = encode_raw(msg, raw)
        out["feedback"].append(
            {
                "id": msg.frame_id,
                "data": data.hex(),
                "dbc": phys,
                "si": {
                    "position": phys["Position"] * math.pi / 180.0,  # deg -> rad
                    "rate": phys["Rate"] * 2.0 * math.pi / 60.0,  # rpm -> rad/s
                    "torque": phys["Torque"],
                },
            }
        )
    return out


AXIS_STATES = [0, 1, 2, 3, 4, 6, 7, 8, 9, 10, 11, 12, 13, 14]
AXIS_ERROR_NAMED = [
    0x1, 0x40, 0x80, 0x100, 0x200, 0x800, 0x1000, 0x2000, 0x4000,
    0x20000, 0x40000, 0x80000,
]


def odrive(rng: random.Random) -> dict:
    db = cantools.database.load_file(DBC / "odrive-cansimple.dbc", strict=True)
    out: dict = {
        "heartbeat": [],
        "set_axis_state": [],
        "set_controller_mode": [],
        "encoder_estimates": [],
        "set_input_torque": [],
    }

    def frame(name: str, node: int, raw: dict) -> tuple[int, bytes, dict]:
        msg = db.get_message_by_name(name)
        data, phys = encode_raw(msg, raw)
        # The vendor DBC describes node 0; node N shifts the id by N << 5.
        return (node << 5) | msg.frame_id, data, phys

    def extreme_f32(i: int, scale: float) -> float:
        specials = [0.0, -0.0, 1e-38, -1e-38, 3.4e38, -3.4e38, 1.0, -0.5]
        if i < len(specials):
            return f32(specials[i])
        return f32(rng.uniform(-scale, scale))

    for i in range(N):
        node = rng.randint(0, 63)
        if i % 2:
            err = rng.randint(0, 2**32 - 1)
        else:
            err = 0
            for bit in rng.sample(AXIS_ERROR_NAMED, rng.randint(0, 3)):
                err |= bit
        state = rng.choice(AXIS_STATES)
        fid, data, phys = frame("Heartbeat", node, {"Axis_Error": err, "Axis_State": state})
        out["heartbeat"].append(
            {"node": node, "id": fid, "data": data.hex(), "dbc": phys,
             "si": {"axis_error": err, "axis_state": state}}
        )

        node = rng.randint(0, 63)
        state = rng.choice(AXIS_STATES[1:])
        fid, data, phys = frame("Set_Axis_State", node, {"Axis_Requested_State": state})
        out["set_axis_state"].append(
            {"node": node, "id": fid, "data": data.hex(), "dbc": phys,
             "si": {"requested": state}}
        )

        node = rng.randint(0, 63)
        cm, im = rng.randint(0, 3), rng.randint(0, 8)
        fid, data, phys = frame(
            "Set_Controller_Mode", node, {"Control_Mode": cm, "Input_Mode": im}
        )
        out["set_controller_mode"].append(
            {"node": node, "id": fid, "data": data.hex(), "dbc": phys,
             "si": {"control_mode": cm, "input_mode": im}}
        )

        node = rng.randint(0, 63)
        pos, vel = extreme_f32(i, 1000.0), extreme_f32(N - 1 - i, 50.0)
        fid, data, phys = frame(
            "Get_Encoder_Estimates", node, {"Pos_Estimate": pos, "Vel_Estimate": vel}
        )
        out["encoder_estimates"].append(
            {"node": node, "id": fid, "data": data.hex(), "dbc": phys,
             # rev -> rad, rev/s -> rad/s
             "si": {"position": pos * 2.0 * math.pi, "velocity": vel * 2.0 * math.pi}}
        )

        node = rng.randint(0, 63)
        torque = extreme_f32(i, 20.0)
        fid, data, phys = frame("Set_Input_Torque", node, {"Input_Torque": torque})
        out["set_input_torque"].append(
            {"node": node, "id": fid, "data": data.hex(), "dbc": phys,
             "si": {"torque": torque}}
        )
    return out


def torque_sensor(rng: random.Random) -> dict:
    db = cantools.database.load_file(DBC / "torque_sensor.dbc", strict=True)
    msg = db.get_message_by_name("TorqueSensor")
    frames = []
    for i in range(N):
        counter = i % 15 if i < 30 else rng.randint(0, 14)
        raw = {
            "E2E_CRC": 0,
            "E2E_Counter": counter,
            "Status_Fault": rng.randint(0, 1),
            "Status_Saturated": rng.randint(0, 1),
            "Status_Reserved": 0,
            "M_tb": rng.choice([-32767, 32767, 0]) if i < 3 else rng.randint(-32767, 32767),
        }
        data = bytearray(msg.encode(raw, scaling=False, strict=False))
        e2e_p11_protect(
            data, TORQUE_SENSOR_DATA_ID, data_id_mode=E2E_P11_DATAID_BOTH,
            length=len(data), increment_counter=False,
        )
        assert e2e_p11_check(data, TORQUE_SENSOR_DATA_ID, data_id_mode=E2E_P11_DATAID_BOTH)
        phys = msg.decode(bytes(data), decode_choices=False)
        assert phys["E2E_Counter"] == counter and phys["E2E_CRC"] == data[0]
        frames.append(
            {
                "id": msg.frame_id,
                "data": bytes(data).hex(),
                "dbc": dict(phys),
                "si": {
                    "counter": counter,
                    "m_tb": phys["M_tb"],
                    "fault": bool(raw["Status_Fault"]),
                    "saturated": bool(raw["Status_Saturated"]),
                },
            }
        )
    return {"data_id": TORQUE_SENSOR_DATA_ID, "frames": frames}


def e2e(rng: random.Random) -> dict:
    # The package must reproduce the published AUTOSAR check values first.
    published = {
        "313233343536373839": 0x4B,
        "00000000": 0x59,
        "f20183": 0x37,
        "0faa0055": 0x79,
        "00ff5511": 0xB8,
        "332255aabbccddeeff": 0xCB,
        "926b55": 0x8C,
        "ffffffff": 0x74,
    }
    for hexdata, want in published.items():
        assert calculate_crc8(bytes.fromhex(hexdata)) == want, hexdata

    crc8 = []
    for _ in range(N):
        data = bytes(rng.randint(0, 255) for _ in range(rng.randint(0, 20)))
        start = rng.randint(0, 255)
        crc8.append(
            {
                "data": data.hex(),
                "crc": calculate_crc8(data),
                "start": start,
                "chained": calculate_crc8(data, start_value=start, first_call=False),
            }
        )

    def protected(protect, check, mode, max_id: int) -> list:
        out = []
        for _ in range(N):
            data_id = rng.randint(0, max_id)
            length = rng.randint(2, 8)
            counter = rng.randint(0, 14)
            plain = bytearray(rng.randint(0, 255) for _ in range(length))
            plain[0] = 0
            # Profile 11 counter: low nibble of byte 1.
            plain[1] = (plain[1] & 0xF0) | counter
            data = bytearray(plain)
            protect(data, data_id, data_id_mode=mode, length=length, increment_counter=False)
            assert check(data, data_id, data_id_mode=mode, length=length)
            out.append(
                {
                    "data_id": data_id,
                    "counter": counter,
                    "plain": bytes(plain).hex(),
                    "protected": bytes(data).hex(),
                }
            )
        return out

    return {
        "crc8": crc8,
        "p11_both": protected(e2e_p11_protect, e2e_p11_check, E2E_P11_DATAID_BOTH, 0xFFFF),
        "p11_nibble": protected(e2e_p11_protect, e2e_p11_check, E2E_P11_DATAID_NIBBLE, 0x0FFF),
        # Profile 01 with the Profile 11 layout (CRC byte 0, counter low
        # nibble of byte 1, DATAID BOTH) is the same computation.
        "p01_both": protected(e2e_p01_protect, e2e_p01_check, E2E_P01_DATAID_BOTH, 0xFFFF),
    }


def main() -> None:
    rng = random.Random(SEED)
    vectors = {
        "seed": SEED,
        "sensowheel": sensowheel(rng),
        "odrive": odrive(rng),
        "torque_sensor": torque_sensor(rng),
        "e2e": e2e(rng),
    }
    text = json.dumps(vectors, indent=1, sort_keys=True, allow_nan=False) + "\n"
    OUT.write_text(text)
    count = sum(
        len(v) for group in ("sensowheel", "odrive") for v in vectors[group].values()
    ) + len(vectors["torque_sensor"]["frames"]) + sum(len(v) for v in vectors["e2e"].values())
    print(f"wrote {OUT.relative_to(Path.cwd()) if OUT.is_relative_to(Path.cwd()) else OUT}: {count} vectors")


if __name__ == "__main__":
    main()
