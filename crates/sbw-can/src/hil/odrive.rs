//! A virtual ODrive axis: the drive's side of CANSimple.
//!
//! | receives | does |
//! |---|---|
//! | Set_Axis_State | IDLE always; CLOSED_LOOP_CONTROL only without axis errors (else `INVALID_STATE`); the calibration states are not simulated (the axis counts as calibrated) and are refused with `INVALID_STATE` |
//! | Set_Controller_Mode | stored; torque reaches the motor only in torque control |
//! | Set_Input_Torque | stored setpoint |
//! | RTR Get_Encoder_Estimates | answered at once |
//! | any frame for the node | feeds the axis watchdog |
//!
//! Cyclic: the Heartbeat every [`heartbeat_period`](VirtualODriveConfig::heartbeat_period)
//! (firmware default 100 ms) and the encoder estimates every
//! [`encoder_period`](VirtualODriveConfig::encoder_period) (1 ms here). Any
//! axis error puts the axis in IDLE (torque off), as the firmware does; the
//! watchdog, when enabled, raises `WATCHDOG_TIMER_EXPIRED` after
//! [`watchdog_timeout`](VirtualODriveConfig::watchdog_timeout) without a
//! frame in closed-loop control.

use core::f64::consts::TAU;
use std::time::Duration;

use crate::bus::CanBus;
use crate::codec::odrive::{
    cmd, split_id, AxisError, AxisState, ControlMode, EncoderEstimates, Heartbeat, InputMode,
    NodeId, SetAxisState, SetControllerMode, SetInputTorque,
};
use crate::CanFrame;

/// Settings of the virtual ODrive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VirtualODriveConfig {
    /// The node id.
    pub node: NodeId,
    /// Heartbeat period (default 100 ms, the firmware's).
    pub heartbeat_period: Duration,
    /// Encoder-estimates period (default 1 ms); `None`: only on RTR.
    pub encoder_period: Option<Duration>,
    /// Axis watchdog (default 200 ms: longer than a heartbeat period, or
    /// it would trip while a host waits for the heartbeat that confirms
    /// closed-loop control); `None`: off, the firmware default.
    pub watchdog_timeout: Option<Duration>,
    /// The torque limit \[Nm\] (default 7.5).
    pub torque_limit: f64,
}

impl VirtualODriveConfig {
    /// Defaults for `node`.
    #[must_use]
    pub fn new(node: NodeId) -> Self {
        VirtualODriveConfig {
            node,
            heartbeat_period: Duration::from_millis(100),
            encoder_period: Some(Duration::from_millis(1)),
            watchdog_timeout: Some(Duration::from_millis(200)),
            torque_limit: 7.5,
        }
    }
}

/// The axis's protocol state; see the [module docs](self).
#[derive(Clone, Copy, Debug)]
pub struct VirtualODrive {
    cfg: VirtualODriveConfig,
    state: AxisState,
    error: AxisError,
    mode: SetControllerMode,
    torque: f64,
    last_frame: Option<Duration>,
    next_heartbeat: Duration,
    next_encoder: Duration,
    rtr_pending: bool,
    silent: bool,
    nan_next: u32,
    position_offset: f64,
    applied: f64,
}

impl VirtualODrive {
    /// An axis in IDLE, position control (the firmware's default mode).
    #[must_use]
    pub fn new(cfg: VirtualODriveConfig) -> Self {
        VirtualODrive {
            cfg,
            state: AxisState::Idle,
            error: AxisError::NONE,
            mode: SetControllerMode {
                control_mode: ControlMode::Position,
                input_mode: InputMode::Passthrough,
            },
            torque: 0.0,
            last_frame: None,
            next_heartbeat: Duration::ZERO,
            next_encoder: Duration::ZERO,
            rtr_pending: false,
            silent: false,
            nan_next: 0,
            position_offset: 0.0,
            applied: 0.0,
        }
    }

    /// The axis state.
    #[must_use]
    pub fn state(&self) -> AxisState {
        self.state
    }

    /// The axis error word.
    #[must_use]
    pub fn error(&self) -> AxisError {
        self.error
    }

    /// The motor torque `M_mot` (paper sign) applied in the last cycle.
    #[must_use]
    pub fn applied(&self) -> f64 {
        self.applied
    }

    /// Stop sending and answering anything.
    pub fn set_silent(&mut self, silent: bool) {
        self.silent = silent;
    }

    /// Raise axis error bits now (the axis drops to IDLE).
    pub fn inject_error(&mut self, e: AxisError) {
        self.error = AxisError(self.error.0 | e.0);
        self.state = AxisState::Idle;
    }

