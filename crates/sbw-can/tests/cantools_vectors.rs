//! The codecs against cantools (our DBCs and the vendor ODrive DBC) and the
//! E2E implementation against the `autosar-e2e` package.
//!
//! `tests/data/can_vectors.json` is written by the committed generator
//! `tests/data/gen_can_vectors.py` (fixed seed). For every vector: decode
//! the bytes with the Rust codec and compare the SI values the generator
//! derived from cantools' physical values; then encode those SI values and
//! compare the bytes exactly.

use std::sync::OnceLock;

use sbw_can::codec::odrive::{
    self, AxisError, AxisState, ControlMode, EncoderEstimates, Heartbeat, InputMode, NodeId,
    SetAxisState, SetControllerMode, SetInputTorque,
};
use sbw_can::codec::sensowheel::{
    Command, Control, DriveState, ErrorFlags, Feedback, Mode, Status, Transition,
};
use sbw_can::codec::torque_sensor::{TorqueSample, TorqueSensorConfig, TorqueSensorReceiver};
use sbw_can::e2e::{self, DataIdMode, E2eStatus, P11Config};
use serde_json::Value;

const PER_MESSAGE: usize = 64;

fn vectors() -> &'static Value {
    static V: OnceLock<Value> = OnceLock::new();
    V.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/can_vectors.json");
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("{path}: {e} (run tests/data/gen_can_vectors.py)"));
        serde_json::from_str(&text).unwrap()
    })
}

fn list(path: &[&str]) -> &'static [Value] {
    let mut v = vectors();
    for p in path {
        v = &v[*p];
    }
    let a = v
        .as_array()
        .unwrap_or_else(|| panic!("no array at {path:?}"));
    assert!(a.len() >= PER_MESSAGE, "{path:?}: only {} vectors", a.len());
    a
}

