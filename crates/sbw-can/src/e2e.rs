//! AUTOSAR E2E Profile 11 (the CAN variant of Profile 1): CRC-8 SAE J1850,
//! a 4-bit alive counter, and the receiver's classification of each cycle.
//!
//! # Layout (Profile 11, fixed)
//!
//! | byte | bits | content |
//! |---|---|---|
//! | 0 | 0–7 | CRC-8 SAE J1850 |
//! | 1 | 0–3 | alive counter 0..=14 (15 is never sent) |
//! | 1 | 4–7 | `Nibble` mode: bits 8–11 of the Data ID; `Both` mode: payload |
//! | 2.. | | payload |
//!
//! # CRC
//!
//! The CRC primitive is AUTOSAR's `Crc_CalculateCRC8`
//! ([`crc8_sae_j1850`]): polynomial 0x1D, initial value 0xFF, final XOR
//! 0xFF per call, check value 0x4B over `"123456789"`. The profile chains
//! it with `IsFirstCall = FALSE` over the Data ID (low byte, then the high
//! byte in [`DataIdMode::Both`] or a zero byte in [`DataIdMode::Nibble`])
//! and then bytes `1..len` of the frame, starting from 0xFF and XORing the
//! result with 0xFF. Since each non-first call undoes the previous call's
//! final XOR, the net effect is one CRC over `id_lo, id_hi|0, data[1..]`
//! with register start 0x00 and no final XOR — *not* a plain
//! `CRC8(init 0xFF, xorout 0xFF)` over the same bytes. The cross-check
//! against the `autosar-e2e` package (tests/data/gen_can_vectors.py) pins
//! this down.
//!
//! ```
//! use sbw_can::e2e::{crc8_sae_j1850, protect, P11Config, DataIdMode};
//!
//! assert_eq!(crc8_sae_j1850(b"123456789", 0xFF, true), 0x4B);
//!
//! let cfg = P11Config::new(0x10F0, DataIdMode::Both, 1);
//! let mut frame = [0u8, 0x00, 0x34, 0x12];
//! protect(&cfg, &mut frame, 3).unwrap();
//! assert_eq!(frame, [0x21, 0x03, 0x34, 0x12]); // autosar-e2e: e2e_p11_protect
//! ```
//!
//! # Receiver classification
//!
//! [`P11Receiver::check`] is called once per receive cycle with the frame
//! of that cycle, or `None` if none arrived, and returns an [`E2eStatus`]:
//!
//! | status | when | counter state |
//! |---|---|---|
//! | `NoData` | no frame this cycle | kept |
//! | `Error` | wrong length, wrong CRC, counter 15, wrong Data ID nibble | kept |
//! | `Repeated` | counter equals the last accepted one | kept |
//! | `Ok` | first frame, or counter advanced by 1..=`max_delta_counter` | updated |
//! | `WrongSequence` | counter advanced by more than `max_delta_counter` | re-synchronised |
//!
//! The counter difference is taken modulo 15, so 14 → 0 is an advance of
//! one. With `max_delta_counter = 1` any lost frame is a `WrongSequence`;
//! a larger value tolerates that many − 1 lost frames in a row
//! ([`Check::delta`] still reports how many were skipped).

use core::fmt;

/// The CRC-8 SAE J1850 table (polynomial 0x1D, MSB first), built at compile
/// time so the per-byte cost is one lookup.
const TABLE: [u8; 256] = {
    let mut t = [0u8; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u8;
        let mut bit = 0;
        while bit < 8 {
            c = if c & 0x80 != 0 {
                (c << 1) ^ 0x1D
            } else {
                c << 1
            };
            bit += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
};

/// AUTOSAR `Crc_CalculateCRC8`: CRC-8 SAE J1850 (poly 0x1D, init 0xFF,
/// final XOR 0xFF).
///
/// With `first_call = true` the register starts at 0xFF and `start_value`
/// is ignored; otherwise `start_value` is the result of the previous call,
/// so a CRC can be computed over several buffers.
///
/// ```
/// use sbw_can::e2e::crc8_sae_j1850;
/// // AUTOSAR SWS CRC Library, CRC-8 SAE J1850 test vectors:
/// assert_eq!(crc8_sae_j1850(&[0x00, 0x00, 0x00, 0x00], 0xFF, true), 0x59);
/// assert_eq!(crc8_sae_j1850(&[0xF2, 0x01, 0x83], 0xFF, true), 0x37);
/// // Chained calls equal one call over the concatenation:
/// let a = crc8_sae_j1850(&[0xF2], 0xFF, true);
/// assert_eq!(crc8_sae_j1850(&[0x01, 0x83], a, false), 0x37);
/// ```
#[must_use]
pub fn crc8_sae_j1850(data: &[u8], start_value: u8, first_call: bool) -> u8 {
    let mut crc = if first_call { 0xFF } else { start_value ^ 0xFF };
    for &b in data {
        crc = TABLE[usize::from(crc ^ b)];
    }
    crc ^ 0xFF
}

/// How the 16-bit Data ID enters the CRC (Profile 11 `DataIDMode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DataIdMode {
    /// `E2E_P11_DATAID_BOTH`: both Data ID bytes are in the CRC and
    /// nothing of the Data ID is sent; byte 1's high nibble is payload.
    Both,
    /// `E2E_P11_DATAID_NIBBLE`: the low byte and a zero byte are in the CRC;
    /// bits 8–11 of the Data ID are sent in byte 1's high nibble (so the
    /// Data ID is at most 12 bits).
    Nibble,
}

/// A Profile 11 configuration. Build it outside the loop and check it once
/// with [`validate`](Self::validate); [`protect`] and [`P11Receiver::check`]
/// rely on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct P11Config {
    /// The Data ID: a system-wide unique number per protected message, so
    /// a frame routed to the wrong receiver fails the CRC (masquerading).
    pub data_id: u16,
    /// How the Data ID enters the CRC.
    pub mode: DataIdMode,
    /// The largest counter advance still classified `Ok` (1..=14).
    pub max_delta_counter: u8,
}

