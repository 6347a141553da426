//! A firmware-shaped user of `sbw-core` and `sbw-can`: build the torque
//! controller (13) and the safety supervisor once at start-up, then run
//! one control period per loop iteration, as a 1 kHz timer interrupt
//! would.
//!
//! Not a board support package: there is no vector table and no peripheral
//! access; the drive's feedback and the torque sensor's frame are read
//! through `core::hint::black_box` (so the compiler cannot constant-fold
//! the loop) and the command is written the same way. What it shows is
//! what the controller and the supervisor cost in flash and that both link
//! for `thumbv7em-none-eabihf` without `std`, an allocator or `unsafe`
//! beyond the exported entry symbol.
//!
//! One period ([`supervised_period`]): the torque sensor's E2E-protected
//! frame through its receiver, the supervisor's checks on feedback, status
//! and sensor, the controller on the supervisor's measurement, and the
//! supervisor's limit on the command (the ramp to zero after a trip).
//!
//! Budget of the controller's share, [`control_period`]: one
//! `TorqueControl::<f32>::step` — two SVF sections of `G_ref⁻¹F` (9), the
//! PI law (13), saturation and anti-windup; no `f64`, no division, no
//! libm call.

#![no_std]
#![no_main]

use core::convert::Infallible;
use core::hint::black_box;
use core::panic::PanicInfo;
use core::time::Duration;

use sbw_can::codec::torque_sensor::{TorqueSensorConfig, TorqueSensorReceiver};
use sbw_can::status::{DriveStatus, Feedback, PowerState};
use sbw_can::supervisor::{
    ObservationOf, Output, SafeState, SensorCycle, SupervisorConfig, SupervisorOf,
};
use sbw_core::control::{Controller, Limits, Measurement, TorqueControl};
use sbw_core::params::Params;

/// No operating system: a bus fault here has no I/O variant.
type Supervisor = SupervisorOf<Infallible>;

/// The loop period.
const TS: Duration = Duration::from_millis(1);

/// A panic halts the core; `step`, `observe` and `limit` themselves never
/// panic (the crates' contract), only a failing start-up could get here.
#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    loop {
        core::hint::spin_loop();
    }
}

/// The controller's share of a period: measurement in, saturated motor
/// torque out \[Nm\]. Kept out of line so its size is visible in the
/// symbol table.
#[inline(never)]
fn control_period(c: &mut TorqueControl<f32>, m: &Measurement<f32>) -> f32 {
    c.step(m)
}

/// One 1 kHz period: the supervisor checks `o`, the controller steps on
/// the supervisor's measurement while it runs, the supervisor limits the
/// command. Out of line, like [`control_period`].
#[inline(never)]
fn supervised_period(
    c: &mut TorqueControl<f32>,
    s: &mut Supervisor,
    o: &ObservationOf<Infallible>,
) -> Output {
    s.observe(o);
    let command = match s.measurement() {
        Some((theta_mot, m_tb)) if s.state() == SafeState::Running => {
            control_period(c, &Measurement::new(theta_mot as f32, m_tb as f32))
        }
        _ => 0.0,
    };
    s.limit(f64::from(command))
}

// `no_mangle` makes this the `_start` symbol the linker enters (the
// `unsafe_code` lint flags `no_mangle` because exported symbols can clash);
// nothing else in the crate is unsafe.
#[allow(unsafe_code)]
#[no_mangle]
/// Entry point: design the controller and set up the supervisor and the
/// torque sensor's receiver, then run control periods forever.
pub extern "C" fn _start() -> ! {
    let p = Params::start();
    let limits = Limits {
        quantum: Some(Limits::SENSO_QUANTUM),
        ..Limits::default()
    };
    let Ok(mut c) = TorqueControl::<f32>::try_new(&p, &limits) else {
        panic!("invalid parameters")
    };
    let Ok(mut s) = Supervisor::new(SupervisorConfig {
        ts: TS,
        ..SupervisorConfig::default()
    }) else {
        panic!("invalid supervisor settings")
    };
    let sensor = TorqueSensorConfig::DEFAULT;
    let Ok(mut receiver) = TorqueSensorReceiver::new(sensor) else {
        panic!("invalid torque-sensor settings")
    };
    let sensor_id = u32::from(sensor.id.as_raw());
    let mut now = Duration::ZERO;
    let mut seq = 0u32;
    loop {
        now = now.saturating_add(TS);
        seq = seq.wrapping_add(1);
        // The drive's feedback (θ_mot [rad], ω_mot [rad/s]) and status.
        let feedback = Feedback {
            theta_mot: black_box(0.0),
            omega_mot: black_box(0.0),
            m_mot: None,
            at: now,
            seq,
        };
        let status = DriveStatus {
            state: PowerState::On,
            fault: None,
            updated_at: Some(now),
        };
        // The torque sensor's frame (M_tb, alive counter, CRC).
        let frame: [u8; 8] = black_box([0; 8]);
        let mut cycle = SensorCycle::NONE;
        cycle.add(&receiver.receive_raw(Some((sensor_id, &frame))));
        let o = ObservationOf {
            feedback: Some(feedback),
            status: Some((status, 3 * TS)),
            sensor: Some(cycle),
            ..ObservationOf::at(now)
        };
        let out = supervised_period(&mut c, &mut s, &o);
        black_box((out.m_mot, out.send, out.disable));
    }
}
