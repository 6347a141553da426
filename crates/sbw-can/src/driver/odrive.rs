//! The ODrive host driver (CANSimple, one axis per node id).
//!
//! # What goes on the bus
//!
//! | when | frame | why |
//! |---|---|---|
//! | bring-up | wait for a Heartbeat (0x01); Set_Axis_State IDLE if it is not; Set_Controller_Mode torque / passthrough (0x0B) | find the node, refuse a node with axis errors, no ramp in the haptic loop's path |
//! | enable | Set_Input_Torque 0 (0x0E), Set_Axis_State CLOSED_LOOP_CONTROL (0x07), wait for the heartbeat to confirm | torque on from a zero setpoint |
//! | every period | Set_Input_Torque `τ = −M_mot` (plus an RTR for Get_Encoder_Estimates if [`request_estimates`](ODriveConfig::request_estimates)) | the setpoint; feeds the axis watchdog |
//! | disable | Set_Input_Torque 0, Set_Axis_State IDLE | |
//!
//! The drive sends its Heartbeat cyclically (`heartbeat_rate_ms`, default
//! 100 ms) and the encoder estimates cyclically (`encoder_rate_ms`, which
//! a haptic loop sets to 1 ms) or on request. Heartbeats are supervised:
//! the link counts as lost after [`heartbeat_timeout`](ODriveConfig::heartbeat_timeout).
//!
//! CANSimple has no acknowledgement of Set_Controller_Mode; the axis state
//! in the heartbeat is the only confirmation the protocol offers, and
//! enable waits for it.
//!
//! An estimates frame whose floats are NaN or infinite does not decode
//! under the codec; this driver still reads the raw `f32`s and hands them
//! on, so the supervisor's plausibility check names the non-finite signal
//! instead of seeing a silent gap.

use core::f64::consts::TAU;
use std::time::Duration;

use super::{
    wait_for, DriveError, DriveFault, DriveKind, DriveStatus, Feedback, MotorDriver, Phase,
    PowerState, Tracked,
};
use crate::bus::CanBus;
use crate::clock::Clock;
use crate::codec::odrive::{
    cmd, encoder_estimates_request, split_id, AxisState, EncoderEstimates, Heartbeat, NodeId,
    SetAxisState, SetControllerMode, SetInputTorque,
};
use crate::CanFrame;

const NODE: &str = "ODrive";

/// Settings of the ODrive driver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ODriveConfig {
    /// The axis's CAN node id.
    pub node: NodeId,
    /// How long bring-up and enable wait for a heartbeat (default 300 ms:
    /// three of the firmware's default 100 ms heartbeats).
    pub answer_timeout: Duration,
    /// How long bring-up waits for the node's first heartbeat (default
    /// 3 s): a drive still booting when the host starts is normal on a
    /// bench. The heartbeat is cyclic, so nothing is re-sent meanwhile.
    pub bring_up_timeout: Duration,
    /// The link counts as lost when no heartbeat came for this long
    /// (default 350 ms).
    pub heartbeat_timeout: Duration,
    /// Ask for the encoder estimates with an RTR every period (for drives
    /// with `encoder_rate_ms = 0`); default `false`: the drive sends them
    /// cyclically.
    pub request_estimates: bool,
}

impl ODriveConfig {
    /// Defaults for `node`.
    #[must_use]
    pub fn new(node: NodeId) -> Self {
        ODriveConfig {
            node,
            answer_timeout: Duration::from_millis(300),
            bring_up_timeout: Duration::from_secs(3),
            heartbeat_timeout: Duration::from_millis(350),
            request_estimates: false,
        }
    }
}

/// The ODrive driver; see the [module docs](self).
#[derive(Clone, Debug)]
pub struct ODrive {
    cfg: ODriveConfig,
    tracked: Tracked,
    last_heartbeat: Option<Heartbeat>,
}

