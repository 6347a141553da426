//! The motor drivers against the virtual drives and scripted answers: what
//! goes on the wire, in which order, with which signs; what bring-up says
//! when a drive is wrong.

use std::time::Duration;

use sbw_can::bus::{CanBus, VirtualBus, VirtualNode};
use sbw_can::clock::{Clock, SimClock};
use sbw_can::codec::odrive::{
    self, AxisError, AxisState, EncoderEstimates, Heartbeat, NodeId, SetAxisState,
    SetControllerMode, SetInputTorque,
};
use sbw_can::codec::sensowheel::{
    self, Command, Control, DriveState, ErrorFlags, Mode, Status, Transition,
};
use sbw_can::driver::{
    DriveError, DriveFault, MotorDriver, ODrive, ODriveConfig, PowerState, SensoWheel,
    SensoWheelConfig,
};
use sbw_can::hil::{
    HilBus, PlantSim, PlantStart, VirtualDrive, VirtualODrive, VirtualODriveConfig,
    VirtualSensoWheel,
};
use sbw_can::CanFrame;
use sbw_core::excitation::Excitation;
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::sim::Options;

fn plant() -> PlantSim {
    let ex = Excitation::Sine {
        amplitude: 0.05,
        hz: 1.0,
    };
    PlantSim::new(
        &Params::start(),
        Config::Impedance,
        ex,
        1,
        &Options::default(),
    )
    .unwrap()
}

/// A rig with `drive`, plus a node that hears every frame.
fn rig(drive: VirtualDrive) -> (SimClock, HilBus, VirtualNode) {
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), 3);
    let hil = HilBus::new(&bus, plant(), drive, None, PlantStart::OnEnable).unwrap();
    let sniffer = bus.add_node("sniffer");
    (clock, hil, sniffer)
}

fn heard(n: &mut VirtualNode) -> Vec<CanFrame> {
    let mut v = Vec::new();
    while let Some(f) = n.try_receive().unwrap() {
        v.push(f);
    }
    v
}

fn senso() -> VirtualDrive {
    VirtualDrive::SensoWheel(VirtualSensoWheel::new(Default::default()))
}

fn host_controls(frames: &[CanFrame]) -> Vec<Transition> {
    frames
        .iter()
        .filter_map(|f| Control::decode_frame(f).ok())
        .map(|c| c.transition)
        .collect()
}

#[test]
fn senso_bring_up_and_enable_walk_the_state_machine_one_confirmed_step_at_a_time() {
    let (clock, mut hil, mut sniff) = rig(senso());
    let mut d = SensoWheel::new(SensoWheelConfig::default());
    assert_eq!(
        d.enable(&mut hil, &clock),
        Err(DriveError::NotReady {
            node: "SENSO-Wheel"
        })
    );
    d.bring_up(&mut hil, &clock).unwrap();
    assert_eq!(d.status().state, PowerState::Ready);
    assert_eq!(
        host_controls(&heard(&mut sniff)),
        [Transition::Off, Transition::Ready]
    );
    d.enable(&mut hil, &clock).unwrap();
    assert_eq!(d.status().state, PowerState::On);
    let frames = heard(&mut sniff);
    // A zero command before ON, so the watchdog sees traffic first.
    let first_cmd = frames.iter().position(|f| f.raw_id() == 0x201).unwrap();
    let on = frames
        .iter()
        .position(|f| Control::decode_frame(f).is_ok_and(|c| c.transition == Transition::On))
        .unwrap();
    assert!(first_cmd < on);
    assert_eq!(
        Command::decode_frame(&frames[first_cmd]).unwrap(),
        Command::ZERO
    );
    // Every control frame keeps the watchdog armed.
    for f in frames.iter().filter(|f| f.raw_id() == 0x200) {
        assert!(!Control::decode_frame(f).unwrap().can_watchdog_off);
    }
    assert!(clock.now() <= Duration::from_millis(5), "{:?}", clock.now());
}

