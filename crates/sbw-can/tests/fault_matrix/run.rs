//! One fault at one moment on one drive: run it, measure it, check it
//! against its bound; and the fault-free run it is compared with.

use std::collections::HashMap;
use std::time::Duration;

use sbw_can::codec::odrive::AxisError;
use sbw_can::codec::sensowheel::ErrorFlags;
use sbw_can::driver::DriveKind;
use sbw_can::hil::VirtualDrive;
use sbw_can::supervisor::{SafeState, SupervisorConfig, TripReason};
use sbw_core::control::{Kind, Limits};

use crate::bench::Bench;
use crate::catalogue::{Expect, Fault};
use crate::moment::Moment;

/// Periods observed from the injection on.
pub const RUN: usize = 600;
/// Periods more for a fault that latched late, until its safe state.
pub const TAIL: usize = 400;

/// The controller's and the drive's torque limit \[Nm\].
pub fn m_max() -> f64 {
    Limits::default().m_max
}

/// The fault-free run from the injection period on: the applied torque per
/// period, and the state at the injection.
pub struct Reference {
    pub torque: Vec<f64>,
    /// `(M_mot applied, ω_mot, θ_mot, M_tb)` in the period before the
    /// injection.
    pub at_injection: (f64, f64, f64, f64),
}

#[derive(Default)]
pub struct References(HashMap<(DriveKind, Moment), Reference>);

impl References {
    pub fn get(&mut self, d: DriveKind, m: Moment) -> &Reference {
        self.0.entry((d, m)).or_insert_with(|| {
            let mut b = Bench::running(d, m);
            let l = b.last();
            let at_injection = (
                l.m_mot_applied,
                l.plant.omega_mot,
                l.plant.theta_mot,
                l.plant.m_tb,
            );
            let mut torque = Vec::with_capacity(RUN + TAIL);
            for _ in 0..RUN + TAIL {
                let r = b.tick();
                assert_eq!(
                    r.state,
                    SafeState::Running,
                    "{d} {m:?} fault-free: {:?}",
                    r.fault
                );
                torque.push(b.last().m_mot_applied);
            }
            if m.switch().is_some() {
                assert_eq!(b.s.controller().inner().active(), Kind::Torque, "{d} {m:?}");
            }
            Reference {
                torque,
                at_injection,
            }
        })
    }
}

/// What one run gave.
pub struct Cell {
    pub moment: Moment,
    pub expect: Expect,
    /// The bound, in words.
    pub bound: String,
    /// ms from the injection, and what latched.
    pub detected: Option<(u64, String)>,
    /// ms from the injection to the onset of a limit cycle: the first
    /// period whose step exceeds the fault-free run's largest plus the
    /// margin (`ToleratedOrDetected` only).
    pub onset: Option<u64>,
    /// ms from the injection to the period from which on the applied
    /// torque is exactly zero and the drive disabled.
    pub safe: Option<u64>,
    /// The largest |applied torque| from the injection to the safe state
    /// (the whole run when none), and the fault-free run's in the same
    /// window.
    pub peak: f64,
    pub ref_peak: f64,
    /// The largest |applied − fault-free| in that window.
    pub dev: f64,
    /// The largest change of the applied torque from one period to the
    /// next in that window, and the fault-free run's.
    pub step: f64,
    pub ref_step: f64,
    /// The applied torque when the fault latched.
    pub m_det: f64,
    /// |torque| the ramp starts from: the larger of the applied one and
    /// the last command sent before the fault latched.
    pub ramp_from: f64,
    pub end: String,
    pub after: String,
    pub errs: Vec<String>,
}

impl Cell {
    fn new(moment: Moment, expect: Expect, bound: String) -> Cell {
        Cell {
            moment,
            expect,
            bound,
            detected: None,
            onset: None,
            safe: None,
            peak: 0.0,
            ref_peak: 0.0,
            dev: 0.0,
            step: 0.0,
            ref_step: 0.0,
            m_det: 0.0,
            ramp_from: 0.0,
            end: String::new(),
            after: String::new(),
            errs: Vec::new(),
        }
    }

