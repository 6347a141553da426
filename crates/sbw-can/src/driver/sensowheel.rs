//! The SENSO-Wheel host driver (normal mode, SPEC §8).
//!
//! # What goes on the bus
//!
//! | when | frame | why |
//! |---|---|---|
//! | every period | 0x201 [`Command`] torque `τ = −M_mot`, no friction, damping or spring | the setpoint; also feeds the drive's CAN watchdog; the drive answers 0x211 feedback |
//! | every [`control_every`](SensoWheelConfig::control_every) periods | 0x200 [`Control`] with the goal state (ON while enabled) | status poll; the drive answers 0x210 |
//! | bring-up / enable / disable | 0x200 one transition at a time | the drive's state machine OFF ⇄ READY ⇄ ON, quit-error from ERROR |
//!
//! The drive's own friction, damping and spring stay zero: the haptic
//! controller is the only source of feel, and the supervisor sees all of
//! it as torque. The CAN watchdog is never switched off
//! ([`Control::encode`] refuses); bring-up fails if the drive reports it
//! off.
//!
//! In the tick path the goal state is repeated, never a quit-error: an
//! error latched by the drive (its watchdog, an overcurrent) stays latched
//! until a new bring-up, which only the application triggers after the
//! supervisor was reset.

use std::time::Duration;

use super::{
    wait_for, DriveError, DriveFault, DriveKind, DriveStatus, Feedback, MotorDriver, Phase,
    PowerState, Tracked,
};
use crate::bus::CanBus;
use crate::clock::Clock;
use crate::codec::sensowheel::{
    Command, Control, DriveState, Feedback as FeedbackFrame, Mode, Status, Transition, FEEDBACK_ID,
    STATUS_ID,
};
use crate::CanFrame;

const NODE: &str = "SENSO-Wheel";

/// Settings of the SENSO-Wheel driver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensoWheelConfig {
    /// How long bring-up and enable wait for each status answer (default
    /// 100 ms).
    pub answer_timeout: Duration,
    /// How long bring-up looks for the drive at all (default 3 s): the
    /// first request is sent again every `answer_timeout` until an answer
    /// comes or this passes. A drive that is still booting when the host
    /// starts is normal on a bench; one that never answers is
    /// [`DriveError::NoAnswer`] after this long.
    pub bring_up_timeout: Duration,
    /// Send the control frame (status poll) every this many commands
    /// (default 10: a status every 10 ms at 1 kHz).
    pub control_every: u32,
    /// The link counts as lost when no status came for this long (default
    /// 35 ms: three polls and a half).
    pub status_timeout: Duration,
    /// End-stop position \[rad\], symmetric (default 450°, 2.5 turns lock to
    /// lock).
    pub end_stop: f64,
    /// Torque limit between the end stops, fraction of the rating (default
    /// 1.0).
    pub torque_limit: f64,
    /// Torque limit beyond the end stops (default 1.0).
    pub torque_limit_beyond: f64,
}

impl Default for SensoWheelConfig {
    fn default() -> Self {
        SensoWheelConfig {
            answer_timeout: Duration::from_millis(100),
            bring_up_timeout: Duration::from_secs(3),
            control_every: 10,
            status_timeout: Duration::from_millis(35),
            end_stop: 450f64.to_radians(),
            torque_limit: 1.0,
            torque_limit_beyond: 1.0,
        }
    }
}

/// The SENSO-Wheel driver; see the [module docs](self).
#[derive(Clone, Debug)]
pub struct SensoWheel {
    cfg: SensoWheelConfig,
    tracked: Tracked,
    last_raw: Option<Status>,
    commands: u32,
}