#[test]
fn senso_command_sign_feedback_and_status_poll() {
    let (clock, mut hil, mut sniff) = rig(senso());
    let mut d = SensoWheel::new(SensoWheelConfig::default());
    d.bring_up(&mut hil, &clock).unwrap();
    d.enable(&mut hil, &clock).unwrap();
    heard(&mut sniff);
    // M_mot = +1.2345 Nm resists positive motion: the drive gets τ = −1.235 Nm.
    for _ in 0..10 {
        d.command(&mut hil, 1.2345).unwrap();
    }
    let frames = heard(&mut sniff);
    let c = Command::decode_frame(&frames[0]).unwrap();
    assert_eq!(c.torque, -1.235);
    // The tenth command is followed by the status poll with the goal ON.
    assert_eq!(frames.len(), 11);
    assert_eq!(host_controls(&frames), [Transition::On]);
    // The wheel applies −τ = M_mot and reports τ; the driver maps it back.
    clock.advance(Duration::from_millis(1));
    hil.try_receive().unwrap(); // run the rig period
    assert_eq!(hil.rig().drive().applied(), 1.235);
    clock.advance(Duration::from_millis(1));
    while let Some(f) = hil.try_receive().unwrap() {
        d.handle_frame(&f, clock.now());
    }
    let fb = d.feedback().unwrap();
    assert_eq!(fb.m_mot, Some(1.235));
    assert!(fb.seq >= 1);
    assert_eq!(d.status().fault, None);
}

#[test]
fn senso_bring_up_quits_a_stale_error_but_names_a_persistent_one() {
    let mut w = VirtualSensoWheel::new(Default::default());
    w.inject_error(ErrorFlags::CAN_WATCHDOG, false);
    let (clock, mut hil, mut sniff) = rig(VirtualDrive::SensoWheel(w));
    let mut d = SensoWheel::new(SensoWheelConfig::default());
    d.bring_up(&mut hil, &clock).unwrap();
    assert_eq!(
        host_controls(&heard(&mut sniff)),
        [Transition::Off, Transition::QuitError, Transition::Ready]
    );

    let mut w = VirtualSensoWheel::new(Default::default());
    w.inject_error(ErrorFlags::OVERTEMPERATURE | ErrorFlags::ENCODER, true);
    let (clock, mut hil, _) = rig(VirtualDrive::SensoWheel(w));
    let mut d = SensoWheel::new(SensoWheelConfig::default());
    let e = d.bring_up(&mut hil, &clock).unwrap_err();
    assert_eq!(
        e,
        DriveError::DriveFault {
            node: "SENSO-Wheel",
            fault: DriveFault::SensoErrors(ErrorFlags::OVERTEMPERATURE | ErrorFlags::ENCODER)
        }
    );
    assert_eq!(
        e.to_string(),
        "SENSO-Wheel: SENSO-Wheel error bits 0x0018 (overtemperature | encoder)"
    );
}

/// Scripted answers: queue the drive's frames before the host asks.
fn scripted(answers: &[CanFrame]) -> (SimClock, VirtualNode) {
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), 0);
    let host = bus.add_node("host");
    let mut drive = bus.add_node("drive");
    for f in answers {
        drive.send(f).unwrap();
    }
    (clock, host)
}

#[test]
fn senso_refuses_a_drive_with_its_watchdog_off_or_in_another_mode() {
    for status in [
        Status {
            state: DriveState::Off,
            mode: Mode::Normal,
            can_watchdog_off: true,
            errors: ErrorFlags::NONE,
        },
        Status {
            state: DriveState::Off,
            mode: Mode::Other(2),
            can_watchdog_off: false,
            errors: ErrorFlags::NONE,
        },
    ] {
        let (clock, mut host) = scripted(&[status.encode().unwrap()]);
        let mut d = SensoWheel::new(SensoWheelConfig::default());
        assert_eq!(
            d.bring_up(&mut host, &clock),
            Err(DriveError::DriveFault {
                node: "SENSO-Wheel",
                fault: DriveFault::WrongMode
            })
        );
    }
}