    pub fn ok(&self) -> bool {
        self.errs.is_empty()
    }
}

/// Peak, distance and largest step of `torque` against `reference` over
/// the first `window` periods (the step from the period before the
/// injection, `m_prev`, on).
fn measure(c: &mut Cell, torque: &[f64], reference: &[f64], m_prev: f64, window: usize) {
    let (mut prev, mut prev_ref) = (m_prev, m_prev);
    for (m, m_ref) in torque.iter().zip(reference).take(window) {
        c.peak = c.peak.max(m.abs());
        c.ref_peak = c.ref_peak.max(m_ref.abs());
        c.dev = c.dev.max((m - m_ref).abs());
        c.step = c.step.max((m - prev).abs());
        c.ref_step = c.ref_step.max((m_ref - prev_ref).abs());
        prev = *m;
        prev_ref = *m_ref;
    }
}

/// From the per-period applied torque and "safe" flags: the first period
/// from which every later one is safe.
fn safe_from(safe: &[bool]) -> Option<usize> {
    let n = safe.iter().rev().take_while(|s| **s).count();
    (n > 0).then(|| safe.len() - n)
}

/// The time to the safe state a latched fault may take: the ramp from the
/// torque at detection at the supervisor's slope, plus the bus's one-period
/// delay and one for rounding, plus what the fault itself delays the
/// commands by; on a dead bus the drive's own watchdog.
fn safe_bound(r: &TripReason, drive: DriveKind, det: u64, ramp_from: f64, late: u64) -> u64 {
    let slope = SupervisorConfig::default().ramp_slope;
    match (r, drive) {
        (TripReason::Bus(_), DriveKind::SensoWheel) => 10 + 2,
        (TripReason::Bus(_), DriveKind::ODrive) => 200 + 2,
        _ => det + (ramp_from / (slope * 1e-3)).ceil() as u64 + 2 + late,
    }
}

