//! The torsion-bar torque sensor frame: `M_tb` with AUTOSAR E2E Profile 11
//! protection. DBC: `dbc/torque_sensor.dbc`.
//!
//! # Layout (DLC 4, little-endian)
//!
//! | byte | bits | signal | content |
//! |---|---|---|---|
//! | 0 | 0–7 | `E2E_CRC` | CRC-8 SAE J1850, Profile 11 ([`crate::e2e`]) |
//! | 1 | 0–3 | `E2E_Counter` | alive counter 0..=14 |
//! | 1 | 4 | `Status_Fault` | the sensor's own diagnosis failed |
//! | 1 | 5 | `Status_Saturated` | the measurement is at the sensor's range limit |
//! | 1 | 6–7 | `Status_Reserved` | 0 |
//! | 2–3 | | `M_tb` | int16, 0.001 Nm/bit, ±32.767 Nm; 0x8000 = signal invalid |
//!
//! # Decisions and their reasons
//!
//! * **Profile 11, `DATAID BOTH`, Data ID [`DEFAULT_DATA_ID`] = 0x10F0.**
//!   Both Data ID bytes enter the CRC and none is sent, which leaves byte
//!   1's high nibble for the sensor status and protects a full 16-bit id.
//!   The high byte is non-zero on purpose: a receiver configured for the
//!   `NIBBLE` variant, or with the id bytes swapped, fails every CRC
//!   instead of passing by accident.
//! * **0.001 Nm/bit.** Ten times finer than the rig's 0.01 Nm sensor
//!   resolution (SPEC §2), so the frame adds no quantisation of its own
//!   that matters, while ±32.767 Nm covers every torsion bar of a steering
//!   wheel (drivers exceed 15 Nm only in a crash).
//! * **0x8000 is "invalid"**, not −32.768 Nm: the usual automotive way to
//!   say "no valid measurement" (sensor starting up) in-band, and it keeps
//!   the range symmetric.
//! * **DLC 4**: the smallest frame that holds the E2E header and an int16;
//!   at 1 kHz every byte is bus load.
//! * **CAN id [`DEFAULT_ID`] = 0x0F0** (configurable): below the SENSO-Wheel
//!   frames, so the measurement wins arbitration over the command it feeds.
//!
//! ```
//! use sbw_can::codec::torque_sensor::{TorqueSensorConfig, TorqueSensorReceiver, TorqueSensorSender, TorqueSample};
//! use sbw_can::e2e::E2eStatus;
//!
//! let cfg = TorqueSensorConfig::DEFAULT;
//! let mut tx = TorqueSensorSender::new(cfg).unwrap();
//! let mut rx = TorqueSensorReceiver::new(cfg).unwrap();
//!
//! let f = tx.encode(&TorqueSample::new(1.234)).unwrap();
//! let r = rx.receive(Some(&f));
//! assert_eq!(r.status, E2eStatus::Ok);
//! assert_eq!(r.sample.unwrap().unwrap().m_tb, 1.234);
//! assert_eq!(rx.receive(Some(&f)).status, E2eStatus::Repeated); // same counter
//! assert_eq!(rx.receive(None).status, E2eStatus::NoData);
//! ```

use embedded_can::StandardId;

use super::{check, le_i16, quantize, sid, standard_data, DecodeError, EncodeError};
use crate::e2e::{self, DataIdMode, E2eError, E2eStatus, P11Config, P11Receiver};
use crate::CanFrame;

/// The default CAN id.
pub const DEFAULT_ID: u16 = 0x0F0;
/// The default E2E Data ID.
pub const DEFAULT_DATA_ID: u16 = 0x10F0;
/// The frame length.
pub const DLC: usize = 4;
/// One bit of `M_tb`: 0.001 Nm.
pub const TORQUE_STEP: f64 = 1e-3;
/// The largest |`M_tb`| the frame carries \[Nm\].
pub const TORQUE_RANGE: f64 = 32.767;
/// The raw value that marks an invalid measurement.
pub const INVALID_RAW: i16 = i16::MIN;

const STATUS_FAULT: u8 = 0x10;
const STATUS_SATURATED: u8 = 0x20;
const STATUS_RESERVED: u8 = 0xC0;

/// Where the sensor frame lives and how it is protected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TorqueSensorConfig {
    /// The 11-bit CAN id.
    pub id: StandardId,
    /// The E2E Data ID (Profile 11, `DATAID BOTH`).
    pub data_id: u16,
    /// The largest counter advance still `Ok` (1..=14); 1 means every lost
    /// frame is a `WrongSequence`.
    pub max_delta_counter: u8,
}

