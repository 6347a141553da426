//! Every drive feedback frame is checked for plausibility as it arrives,
//! not only the period's latest one.
//!
//! The case, as the SocketCAN VM step produced it: another node puts a
//! SENSO-Wheel 0x211 feedback frame with a stale position (720°) on the
//! bus, and the wheel's own answer follows it within the same host period.
//! The period's [`Observation`](sbw_can::supervisor::Observation) carries
//! only the latest sample, so a check there never sees the stale one.
//! Here frames are injected from a third node just before a period; the
//! rig runs its period (and the wheel answers) when the host first reads,
//! so the wheel's answer comes after them, as in the VM. The session must
//! latch [`TripReason::AngleJump`] in that period. Without the per-frame
//! check (`Supervisor::feedback_frame`) both trip tests fail: the fault
//! stays `None`.

use sbw_can::bus::{CanBus, VirtualBus};
use sbw_can::clock::SimClock;
use sbw_can::codec::sensowheel::{DriveState, ErrorFlags, Feedback as FeedbackFrame, Mode, Status};
use sbw_can::codec::torque_sensor::TorqueSensorConfig;
use sbw_can::driver::{MotorDriver, SensoWheel, SensoWheelConfig};
use sbw_can::hil::{HilBus, PlantSim, PlantStart, VirtualDrive, VirtualSensoWheel};
use sbw_can::session::Session;
use sbw_can::status::DriveFault;
use sbw_can::supervisor::{SafeState, SupervisorConfig, TripReason};
use sbw_can::CanFrame;
use sbw_core::control::{Haptic, Kind, Limits};
use sbw_core::excitation::Excitation;
use sbw_core::params::Params;
use sbw_core::plant::Config;
use sbw_core::sim::Options;

/// The stale position: 720° (12.6 rad), as the VM step's injection.
const STALE: f64 = 4.0 * core::f64::consts::PI;

/// Run 300 healthy periods, then inject `frames(last θ_mot)` from another
/// node and run one more period; the state and fault after it.
fn inject(frames: impl Fn(f64) -> Vec<f64>) -> (SafeState, Option<TripReason>) {
    inject_frames(|theta| {
        frames(theta)
            .into_iter()
            .map(|position| {
                FeedbackFrame {
                    position,
                    rate: 0.0,
                    torque: 0.0,
                }
                .encode()
                .unwrap()
            })
            .collect()
    })
}

/// [`inject`] with any frames.
fn inject_frames(frames: impl Fn(f64) -> Vec<CanFrame>) -> (SafeState, Option<TripReason>) {
    let p = Params::rig();
    let opts = Options::default();
    let ex = Excitation::Sine {
        amplitude: 0.3,
        hz: 0.5,
    };
    let plant = PlantSim::new(&p, Config::Impedance, ex, 7, &opts).unwrap();
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), 7);
    let mut intruder = bus.add_node("intruder");
    let wheel = VirtualDrive::SensoWheel(VirtualSensoWheel::new(Default::default()));
    let sensor = TorqueSensorConfig::DEFAULT;
    let hil = HilBus::new(&bus, plant, wheel, Some(sensor), PlantStart::OnEnable).unwrap();
    let h = Haptic::<f64>::try_new(&p, &Limits::default(), Kind::OpenLoop).unwrap();
    let driver = SensoWheel::new(SensoWheelConfig::default());
    let mut s = Session::new(hil, driver, h, SupervisorConfig::default(), Some(sensor)).unwrap();
    s.start(&clock).unwrap();
    for _ in 0..300 {
        let t = s.bus().rig().next_tick();
        clock.advance_to(t);
        let r = s.tick(t);
        assert_eq!(r.state, SafeState::Running, "{:?}", r.fault);
    }
    let last = s.driver().feedback().expect("feedback after 300 periods");
    let t = s.bus().rig().next_tick();
    clock.advance_to(t);
    // The rig runs this period, and the wheel answers, when the host
    // first reads the bus: the wheel's good answer follows these.
    for f in frames(last.theta_mot) {
        intruder.send(&f).unwrap();
    }
    let r = s.tick(t);
    (r.state, r.fault.map(|f| f.reason))
}

/// The stale frame, then a copy of the last good sample, then the wheel.
#[test]
fn a_stale_frame_followed_by_a_good_one_trips() {
    let (state, fault) = inject(|theta| vec![theta + STALE, theta]);
    assert_eq!(fault, Some(TripReason::AngleJump));
    assert_eq!(state, SafeState::Ramping);
}

/// The VM step's case: the stale frame, then the wheel's answer.
#[test]
fn a_stale_frame_alone_trips() {
    let (_, fault) = inject(|theta| vec![theta + STALE]);
    assert_eq!(fault, Some(TripReason::AngleJump));
}

/// The control: the same injection with plausible positions only (a
/// duplicate of the last answer, twice) does not trip, so the trips above
/// come from the stale position, not from the extra frames.
#[test]
fn plausible_extra_frames_do_not_trip() {
    let (state, fault) = inject(|theta| vec![theta, theta]);
    assert_eq!(fault, None);
    assert_eq!(state, SafeState::Running);
}

/// The SocketCAN VM step's `wrong-dlc-211` case, as it failed once in CI:
/// a 2-byte 0x211 from another node, then a good 0x210 status frame in
/// the same period. The status used to overwrite the driver's `BadFrame`
/// report before the supervisor saw it (no fault); the bad frame must
/// trip.
#[test]
fn a_bad_frame_followed_by_a_good_status_trips() {
    let (state, fault) = inject_frames(|_| {
        let status = Status {
            state: DriveState::On,
            mode: Mode::Normal,
            can_watchdog_off: false,
            errors: ErrorFlags::NONE,
        };
        vec![
            CanFrame::standard(0x211, &[1, 2]).unwrap(),
            status.encode().unwrap(),
        ]
    });
    assert!(
        matches!(
            fault,
            Some(TripReason::Drive(DriveFault::BadFrame { id: 0x211, .. }))
        ),
        "{state:?} {fault:?}"
    );
}
