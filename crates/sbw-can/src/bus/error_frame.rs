//! Linux CAN error frames (`linux/can/error.h`) mapped to one [`BusError`],
//! as a pure function: testable without a kernel, and the same mapping for
//! any source of such frames (SocketCAN, a `candump` log).
//!
//! An error frame carries class bits in its id and details in its data
//! (`data[1]` controller state, `data[6]`/`data[7]` the TX/RX error
//! counters). One frame routinely sets several classes (a state change is
//! `CRTL | CNT`), so the mapping picks the *most severe* one, in this
//! order, because the most severe condition is what a supervisor must act
//! on:
//!
//! 1. bus-off
//! 2. error-passive (controller bits, or an error counter ≥ 128)
//! 3. buffer overflow (frames lost)
//! 4. no ACK, TX timeout, transceiver fault, protocol violation / bus error
//! 5. error warning (controller bits, or an error counter ≥ 96)
//! 6. lost arbitration, restarted, back to error-active
//! 7. an unspecified controller problem, then unknown class bits.

use super::BusError;

// Class bits in the id of an error frame (linux/can/error.h).
pub(crate) const ERR_TX_TIMEOUT: u32 = 0x001;
pub(crate) const ERR_LOSTARB: u32 = 0x002;
pub(crate) const ERR_CRTL: u32 = 0x004;
pub(crate) const ERR_PROT: u32 = 0x008;
pub(crate) const ERR_TRX: u32 = 0x010;
pub(crate) const ERR_ACK: u32 = 0x020;
pub(crate) const ERR_BUSOFF: u32 = 0x040;
pub(crate) const ERR_BUSERROR: u32 = 0x080;
pub(crate) const ERR_RESTARTED: u32 = 0x100;
pub(crate) const ERR_CNT: u32 = 0x200;
const KNOWN: u32 = 0x3FF;

// data[1] for ERR_CRTL.
pub(crate) const CRTL_RX_OVERFLOW: u8 = 0x01;
pub(crate) const CRTL_TX_OVERFLOW: u8 = 0x02;
pub(crate) const CRTL_RX_WARNING: u8 = 0x04;
pub(crate) const CRTL_TX_WARNING: u8 = 0x08;
pub(crate) const CRTL_RX_PASSIVE: u8 = 0x10;
pub(crate) const CRTL_TX_PASSIVE: u8 = 0x20;
pub(crate) const CRTL_ACTIVE: u8 = 0x40;

/// Error-counter thresholds (ISO 11898-1; `CAN_ERROR_*_THRESHOLD`).
const WARNING_THRESHOLD: u8 = 96;
const PASSIVE_THRESHOLD: u8 = 128;