fn power_state(hb: &Heartbeat) -> PowerState {
    if !hb.axis_error.is_empty() {
        PowerState::Error
    } else if hb.axis_state == AxisState::ClosedLoopControl {
        PowerState::On
    } else {
        PowerState::Off
    }
}

impl ODrive {
    /// A driver that has not talked to the drive yet.
    #[must_use]
    pub fn new(cfg: ODriveConfig) -> Self {
        ODrive {
            cfg,
            tracked: Tracked::new(),
            last_heartbeat: None,
        }
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &ODriveConfig {
        &self.cfg
    }

    /// The last heartbeat as decoded.
    #[must_use]
    pub fn heartbeat(&self) -> Option<Heartbeat> {
        self.last_heartbeat
    }

    fn absorb_heartbeat(&mut self, hb: Heartbeat, now: Duration) {
        self.last_heartbeat = Some(hb);
        let state = power_state(&hb);
        let fault = (!hb.axis_error.is_empty()).then_some(DriveFault::AxisErrors(hb.axis_error));
        self.tracked.report(state, fault, now);
    }

    /// Wait at most `timeout` for the next heartbeat (any state) from our
    /// node.
    fn next_heartbeat(
        &mut self,
        bus: &mut dyn CanBus,
        clock: &dyn Clock,
        timeout: Duration,
    ) -> Result<Heartbeat, DriveError> {
        let node = self.cfg.node;
        let got = wait_for(bus, clock, timeout, |f, _| {
            (f.raw_id() == u32::from(node.can_id(cmd::HEARTBEAT)))
                .then(|| Heartbeat::decode_frame(node, f).ok())
                .flatten()
        })?;
        match got {
            Some(hb) => {
                self.absorb_heartbeat(hb, clock.now());
                Ok(hb)
            }
            None => Err(DriveError::NoAnswer {
                node: "ODrive heartbeat",
                node_id: Some(node.get()),
                waited: timeout,
                requests: 0,
            }),
        }
    }

    /// Wait until a heartbeat shows `state` (or an error), at most one
    /// answer timeout.
    fn await_state(
        &mut self,
        bus: &mut dyn CanBus,
        clock: &dyn Clock,
        want: AxisState,
    ) -> Result<(), DriveError> {
        let deadline = clock.now().saturating_add(self.cfg.answer_timeout);
        loop {
            let hb = match self.next_heartbeat(bus, clock, self.cfg.answer_timeout) {
                Ok(hb) => hb,
                Err(DriveError::NoAnswer { .. }) if self.last_heartbeat.is_some() => {
                    return Err(self.state_timeout(want))
                }
                Err(e) => return Err(e),
            };
            if !hb.axis_error.is_empty() {
                return Err(DriveError::DriveFault {
                    node: NODE,
                    fault: DriveFault::AxisErrors(hb.axis_error),
                });
            }
            if hb.axis_state == want {
                return Ok(());
            }
            if clock.now() >= deadline {
                return Err(self.state_timeout(want));
            }
        }
    }

    fn state_timeout(&self, want: AxisState) -> DriveError {
        DriveError::StateTimeout {
            node: NODE,
            wanted: if want == AxisState::ClosedLoopControl {
                PowerState::On
            } else {
                PowerState::Off
            },
            last: self.tracked.status.state,
            waited: self.cfg.answer_timeout,
        }
    }

    fn torque_frame(&self, m_mot: f64) -> Result<CanFrame, DriveError> {
        // τ = −M_mot: the drive's torque acts in its positive direction,
        // M_mot resists positive motion (eq. 2).
        Ok(SetInputTorque { torque: -m_mot }.encode(self.cfg.node)?)
    }

    fn axis_state_frame(&self, requested: AxisState) -> Result<CanFrame, DriveError> {
        Ok(SetAxisState { requested }.encode(self.cfg.node)?)
    }
}

impl MotorDriver for ODrive {
    fn kind(&self) -> DriveKind {
        DriveKind::ODrive
    }

