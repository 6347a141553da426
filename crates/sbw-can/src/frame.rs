//! A classic CAN 2.0 frame as plain `Copy` data.
//!
//! The codecs produce and the buses carry this one concrete type, so a frame
//! can be logged, queued in the virtual bus or compared in a test without a
//! kernel. It implements [`embedded_can::Frame`], and [`CanFrame::from_frame`]
//! / [`CanFrame::to_frame`] convert to and from any other implementation
//! (`socketcan::CanFrame`, a HAL's frame type) without going through bytes.
//!
//! ```
//! use sbw_can::embedded_can::Frame as _;
//! use sbw_can::CanFrame;
//!
//! let f = CanFrame::standard(0x201, &[1, 2, 3]).unwrap();
//! assert_eq!(f.raw_id(), 0x201);
//! assert_eq!(f.data(), &[1, 2, 3]);
//! assert!(CanFrame::standard(0x800, &[]).is_none()); // 11-bit ids only
//! assert!(CanFrame::standard(0x201, &[0; 9]).is_none()); // at most 8 bytes
//! ```

use core::fmt;

use embedded_can::{ExtendedId, Frame, Id, StandardId};

/// A classic CAN 2.0 data or remote frame (at most 8 data bytes).
///
/// Bytes beyond [`dlc`](Frame::dlc) are always zero, so the derived equality
/// compares exactly what is on the wire.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct CanFrame {
    id: Id,
    len: u8,
    remote: bool,
    data: [u8; 8],
}

impl CanFrame {
    /// The largest payload of a classic CAN frame.
    pub const MAX_LEN: usize = 8;

    /// A data frame with an 11-bit identifier; `None` if `id > 0x7FF` or
    /// `data` is longer than 8 bytes.
    #[must_use]
    pub fn standard(id: u16, data: &[u8]) -> Option<Self> {
        Self::new(StandardId::new(id)?, data)
    }

    /// A data frame with a 29-bit identifier; `None` if `id > 0x1FFF_FFFF`
    /// or `data` is longer than 8 bytes.
    #[must_use]
    pub fn extended(id: u32, data: &[u8]) -> Option<Self> {
        Self::new(ExtendedId::new(id)?, data)
    }

    /// A data frame from a fixed-size payload (`N <= 8` is checked at
    /// compile time), for codecs whose layout is a constant.
    #[must_use]
    pub const fn from_array<const N: usize>(id: StandardId, payload: [u8; N]) -> Self {
        const { assert!(N <= 8, "a classic CAN frame carries at most 8 bytes") };
        let mut data = [0u8; 8];
        let mut i = 0;
        while i < N {
            data[i] = payload[i];
            i += 1;
        }
        CanFrame {
            id: Id::Standard(id),
            len: N as u8,
            remote: false,
            data,
        }
    }

    /// The identifier as a number (11 or 29 bits; see
    /// [`is_extended`](Frame::is_extended) for which).
    #[must_use]
    pub fn raw_id(&self) -> u32 {
        match self.id {
            Id::Standard(id) => u32::from(id.as_raw()),
            Id::Extended(id) => id.as_raw(),
        }
    }

    /// Copy any [`embedded_can::Frame`] (e.g. `socketcan::CanFrame`) into
    /// this type. A frame longer than 8 bytes (CAN FD) is truncated to 8.
    #[must_use]
    pub fn from_frame<F: Frame>(frame: &F) -> Self {
        let mut data = [0u8; 8];
        let src = frame.data();
        let n = src.len().min(8);
        data[..n].copy_from_slice(&src[..n]);
        let len = if frame.is_remote_frame() {
            frame.dlc().min(8)
        } else {
            n
        };
        CanFrame {
            id: frame.id(),
            // `len <= 8` by construction above.
            len: len as u8,
            remote: frame.is_remote_frame(),
            data: if frame.is_remote_frame() {
                [0; 8]
            } else {
                data
            },
        }
    }

    /// Convert into another [`embedded_can::Frame`] implementation
    /// (`None` only if that type refuses the id or length).
    #[must_use]
    pub fn to_frame<F: Frame>(&self) -> Option<F> {
        if self.remote {
            F::new_remote(self.id, usize::from(self.len))
        } else {
            F::new(self.id, self.data())
        }
    }

    /// The identifier (the [`Frame`] method, callable without importing
    /// the trait).
    #[must_use]
    pub const fn id(&self) -> Id {
        self.id
    }

    /// A 29-bit identifier?
    #[must_use]
    pub const fn is_extended(&self) -> bool {
        matches!(self.id, Id::Extended(_))
    }

