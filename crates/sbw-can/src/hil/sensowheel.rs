//! A virtual SENSO-Wheel: the drive's side of normal mode.
//!
//! | receives | does | answers |
//! |---|---|---|
//! | 0x200 control | applies the transition by the drive's state machine ([`DriveState::apply`]); a forbidden one latches ERROR with `INVALID_COMMAND`; in ERROR only quit-error is heard (→ OFF, or ERROR again while an injected persistent error remains) | 0x210 status |
//! | 0x201 command | stores torque, friction, damping, stiffness; feeds the CAN watchdog | — |
//! | (every 1 ms cycle) | | 0x211 feedback: position, rate, the torque it applies |
//! | (watchdog) | READY or ON and no 0x201 for [`watchdog_timeout`](VirtualSensoWheelConfig::watchdog_timeout): ERROR with `CAN_WATCHDOG` (0x0080), torque off | 0x210 status, unsolicited |
//!
//! Torque reaches the motor only in ON: the commanded `τ` minus the drive's
//! own passive elements (`friction · sign(ω) + damping · ω + stiffness · θ`),
//! clipped to `torque_limit ×` the rating. An undecodable frame with a
//! control or command id latches `INVALID_COMMAND`.

use std::time::Duration;

use crate::bus::CanBus;
use crate::codec::sensowheel::{
    Command, Control, DriveState, ErrorFlags, Feedback, Mode, Status, COMMAND_ID, CONTROL_ID,
};
use crate::CanFrame;

/// Settings of the virtual SENSO-Wheel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VirtualSensoWheelConfig {
    /// Command silence that trips the watchdog (default 10 ms).
    pub watchdog_timeout: Duration,
    /// The drive's rated torque \[Nm\] (default 7.5); the control frame's
    /// torque limit is a fraction of it.
    pub rated_torque: f64,
}

impl Default for VirtualSensoWheelConfig {
    fn default() -> Self {
        VirtualSensoWheelConfig {
            watchdog_timeout: Duration::from_millis(10),
            rated_torque: 7.5,
        }
    }
}

/// The drive's protocol state; see the [module docs](self).
#[derive(Clone, Copy, Debug)]
pub struct VirtualSensoWheel {
    cfg: VirtualSensoWheelConfig,
    state: DriveState,
    errors: ErrorFlags,
    persistent: ErrorFlags,
    watchdog_off: bool,
    command: Command,
    torque_limit: f64,
    last_command: Option<Duration>,
    silent: bool,
    position_offset: f64,
    applied: f64,
}

impl VirtualSensoWheel {
    /// A drive in OFF, no error, zero command.
    #[must_use]
    pub fn new(cfg: VirtualSensoWheelConfig) -> Self {
        VirtualSensoWheel {
            cfg,
            state: DriveState::Off,
            errors: ErrorFlags::NONE,
            persistent: ErrorFlags::NONE,
            watchdog_off: false,
            command: Command::ZERO,
            torque_limit: 1.0,
            last_command: None,
            silent: false,
            position_offset: 0.0,
            applied: 0.0,
        }
    }

    /// The drive's state.
    #[must_use]
    pub fn state(&self) -> DriveState {
        self.state
    }

    /// The error word.
    #[must_use]
    pub fn errors(&self) -> ErrorFlags {
        self.errors
    }

    /// The motor torque `M_mot` (paper sign) applied in the last cycle.
    #[must_use]
    pub fn applied(&self) -> f64 {
        self.applied
    }

    /// Stop answering and sending anything (a drive that is off the bus or
    /// not powered).
    pub fn set_silent(&mut self, silent: bool) {
        self.silent = silent;
    }

    /// Latch an error now (e.g. `OVERTEMPERATURE`); with `persistent` it
    /// survives quit-error until [`clear_persistent`](Self::clear_persistent).
    pub fn inject_error(&mut self, flags: ErrorFlags, persistent: bool) {
        self.errors = self.errors | flags;
        if persistent {
            self.persistent = self.persistent | flags;
        }
        self.state = DriveState::Error;
    }