fn hex(s: &Value) -> Vec<u8> {
    let s = s.as_str().unwrap();
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

fn f(v: &Value, k: &str) -> f64 {
    v["si"][k]
        .as_f64()
        .unwrap_or_else(|| panic!("si.{k} in {v}"))
}

fn u(v: &Value, k: &str) -> u64 {
    v["si"][k]
        .as_u64()
        .unwrap_or_else(|| panic!("si.{k} in {v}"))
}

fn b(v: &Value, k: &str) -> bool {
    v["si"][k].as_bool().unwrap()
}

fn id(v: &Value) -> u32 {
    v["id"].as_u64().unwrap() as u32
}

/// Equal up to floating-point rounding of two unit conversions done in a
/// different order (Python vs Rust), never up to a quantisation step.
#[track_caller]
fn close(ours: f64, theirs: f64, what: &str) {
    let tol = 1e-12 * theirs.abs().max(1e-300) + 1e-15;
    assert!(
        (ours - theirs).abs() <= tol,
        "{what}: ours {ours:e}, cantools {theirs:e}"
    );
}

#[test]
fn sensowheel_control() {
    for v in list(&["sensowheel", "control"]) {
        let data = hex(&v["data"]);
        let c = Control::decode(id(v), &data).unwrap();
        assert_eq!(c.transition.raw(), u(v, "transition") as u8, "{v}");
        assert_eq!(c.can_watchdog_off, b(v, "can_watchdog_off"));
        close(c.end_stop, f(v, "end_stop"), "end_stop");
        close(c.torque_limit, f(v, "torque_limit"), "torque_limit");
        close(
            c.torque_limit_beyond,
            f(v, "torque_limit_beyond"),
            "torque_limit_beyond",
        );

        let c = Control {
            transition: Transition::from_raw(u(v, "transition") as u8).unwrap(),
            end_stop: f(v, "end_stop"),
            torque_limit: f(v, "torque_limit"),
            torque_limit_beyond: f(v, "torque_limit_beyond"),
            can_watchdog_off: b(v, "can_watchdog_off"),
        };
        let frame = if c.can_watchdog_off {
            assert!(c.encode().is_err(), "watchdog off must be refused");
            c.encode_allowing_watchdog_off().unwrap()
        } else {
            c.encode().unwrap()
        };
        assert_eq!(frame.raw_id(), id(v));
        assert_eq!(frame.data(), &data[..], "{v}");
    }
}

#[test]
fn sensowheel_status() {
    for v in list(&["sensowheel", "status"]) {
        let data = hex(&v["data"]);
        let s = Status::decode(id(v), &data).unwrap();
        assert_eq!(s.state.raw(), u(v, "state") as u8);
        let mode = u(v, "mode") as u8;
        assert_eq!(
            s.mode,
            if mode == 1 {
                Mode::Normal
            } else {
                Mode::Other(mode)
            }
        );
        assert_eq!(s.can_watchdog_off, b(v, "can_watchdog_off"));
        assert_eq!(s.errors, ErrorFlags(u(v, "errors") as u16));
        // The named DBC bits and our named flags agree.
        let dbc = &v["dbc"];
        for (flag, signal) in [
            (ErrorFlags::OVERCURRENT, "Error_Overcurrent"),
            (ErrorFlags::OVERVOLTAGE, "Error_Overvoltage"),
            (ErrorFlags::UNDERVOLTAGE, "Error_Undervoltage"),
            (ErrorFlags::OVERTEMPERATURE, "Error_Overtemperature"),
            (ErrorFlags::ENCODER, "Error_Encoder"),
            (ErrorFlags::EMERGENCY_STOP, "Error_EmergencyStop"),
            (ErrorFlags::INVALID_COMMAND, "Error_InvalidCommand"),
            (ErrorFlags::CAN_WATCHDOG, "Error_CanWatchdog"),
        ] {
            assert_eq!(
                s.errors.contains(flag),
                dbc[signal].as_u64() == Some(1),
                "{signal} in {v}"
            );
        }
        assert_eq!(
            u64::from(s.errors.unknown() >> 8),
            dbc["Error_Unassigned"].as_u64().unwrap()
        );

        let s = Status {
            state: DriveState::from_raw(u(v, "state") as u8).unwrap(),
            mode: s.mode,
            can_watchdog_off: b(v, "can_watchdog_off"),
            errors: ErrorFlags(u(v, "errors") as u16),
        };
        assert_eq!(s.encode().unwrap().data(), &data[..], "{v}");
    }
}

#[test]
fn sensowheel_command() {
    for v in list(&["sensowheel", "command"]) {
        let data = hex(&v["data"]);
        let c = Command::decode(id(v), &data).unwrap();
        close(c.torque, f(v, "torque"), "torque");
        close(c.friction, f(v, "friction"), "friction");
        close(c.damping, f(v, "damping"), "damping");
        close(c.stiffness, f(v, "stiffness"), "stiffness");
        let c = Command {
            torque: f(v, "torque"),
            friction: f(v, "friction"),
            damping: f(v, "damping"),
            stiffness: f(v, "stiffness"),
        };
        let frame = c.encode().unwrap();
        assert_eq!((frame.raw_id(), frame.data()), (id(v), &data[..]), "{v}");
    }
}

#[test]
fn sensowheel_feedback() {
    for v in list(&["sensowheel", "feedback"]) {
        let data = hex(&v["data"]);
        let fb = Feedback::decode(id(v), &data).unwrap();
        close(fb.position, f(v, "position"), "position");
        close(fb.rate, f(v, "rate"), "rate");
        close(fb.torque, f(v, "torque"), "torque");
        let fb = Feedback {
            position: f(v, "position"),
            rate: f(v, "rate"),
            torque: f(v, "torque"),
        };
        let frame = fb.encode().unwrap();
        assert_eq!((frame.raw_id(), frame.data()), (id(v), &data[..]), "{v}");
    }
}

fn node(v: &Value) -> NodeId {
    NodeId::new(v["node"].as_u64().unwrap() as u8).unwrap()
}

#[test]
fn odrive_heartbeat_against_the_vendor_dbc() {
    for v in list(&["odrive", "heartbeat"]) {
        let (n, data) = (node(v), hex(&v["data"]));
        assert_eq!(odrive::split_id(id(v)), Some((n, odrive::cmd::HEARTBEAT)));
        let hb = Heartbeat::decode(n, id(v), &data).unwrap();
        assert_eq!(u64::from(hb.axis_error.bits()), u(v, "axis_error"));
        assert_eq!(u64::from(hb.axis_state.raw()), u(v, "axis_state"));
        let hb = Heartbeat {
            axis_error: AxisError(u(v, "axis_error") as u32),
            axis_state: AxisState::from_raw(u(v, "axis_state") as u32).unwrap(),
        };
        let frame = hb.encode(n).unwrap();
        assert_eq!((frame.raw_id(), frame.data()), (id(v), &data[..]), "{v}");
    }
}

#[test]
fn odrive_set_axis_state_against_the_vendor_dbc() {
    for v in list(&["odrive", "set_axis_state"]) {
        let (n, data) = (node(v), hex(&v["data"]));
        let m = SetAxisState::decode(n, id(v), &data).unwrap();
        assert_eq!(u64::from(m.requested.raw()), u(v, "requested"));
        let frame = m.encode(n).unwrap();
        assert_eq!((frame.raw_id(), frame.data()), (id(v), &data[..]), "{v}");
    }
}

#[test]
fn odrive_set_controller_mode_against_the_vendor_dbc() {
    for v in list(&["odrive", "set_controller_mode"]) {
        let (n, data) = (node(v), hex(&v["data"]));
        let m = SetControllerMode::decode(n, id(v), &data).unwrap();
        assert_eq!(u64::from(m.control_mode.raw()), u(v, "control_mode"));
        assert_eq!(u64::from(m.input_mode.raw()), u(v, "input_mode"));
        let m = SetControllerMode {
            control_mode: ControlMode::from_raw(u(v, "control_mode") as u32).unwrap(),
            input_mode: InputMode::from_raw(u(v, "input_mode") as u32).unwrap(),
        };
        let frame = m.encode(n).unwrap();
        assert_eq!((frame.raw_id(), frame.data()), (id(v), &data[..]), "{v}");
    }
}

#[test]
fn odrive_encoder_estimates_against_the_vendor_dbc() {
    for v in list(&["odrive", "encoder_estimates"]) {
        let (n, data) = (node(v), hex(&v["data"]));
        let e = EncoderEstimates::decode(n, id(v), &data).unwrap();
        // rev → rad is one exact-input f64 multiplication on both sides.
        assert_eq!(e.position.to_bits(), f(v, "position").to_bits(), "{v}");
        assert_eq!(e.velocity.to_bits(), f(v, "velocity").to_bits(), "{v}");
        let e = EncoderEstimates {
            position: f(v, "position"),
            velocity: f(v, "velocity"),
        };
        let frame = e.encode(n).unwrap();
        assert_eq!((frame.raw_id(), frame.data()), (id(v), &data[..]), "{v}");
    }
}

#[test]
fn odrive_set_input_torque_against_the_vendor_dbc() {
    for v in list(&["odrive", "set_input_torque"]) {
        let (n, data) = (node(v), hex(&v["data"]));
        let t = SetInputTorque::decode(n, id(v), &data).unwrap();
        assert_eq!(t.torque.to_bits(), f(v, "torque").to_bits(), "{v}");
        let frame = SetInputTorque {
            torque: f(v, "torque"),
        }
        .encode(n)
        .unwrap();
        assert_eq!((frame.raw_id(), frame.data()), (id(v), &data[..]), "{v}");
    }
}

#[test]
fn torque_sensor_frames_from_cantools_and_autosar_e2e() {
    let ts = &vectors()["torque_sensor"];
    let cfg = TorqueSensorConfig {
        data_id: ts["data_id"].as_u64().unwrap() as u16,
        ..TorqueSensorConfig::DEFAULT
    };
    assert_eq!(
        cfg,
        TorqueSensorConfig::DEFAULT,
        "generator and codec defaults differ"
    );
    for v in list(&["torque_sensor", "frames"]) {
        let data = hex(&v["data"]);
        // A fresh receiver accepts every frame: CRC and layout agree.
        let mut rx = TorqueSensorReceiver::new(cfg).unwrap();
        let r = rx.receive_raw(Some((id(v), &data)));
        assert_eq!(r.status, E2eStatus::Ok, "{v}");
        let s = r.sample.unwrap().unwrap();
        close(s.m_tb, f(v, "m_tb"), "m_tb");
        assert_eq!((s.fault, s.saturated), (b(v, "fault"), b(v, "saturated")));
        let (_, counter) = TorqueSample::decode_unchecked(&cfg, id(v), &data).unwrap();
        assert_eq!(u64::from(counter), u(v, "counter"));

        let s = TorqueSample {
            m_tb: f(v, "m_tb"),
            fault: b(v, "fault"),
            saturated: b(v, "saturated"),
        };
        let frame = s.encode(&cfg, counter).unwrap();
        assert_eq!((frame.raw_id(), frame.data()), (id(v), &data[..]), "{v}");
    }
}

#[test]
fn crc8_against_autosar_e2e() {
    for v in list(&["e2e", "crc8"]) {
        let data = hex(&v["data"]);
        let crc = v["crc"].as_u64().unwrap() as u8;
        assert_eq!(e2e::crc8_sae_j1850(&data, 0xFF, true), crc, "{v}");
        let start = v["start"].as_u64().unwrap() as u8;
        let chained = v["chained"].as_u64().unwrap() as u8;
        assert_eq!(e2e::crc8_sae_j1850(&data, start, false), chained, "{v}");
    }
}

fn check_protected(group: &str, mode: DataIdMode) {
    for v in list(&["e2e", group]) {
        let data_id = v["data_id"].as_u64().unwrap() as u16;
        let counter = v["counter"].as_u64().unwrap() as u8;
        let want = hex(&v["protected"]);
        let cfg = P11Config::new(data_id, mode, 1);
        cfg.validate().unwrap();
        let mut ours = hex(&v["plain"]);
        e2e::protect(&cfg, &mut ours, counter).unwrap();
        assert_eq!(ours, want, "{group} {v}");
        assert_eq!(e2e::crc(&cfg, &want), want[0]);
        let mut rx = e2e::P11Receiver::new(cfg).unwrap();
        assert_eq!(rx.check(Some(&want)).status, E2eStatus::Ok);
    }
}

#[test]
fn p11_dataid_both_against_autosar_e2e() {
    check_protected("p11_both", DataIdMode::Both);
}

#[test]
fn p11_dataid_nibble_against_autosar_e2e() {
    check_protected("p11_nibble", DataIdMode::Nibble);
}

#[test]
fn p01_with_the_p11_layout_is_the_same_computation() {
    check_protected("p01_both", DataIdMode::Both);
}

#[test]
fn vendor_dbc_copy_is_identical_to_the_reference() {
    let ours = concat!(env!("CARGO_MANIFEST_DIR"), "/dbc/odrive-cansimple.dbc");
    let reference = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/ref/odrive-cansimple.dbc"
    );
    let ours = std::fs::read(ours).unwrap();
    match std::fs::read(reference) {
        Ok(theirs) => assert_eq!(ours, theirs, "dbc/odrive-cansimple.dbc was modified"),
        Err(_) => eprintln!("reference DBC not found beside the repository; copy not compared"),
    }
}
