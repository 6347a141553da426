//! `sbw replay` on candump logs written with the codecs: the summary
//! accounts for every frame, the CSV holds the decoded values, malformed
//! lines stop it with their line number.

mod cli_support;

use std::path::{Path, PathBuf};
use std::time::Duration;

use cli_support::run as sbw;
use sbw::can::codec::odrive::{EncoderEstimates, NodeId, SetInputTorque};
use sbw::can::codec::sensowheel::{Command as SwCommand, Feedback};
use sbw::can::codec::torque_sensor::{TorqueSample, TorqueSensorConfig, TorqueSensorSender};
use sbw::can::log::candump::{CandumpWriter, Direction};
use sbw::can::CanFrame;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("sbw-replay-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const T0: Duration = Duration::new(1_700_000_000, 0);

/// 100 cycles of SENSO-Wheel traffic with the torque sensor, one
/// truncated feedback, one foreign id, one repeated sensor frame and one
/// bus error frame.
fn sensowheel_log(path: &Path) {
    let mut w = CandumpWriter::new(std::fs::File::create(path).unwrap(), "can0").unwrap();
    let mut sensor = TorqueSensorSender::new(TorqueSensorConfig::DEFAULT).unwrap();
    for k in 0..100u32 {
        let t = T0 + Duration::from_millis(u64::from(k));
        let x = f64::from(k) * 1e-3;
        let ts = sensor.encode(&TorqueSample::new(x)).unwrap();
        w.write(t, &ts, Some(Direction::Rx)).unwrap();
        if k == 50 {
            w.write(t, &ts, Some(Direction::Rx)).unwrap(); // repeated counter
        }
        let fb = Feedback {
            position: f64::from(k) * sbw::can::codec::sensowheel::POSITION_STEP,
            rate: 0.0,
            torque: -x,
        };
        let fb = if k == 30 {
            CanFrame::standard(0x211, &fb.encode().unwrap().data()[..7]).unwrap()
        } else {
            fb.encode().unwrap()
        };
        w.write(t, &fb, Some(Direction::Rx)).unwrap();
        let cmd = SwCommand {
            torque: x,
            ..SwCommand::ZERO
        };
        w.write(t, &cmd.encode().unwrap(), Some(Direction::Tx))
            .unwrap();
    }
    let foreign = CanFrame::standard(0x123, &[1, 2]).unwrap();
    w.write(T0 + Duration::from_millis(99), &foreign, None)
        .unwrap();
    drop(w.finish().unwrap());
    // A bus error frame, as candump logs it.
    let mut text = std::fs::read_to_string(path).unwrap();
    text.push_str("(1700000000.099500) can0 20000004#0004000000000000\n");
    std::fs::write(path, text).unwrap();
}

#[test]
fn summary_accounts_for_every_frame() {
    let d = dir();
    let log = d.join("sw.log");
    let csv = d.join("sw.csv");
    sensowheel_log(&log);
    let (code, out, err) = sbw(&["replay", s(&log), "--out", s(&csv)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("302 frames, 1 error frames, over 0.099500 s (1700000000.000000 .. 1700000000.099500) on can0 (303)"),
        "{out}"
    );
    let row = |id: &str| {
        out.lines()
            .find(|l| l.starts_with(id))
            .unwrap_or_else(|| panic!("no {id} row in {out}"))
            .split_whitespace()
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    assert_eq!(row("0x0F0")[1..4], ["torque_sensor", "101", "0"]);
    assert_eq!(row("0x201")[1..4], ["sensowheel.command", "100", "0"]);
    let fb = row("0x211");
    assert_eq!(fb[1..4], ["sensowheel.feedback", "100", "1"]);
    // Cycle 30's feedback is on line 3·30 + 2 (the repeat comes later).
    assert_eq!(fb[4..8].join(" "), "first at line 92:");
    assert!(out.contains("wrong DLC 7 (expected 8)"), "{out}");
    assert_eq!(row("0x123")[1..5], ["(unknown", "id)", "1", "0"]);
    assert!(
        out.contains("decoded 300 frames, 1 decode errors, 1 unknown ids (1 frames)"),
        "{out}"
    );
    assert!(
        out.contains("torque sensor E2E: 100 ok, 1 repeated"),
        "{out}"
    );

    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,line,id,message,signal,value"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let feedback_positions: Vec<f64> = rows
        .iter()
        .filter(|r| r[3] == "sensowheel.feedback" && r[4] == "position")
        .map(|r| r[5].parse().unwrap())
        .collect();
    assert_eq!(feedback_positions.len(), 99);
    let step = sbw::can::codec::sensowheel::POSITION_STEP;
    assert_eq!(feedback_positions[10], 10.0 * step);
    let m_tb: Vec<(&str, f64)> = rows
        .iter()
        .filter(|r| r[4] == "m_tb")
        .map(|r| (r[0], r[5].parse().unwrap()))
        .collect();
    assert_eq!(m_tb.len(), 100); // the repeated frame offers no value
    assert_eq!(m_tb[42], ("0.042000", 0.042));
    assert!(
        out.contains(&format!("wrote {} signal rows", rows.len())),
        "{out}"
    );
}

#[test]
fn odrive_logs_decode_with_the_node_id() {
    let d = dir();
    let log = d.join("odrive.log");
    let node = NodeId::new(3).unwrap();
    let mut w = CandumpWriter::new(std::fs::File::create(&log).unwrap(), "vcan0").unwrap();
    for k in 0..10u64 {
        let t = Duration::from_millis(k);
        let est = EncoderEstimates {
            position: 0.25 * std::f64::consts::TAU,
            velocity: 0.0,
        };
        w.write(
            t,
            &sbw::can::codec::odrive::encoder_estimates_request(node),
            None,
        )
        .unwrap();
        w.write(t, &est.encode(node).unwrap(), None).unwrap();
        w.write(
            t,
            &SetInputTorque { torque: 0.5 }.encode(node).unwrap(),
            None,
        )
        .unwrap();
    }
    drop(w.finish().unwrap());
    let (code, out, err) = sbw(&["replay", s(&log), "--motor", "odrive", "--node-id", "3"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("odrive.encoder_estimates_request"), "{out}");
    assert!(
        out.contains("decoded 30 frames, 0 decode errors, 0 unknown ids"),
        "{out}"
    );
    // Another node's frames are unknown here, not misdecoded.
    let (code, out, _) = sbw(&["replay", s(&log), "--motor", "odrive", "--node-id", "4"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("decoded 0 frames, 0 decode errors, 2 unknown ids (30 frames)"),
        "{out}"
    );
}

#[test]
fn malformed_lines_stop_the_replay_with_their_number() {
    let d = dir();
    let log = d.join("bad.log");
    std::fs::write(
        &log,
        "(1.000000) can0 211#0000000000000000\n\n(1.001000) can0 211##10000\n",
    )
    .unwrap();
    let (code, out, err) = sbw(&["replay", s(&log)]);
    assert_eq!(code, 1);
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("bad.log: line 3: CAN FD frame (`##`) not supported: classic CAN only"),
        "{err}"
    );
    let (code, _, err) = sbw(&["replay", s(&d.join("missing.log"))]);
    assert_eq!(code, 1);
    assert!(err.contains("missing.log: cannot open"), "{err}");
    let (code, _, err) = sbw(&["replay", s(&log), "--node-id", "3"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("--node-id applies to --motor odrive only"),
        "{err}"
    );
    let (code, _, err) = sbw(&["replay", s(&log), "--motor", "odrive", "--node-id", "64"]);
    assert_eq!(code, 1);
    assert!(err.contains("--node-id 64 outside 0..=63"), "{err}");
}