    /// The next `n` estimates frames carry NaN (a failed estimator).
    pub fn inject_nan_estimates(&mut self, n: u32) {
        self.nan_next = n;
    }

    /// Add `offset` \[rad\] to every position estimate sent from now on
    /// (an encoder glitch).
    pub fn inject_position_offset(&mut self, offset: f64) {
        self.position_offset += offset;
    }

    /// Handle one received frame.
    pub fn handle(&mut self, frame: &CanFrame, now: Duration) {
        if self.silent || frame.is_extended() {
            return;
        }
        let Some((node, command)) = split_id(frame.raw_id()) else {
            return;
        };
        if node != self.cfg.node {
            return;
        }
        self.last_frame = Some(now);
        let n = self.cfg.node;
        match command {
            cmd::SET_AXIS_STATE => match SetAxisState::decode_frame(n, frame) {
                Ok(SetAxisState {
                    requested: AxisState::Idle,
                }) => self.state = AxisState::Idle,
                Ok(SetAxisState {
                    requested: AxisState::ClosedLoopControl,
                }) if self.error.is_empty() => self.state = AxisState::ClosedLoopControl,
                _ => self.inject_error(AxisError::INVALID_STATE),
            },
            cmd::SET_CONTROLLER_MODE => {
                if let Ok(m) = SetControllerMode::decode_frame(n, frame) {
                    self.mode = m;
                }
            }
            cmd::SET_INPUT_TORQUE => {
                if let Ok(t) = SetInputTorque::decode_frame(n, frame) {
                    self.torque = t.torque;
                }
            }
            cmd::GET_ENCODER_ESTIMATES if frame.is_remote_frame() => self.rtr_pending = true,
            _ => {}
        }
    }

    fn send_estimates(&mut self, theta: f64, omega: f64, bus: &mut dyn CanBus) {
        let n = self.cfg.node;
        let frame = if self.nan_next > 0 {
            self.nan_next -= 1;
            let mut d = [0u8; 8];
            d[..4].copy_from_slice(&f32::NAN.to_le_bytes());
            d[4..].copy_from_slice(&((omega / TAU) as f32).to_le_bytes());
            CanFrame::standard(n.can_id(cmd::GET_ENCODER_ESTIMATES), &d)
        } else {
            EncoderEstimates {
                position: theta + self.position_offset,
                velocity: omega,
            }
            .encode(n)
            .ok()
        };
        if let Some(f) = frame {
            let _ = bus.send(&f);
        }
    }

    /// The motor torque `M_mot` (paper sign) the axis sets for the input
    /// torque it holds now (0 unless in closed-loop torque control): what
    /// a command handled mid-period applies until the next
    /// [`cycle`](Self::cycle).
    #[must_use]
    pub fn torque_now(&self) -> f64 {
        if self.state == AxisState::ClosedLoopControl
            && self.mode.control_mode == ControlMode::Torque
        {
            let lim = self.cfg.torque_limit;
            -self.torque.clamp(-lim, lim)
        } else {
            0.0
        }
    }

    /// One 1 ms cycle: watchdog, cyclic frames for the reading `theta`
    /// \[rad\] and rate `omega` \[rad/s\]; returns `M_mot` (paper sign) to
    /// apply.
    pub fn cycle(&mut self, now: Duration, theta: f64, omega: f64, bus: &mut dyn CanBus) -> f64 {
        if let (Some(timeout), AxisState::ClosedLoopControl) =
            (self.cfg.watchdog_timeout, self.state)
        {
            let last = self.last_frame.unwrap_or(now);
            if now.saturating_sub(last) > timeout {
                self.inject_error(AxisError::WATCHDOG_TIMER_EXPIRED);
            }
        }
        let tau = -self.torque_now();
        if !self.silent {
            if now >= self.next_heartbeat {
                let hb = Heartbeat {
                    axis_error: self.error,
                    axis_state: self.state,
                };
                if let Ok(f) = hb.encode(self.cfg.node) {
                    let _ = bus.send(&f);
                }
                self.next_heartbeat = now + self.cfg.heartbeat_period;
            }
            let cyclic = match self.cfg.encoder_period {
                Some(p) if now >= self.next_encoder => {
                    self.next_encoder = now + p;
                    true
                }
                _ => false,
            };
            if cyclic || self.rtr_pending {
                self.send_estimates(theta, omega, bus);
            }
        }
        self.rtr_pending = false;
        // τ acts in the drive's positive direction: M_mot = −τ.
        self.applied = -tau;
        self.applied
    }
}