/// A Profile 11 configuration or call that cannot work.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum E2eError {
    /// `Nibble` mode carries only bits 0–11 of the Data ID.
    DataIdTooWideForNibble,
    /// `max_delta_counter` must be in 1..=14.
    MaxDeltaCounter,
    /// A protected frame needs at least the CRC and counter bytes.
    TooShort,
    /// The alive counter runs 0..=14.
    Counter,
}

impl fmt::Display for E2eError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            E2eError::DataIdTooWideForNibble => "Data ID above 0x0FFF in NIBBLE mode",
            E2eError::MaxDeltaCounter => "max_delta_counter must be in 1..=14",
            E2eError::TooShort => "an E2E P11 frame needs at least 2 bytes",
            E2eError::Counter => "alive counter must be in 0..=14",
        })
    }
}

#[cfg(feature = "std")]
impl std::error::Error for E2eError {}

/// The alive counter's modulus: it counts 0..=14 and 15 is invalid.
pub const COUNTER_MODULUS: u8 = 15;

impl P11Config {
    /// A configuration (not yet validated).
    #[must_use]
    pub const fn new(data_id: u16, mode: DataIdMode, max_delta_counter: u8) -> Self {
        P11Config {
            data_id,
            mode,
            max_delta_counter,
        }
    }

    /// Check the configuration once, outside the loop.
    pub fn validate(&self) -> Result<(), E2eError> {
        if self.mode == DataIdMode::Nibble && self.data_id > 0x0FFF {
            return Err(E2eError::DataIdTooWideForNibble);
        }
        if self.max_delta_counter == 0 || self.max_delta_counter >= COUNTER_MODULUS {
            return Err(E2eError::MaxDeltaCounter);
        }
        Ok(())
    }

    /// The byte that stands for the Data ID's high byte in the CRC.
    fn id_high_in_crc(&self) -> u8 {
        match self.mode {
            DataIdMode::Both => (self.data_id >> 8) as u8,
            DataIdMode::Nibble => 0,
        }
    }

    /// The high nibble of byte 1 in `Nibble` mode (bits 8–11 of the id).
    fn id_nibble(&self) -> u8 {
        ((self.data_id >> 8) & 0x0F) as u8
    }
}

/// The Profile 11 CRC of a frame (byte 0 itself is not covered).
///
/// `data` must hold at least 2 bytes; shorter input yields the CRC of the
/// Data ID alone, which [`P11Receiver::check`] never accepts since it
/// rejects short frames first.
#[must_use]
pub fn crc(cfg: &P11Config, data: &[u8]) -> u8 {
    let [id_lo, _] = cfg.data_id.to_le_bytes();
    let mut c = crc8_sae_j1850(&[id_lo], 0xFF, false);
    c = crc8_sae_j1850(&[cfg.id_high_in_crc()], c, false);
    c = crc8_sae_j1850(data.get(1..).unwrap_or(&[]), c, false);
    c ^ 0xFF
}

/// Protect a frame in place: write `counter` into byte 1's low nibble (and
/// the Data ID nibble in `Nibble` mode), then the CRC into byte 0. The
/// payload (byte 1's high nibble in `Both` mode, bytes 2..) is left as is.
pub fn protect(cfg: &P11Config, data: &mut [u8], counter: u8) -> Result<(), E2eError> {
    if data.len() < 2 {
        return Err(E2eError::TooShort);
    }
    if counter >= COUNTER_MODULUS {
        return Err(E2eError::Counter);
    }
    let high = match cfg.mode {
        DataIdMode::Both => data[1] & 0xF0,
        DataIdMode::Nibble => cfg.id_nibble() << 4,
    };
    data[1] = high | counter;
    data[0] = crc(cfg, data);
    Ok(())
}