impl TorqueSensorConfig {
    /// Id 0x0F0, Data ID 0x10F0, and `max_delta_counter = 1`: at 1 kHz the
    /// supervisor counts lost frames itself (NODATA cycles), so the E2E
    /// layer flags the first gap instead of hiding it.
    pub const DEFAULT: TorqueSensorConfig = TorqueSensorConfig {
        id: sid(DEFAULT_ID),
        data_id: DEFAULT_DATA_ID,
        max_delta_counter: 1,
    };

    /// The E2E configuration.
    #[must_use]
    pub const fn e2e(&self) -> P11Config {
        P11Config::new(self.data_id, DataIdMode::Both, self.max_delta_counter)
    }

    /// Check once, outside the loop.
    pub fn validate(&self) -> Result<(), E2eError> {
        self.e2e().validate()
    }
}

impl Default for TorqueSensorConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// One measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueSample {
    /// Torsion-bar torque `M_tb` \[Nm\].
    pub m_tb: f64,
    /// The sensor's own diagnosis failed (the value is not to be trusted).
    pub fault: bool,
    /// The measurement is at the sensor's range limit (the true torque may
    /// be larger).
    pub saturated: bool,
}

impl TorqueSample {
    /// A healthy measurement.
    #[must_use]
    pub const fn new(m_tb: f64) -> Self {
        TorqueSample {
            m_tb,
            fault: false,
            saturated: false,
        }
    }

    /// The unprotected payload: bytes 1 (status nibble; counter 0) to 3.
    fn payload(&self) -> Result<[u8; DLC], EncodeError> {
        let max = i64::from(i16::MAX);
        let raw = quantize(self.m_tb, TORQUE_STEP, -max, max, "M_tb")?;
        let mut status = 0;
        if self.fault {
            status |= STATUS_FAULT;
        }
        if self.saturated {
            status |= STATUS_SATURATED;
        }
        let [t0, t1] = (raw as i16).to_le_bytes();
        Ok([0, status, t0, t1])
    }

    /// Encode with an explicit alive counter (0..=14), e.g. to replay or
    /// forge a sequence in a test; [`TorqueSensorSender`] keeps the counter.
    pub fn encode(&self, cfg: &TorqueSensorConfig, counter: u8) -> Result<CanFrame, EncodeError> {
        let mut d = self.payload()?;
        e2e::protect(&cfg.e2e(), &mut d, counter).map_err(|_| EncodeError::OutOfRange {
            field: "E2E_Counter",
        })?;
        Ok(CanFrame::from_array(cfg.id, d))
    }

    /// Decode the payload *without* the E2E check (id, length and value
    /// ranges only); returns the sample and its alive counter. Use
    /// [`TorqueSensorReceiver`] in the loop: it checks the CRC and
    /// sequence first.
    pub fn decode_unchecked(
        cfg: &TorqueSensorConfig,
        id: u32,
        data: &[u8],
    ) -> Result<(Self, u8), DecodeError> {
        check(id, data, cfg.id.as_raw().into(), DLC)?;
        if data[1] & STATUS_RESERVED != 0 {
            return Err(DecodeError::ReservedBits {
                field: "Status_Reserved",
            });
        }
        let raw = le_i16(data, 2);
        if raw == INVALID_RAW {
            return Err(DecodeError::OutOfRange { field: "M_tb" });
        }
        let sample = TorqueSample {
            m_tb: f64::from(raw) * TORQUE_STEP,
            fault: data[1] & STATUS_FAULT != 0,
            saturated: data[1] & STATUS_SATURATED != 0,
        };
        Ok((sample, data[1] & 0x0F))
    }
}

/// The sensor's side: encodes samples with a running alive counter.
#[derive(Clone, Copy, Debug)]
pub struct TorqueSensorSender {
    cfg: TorqueSensorConfig,
    counter: u8,
}

impl TorqueSensorSender {
    /// A sender whose first frame carries counter 0.
    pub fn new(cfg: TorqueSensorConfig) -> Result<Self, E2eError> {
        cfg.validate()?;
        Ok(TorqueSensorSender { cfg, counter: 0 })
    }

    /// The counter the next frame will carry.
    #[must_use]
    pub fn next_counter(&self) -> u8 {
        self.counter
    }

    fn advance(&mut self) {
        self.counter = (self.counter + 1) % e2e::COUNTER_MODULUS;
    }

    /// Encode the next frame; the counter advances only on success.
    pub fn encode(&mut self, sample: &TorqueSample) -> Result<CanFrame, EncodeError> {
        let f = sample.encode(&self.cfg, self.counter)?;
        self.advance();
        Ok(f)
    }