pub fn run(f: &Fault, drive: DriveKind, moment: Moment, refs: &mut References) -> Cell {
    if f.host_stops {
        return host_stops(drive, moment, refs);
    }
    let expect = (f.expect)(moment);
    let margin = moment.peak_margin();
    let bound = match expect {
        Expect::Tolerated => "no fault; peak, step ≤ fault-free + m".to_string(),
        Expect::Trips { bound_ms, .. } => {
            format!("≤ {bound_ms} ms; safe ≤ ramp; peak ≤ fault-free + m")
        }
        Expect::Unsupervised => "peak ≤ M_max; a consequence fault: safe ≤ ramp".to_string(),
        Expect::ToleratedOrDetected { bound_ms, .. } => format!(
            "no fault, peak and step ≤ fault-free + m; or latched ≤ {bound_ms} ms after the onset, safe ≤ ramp"
        ),
    };
    let reference = refs.get(drive, moment).torque.clone();
    let mut c = Cell::new(moment, expect, bound);
    let mut detected: Option<(u64, TripReason)> = None;
    let mut b = Bench::running(drive, moment);
    let t0 = b.s.bus().rig().next_tick();
    let m_prev = b.last().m_mot_applied;
    let ms = |d: Duration| d.saturating_sub(t0).as_millis() as u64;
    (f.inject)(&mut b);
    let mut torque = Vec::with_capacity(RUN + TAIL);
    let mut safe = Vec::with_capacity(RUN + TAIL);
    let mut safe_for = 0;
    let mut sent = m_prev;
    // RUN periods; a fault latched late gets the tail to reach its safe
    // state (and 10 periods of it).
    while torque.len() < RUN || (detected.is_some() && safe_for < 10 && torque.len() < RUN + TAIL) {
        let r = b.tick();
        let last = b.last();
        if let (None, Some(fault)) = (detected, r.fault) {
            detected = Some((ms(r.at), fault.reason));
            // The ramp starts from the supervisor's last command; the drive
            // may apply something else (a late command).
            c.m_det = last.m_mot_applied;
            c.ramp_from = last.m_mot_applied.abs().max(sent.abs());
        }
        sent = r.sent.unwrap_or(sent);
        let s = last.m_mot_applied == 0.0 && b.drive_disabled();
        safe_for = if s { safe_for + 1 } else { 0 };
        torque.push(last.m_mot_applied);
        safe.push(s);
    }
    let safe_at = safe_from(&safe);
    c.safe = safe_at.map(|k| ms(t0 + Duration::from_millis(k as u64)));
    c.detected = detected.map(|(at, r)| (at, r.to_string()));
    let window = match (detected, safe_at) {
        (Some(_), Some(k)) => k + 1,
        _ => torque.len(),
    };
    measure(&mut c, &torque, &reference, m_prev, window);
    c.end = format!("{}, drive {}", b.s.supervisor().state(), b.drive_state());

    match expect {
        Expect::Tolerated => {
            if let Some((_, r)) = &detected {
                c.errs.push(format!("expected no fault, got {r}"));
            }
            if c.peak > c.ref_peak + margin {
                c.errs.push(format!(
                    "peak {:.2} Nm > fault-free {:.2} + {margin} Nm",
                    c.peak, c.ref_peak
                ));
            }
            if c.step > c.ref_step + margin {
                c.errs.push(format!(
                    "step {:.2} Nm > fault-free {:.2} + {margin} Nm",
                    c.step, c.ref_step
                ));
            }
        }
        Expect::Trips { reason, bound_ms } => match detected {
            None => c.errs.push("no fault latched".into()),
            Some((at, r)) => {
                if !reason(&r) {
                    c.errs.push(format!("wrong reason: {r}"));
                }
                if at > bound_ms {
                    c.errs
                        .push(format!("detected after {at} ms > {bound_ms} ms"));
                }
                if c.peak > c.ref_peak + margin {
                    c.errs.push(format!(
                        "peak {:.2} Nm > fault-free {:.2} + {margin} Nm",
                        c.peak, c.ref_peak
                    ));
                }
            }
        },
        Expect::Unsupervised => {}
        Expect::ToleratedOrDetected { reason, bound_ms } => {
            // The onset: the first step beyond the fault-free run's largest
            // (over the whole run) plus the margin.
            let mut prev_ref = m_prev;
            let mut ref_step = 0.0f64;
            for m in &reference {
                ref_step = ref_step.max((m - prev_ref).abs());
                prev_ref = *m;
            }
            let mut prev = m_prev;
            for (k, m) in torque.iter().enumerate().take(window) {
                if (m - prev).abs() > ref_step + margin {
                    c.onset = Some(k as u64);
                    break;
                }
                prev = *m;
            }
            match detected {
                None => {
                    if c.peak > c.ref_peak + margin {
                        c.errs.push(format!(
                            "not detected, peak {:.2} Nm > fault-free {:.2} + {margin} Nm",
                            c.peak, c.ref_peak
                        ));
                    }
                    if c.step > c.ref_step + margin {
                        c.errs.push(format!(
                            "not detected, step {:.2} Nm > fault-free {:.2} + {margin} Nm",
                            c.step, c.ref_step
                        ));
                    }
                }
                Some((at, r)) => {
                    if !reason(&r) {
                        c.errs.push(format!("wrong reason: {r}"));
                    }
                    match c.onset {
                        Some(on) if at > on + bound_ms => c.errs.push(format!(
                            "latched {} ms after the onset > {bound_ms} ms",
                            at - on
                        )),
                        Some(_) => {}
                        None => c.errs.push(format!("latched ({r}) without a limit cycle")),
                    }
                }
            }
        }
    }
    if c.peak > m_max() + 1e-9 {
        c.errs.push(format!("peak {:.3} Nm beyond M_max", c.peak));
    }
    if let Some((at, r)) = detected {
        check_safe_state(&mut c, &mut b, f, drive, at, r);
    }
    c
}

