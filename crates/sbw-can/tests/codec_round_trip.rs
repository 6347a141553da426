//! Property tests of every codec: encode → decode is the identity within
//! the field's quantisation (exact for enums, flags and f32 fields), decode
//! → encode reproduces the bytes, and no input makes a decoder panic.

use proptest::prelude::*;

use sbw_can::codec::odrive::{
    AxisError, AxisState, ControlMode, EncoderEstimates, Heartbeat, InputMode, NodeId,
    SetAxisState, SetControllerMode, SetInputTorque,
};
use sbw_can::codec::sensowheel::{
    self as sw, Command, Control, DriveState, ErrorFlags, Feedback, Mode, Status, Transition,
};
use sbw_can::codec::torque_sensor::{
    self as ts, TorqueSample, TorqueSensorConfig, TorqueSensorReceiver,
};
use sbw_can::e2e::{self, DataIdMode, E2eStatus, P11Config, P11Receiver};
use sbw_can::CanFrame;

/// Within half a quantisation step, plus the rounding of one f64 multiply.
#[track_caller]
fn within_half_step(decoded: f64, original: f64, step: f64) {
    let tol = step / 2.0 * (1.0 + 1e-9) + 1e-12 * original.abs();
    assert!(
        (decoded - original).abs() <= tol,
        "decoded {decoded}, original {original}, step {step}"
    );
}

fn transition() -> impl Strategy<Value = Transition> {
    prop_oneof![
        Just(Transition::Off),
        Just(Transition::Ready),
        Just(Transition::On),
        Just(Transition::QuitError)
    ]
}

fn drive_state() -> impl Strategy<Value = DriveState> {
    prop_oneof![
        Just(DriveState::Off),
        Just(DriveState::Ready),
        Just(DriveState::On),
        Just(DriveState::Error)
    ]
}

fn mode() -> impl Strategy<Value = Mode> {
    (0u8..16).prop_map(|n| if n == 1 { Mode::Normal } else { Mode::Other(n) })
}

fn node() -> impl Strategy<Value = NodeId> {
    (0u8..=63).prop_map(|n| NodeId::new(n).unwrap())
}