    /// An invalid-measurement frame (raw 0x8000, fault bit set), properly
    /// protected: what a sensor sends while it has no valid value.
    pub fn encode_invalid(&mut self) -> CanFrame {
        let [t0, t1] = INVALID_RAW.to_le_bytes();
        let mut d = [0, STATUS_FAULT, t0, t1];
        // Cannot fail: 4 bytes, counter kept in 0..=14 by `advance`.
        let _ = e2e::protect(&self.cfg.e2e(), &mut d, self.counter);
        self.advance();
        CanFrame::from_array(self.cfg.id, d)
    }
}

/// What one receive cycle yielded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reception {
    /// The E2E classification of the cycle.
    pub status: E2eStatus,
    /// For `Ok` and `WrongSequence`: the counter advance (1 = nothing lost).
    pub delta: u8,
    /// `Some` exactly when `status` is `Ok`: the fresh sample, or why its
    /// value is unusable although the frame was intact (invalid marker,
    /// reserved bits). Stale (`Repeated`) and out-of-sequence data is not
    /// offered.
    pub sample: Option<Result<TorqueSample, DecodeError>>,
}

/// The receiver's side: E2E check, then decode.
#[derive(Clone, Copy, Debug)]
pub struct TorqueSensorReceiver {
    cfg: TorqueSensorConfig,
    e2e: P11Receiver,
}