    /// The cause of a persistent error went away.
    pub fn clear_persistent(&mut self) {
        self.persistent = ErrorFlags::NONE;
    }

    /// Add `offset` \[rad\] to every position reported from now on (an
    /// encoder glitch).
    pub fn inject_position_offset(&mut self, offset: f64) {
        self.position_offset += offset;
    }

    fn status(&self) -> Status {
        Status {
            state: self.state,
            mode: Mode::Normal,
            can_watchdog_off: self.watchdog_off,
            errors: self.errors,
        }
    }

    fn send_status(&self, bus: &mut dyn CanBus) {
        if let Ok(f) = self.status().encode() {
            // A drive does not stop for a full transmit queue.
            let _ = bus.send(&f);
        }
    }

    fn trip(&mut self, flags: ErrorFlags, bus: &mut dyn CanBus) {
        let was = self.state;
        self.errors = self.errors | flags;
        self.state = DriveState::Error;
        if was != DriveState::Error && !self.silent {
            self.send_status(bus);
        }
    }

    /// Handle one received frame (answers on `bus`).
    pub fn handle(&mut self, frame: &CanFrame, now: Duration, bus: &mut dyn CanBus) {
        if self.silent || frame.is_extended() {
            return;
        }
        let id = frame.raw_id();
        if id == u32::from(CONTROL_ID) {
            match Control::decode_frame(frame) {
                Ok(c) => self.control(c, now, bus),
                Err(_) => self.trip(ErrorFlags::INVALID_COMMAND, bus),
            }
            self.send_status(bus);
        } else if id == u32::from(COMMAND_ID) {
            match Command::decode_frame(frame) {
                Ok(c) => {
                    self.command = c;
                    self.last_command = Some(now);
                }
                Err(_) => self.trip(ErrorFlags::INVALID_COMMAND, bus),
            }
        }
    }

    fn control(&mut self, c: Control, now: Duration, bus: &mut dyn CanBus) {
        self.watchdog_off = c.can_watchdog_off;
        self.torque_limit = c.torque_limit;
        if self.state == DriveState::Error {
            if c.transition == crate::codec::sensowheel::Transition::QuitError {
                self.errors = self.persistent;
                if self.errors.is_empty() {
                    self.state = DriveState::Off;
                }
            }
            return;
        }
        match self.state.apply(c.transition) {
            Ok(next) => {
                if self.state == DriveState::Off && next != DriveState::Off {
                    // Power stage on: the watchdog starts counting now.
                    self.last_command = Some(now);
                }
                self.state = next;
            }
            Err(_) => self.trip(ErrorFlags::INVALID_COMMAND, bus),
        }
    }

    /// The cyclic part of one 1 ms cycle: the watchdog, then the feedback
    /// of the reading `theta` \[rad\] and rate `omega` \[rad/s\]; returns the
    /// motor torque `M_mot` (paper sign) to apply this cycle.
    pub fn cycle(&mut self, now: Duration, theta: f64, omega: f64, bus: &mut dyn CanBus) -> f64 {
        let powered = matches!(self.state, DriveState::Ready | DriveState::On);
        if powered && !self.watchdog_off {
            let last = self.last_command.unwrap_or(now);
            if now.saturating_sub(last) > self.cfg.watchdog_timeout {
                self.trip(ErrorFlags::CAN_WATCHDOG, bus);
            }
        }
        let tau = if self.state == DriveState::On {
            let c = &self.command;
            let passive = c.friction * omega.signum() * f64::from(u8::from(omega != 0.0))
                + c.damping * omega
                + c.stiffness * theta;
            let lim = self.torque_limit * self.cfg.rated_torque;
            (c.torque - passive).clamp(-lim, lim)
        } else {
            0.0
        };
        if !self.silent {
            let fb = Feedback {
                position: theta + self.position_offset,
                rate: omega,
                torque: tau,
            };
            if let Ok(f) = fb.encode() {
                let _ = bus.send(&f);
            }
        }
        // The drive's τ acts in its positive direction: M_mot = −τ.
        self.applied = -tau;
        self.applied
    }
}