    /// Heartbeat within the bring-up timeout ([`DriveError::NoAnswer`]
    /// with the node id otherwise), no axis error ([`DriveError::DriveFault`]
    /// naming the bits: clear them with the vendor's tools), IDLE, then
    /// torque control with passthrough input.
    fn bring_up(&mut self, bus: &mut dyn CanBus, clock: &dyn Clock) -> Result<(), DriveError> {
        self.tracked.restart();
        let timeout = self.cfg.bring_up_timeout.max(self.cfg.answer_timeout);
        let hb = self.next_heartbeat(bus, clock, timeout)?;
        if !hb.axis_error.is_empty() {
            return Err(DriveError::DriveFault {
                node: NODE,
                fault: DriveFault::AxisErrors(hb.axis_error),
            });
        }
        if hb.axis_state != AxisState::Idle {
            bus.send(&self.axis_state_frame(AxisState::Idle)?)?;
            self.await_state(bus, clock, AxisState::Idle)?;
        }
        bus.send(&SetControllerMode::TORQUE_PASSTHROUGH.encode(self.cfg.node)?)?;
        self.tracked.phase = Phase::Up;
        Ok(())
    }

    fn enable(&mut self, bus: &mut dyn CanBus, clock: &dyn Clock) -> Result<(), DriveError> {
        self.tracked.check_up(NODE)?;
        bus.send(&self.torque_frame(0.0)?)?;
        bus.send(&self.axis_state_frame(AxisState::ClosedLoopControl)?)?;
        self.await_state(bus, clock, AxisState::ClosedLoopControl)?;
        self.tracked.phase = Phase::Enabled;
        self.tracked.status.fault = None;
        Ok(())
    }

    fn handle_frame(&mut self, frame: &CanFrame, now: Duration) -> bool {
        if frame.is_extended() {
            return false;
        }
        let Some((node, command)) = split_id(frame.raw_id()) else {
            return false;
        };
        if node != self.cfg.node {
            return false;
        }
        let id = self.cfg.node.can_id(command);
        match command {
            cmd::HEARTBEAT => match Heartbeat::decode_frame(node, frame) {
                Ok(hb) => self.absorb_heartbeat(hb, now),
                Err(error) => self.tracked.status.fault = Some(DriveFault::BadFrame { id, error }),
            },
            cmd::GET_ENCODER_ESTIMATES if !frame.is_remote_frame() => {
                let est = match EncoderEstimates::decode_frame(node, frame) {
                    Ok(e) => Some((e.position, e.velocity)),
                    // Only non-finite floats fail past the id and length
                    // checks: hand them on (module docs).
                    Err(crate::DecodeError::OutOfRange { .. }) => {
                        let d = frame.data_padded();
                        let pos = f32::from_le_bytes([d[0], d[1], d[2], d[3]]);
                        let vel = f32::from_le_bytes([d[4], d[5], d[6], d[7]]);
                        Some((f64::from(pos) * TAU, f64::from(vel) * TAU))
                    }
                    Err(error) => {
                        self.tracked.status.fault = Some(DriveFault::BadFrame { id, error });
                        None
                    }
                };
                if let Some((theta, omega)) = est {
                    self.tracked.sample(theta, omega, None, now);
                }
            }
            _ => {}
        }
        true
    }

    fn command(&mut self, bus: &mut dyn CanBus, m_mot: f64) -> Result<(), DriveError> {
        bus.send(&self.torque_frame(m_mot)?)?;
        if self.cfg.request_estimates {
            bus.send(&encoder_estimates_request(self.cfg.node))?;
        }
        Ok(())
    }

    tracked_accessors!();

    fn status_timeout(&self) -> Duration {
        self.cfg.heartbeat_timeout
    }

    fn disable(&mut self, bus: &mut dyn CanBus) -> Result<(), DriveError> {
        self.tracked.phase = Phase::Disabled;
        bus.send(&self.torque_frame(0.0)?)?;
        bus.send(&self.axis_state_frame(AxisState::Idle)?)?;
        Ok(())
    }
}
