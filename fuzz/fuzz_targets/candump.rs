//! The `candump -L` parser behind `sbw replay` on arbitrary bytes, then
//! the decoders `sbw replay` routes the parsed frames to.
//!
//! Never panics, and:
//! * every accepted line holds a classic frame: 11-bit id ≤ 0x7FF or
//!   29-bit id ≤ 0x1FFF_FFFF, DLC ≤ 8, the payload `dlc` bytes (none for
//!   a remote frame), zero beyond; an error frame's class is below the
//!   error flag and its length ≤ 8, zero beyond;
//! * the interface is one non-empty token without whitespace;
//! * `format_line` of what was parsed parses back to the same entry (time
//!   truncated to the microsecond, as candump prints it), and formatting
//!   that again gives the same text;
//! * the file reader (`CandumpReader`, what `sbw replay` iterates) agrees
//!   with the line parser line by line: same entries with the right line
//!   numbers, and the first bad line (not UTF-8, or refused by
//!   `parse_line`) is the error it stops at, with that line's number;
//! * an E2E-accepted torque-sensor sample has a finite torque.
#![no_main]

use std::time::Duration;

use libfuzzer_sys::fuzz_target;
use sbw_can::codec::odrive;
use sbw_can::codec::sensowheel;
use sbw_can::codec::torque_sensor::{TorqueSensorConfig, TorqueSensorReceiver};
use sbw_can::e2e::E2eStatus;
use sbw_can::embedded_can::Id;
use sbw_can::log::candump::{
    format_line, parse_line, CandumpReader, Entry, ErrorKind, Payload, CAN_ERR_FLAG,
};
use sbw_can::CanFrame;

fn check_frame(f: &CanFrame) {
    match f.id() {
        Id::Standard(id) => assert!(id.as_raw() <= 0x7FF),
        Id::Extended(id) => assert!(id.as_raw() <= 0x1FFF_FFFF),
    }
    assert!(f.dlc() <= 8, "{f}");
    if f.is_remote_frame() {
        assert!(f.data().is_empty(), "{f}");
        assert_eq!(f.data_padded(), &[0; 8], "{f}");
    } else {
        assert_eq!(f.data().len(), f.dlc(), "{f}");
        assert!(f.data_padded()[f.dlc()..].iter().all(|&b| b == 0), "{f}");
    }
}

fn check_entry(e: &Entry) {
    assert!(!e.iface.is_empty() && !e.iface.chars().any(char::is_whitespace), "{e:?}");
    match &e.payload {
        Payload::Frame(f) => {
            check_frame(f);
            let t = Duration::new(e.time.as_secs(), e.time.subsec_micros() * 1000);
            let line = format_line(e.time, &e.iface, f, e.direction);
            let back = parse_line(&line)
                .unwrap_or_else(|k| panic!("`{line}` from {e:?} does not parse back: {k}"))
                .expect("a formatted line is not blank");
            assert_eq!(back, Entry { time: t, ..e.clone() }, "`{line}`");
            assert_eq!(format_line(back.time, &back.iface, f, back.direction), line);
        }
        Payload::ErrorFrame { class, data, len } => {
            assert!(class & CAN_ERR_FLAG == 0 && *class <= 0x1FFF_FFFF, "{e:?}");
            assert!(*len <= 8, "{e:?}");
            assert!(data[usize::from(*len)..].iter().all(|&b| b == 0), "{e:?}");
        }
    }
}

/// A decode result as `sbw replay` uses it: the error is reported as text.
fn seen<T: std::fmt::Debug, E: std::fmt::Display>(r: Result<T, E>) {
    match r {
        Ok(v) => drop(format!("{v:?}")),
        Err(e) => drop(e.to_string()),
    }
}