impl BusError {
    /// The most severe condition an error frame reports (see the order in
    /// the module docs). `class` is the frame's id without the error flag,
    /// `data` its 8 data bytes.
    ///
    /// ```
    /// use sbw_can::bus::BusError;
    /// // A controller state change to RX/TX passive, with the counters.
    /// let data = [0, 0x30, 0, 0, 0, 0, 130, 0];
    /// assert_eq!(BusError::from_error_frame(0x004 | 0x200, &data), BusError::ErrorPassive);
    /// assert_eq!(BusError::from_error_frame(0x040, &[0; 8]), BusError::BusOff);
    /// ```
    #[must_use]
    pub fn from_error_frame(class: u32, data: &[u8; 8]) -> BusError {
        let has = |bit: u32| class & bit != 0;
        let crtl = if has(ERR_CRTL) { data[1] } else { 0 };
        let (tx, rx) = if has(ERR_CNT) {
            (data[6], data[7])
        } else {
            (0, 0)
        };
        let counters_at = |level: u8| tx >= level || rx >= level;

        if has(ERR_BUSOFF) {
            return BusError::BusOff;
        }
        if crtl & (CRTL_RX_PASSIVE | CRTL_TX_PASSIVE) != 0 || counters_at(PASSIVE_THRESHOLD) {
            return BusError::ErrorPassive;
        }
        if crtl & (CRTL_RX_OVERFLOW | CRTL_TX_OVERFLOW) != 0 {
            return BusError::Overrun;
        }
        if has(ERR_ACK) {
            return BusError::NoAck;
        }
        if has(ERR_TX_TIMEOUT) {
            return BusError::TxTimeout;
        }
        if has(ERR_TRX) {
            return BusError::Transceiver;
        }
        if has(ERR_PROT) || has(ERR_BUSERROR) {
            return BusError::Protocol;
        }
        if crtl & (CRTL_RX_WARNING | CRTL_TX_WARNING) != 0 || counters_at(WARNING_THRESHOLD) {
            return BusError::ErrorWarning;
        }
        if has(ERR_LOSTARB) {
            return BusError::LostArbitration;
        }
        if has(ERR_RESTARTED) {
            return BusError::Restarted;
        }
        if crtl & CRTL_ACTIVE != 0 {
            return BusError::BackToErrorActive;
        }
        if has(ERR_CRTL) {
            return BusError::Controller;
        }
        if has(ERR_CNT) {
            // Counters below the warning level and nothing else: the bus is
            // error-active; report it as such rather than as unknown.
            return BusError::BackToErrorActive;
        }
        BusError::UnknownError(class & !KNOWN)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(class: u32, data: [u8; 8]) -> BusError {
        BusError::from_error_frame(class, &data)
    }

    #[test]
    fn single_classes() {
        assert_eq!(map(ERR_BUSOFF, [0; 8]), BusError::BusOff);
        assert_eq!(map(ERR_ACK, [0; 8]), BusError::NoAck);
        assert_eq!(map(ERR_TX_TIMEOUT, [0; 8]), BusError::TxTimeout);
        assert_eq!(
            map(ERR_TRX, [0, 0, 0, 0, 0x04, 0, 0, 0]),
            BusError::Transceiver
        );
        assert_eq!(
            map(ERR_PROT, [0, 0, 0x04, 0x08, 0, 0, 0, 0]),
            BusError::Protocol
        );
        assert_eq!(map(ERR_BUSERROR, [0; 8]), BusError::Protocol);
        assert_eq!(
            map(ERR_LOSTARB, [7, 0, 0, 0, 0, 0, 0, 0]),
            BusError::LostArbitration
        );
        assert_eq!(map(ERR_RESTARTED, [0; 8]), BusError::Restarted);
        assert_eq!(map(ERR_CRTL, [0; 8]), BusError::Controller);
        assert_eq!(map(0x400, [0; 8]), BusError::UnknownError(0x400));
    }

    #[test]
    fn controller_states() {
        let crtl = |b: u8| map(ERR_CRTL, [0, b, 0, 0, 0, 0, 0, 0]);
        assert_eq!(
            crtl(CRTL_RX_WARNING | CRTL_TX_WARNING),
            BusError::ErrorWarning
        );
        assert_eq!(crtl(CRTL_TX_PASSIVE), BusError::ErrorPassive);
        assert_eq!(crtl(CRTL_RX_OVERFLOW), BusError::Overrun);
        assert_eq!(crtl(CRTL_TX_OVERFLOW), BusError::Overrun);
        assert_eq!(crtl(CRTL_ACTIVE), BusError::BackToErrorActive);
    }

    #[test]
    fn counters_alone_classify_by_threshold() {
        let cnt = |tx: u8, rx: u8| map(ERR_CNT, [0, 0, 0, 0, 0, 0, tx, rx]);
        assert_eq!(cnt(0, 0), BusError::BackToErrorActive);
        assert_eq!(cnt(95, 0), BusError::BackToErrorActive);
        assert_eq!(cnt(96, 0), BusError::ErrorWarning);
        assert_eq!(cnt(0, 127), BusError::ErrorWarning);
        assert_eq!(cnt(0, 128), BusError::ErrorPassive);
        // Counters in the data are ignored when the class bit is not set.
        assert_eq!(
            map(ERR_LOSTARB, [0, 0, 0, 0, 0, 0, 200, 200]),
            BusError::LostArbitration
        );
    }

    #[test]
    fn most_severe_class_wins() {
        // sja1000 style: five classes on one frame.
        let all = ERR_LOSTARB | ERR_CRTL | ERR_PROT | ERR_BUSERROR | ERR_CNT;
        assert_eq!(
            map(all, [3, 0x0C, 0x86, 0x1C, 0, 0, 100, 90]),
            BusError::Protocol
        );
        assert_eq!(
            map(all | ERR_BUSOFF, [3, 0x0C, 0, 0, 0, 0, 0, 0]),
            BusError::BusOff
        );
        // Overflow outranks a warning on the same frame.
        assert_eq!(
            map(
                ERR_CRTL,
                [0, CRTL_RX_OVERFLOW | CRTL_RX_WARNING, 0, 0, 0, 0, 0, 0]
            ),
            BusError::Overrun
        );
        // Passive outranks everything but bus-off.
        assert_eq!(
            map(ERR_ACK | ERR_CRTL, [0, CRTL_RX_PASSIVE, 0, 0, 0, 0, 0, 0]),
            BusError::ErrorPassive
        );
        // Restarted after bus-off with counters back to zero.
        assert_eq!(map(ERR_RESTARTED | ERR_CNT, [0; 8]), BusError::Restarted);
    }
}