impl TorqueSensorReceiver {
    /// A receiver that has seen no frame yet.
    pub fn new(cfg: TorqueSensorConfig) -> Result<Self, E2eError> {
        cfg.validate()?;
        Ok(TorqueSensorReceiver {
            cfg,
            e2e: P11Receiver::new(cfg.e2e())?,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &TorqueSensorConfig {
        &self.cfg
    }

    /// Forget the counter history.
    pub fn reset(&mut self) {
        self.e2e.reset();
    }

    /// Classify this cycle's raw frame (`None`: nothing arrived). A frame
    /// with another id, an extended id or the wrong DLC is an `Error`: the
    /// caller routed something that is not this sensor's frame.
    pub fn receive_raw(&mut self, frame: Option<(u32, &[u8])>) -> Reception {
        let error = Reception {
            status: E2eStatus::Error,
            delta: 0,
            sample: None,
        };
        let data = match frame {
            None => None,
            Some((id, data)) => {
                if id != u32::from(self.cfg.id.as_raw()) || data.len() != DLC {
                    return error;
                }
                Some(data)
            }
        };
        let c = self.e2e.check(data);
        let sample = match (c.status, data) {
            (E2eStatus::Ok, Some(d)) => Some(
                TorqueSample::decode_unchecked(&self.cfg, self.cfg.id.as_raw().into(), d)
                    .map(|(s, _)| s),
            ),
            _ => None,
        };
        Reception {
            status: c.status,
            delta: c.delta,
            sample,
        }
    }

    /// [`receive_raw`](Self::receive_raw) for a [`CanFrame`] (use
    /// `receive_raw` for another [`embedded_can::Frame`] type).
    pub fn receive(&mut self, frame: Option<&CanFrame>) -> Reception {
        match frame {
            None => self.receive_raw(None),
            Some(f) => match standard_data(f) {
                Ok((id, data)) => self.receive_raw(Some((id, data))),
                Err(_) => Reception {
                    status: E2eStatus::Error,
                    delta: 0,
                    sample: None,
                },
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rx() -> TorqueSensorReceiver {
        TorqueSensorReceiver::new(TorqueSensorConfig::DEFAULT).unwrap()
    }

    fn at(counter: u8, m_tb: f64) -> CanFrame {
        TorqueSample::new(m_tb)
            .encode(&TorqueSensorConfig::DEFAULT, counter)
            .unwrap()
    }

    #[test]
    fn sequence_ok_then_repeated() {
        let mut r = rx();
        assert_eq!(r.receive(Some(&at(3, 1.0))).status, E2eStatus::Ok);
        assert_eq!(r.receive(Some(&at(4, 1.0))).status, E2eStatus::Ok);
        let rep = r.receive(Some(&at(4, 1.0)));
        assert_eq!(rep.status, E2eStatus::Repeated);
        assert_eq!(rep.sample, None);
        assert_eq!(r.receive(Some(&at(5, 1.0))).status, E2eStatus::Ok);
    }

    #[test]
    fn counter_wraps_from_14_to_0() {
        let mut r = rx();
        assert_eq!(r.receive(Some(&at(13, 0.0))).status, E2eStatus::Ok);
        assert_eq!(r.receive(Some(&at(14, 0.0))).status, E2eStatus::Ok);
        let w = r.receive(Some(&at(0, 0.0)));
        assert_eq!((w.status, w.delta), (E2eStatus::Ok, 1));
        assert_eq!(r.receive(Some(&at(1, 0.0))).status, E2eStatus::Ok);
    }

    #[test]
    fn skipped_counters_are_a_wrong_sequence_beyond_max_delta() {
        let mut r = rx(); // max_delta_counter = 1
        r.receive(Some(&at(0, 0.0)));
        let s = r.receive(Some(&at(2, 0.0)));
        assert_eq!(
            (s.status, s.delta, s.sample),
            (E2eStatus::WrongSequence, 2, None)
        );
        // Re-synchronised on the new counter.
        assert_eq!(r.receive(Some(&at(3, 0.0))).status, E2eStatus::Ok);

        let cfg = TorqueSensorConfig {
            max_delta_counter: 3,
            ..TorqueSensorConfig::DEFAULT
        };
        let mut r = TorqueSensorReceiver::new(cfg).unwrap();
        let f = |c| TorqueSample::new(0.5).encode(&cfg, c).unwrap();
        r.receive(Some(&f(12)));
        let s = r.receive(Some(&f(0))); // 13 and 14 lost: delta 3 over the wrap
        assert_eq!((s.status, s.delta), (E2eStatus::Ok, 3));
        let s = r.receive(Some(&f(4))); // delta 4 > 3
        assert_eq!((s.status, s.delta), (E2eStatus::WrongSequence, 4));
    }

    #[test]
    fn corruption_and_foreign_frames_are_errors_and_keep_the_state() {
        let mut r = rx();
        r.receive(Some(&at(7, 2.0)));
        for byte in 0..DLC {
            for bit in 0..8 {
                let mut f = at(8, 2.0);
                f.data_mut()[byte] ^= 1 << bit;
                let got = r.receive(Some(&f));
                assert_eq!(got.status, E2eStatus::Error, "byte {byte} bit {bit}");
                assert_eq!(got.sample, None);
            }
        }
        // Wrong Data ID: a frame protected for another receiver.
        let other = TorqueSensorConfig {
            data_id: 0x10F1,
            ..TorqueSensorConfig::DEFAULT
        };
        let f = TorqueSample::new(2.0).encode(&other, 8).unwrap();
        assert_eq!(r.receive(Some(&f)).status, E2eStatus::Error);
        // Counter 15 with a valid CRC.
        let mut d = *at(0, 2.0).data_padded();
        d[1] = 0x0F;
        d[0] = e2e::crc(&TorqueSensorConfig::DEFAULT.e2e(), &d[..DLC]);
        assert_eq!(
            r.receive_raw(Some((0x0F0, &d[..DLC]))).status,
            E2eStatus::Error
        );
        // Wrong id or DLC.
        assert_eq!(
            r.receive_raw(Some((0x0F1, &d[..DLC]))).status,
            E2eStatus::Error
        );
        assert_eq!(
            r.receive_raw(Some((0x0F0, &d[..3]))).status,
            E2eStatus::Error
        );
        // None of that moved the counter: 8 is still the next in sequence.
        assert_eq!(r.receive(Some(&at(8, 2.0))).status, E2eStatus::Ok);
    }

    #[test]
    fn timeout_is_nodata_and_keeps_the_state() {
        let mut r = rx();
        r.receive(Some(&at(0, 0.0)));
        for _ in 0..3 {
            let n = r.receive(None);
            assert_eq!((n.status, n.sample), (E2eStatus::NoData, None));
        }
        assert_eq!(r.receive(Some(&at(1, 0.0))).status, E2eStatus::Ok);
    }

    #[test]
    fn invalid_marker_and_status_bits() {
        let mut tx = TorqueSensorSender::new(TorqueSensorConfig::DEFAULT).unwrap();
        let mut r = rx();
        let f = tx.encode_invalid();
        let got = r.receive(Some(&f));
        assert_eq!(got.status, E2eStatus::Ok);
        assert_eq!(
            got.sample,
            Some(Err(DecodeError::OutOfRange { field: "M_tb" }))
        );
        let s = TorqueSample {
            m_tb: -3.0,
            fault: true,
            saturated: true,
        };
        let f = tx.encode(&s).unwrap();
        assert_eq!(f.data()[1], 0x31); // counter 1 | fault | saturated
        assert_eq!(r.receive(Some(&f)).sample, Some(Ok(s)));
    }

    #[test]
    fn range_is_symmetric() {
        let cfg = TorqueSensorConfig::DEFAULT;
        assert!(TorqueSample::new(TORQUE_RANGE).encode(&cfg, 0).is_ok());
        assert!(TorqueSample::new(-TORQUE_RANGE).encode(&cfg, 0).is_ok());
        assert_eq!(
            TorqueSample::new(-32.768).encode(&cfg, 0),
            Err(EncodeError::OutOfRange { field: "M_tb" })
        );
    }
}