/// After a latched fault: the safe state in time, latched after the cause
/// went away, and only a reset and a new bring-up restart the loop.
fn check_safe_state(
    c: &mut Cell,
    b: &mut Bench,
    f: &Fault,
    drive: DriveKind,
    at: u64,
    r: TripReason,
) {
    let limit = safe_bound(&r, drive, at, c.ramp_from, f.command_delay_ms);
    match c.safe {
        Some(z) if z <= limit => {}
        Some(z) => c.errs.push(format!("safe state after {z} ms > {limit} ms")),
        None => c.errs.push("never torque-free and disabled".into()),
    }
    if b.s.supervisor().state() != SafeState::Disabled {
        c.errs
            .push(format!("supervisor {}", b.s.supervisor().state()));
    }
    if !b.drive_disabled() {
        c.errs.push(format!("drive still on: {}", b.drive_state()));
    }
    (f.restore)(b);
    for _ in 0..200 {
        b.tick();
    }
    let still = b.s.supervisor().fault().is_some()
        && b.s.supervisor().state() == SafeState::Disabled
        && b.last().m_mot_applied == 0.0;
    if !still {
        c.errs
            .push("fault did not stay latched after the cause went away".into());
    }
    b.s.reset();
    c.after = match b.s.start(&b.clock) {
        Ok(()) => {
            let mut ok = true;
            for _ in 0..100 {
                ok &= b.tick().state == SafeState::Running;
            }
            if !ok {
                c.errs.push("did not run after reset".into());
            }
            "latched; runs after reset".into()
        }
        Err(e) => format!("latched; restart refused: {e}"),
    };
}

/// The host stops (a crash): the rig runs on, the drive's watchdog must
/// remove the torque within its timeout plus one period.
fn host_stops(drive: DriveKind, moment: Moment, refs: &mut References) -> Cell {
    let bound = match drive {
        DriveKind::SensoWheel => 10 + 1,
        DriveKind::ODrive => 200 + 1,
    };
    let reference = refs.get(drive, moment).torque.clone();
    let mut c = Cell::new(
        moment,
        Expect::Trips {
            reason: |_| true,
            bound_ms: bound,
        },
        format!("drive watchdog ≤ {bound} ms; safe ≤ {bound} ms; peak ≤ the held command"),
    );
    let mut b = Bench::running(drive, moment);
    let t0 = b.s.bus().rig().next_tick();
    let m_prev = b.last().m_mot_applied;
    let ms = |x: Duration| x.saturating_sub(t0).as_millis() as u64;
    let mut tripped = None;
    let mut safe = Vec::with_capacity(RUN);
    let mut torque = Vec::with_capacity(RUN);
    for _ in 0..RUN {
        let t = b.s.bus().rig().next_tick();
        b.clock.advance_to(t);
        b.hil().rig_mut().run_until(t);
        let last = b.last();
        let err = match b.s.bus().rig().drive() {
            VirtualDrive::SensoWheel(w) => w.errors().contains(ErrorFlags::CAN_WATCHDOG),
            VirtualDrive::ODrive(o) => o.error().contains(AxisError::WATCHDOG_TIMER_EXPIRED),
        };
        if err && tripped.is_none() {
            tripped = Some(ms(last.at));
        }
        torque.push(last.m_mot_applied);
        safe.push(last.m_mot_applied == 0.0 && b.drive_disabled());
    }
    let safe_at = safe_from(&safe);
    c.safe = safe_at.map(|k| ms(t0 + Duration::from_millis(k as u64)));
    let window = safe_at.map_or(RUN, |k| k + 1);
    measure(&mut c, &torque, &reference, m_prev, window);
    c.m_det = torque.first().copied().unwrap_or(0.0);
    match tripped {
        Some(t) if t <= bound => {}
        other => c
            .errs
            .push(format!("watchdog at {other:?} ms, bound {bound} ms")),
    }
    match c.safe {
        Some(z) if z <= bound => {}
        other => c
            .errs
            .push(format!("safe state at {other:?} ms, bound {bound} ms")),
    }
    // The drive holds the last command until its watchdog: no more than
    // it had.
    if c.peak > c.m_det.abs() + 1e-9 {
        c.errs.push(format!(
            "peak {:.2} Nm above the held {:.2}",
            c.peak, c.m_det
        ));
    }
    c.detected = tripped.map(|t| (t, "the drive's watchdog".to_string()));
    c.end = format!("drive {}", b.drive_state());
    c.after = "latched in the drive until quit-error / bring-up".into();
    c
}
