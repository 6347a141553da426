//! A virtual torsion-bar torque sensor: one E2E-protected `M_tb` frame per
//! 1 ms cycle ([`crate::codec::torque_sensor`]), with the faults a sensor
//! itself can have (a stuck alive counter, the invalid marker, a forced
//! value, silence). Bus-level faults (lost, corrupted, duplicated frames)
//! are the virtual bus's ([`crate::bus::VirtualBus`]).

use crate::bus::CanBus;
use crate::codec::torque_sensor::{TorqueSample, TorqueSensorConfig, TorqueSensorSender};
use crate::e2e::{E2eError, COUNTER_MODULUS};

/// The sensor; see the [module docs](self).
#[derive(Clone, Copy, Debug)]
pub struct VirtualTorqueSensor {
    cfg: TorqueSensorConfig,
    sender: TorqueSensorSender,
    stuck_next: u32,
    last_counter: Option<u8>,
    invalid_next: u32,
    forced: Option<f64>,
    silent: bool,
}

impl VirtualTorqueSensor {
    /// A sensor whose first frame carries counter 0.
    pub fn new(cfg: TorqueSensorConfig) -> Result<Self, E2eError> {
        Ok(VirtualTorqueSensor {
            cfg,
            sender: TorqueSensorSender::new(cfg)?,
            stuck_next: 0,
            last_counter: None,
            invalid_next: 0,
            forced: None,
            silent: false,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &TorqueSensorConfig {
        &self.cfg
    }

    /// The next `n` frames repeat the previous frame's alive counter (a
    /// stuck sender: fresh values, stale counter).
    pub fn stick_counter(&mut self, n: u32) {
        self.stuck_next = n;
    }

    /// The next `n` frames carry the invalid marker.
    pub fn send_invalid(&mut self, n: u32) {
        self.invalid_next = n;
    }

    /// Report `value` \[Nm\] instead of the measurement (`None`: measure).
    pub fn force(&mut self, value: Option<f64>) {
        self.forced = value;
    }

    /// Stop sending.
    pub fn set_silent(&mut self, silent: bool) {
        self.silent = silent;
    }

    /// Send this cycle's frame for the reading `m_tb` \[Nm\].
    pub fn cycle(&mut self, m_tb: f64, bus: &mut dyn CanBus) {
        if self.silent {
            return;
        }
        let frame = if self.invalid_next > 0 {
            self.invalid_next -= 1;
            Some(self.sender.encode_invalid())
        } else {
            let sample = TorqueSample::new(self.forced.unwrap_or(m_tb));
            match (self.stuck_next, self.last_counter) {
                (n, Some(c)) if n > 0 => {
                    self.stuck_next -= 1;
                    sample.encode(&self.cfg, c).ok()
                }
                _ => self.sender.encode(&sample).ok(),
            }
        };
        if let Some(f) = frame {
            // The counter of the frame just built: the sender's previous
            // one (a stuck frame did not advance the sender).
            self.last_counter =
                Some((self.sender.next_counter() + COUNTER_MODULUS - 1) % COUNTER_MODULUS);
            let _ = bus.send(&f);
        }
    }
}