    /// A remote (RTR) frame?
    #[must_use]
    pub const fn is_remote_frame(&self) -> bool {
        self.remote
    }

    /// The data length code (for a remote frame: the requested length).
    #[must_use]
    pub const fn dlc(&self) -> usize {
        self.len as usize
    }

    /// The payload (`dlc` bytes; empty for a remote frame).
    #[must_use]
    pub fn data(&self) -> &[u8] {
        if self.remote {
            &[]
        } else {
            &self.data[..usize::from(self.len)]
        }
    }

    /// The full 8-byte data buffer (zero beyond the DLC).
    #[must_use]
    pub fn data_padded(&self) -> &[u8; 8] {
        &self.data
    }

    /// A mutable view of the payload (`dlc` bytes), e.g. to corrupt a frame
    /// in a fault-injection test.
    pub fn data_mut(&mut self) -> &mut [u8] {
        &mut self.data[..usize::from(self.len)]
    }
}

impl Frame for CanFrame {
    fn new(id: impl Into<Id>, data: &[u8]) -> Option<Self> {
        if data.len() > Self::MAX_LEN {
            return None;
        }
        let mut buf = [0u8; 8];
        buf[..data.len()].copy_from_slice(data);
        Some(CanFrame {
            id: id.into(),
            len: data.len() as u8,
            remote: false,
            data: buf,
        })
    }

    fn new_remote(id: impl Into<Id>, dlc: usize) -> Option<Self> {
        if dlc > Self::MAX_LEN {
            return None;
        }
        Some(CanFrame {
            id: id.into(),
            len: dlc as u8,
            remote: true,
            data: [0; 8],
        })
    }

    fn is_extended(&self) -> bool {
        CanFrame::is_extended(self)
    }

    fn is_remote_frame(&self) -> bool {
        CanFrame::is_remote_frame(self)
    }

    fn id(&self) -> Id {
        CanFrame::id(self)
    }

    fn dlc(&self) -> usize {
        CanFrame::dlc(self)
    }

    fn data(&self) -> &[u8] {
        CanFrame::data(self)
    }
}

/// `candump`-like: `201#0102` for data, `201#R2` for remote frames,
/// extended ids with 8 hex digits.
impl fmt::Debug for CanFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

/// `candump -L` payload syntax: `201#0102`, `12345678#FF`, `201#R2`.
impl fmt::Display for CanFrame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.id {
            Id::Standard(id) => write!(f, "{:03X}#", id.as_raw())?,
            Id::Extended(id) => write!(f, "{:08X}#", id.as_raw())?,
        }
        if self.remote {
            return write!(f, "R{}", self.len);
        }
        for b in self.data() {
            write!(f, "{b:02X}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_is_zero_and_equality_is_wire_equality() {
        let a = CanFrame::standard(0x10, &[1, 2]).unwrap();
        let mut b = CanFrame::standard(0x10, &[1, 2, 3]).unwrap();
        assert_ne!(a, b);
        b = CanFrame::standard(0x10, &[1, 2]).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.data_padded(), &[1, 2, 0, 0, 0, 0, 0, 0]);
    }

    #[test]
    fn remote_frames_have_a_dlc_but_no_data() {
        let r = CanFrame::new_remote(StandardId::new(0x29).unwrap(), 8).unwrap();
        assert!(r.is_remote_frame());
        assert_eq!(r.dlc(), 8);
        assert!(r.data().is_empty());
        assert!(CanFrame::new_remote(StandardId::ZERO, 9).is_none());
    }

    #[test]
    fn display_is_candump_syntax() {
        extern crate std;
        use std::string::ToString;
        assert_eq!(
            CanFrame::standard(0x201, &[0xAB, 0x01])
                .unwrap()
                .to_string(),
            "201#AB01"
        );
        assert_eq!(
            CanFrame::extended(0x1234_5678, &[]).unwrap().to_string(),
            "12345678#"
        );
        let r = CanFrame::new_remote(StandardId::new(0x29).unwrap(), 8).unwrap();
        assert_eq!(r.to_string(), "029#R8");
    }

    #[test]
    fn conversion_round_trip_through_itself() {
        let a = CanFrame::extended(0x1ABC_DEF0, &[9; 8]).unwrap();
        let b: CanFrame = a.to_frame().unwrap();
        assert_eq!(CanFrame::from_frame(&b), a);
        assert_eq!(a.raw_id(), 0x1ABC_DEF0);
    }
}