/// The alive counter of a protected frame (byte 1, low nibble).
#[must_use]
pub fn counter(data: &[u8]) -> Option<u8> {
    data.get(1).map(|b| b & 0x0F)
}

/// A sender's state: the next alive counter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct P11Sender {
    cfg: P11Config,
    next: u8,
}

impl P11Sender {
    /// A sender whose first frame carries counter 0.
    pub fn new(cfg: P11Config) -> Result<Self, E2eError> {
        cfg.validate()?;
        Ok(P11Sender { cfg, next: 0 })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &P11Config {
        &self.cfg
    }

    /// The counter the next frame will carry.
    #[must_use]
    pub fn next_counter(&self) -> u8 {
        self.next
    }

    /// Protect `data` with the next counter and advance it (14 → 0).
    pub fn protect(&mut self, data: &mut [u8]) -> Result<(), E2eError> {
        protect(&self.cfg, data, self.next)?;
        self.next = (self.next + 1) % COUNTER_MODULUS;
        Ok(())
    }
}

/// The receiver's classification of one cycle (AUTOSAR `E2E_P11CheckStatusType`
/// without the `OKSOMELOST` split: see [`Check::delta`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum E2eStatus {
    /// A new frame, correctly protected, in sequence.
    Ok,
    /// A correctly protected frame with the same counter as the last one:
    /// stale data (a stuck sender or a duplicated frame).
    Repeated,
    /// A correctly protected frame whose counter jumped by more than
    /// `max_delta_counter`: too many frames were lost in between.
    WrongSequence,
    /// A corrupted or foreign frame: wrong length, CRC, Data ID or counter.
    Error,
    /// No frame arrived this cycle.
    NoData,
}

impl E2eStatus {
    /// AUTOSAR's name for the status.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            E2eStatus::Ok => "OK",
            E2eStatus::Repeated => "REPEATED",
            E2eStatus::WrongSequence => "WRONGSEQUENCE",
            E2eStatus::Error => "ERROR",
            E2eStatus::NoData => "NODATA",
        }
    }
}

impl fmt::Display for E2eStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The result of checking one cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Check {
    /// The classification.
    pub status: E2eStatus,
    /// For `Ok` and `WrongSequence`: the counter advance since the last
    /// accepted frame (1 = nothing lost; 0 for the very first frame).
    /// Otherwise 0.
    pub delta: u8,
}

/// A receiver's state: the last accepted alive counter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct P11Receiver {
    cfg: P11Config,
    last: Option<u8>,
}