impl SensoWheel {
    /// A driver that has not talked to the drive yet.
    #[must_use]
    pub fn new(cfg: SensoWheelConfig) -> Self {
        SensoWheel {
            cfg,
            tracked: Tracked::new(),
            last_raw: None,
            commands: 0,
        }
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &SensoWheelConfig {
        &self.cfg
    }

    /// The last status frame as decoded (state, mode, watchdog, error word).
    #[must_use]
    pub fn raw_status(&self) -> Option<Status> {
        self.last_raw
    }

    fn control(&self, transition: Transition) -> Result<CanFrame, DriveError> {
        Ok(Control {
            transition,
            end_stop: self.cfg.end_stop,
            torque_limit: self.cfg.torque_limit,
            torque_limit_beyond: self.cfg.torque_limit_beyond,
            can_watchdog_off: false,
        }
        .encode()?)
    }

    fn goal(&self) -> Transition {
        match self.tracked.phase {
            Phase::Enabled => Transition::On,
            Phase::Up => Transition::Ready,
            Phase::Down | Phase::Disabled => Transition::Off,
        }
    }

    fn absorb_status(&mut self, s: Status, now: Duration) {
        self.last_raw = Some(s);
        let state = match s.state {
            DriveState::Off => PowerState::Off,
            DriveState::Ready => PowerState::Ready,
            DriveState::On => PowerState::On,
            DriveState::Error => PowerState::Error,
        };
        let fault = if !s.errors.is_empty() {
            Some(DriveFault::SensoErrors(s.errors))
        } else if s.mode != Mode::Normal || s.can_watchdog_off {
            Some(DriveFault::WrongMode)
        } else {
            None
        };
        self.tracked.report(state, fault, now);
    }

    /// Send `t` and wait for the status frame that answers it; with
    /// `search`, send it again every answer timeout until the bring-up
    /// timeout (the drive may still be booting, or have missed the frame).
    fn request(
        &mut self,
        bus: &mut dyn CanBus,
        clock: &dyn Clock,
        t: Transition,
        search: bool,
    ) -> Result<Status, DriveError> {
        let frame = self.control(t)?;
        let total = if search {
            self.cfg.bring_up_timeout.max(self.cfg.answer_timeout)
        } else {
            self.cfg.answer_timeout
        };
        let t0 = clock.now();
        let mut requests = 0u32;
        loop {
            let waited = clock.now().saturating_sub(t0);
            if waited >= total {
                return Err(DriveError::NoAnswer {
                    node: "SENSO-Wheel status 0x210",
                    node_id: None,
                    waited,
                    requests,
                });
            }
            bus.send(&frame)?;
            requests += 1;
            let wait = self.cfg.answer_timeout.min(total - waited);
            let got = wait_for(bus, clock, wait, |f, _| {
                (f.raw_id() == u32::from(STATUS_ID) && !f.is_extended())
                    .then(|| Status::decode_frame(f).ok())
                    .flatten()
            })?;
            if let Some(s) = got {
                self.absorb_status(s, clock.now());
                return Ok(s);
            }
        }
    }

    /// Walk the state machine to `goal`, one confirmed transition at a time.
    fn drive_to(
        &mut self,
        bus: &mut dyn CanBus,
        clock: &dyn Clock,
        goal: DriveState,
        first: Transition,
        search: bool,
    ) -> Result<(), DriveError> {
        let mut s = self.request(bus, clock, first, search)?;
        let mut quit_sent = false;
        // At most: quit-error, READY, ON, and one spare answer.
        for _ in 0..4 {
            if s.mode != Mode::Normal || s.can_watchdog_off {
                return Err(DriveError::DriveFault {
                    node: NODE,
                    fault: DriveFault::WrongMode,
                });
            }
            if s.state == DriveState::Error && quit_sent {
                return Err(DriveError::DriveFault {
                    node: NODE,
                    fault: DriveFault::SensoErrors(s.errors),
                });
            }
            match s.state.next_toward(goal) {
                None => return Ok(()),
                Some(t) => {
                    quit_sent |= t == Transition::QuitError;
                    s = self.request(bus, clock, t, false)?;
                }
            }
        }
        Err(DriveError::StateTimeout {
            node: NODE,
            wanted: match goal {
                DriveState::On => PowerState::On,
                DriveState::Ready => PowerState::Ready,
                _ => PowerState::Off,
            },
            last: self.tracked.status.state,
            waited: self.cfg.answer_timeout * 4,
        })
    }
}

impl MotorDriver for SensoWheel {
    fn kind(&self) -> DriveKind {
        DriveKind::SensoWheel
    }

