//! The CAN transport: one trait, two buses.
//!
//! | type | what |
//! |---|---|
//! | [`CanBus`] | send, receive with timeout, non-blocking receive, acceptance filters |
//! | [`BusError`] | timeouts, error frames (bus-off, error-passive, controller problems, ...) and I/O, as one small `Copy` enum ([`BusFaultOf`] with the OS's error kind) |
//! | [`Filter`] | an acceptance filter with SocketCAN's `id`/`mask` semantics |
//! | [`VirtualBus`] | in-process, deterministic, simulated time, injectable faults |
//! | `SocketCanBus` | Linux SocketCAN (`socketcan` feature) |
//! | [`Tap`], [`Census`] | wrappers: record every frame for the log; count received frames by id |
//!
//! Error frames are not frames to the caller: a receive that meets one
//! returns it as `Err` ([`BusError::from_error_frame`]), the way
//! socketcan-rs's `embedded_can` implementation does, so a driver cannot
//! mistake a bus-off report for data.
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::bus::{CanBus, VirtualBus};
//! use sbw_can::clock::SimClock;
//! use sbw_can::CanFrame;
//!
//! let bus = VirtualBus::new(SimClock::new(), 7);
//! let mut host = bus.add_node("host");
//! let mut wheel = bus.add_node("wheel");
//! host.send(&CanFrame::standard(0x201, &[1, 2]).unwrap()).unwrap();
//! assert_eq!(wheel.try_receive().unwrap().unwrap().raw_id(), 0x201);
//! assert_eq!(host.try_receive().unwrap(), None); // no echo of its own frames
//! assert!(wheel.receive(Duration::from_millis(1)).unwrap_err().is_timeout());
//! ```

use std::time::Duration;

use embedded_can::Frame;

pub use crate::status::BusFaultOf;
use crate::CanFrame;

pub mod census;
mod error_frame;
#[cfg(all(feature = "socketcan", target_os = "linux"))]
pub mod socketcan;
pub mod tap;
pub mod virtual_bus;

pub use census::Census;
#[cfg(all(feature = "socketcan", target_os = "linux"))]
pub use socketcan::SocketCanBus;
pub use tap::Tap;
pub use virtual_bus::{Faults, NodeIndex, NodeStats, VirtualBus, VirtualNode};

/// A CAN bus as the loop sees it: one node's view.
///
/// Object safe, so the runtime can choose the bus at start-up
/// (`Box<dyn CanBus>`); implemented for `&mut B` and `Box<B>` too.
pub trait CanBus {
    /// Queue a frame for transmission. Never blocks: a full transmit queue
    /// is [`BusError::TxQueueFull`] (retry next cycle rather than stall a
    /// 1 kHz loop).
    fn send(&mut self, frame: &CanFrame) -> Result<(), BusError>;

    /// The next accepted frame, waiting at most `timeout`
    /// ([`BusError::Timeout`] if none came).
    fn receive(&mut self, timeout: Duration) -> Result<CanFrame, BusError>;

    /// The next accepted frame if one is already there, without waiting.
    fn try_receive(&mut self) -> Result<Option<CanFrame>, BusError>;

    /// Replace the acceptance filters: a frame is received if it matches
    /// any of them. An empty list receives nothing; the default (and
    /// `&[Filter::ACCEPT_ALL]`) receives everything. Error reports are
    /// delivered regardless.
    fn set_filters(&mut self, filters: &[Filter]) -> Result<(), BusError>;

    /// Send any [`embedded_can::Frame`] (converted to [`CanFrame`]).
    fn send_frame<F: Frame>(&mut self, frame: &F) -> Result<(), BusError>
    where
        Self: Sized,
    {
        self.send(&CanFrame::from_frame(frame))
    }
}

/// `CanBus` for a pointer to a bus: every method forwards to the bus
/// pointed to.
macro_rules! forward_can_bus {
    ($($ptr:ty),+) => {$(
        impl<B: CanBus + ?Sized> CanBus for $ptr {
            fn send(&mut self, frame: &CanFrame) -> Result<(), BusError> {
                (**self).send(frame)
            }
            fn receive(&mut self, timeout: Duration) -> Result<CanFrame, BusError> {
                (**self).receive(timeout)
            }
            fn try_receive(&mut self) -> Result<Option<CanFrame>, BusError> {
                (**self).try_receive()
            }
            fn set_filters(&mut self, filters: &[Filter]) -> Result<(), BusError> {
                (**self).set_filters(filters)
            }
        }
    )+};
}

forward_can_bus!(&mut B, Box<B>);

/// Which identifier formats a [`Filter`] accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum IdKind {
    /// 11-bit identifiers only.
    Standard,
    /// 29-bit identifiers only.
    Extended,
    /// Both (the mask then applies to the raw number of either).
    Any,
}