#[test]
fn senso_state_timeout_names_the_last_state() {
    // A drive that answers every request with OFF.
    let off = Status {
        state: DriveState::Off,
        mode: Mode::Normal,
        can_watchdog_off: false,
        errors: ErrorFlags::NONE,
    }
    .encode()
    .unwrap();
    let (clock, mut host) = scripted(&[off; 5]);
    let mut d = SensoWheel::new(SensoWheelConfig::default());
    let e = d.bring_up(&mut host, &clock).unwrap_err();
    assert!(
        matches!(
            e,
            DriveError::StateTimeout {
                wanted: PowerState::Ready,
                last: PowerState::Off,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn senso_feedback_and_bad_frames_in_the_tick_path() {
    let mut d = SensoWheel::new(SensoWheelConfig::default());
    let fb = sensowheel::Feedback {
        position: 1000.0 * sensowheel::POSITION_STEP,
        rate: 60.0 * sensowheel::RATE_STEP,
        torque: -0.5,
    }
    .encode()
    .unwrap();
    assert!(d.handle_frame(&fb, Duration::from_millis(7)));
    let got = d.feedback().unwrap();
    assert!((got.theta_mot - 9f64.to_radians()).abs() < 1e-12);
    assert!((got.omega_mot - std::f64::consts::TAU).abs() < 1e-12);
    assert_eq!(got.m_mot, Some(0.5));
    assert_eq!((got.at, got.seq), (Duration::from_millis(7), 1));
    // A status frame with an undefined state nibble is a bad frame.
    let bad = CanFrame::standard(0x210, &[0x13, 0, 0, 0, 0, 0, 0, 0]).unwrap();
    assert!(d.handle_frame(&bad, Duration::ZERO));
    assert!(matches!(
        d.status().fault,
        Some(DriveFault::BadFrame { id: 0x210, .. })
    ));
    // Other ids are not the driver's.
    assert!(!d.handle_frame(&CanFrame::standard(0x0F0, &[0; 4]).unwrap(), Duration::ZERO));
}

fn od(n: u8) -> NodeId {
    NodeId::new(n).unwrap()
}

#[test]
fn odrive_bring_up_enable_and_command_on_the_wire() {
    let n = od(5);
    let (clock, mut hil, mut sniff) = rig(VirtualDrive::ODrive(VirtualODrive::new(
        VirtualODriveConfig::new(n),
    )));
    let mut d = ODrive::new(ODriveConfig::new(n));
    d.bring_up(&mut hil, &clock).unwrap();
    let host: Vec<_> = heard(&mut sniff)
        .into_iter()
        .filter(|f| f.raw_id() & 0x1F != 0x01 && f.raw_id() & 0x1F != 0x09)
        .collect();
    assert_eq!(
        SetControllerMode::decode_frame(n, &host[0]),
        Ok(SetControllerMode::TORQUE_PASSTHROUGH)
    );
    d.enable(&mut hil, &clock).unwrap();
    let host: Vec<_> = heard(&mut sniff)
        .into_iter()
        .filter(|f| f.raw_id() & 0x1F != 0x01 && f.raw_id() & 0x1F != 0x09)
        .collect();
    assert_eq!(
        SetInputTorque::decode_frame(n, &host[0]),
        Ok(SetInputTorque { torque: 0.0 })
    );
    assert_eq!(
        SetAxisState::decode_frame(n, &host[1]),
        Ok(SetAxisState {
            requested: AxisState::ClosedLoopControl
        })
    );
    assert_eq!(d.status().state, PowerState::On);
    d.command(&mut hil, 0.75).unwrap();
    let f = heard(&mut sniff).pop().unwrap();
    assert_eq!(
        SetInputTorque::decode_frame(n, &f),
        Ok(SetInputTorque { torque: -0.75 })
    );
    d.disable(&mut hil).unwrap();
    let f = heard(&mut sniff);
    assert_eq!(
        SetAxisState::decode_frame(n, &f[1]),
        Ok(SetAxisState {
            requested: AxisState::Idle
        })
    );
}

#[test]
fn odrive_estimates_rev_to_rad_and_nan_passed_on() {
    let n = od(2);
    let mut d = ODrive::new(ODriveConfig::new(n));
    let mut data = [0u8; 8];
    data[..4].copy_from_slice(&0.25f32.to_le_bytes());
    data[4..].copy_from_slice(&(-2.0f32).to_le_bytes());
    let f = CanFrame::standard(n.can_id(odrive::cmd::GET_ENCODER_ESTIMATES), &data).unwrap();
    assert!(d.handle_frame(&f, Duration::ZERO));
    let fb = d.feedback().unwrap();
    assert_eq!(fb.theta_mot, std::f64::consts::FRAC_PI_2);
    assert_eq!(fb.omega_mot, -2.0 * std::f64::consts::TAU);
    assert_eq!(fb.m_mot, None);
    data[..4].copy_from_slice(&f32::NAN.to_le_bytes());
    let f = CanFrame::standard(n.can_id(odrive::cmd::GET_ENCODER_ESTIMATES), &data).unwrap();
    d.handle_frame(&f, Duration::ZERO);
    assert!(d.feedback().unwrap().theta_mot.is_nan());
    assert_eq!(d.feedback().unwrap().seq, 2);
    // Another node's frames are not ours.
    let other = EncoderEstimates {
        position: 0.0,
        velocity: 0.0,
    }
    .encode(od(3))
    .unwrap();
    assert!(!d.handle_frame(&other, Duration::ZERO));
}

#[test]
fn virtual_odrive_position_offset_shifts_every_later_estimate() {
    let n = od(4);
    let bus = VirtualBus::new(SimClock::new(), 1);
    let mut wire = bus.add_node("odrive");
    let mut host = bus.add_node("host");
    let mut v = VirtualODrive::new(VirtualODriveConfig::new(n));
    let position = |host: &mut VirtualNode| {
        heard(host)
            .iter()
            .find_map(|f| EncoderEstimates::decode_frame(n, f).ok())
            .unwrap()
            .position
    };
    v.cycle(Duration::ZERO, 0.5, 0.0, &mut wire);
    assert!((position(&mut host) - 0.5).abs() < 1e-6);
    v.inject_position_offset(0.25);
    for k in 1..=2 {
        v.cycle(Duration::from_millis(k), 0.5, 0.0, &mut wire);
        assert!((position(&mut host) - 0.75).abs() < 1e-6, "cycle {k}");
    }
}

#[test]
fn odrive_bring_up_names_axis_errors_and_idles_a_running_axis() {
    let n = od(1);
    let hb = |e, s| {
        Heartbeat {
            axis_error: e,
            axis_state: s,
        }
        .encode(n)
        .unwrap()
    };
    let (clock, mut host) = scripted(&[hb(
        AxisError(AxisError::ENCODER_FAILED.0 | AxisError::OVER_TEMP.0),
        AxisState::Idle,
    )]);
    let mut d = ODrive::new(ODriveConfig::new(n));
    let e = d.bring_up(&mut host, &clock).unwrap_err();
    assert!(
        e.to_string().contains("encoder failed | over temperature"),
        "{e}"
    );

    let (clock, mut host) = scripted(&[
        hb(AxisError::NONE, AxisState::ClosedLoopControl),
        hb(AxisError::NONE, AxisState::Idle),
    ]);
    let mut d = ODrive::new(ODriveConfig::new(n));
    d.bring_up(&mut host, &clock).unwrap();
    assert_eq!(d.status().state, PowerState::Off);

    // RTR requests when configured.
    let bus = host.bus();
    let mut sniff = bus.add_node("sniffer");
    let mut d = ODrive::new(ODriveConfig {
        request_estimates: true,
        ..ODriveConfig::new(n)
    });
    d.command(&mut host, 0.0).unwrap();
    let f = heard(&mut sniff);
    assert!(f[1].is_remote_frame());
    assert_eq!(f[1].raw_id(), u32::from(n.can_id(0x09)));
}