fn finite_f32() -> impl Strategy<Value = f32> {
    any::<u32>()
        .prop_map(f32::from_bits)
        .prop_filter("finite", |x| x.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn sensowheel_control_round_trip(
        t in transition(),
        end_stop_deg in 0.0f64..=32767.0,
        limit in 0.0f64..=2.55,
        beyond in 0.0f64..=2.55,
        wd_off in any::<bool>(),
    ) {
        let c = Control {
            transition: t,
            end_stop: end_stop_deg.to_radians(),
            torque_limit: limit,
            torque_limit_beyond: beyond,
            can_watchdog_off: wd_off,
        };
        let frame = c.encode_allowing_watchdog_off().unwrap();
        prop_assert_eq!(c.encode().is_err(), wd_off);
        let d = Control::decode_frame(&frame).unwrap();
        prop_assert_eq!(d.transition, t);
        prop_assert_eq!(d.can_watchdog_off, wd_off);
        within_half_step(d.end_stop, c.end_stop, sw::END_STOP_STEP);
        within_half_step(d.torque_limit, limit, sw::LIMIT_STEP);
        within_half_step(d.torque_limit_beyond, beyond, sw::LIMIT_STEP);
        // And the decoded value re-encodes to the same bytes.
        prop_assert_eq!(d.encode_allowing_watchdog_off().unwrap(), frame);
    }

    #[test]
    fn sensowheel_status_round_trip(
        state in drive_state(),
        mode in mode(),
        wd_off in any::<bool>(),
        errors in any::<u16>(),
    ) {
        let s = Status { state, mode, can_watchdog_off: wd_off, errors: ErrorFlags(errors) };
        let frame = s.encode().unwrap();
        prop_assert_eq!(Status::decode_frame(&frame).unwrap(), s);
    }

    #[test]
    fn sensowheel_command_round_trip(
        torque in -32.768f64..=32.767,
        friction in 0.0f64..=32.767,
        damping_raw in 0.0f64..=32767.0,
        stiffness_raw in 0.0f64..=32767.0,
    ) {
        let c = Command {
            torque,
            friction,
            damping: damping_raw * sw::DAMPING_STEP,
            stiffness: stiffness_raw * sw::STIFFNESS_STEP,
        };
        let frame = c.encode().unwrap();
        let d = Command::decode_frame(&frame).unwrap();
        within_half_step(d.torque, c.torque, sw::TORQUE_STEP);
        within_half_step(d.friction, c.friction, sw::TORQUE_STEP);
        within_half_step(d.damping, c.damping, sw::DAMPING_STEP);
        within_half_step(d.stiffness, c.stiffness, sw::STIFFNESS_STEP);
        prop_assert_eq!(d.encode().unwrap(), frame);
    }

    #[test]
    fn sensowheel_feedback_round_trip(
        pos_counts in -2147483648.0f64..=2147483647.0,
        rate_rpm in -32768.0f64..=32767.0,
        torque in -32.768f64..=32.767,
    ) {
        let fb = Feedback {
            position: pos_counts * sw::POSITION_STEP,
            rate: rate_rpm * sw::RATE_STEP,
            torque,
        };
        let frame = fb.encode().unwrap();
        let d = Feedback::decode_frame(&frame).unwrap();
        within_half_step(d.position, fb.position, sw::POSITION_STEP);
        within_half_step(d.rate, fb.rate, sw::RATE_STEP);
        within_half_step(d.torque, fb.torque, sw::TORQUE_STEP);
    }

    /// Every 8-byte feedback decodes, and re-encodes to the same bytes.
    #[test]
    fn sensowheel_feedback_bytes_round_trip(data in any::<[u8; 8]>()) {
        let d = Feedback::decode(sw::FEEDBACK_ID.into(), &data).unwrap();
        let again = d.encode().unwrap();
        prop_assert_eq!(again.data(), &data[..]);
    }

    /// Every command with non-negative passive terms decodes and re-encodes
    /// to the same bytes; a negative one is refused.
    #[test]
    fn sensowheel_command_bytes_round_trip(data in any::<[u8; 8]>()) {
        let negative = [2usize, 4, 6].iter().any(|&i| data[i + 1] & 0x80 != 0);
        match Command::decode(sw::COMMAND_ID.into(), &data) {
            Ok(c) => {
                prop_assert!(!negative);
                let again = c.encode().unwrap();
                prop_assert_eq!(again.data(), &data[..]);
            }
            Err(_) => prop_assert!(negative),
        }
    }

    #[test]
    fn odrive_round_trip(
        n in node(),
        err in any::<u32>(),
        state in prop::sample::select(AxisState::ALL.to_vec()),
        cm in prop::sample::select(ControlMode::ALL.to_vec()),
        im in prop::sample::select(InputMode::ALL.to_vec()),
        pos in finite_f32(),
        vel in finite_f32(),
        torque in finite_f32(),
    ) {
        let hb = Heartbeat { axis_error: AxisError(err), axis_state: state };
        prop_assert_eq!(Heartbeat::decode_frame(n, &hb.encode(n).unwrap()).unwrap(), hb);

        if state != AxisState::Undefined {
            let m = SetAxisState { requested: state };
            prop_assert_eq!(SetAxisState::decode_frame(n, &m.encode(n).unwrap()).unwrap(), m);
        }

        let m = SetControllerMode { control_mode: cm, input_mode: im };
        prop_assert_eq!(SetControllerMode::decode_frame(n, &m.encode(n).unwrap()).unwrap(), m);

        // f32 on the wire: rad → rev → rad is exact for every f32 revolution.
        let e = EncoderEstimates {
            position: f64::from(pos) * core::f64::consts::TAU,
            velocity: f64::from(vel) * core::f64::consts::TAU,
        };
        let frame = e.encode(n).unwrap();
        prop_assert_eq!(&frame.data()[..4], &pos.to_le_bytes()[..]);
        let d = EncoderEstimates::decode_frame(n, &frame).unwrap();
        prop_assert_eq!(d.position.to_bits(), e.position.to_bits());
        prop_assert_eq!(d.velocity.to_bits(), e.velocity.to_bits());

        let t = SetInputTorque { torque: f64::from(torque) };
        let d = SetInputTorque::decode_frame(n, &t.encode(n).unwrap()).unwrap();
        prop_assert_eq!(d.torque.to_bits(), t.torque.to_bits());
    }

    #[test]
    fn odrive_torque_rounds_to_nearest_f32(torque in -100.0f64..100.0) {
        let n = NodeId::new(0).unwrap();
        let d = SetInputTorque::decode_frame(n, &SetInputTorque { torque }.encode(n).unwrap())
            .unwrap();
        prop_assert_eq!(d.torque, f64::from(torque as f32));
    }

    #[test]
    fn torque_sensor_round_trip(
        m_tb in -32.767f64..=32.767,
        fault in any::<bool>(),
        saturated in any::<bool>(),
        counter in 0u8..15,
        data_id in any::<u16>(),
    ) {
        let cfg = TorqueSensorConfig { data_id, ..TorqueSensorConfig::DEFAULT };
        let s = TorqueSample { m_tb, fault, saturated };
        let frame = s.encode(&cfg, counter).unwrap();
        let mut rx = TorqueSensorReceiver::new(cfg).unwrap();
        let r = rx.receive(Some(&frame));
        prop_assert_eq!(r.status, E2eStatus::Ok);
        let d = r.sample.unwrap().unwrap();
        within_half_step(d.m_tb, m_tb, ts::TORQUE_STEP);
        prop_assert_eq!((d.fault, d.saturated), (fault, saturated));
        prop_assert_eq!(e2e::counter(frame.data()), Some(counter));
    }

    /// CRC-8 detects every single-bit error, so any one flipped bit of a
    /// protected frame is an ERROR, whatever the Data ID, mode and payload.
    #[test]
    fn e2e_single_bit_errors_are_always_detected(
        data_id in 0u16..=0x0FFF,
        nibble in any::<bool>(),
        payload in prop::collection::vec(any::<u8>(), 2..8),
        counter in 0u8..15,
        flip in any::<prop::sample::Index>(),
    ) {
        let mode = if nibble { DataIdMode::Nibble } else { DataIdMode::Both };
        let cfg = P11Config::new(data_id, mode, 1);
        let mut data = payload.clone();
        e2e::protect(&cfg, &mut data, counter).unwrap();
        prop_assert_eq!(P11Receiver::new(cfg).unwrap().check(Some(&data)).status, E2eStatus::Ok);
        let bit = flip.index(data.len() * 8);
        data[bit / 8] ^= 1 << (bit % 8);
        prop_assert_eq!(P11Receiver::new(cfg).unwrap().check(Some(&data)).status, E2eStatus::Error);
    }

    /// No id, length or content makes a decoder panic.
    #[test]
    fn decoders_never_panic(id in 0u32..0x800, data in prop::collection::vec(any::<u8>(), 0..=8)) {
        let n = NodeId::new((id >> 5) as u8).unwrap();
        let _ = Control::decode(id, &data);
        let _ = Status::decode(id, &data);
        let _ = Command::decode(id, &data);
        let _ = Feedback::decode(id, &data);
        let _ = Heartbeat::decode(n, id, &data);
        let _ = SetAxisState::decode(n, id, &data);
        let _ = SetControllerMode::decode(n, id, &data);
        let _ = EncoderEstimates::decode(n, id, &data);
        let _ = SetInputTorque::decode(n, id, &data);
        let cfg = TorqueSensorConfig::DEFAULT;
        let _ = TorqueSample::decode_unchecked(&cfg, id, &data);
        let _ = TorqueSensorReceiver::new(cfg).unwrap().receive_raw(Some((id, &data)));
        let _ = P11Receiver::new(cfg.e2e()).unwrap().check(Some(&data));
        if let Some(f) = CanFrame::standard(id as u16, &data) {
            let _ = Feedback::decode_frame(&f);
        }
    }

    /// Encoders never panic either, whatever the float.
    #[test]
    fn encoders_never_panic(x in any::<f64>(), n in node(), counter in any::<u8>()) {
        let _ = Command { torque: x, friction: x, damping: x, stiffness: x }.encode();
        let _ = Feedback { position: x, rate: x, torque: x }.encode();
        let _ = Control {
            transition: Transition::On, end_stop: x, torque_limit: x,
            torque_limit_beyond: x, can_watchdog_off: false,
        }.encode();
        let _ = SetInputTorque { torque: x }.encode(n);
        let _ = EncoderEstimates { position: x, velocity: x }.encode(n);
        let _ = TorqueSample::new(x).encode(&TorqueSensorConfig::DEFAULT, counter);
    }
}

#[test]
fn wrong_frame_kinds_are_typed_errors() {
    use sbw_can::DecodeError;
    let ext = CanFrame::extended(0x211, &[0; 8]).unwrap();
    assert_eq!(
        Feedback::decode_frame(&ext),
        Err(DecodeError::WrongFrameKind)
    );
    let rtr = sbw_can::codec::odrive::encoder_estimates_request(NodeId::new(1).unwrap());
    assert_eq!(
        EncoderEstimates::decode_frame(NodeId::new(1).unwrap(), &rtr),
        Err(DecodeError::WrongFrameKind)
    );
    let short = CanFrame::standard(0x211, &[0; 6]).unwrap();
    assert_eq!(
        Feedback::decode_frame(&short),
        Err(DecodeError::WrongLength {
            expected: 8,
            found: 6
        })
    );
}