/// An acceptance filter: a frame matches when `frame_id & mask == id & mask`
/// and its id format is accepted. Remote and data frames alike.
///
/// The semantics are SocketCAN's `struct can_filter` (with the EFF flag in
/// the mask for `Standard`/`Extended`), so the virtual bus filters exactly
/// as the kernel would.
///
/// ```
/// use sbw_can::bus::Filter;
/// use sbw_can::CanFrame;
///
/// // SENSO-Wheel answers: 0x210 and 0x211, one filter.
/// let f = Filter::standard(0x210, 0x7FE);
/// assert!(f.matches(&CanFrame::standard(0x211, &[]).unwrap()));
/// assert!(!f.matches(&CanFrame::standard(0x201, &[]).unwrap()));
/// assert!(!f.matches(&CanFrame::extended(0x211, &[]).unwrap()));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Filter {
    /// The identifier bits to compare.
    pub id: u32,
    /// Which bits of the identifier must equal `id`'s.
    pub mask: u32,
    /// Which formats are accepted.
    pub kind: IdKind,
}

impl Filter {
    /// Accepts every frame.
    pub const ACCEPT_ALL: Filter = Filter {
        id: 0,
        mask: 0,
        kind: IdKind::Any,
    };

    /// 11-bit ids with `id & mask` bits equal.
    #[must_use]
    pub const fn standard(id: u16, mask: u16) -> Self {
        Filter {
            id: id as u32 & 0x7FF,
            mask: mask as u32 & 0x7FF,
            kind: IdKind::Standard,
        }
    }

    /// Exactly one 11-bit id.
    #[must_use]
    pub const fn exact(id: u16) -> Self {
        Self::standard(id, 0x7FF)
    }

    /// 29-bit ids with `id & mask` bits equal.
    #[must_use]
    pub const fn extended(id: u32, mask: u32) -> Self {
        Filter {
            id: id & 0x1FFF_FFFF,
            mask: mask & 0x1FFF_FFFF,
            kind: IdKind::Extended,
        }
    }

    /// All commands of one ODrive node (`node << 5 | 0..=31`).
    #[must_use]
    pub const fn odrive_node(node: crate::codec::odrive::NodeId) -> Self {
        Self::standard((node.get() as u16) << 5, 0x7E0)
    }

    /// Does `frame` pass this filter?
    #[must_use]
    pub fn matches(&self, frame: &CanFrame) -> bool {
        let (id, mask) = self.socketcan_words();
        let word = frame.raw_id() | if frame.is_extended() { EFF_FLAG } else { 0 };
        word & mask == id & mask
    }

    /// The `(can_id, can_mask)` pair of the equivalent SocketCAN filter.
    #[must_use]
    pub const fn socketcan_words(&self) -> (u32, u32) {
        match self.kind {
            IdKind::Standard => (self.id, self.mask | EFF_FLAG),
            IdKind::Extended => (self.id | EFF_FLAG, self.mask | EFF_FLAG),
            IdKind::Any => (self.id, self.mask),
        }
    }
}

/// `CAN_EFF_FLAG` of `linux/can.h`: the extended-format bit of an id word.
const EFF_FLAG: u32 = 0x8000_0000;

/// What went wrong on the bus, with the operating system's
/// [`std::io::ErrorKind`] as the detail of an I/O error (the variants and
/// their texts: [`BusFaultOf`]).
pub type BusError = BusFaultOf<std::io::ErrorKind>;

impl From<std::io::Error> for BusError {
    fn from(e: std::io::Error) -> Self {
        if e.kind() == std::io::ErrorKind::TimedOut || e.kind() == std::io::ErrorKind::WouldBlock {
            BusError::Timeout
        } else {
            BusError::Io {
                kind: e.kind(),
                errno: e.raw_os_error(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filter_kinds() {
        let std_frame = CanFrame::standard(0x123, &[]).unwrap();
        let ext_frame = CanFrame::extended(0x123, &[]).unwrap();
        assert!(Filter::ACCEPT_ALL.matches(&std_frame));
        assert!(Filter::ACCEPT_ALL.matches(&ext_frame));
        assert!(Filter::exact(0x123).matches(&std_frame));
        assert!(!Filter::exact(0x123).matches(&ext_frame));
        assert!(Filter::extended(0x123, 0x1FFF_FFFF).matches(&ext_frame));
        assert!(!Filter::extended(0x123, 0x1FFF_FFFF).matches(&std_frame));
        let node = crate::codec::odrive::NodeId::new(3).unwrap();
        let f = Filter::odrive_node(node);
        assert!(f.matches(&CanFrame::standard(0x61, &[]).unwrap()));
        assert!(f.matches(&CanFrame::standard(0x7F, &[]).unwrap()));
        assert!(!f.matches(&CanFrame::standard(0x81, &[]).unwrap()));
    }

    #[test]
    fn error_predicates() {
        assert!(BusError::Timeout.is_timeout());
        assert!(BusError::BusOff.is_fatal());
        assert!(!BusError::ErrorPassive.is_fatal());
        assert!(BusError::Overrun.frames_lost());
        let io: BusError = std::io::Error::from(std::io::ErrorKind::NotFound).into();
        assert_eq!(
            io,
            BusError::Io {
                kind: std::io::ErrorKind::NotFound,
                errno: None
            }
        );
        let e: BusError = std::io::Error::from_raw_os_error(19).into(); // ENODEV
        assert!(e.to_string().contains("os error 19"), "{e}");
        let t: BusError = std::io::Error::from(std::io::ErrorKind::TimedOut).into();
        assert_eq!(t, BusError::Timeout);
    }
}