/// What `sbw replay` does with a frame: route it by id to a decoder (both
/// `--motor` choices; the ODrive node the id names) and feed the torque
/// sensor's id to the E2E receiver in log order.
fn replay_decode(f: &CanFrame, sensor: &mut TorqueSensorReceiver, sensor_id: u32) {
    if f.is_extended() {
        return;
    }
    let id = f.raw_id();
    if id == sensor_id {
        let r = sensor.receive(Some(f));
        if let Some(Ok(s)) = r.sample {
            assert_eq!(r.status, E2eStatus::Ok);
            assert!(s.m_tb.is_finite(), "{f}: {s:?}");
        }
    }
    match u16::try_from(id).unwrap_or(u16::MAX) {
        sensowheel::CONTROL_ID => seen(sensowheel::Control::decode_frame(f)),
        sensowheel::COMMAND_ID => seen(sensowheel::Command::decode_frame(f)),
        sensowheel::STATUS_ID => seen(sensowheel::Status::decode_frame(f)),
        sensowheel::FEEDBACK_ID => seen(sensowheel::Feedback::decode_frame(f)),
        _ => {}
    }
    if let Some((n, cmd)) = odrive::split_id(id) {
        match cmd {
            odrive::cmd::HEARTBEAT => seen(odrive::Heartbeat::decode_frame(n, f)),
            odrive::cmd::SET_AXIS_STATE => seen(odrive::SetAxisState::decode_frame(n, f)),
            odrive::cmd::GET_ENCODER_ESTIMATES if f.is_remote_frame() => {}
            odrive::cmd::GET_ENCODER_ESTIMATES => seen(odrive::EncoderEstimates::decode_frame(n, f)),
            odrive::cmd::SET_CONTROLLER_MODE => seen(odrive::SetControllerMode::decode_frame(n, f)),
            odrive::cmd::SET_INPUT_TORQUE => seen(odrive::SetInputTorque::decode_frame(n, f)),
            _ => {}
        }
    }
}

fuzz_target!(|data: &[u8]| {
    // The line parser on every line, as the reader splits them (at `\n`).
    let lines: Vec<&[u8]> = data.split(|&b| b == b'\n').collect();
    // The first line the reader must stop at, if any: (1-based number,
    // not UTF-8?).
    let mut first_bad: Option<(usize, bool)> = None;
    let mut expected: Vec<(usize, Entry)> = Vec::new();
    for (k, raw) in lines.iter().enumerate() {
        let line = k + 1;
        match std::str::from_utf8(raw).map(parse_line) {
            // The reader's `read_line` refuses it.
            Err(_) => {
                first_bad.get_or_insert((line, true));
            }
            Ok(Ok(Some(e))) => {
                check_entry(&e);
                if first_bad.is_none() {
                    expected.push((line, e));
                }
            }
            Ok(Ok(None)) => {}
            Ok(Err(kind)) => {
                let _ = kind.to_string();
                first_bad.get_or_insert((line, false));
            }
        }
    }

    // The reader `sbw replay` iterates, and the replay's decoding.
    let cfg = TorqueSensorConfig::DEFAULT;
    let mut sensor = TorqueSensorReceiver::new(cfg).unwrap();
    let sensor_id = u32::from(cfg.id.as_raw());
    let mut got = 0;
    for item in CandumpReader::new(data) {
        match item {
            Ok((line, e)) => {
                let (want_line, want) = expected
                    .get(got)
                    .unwrap_or_else(|| panic!("reader yields line {line} beyond the parser's entries"));
                assert_eq!((line, &e), (*want_line, want));
                got += 1;
                if let Payload::Frame(f) = &e.payload {
                    replay_decode(f, &mut sensor, sensor_id);
                }
            }
            Err(err) => {
                let (bad, not_utf8) = first_bad.expect("reader errs where every line parses");
                assert_eq!(err.line, bad, "{err}");
                assert_eq!(matches!(err.kind, ErrorKind::Io(_)), not_utf8, "{err}");
                break;
            }
        }
    }
    assert_eq!(got, expected.len(), "the reader stopped early");
});