    /// OFF (to learn the state; repeated every answer timeout until the
    /// drive answers, at most the bring-up timeout), quit a latched error
    /// once, then READY. Fails with [`DriveError::NoAnswer`] if no 0x210
    /// comes, with
    /// [`DriveError::DriveFault`] naming the error bits if an error does
    /// not clear on quit-error, or if the drive is not in normal mode with
    /// its watchdog armed.
    fn bring_up(&mut self, bus: &mut dyn CanBus, clock: &dyn Clock) -> Result<(), DriveError> {
        self.tracked.restart();
        // OFF is valid from every state but ERROR (which answers with its
        // error word): a safe first request that also reveals the state.
        self.drive_to(bus, clock, DriveState::Ready, Transition::Off, true)?;
        self.tracked.phase = Phase::Up;
        self.tracked.status.fault = None;
        Ok(())
    }

    /// A zero command first (so the watchdog sees traffic before torque is
    /// on), then READY → ON.
    fn enable(&mut self, bus: &mut dyn CanBus, clock: &dyn Clock) -> Result<(), DriveError> {
        self.tracked.check_up(NODE)?;
        bus.send(&Command::ZERO.encode()?)?;
        self.drive_to(bus, clock, DriveState::On, Transition::On, false)?;
        self.tracked.phase = Phase::Enabled;
        self.tracked.status.fault = None;
        self.commands = 0;
        Ok(())
    }

    fn handle_frame(&mut self, frame: &CanFrame, now: Duration) -> bool {
        let id = frame.raw_id();
        if frame.is_extended() || (id != u32::from(STATUS_ID) && id != u32::from(FEEDBACK_ID)) {
            return false;
        }
        if id == u32::from(STATUS_ID) {
            match Status::decode_frame(frame) {
                Ok(s) => self.absorb_status(s, now),
                Err(error) => {
                    self.tracked.status.fault = Some(DriveFault::BadFrame {
                        id: STATUS_ID,
                        error,
                    });
                }
            }
        } else {
            match FeedbackFrame::decode_frame(frame) {
                // The drive reports its own torque τ; M_mot = −τ.
                Ok(fb) => self
                    .tracked
                    .sample(fb.position, fb.rate, Some(-fb.torque), now),
                Err(error) => {
                    self.tracked.status.fault = Some(DriveFault::BadFrame {
                        id: FEEDBACK_ID,
                        error,
                    });
                }
            }
        }
        true
    }

    fn command(&mut self, bus: &mut dyn CanBus, m_mot: f64) -> Result<(), DriveError> {
        // The drive applies τ in its positive direction; M_mot resists
        // positive motion (eq. 2), so τ = −M_mot.
        let frame = Command {
            torque: -m_mot,
            ..Command::ZERO
        }
        .encode()?;
        bus.send(&frame)?;
        self.commands = self.commands.wrapping_add(1);
        if self.cfg.control_every > 0 && self.commands.is_multiple_of(self.cfg.control_every) {
            bus.send(&self.control(self.goal())?)?;
        }
        Ok(())
    }

    tracked_accessors!();

    fn status_timeout(&self) -> Duration {
        self.cfg.status_timeout
    }

    fn disable(&mut self, bus: &mut dyn CanBus) -> Result<(), DriveError> {
        self.tracked.phase = Phase::Disabled;
        bus.send(&Command::ZERO.encode()?)?;
        bus.send(&self.control(Transition::Off)?)?;
        Ok(())
    }
}