impl P11Receiver {
    /// A receiver that has seen no frame yet.
    pub fn new(cfg: P11Config) -> Result<Self, E2eError> {
        cfg.validate()?;
        Ok(P11Receiver { cfg, last: None })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &P11Config {
        &self.cfg
    }

    /// The last accepted counter, if any.
    #[must_use]
    pub fn last_counter(&self) -> Option<u8> {
        self.last
    }

    /// Forget the counter history (e.g. after the sender restarted).
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Classify this cycle's frame (`None`: nothing arrived).
    pub fn check(&mut self, data: Option<&[u8]>) -> Check {
        let none = |status| Check { status, delta: 0 };
        let Some(data) = data else {
            return none(E2eStatus::NoData);
        };
        if data.len() < 2 || data[0] != crc(&self.cfg, data) {
            return none(E2eStatus::Error);
        }
        if self.cfg.mode == DataIdMode::Nibble && data[1] >> 4 != self.cfg.id_nibble() {
            return none(E2eStatus::Error);
        }
        let received = data[1] & 0x0F;
        if received >= COUNTER_MODULUS {
            return none(E2eStatus::Error);
        }
        let Some(last) = self.last else {
            self.last = Some(received);
            return Check {
                status: E2eStatus::Ok,
                delta: 0,
            };
        };
        let delta = (received + COUNTER_MODULUS - last) % COUNTER_MODULUS;
        if delta == 0 {
            return none(E2eStatus::Repeated);
        }
        self.last = Some(received);
        let status = if delta <= self.cfg.max_delta_counter {
            E2eStatus::Ok
        } else {
            E2eStatus::WrongSequence
        };
        Check { status, delta }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AUTOSAR SWS CRC Library (R4.x, §7.2.1.1): CRC-8 SAE J1850 check
    /// values, one call with IsFirstCall = TRUE.
    #[test]
    fn published_crc8_sae_j1850_vectors() {
        let cases: [(&[u8], u8); 8] = [
            (b"123456789", 0x4B),
            (&[0x00, 0x00, 0x00, 0x00], 0x59),
            (&[0xF2, 0x01, 0x83], 0x37),
            (&[0x0F, 0xAA, 0x00, 0x55], 0x79),
            (&[0x00, 0xFF, 0x55, 0x11], 0xB8),
            (
                &[0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF],
                0xCB,
            ),
            (&[0x92, 0x6B, 0x55], 0x8C),
            (&[0xFF, 0xFF, 0xFF, 0xFF], 0x74),
        ];
        for (data, want) in cases {
            assert_eq!(crc8_sae_j1850(data, 0xFF, true), want, "{data:02X?}");
        }
    }

    #[test]
    fn chaining_equals_one_call() {
        let data = [0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF];
        for split in 0..=data.len() {
            let (a, b) = data.split_at(split);
            let c = crc8_sae_j1850(a, 0xFF, true);
            assert_eq!(crc8_sae_j1850(b, c, false), 0xCB, "split at {split}");
        }
    }

    #[test]
    fn profile_crc_is_not_a_plain_crc_over_id_and_payload() {
        // The example of the module docs, and why the chaining matters.
        let cfg = P11Config::new(0x10F0, DataIdMode::Both, 1);
        let frame = [0u8, 0x03, 0x34, 0x12];
        assert_eq!(crc(&cfg, &frame), 0x21);
        let naive = crc8_sae_j1850(&[0xF0, 0x10, 0x03, 0x34, 0x12], 0xFF, true);
        assert_eq!(naive, 0x31);
    }

    #[test]
    fn receiver_classification() {
        let cfg = P11Config::new(0x0123, DataIdMode::Nibble, 2);
        let mut rx = P11Receiver::new(cfg).unwrap();
        let frame = |c: u8| {
            let mut d = [0u8, 0, 0xAB, 0xCD];
            protect(&cfg, &mut d, c).unwrap();
            d
        };
        let st = |rx: &mut P11Receiver, d: Option<&[u8]>| rx.check(d).status;
        assert_eq!(st(&mut rx, None), E2eStatus::NoData);
        assert_eq!(
            rx.check(Some(&frame(13))),
            Check {
                status: E2eStatus::Ok,
                delta: 0
            }
        );
        assert_eq!(st(&mut rx, Some(&frame(13))), E2eStatus::Repeated);
        // 14 lost, 0 arrives: delta 2 over the wrap, within max_delta_counter.
        assert_eq!(
            rx.check(Some(&frame(0))),
            Check {
                status: E2eStatus::Ok,
                delta: 2
            }
        );
        assert_eq!(
            rx.check(Some(&frame(3))),
            Check {
                status: E2eStatus::WrongSequence,
                delta: 3
            }
        );
        assert_eq!(rx.last_counter(), Some(3));
        // The Data ID nibble is checked: 0x1 expected in byte 1's high nibble.
        let mut wrong = frame(4);
        wrong[1] = (wrong[1] & 0x0F) | 0x20;
        wrong[0] = crc(&cfg, &wrong);
        assert_eq!(st(&mut rx, Some(&wrong)), E2eStatus::Error);
        assert_eq!(st(&mut rx, Some(&[0u8][..])), E2eStatus::Error);
        assert_eq!(rx.last_counter(), Some(3), "errors keep the state");
        rx.reset();
        assert_eq!(rx.check(Some(&frame(9))).status, E2eStatus::Ok);
        let mut tx = P11Sender::new(cfg).unwrap();
        for want in (0..15).chain(0..2) {
            let mut d = [0u8; 3];
            tx.protect(&mut d).unwrap();
            assert_eq!(counter(&d), Some(want));
        }
    }

    #[test]
    fn config_validation() {
        assert!(P11Config::new(0x1000, DataIdMode::Nibble, 1)
            .validate()
            .is_err());
        assert!(P11Config::new(0x0FFF, DataIdMode::Nibble, 1)
            .validate()
            .is_ok());
        assert_eq!(
            P11Config::new(1, DataIdMode::Both, 0).validate(),
            Err(E2eError::MaxDeltaCounter)
        );
        assert_eq!(
            P11Config::new(1, DataIdMode::Both, 15).validate(),
            Err(E2eError::MaxDeltaCounter)
        );
        let cfg = P11Config::new(1, DataIdMode::Both, 1);
        assert_eq!(protect(&cfg, &mut [0u8; 1], 0), Err(E2eError::TooShort));
        assert_eq!(protect(&cfg, &mut [0u8; 2], 15), Err(E2eError::Counter));
    }
}
