//! Linux SocketCAN through the `socketcan` crate (v4, raw classic frames).
//!
//! The socket is opened **non-blocking** and stays so: `try_receive` is a
//! plain read, `receive(timeout)` polls first (`poll(2)`, then a read), and
//! `send` never blocks: a full transmit queue (`ENOBUFS`/`EAGAIN`) is
//! [`BusError::TxQueueFull`] instead of a stall of the 1 kHz loop. All error
//! classes are subscribed (`CAN_RAW_ERR_FILTER` = all), so bus-off,
//! error-passive, controller and protocol problems reach the caller as
//! `Err` through [`BusError::from_error_frame`].
//!
//! ```no_run
//! use std::time::Duration;
//! use sbw_can::bus::{CanBus, Filter, SocketCanBus};
//!
//! let mut bus = SocketCanBus::open("vcan0").unwrap();
//! bus.set_filters(&[Filter::standard(0x210, 0x7FE)]).unwrap(); // 0x210, 0x211
//! match bus.receive(Duration::from_millis(3)) {
//!     Ok(frame) => println!("{frame}"),
//!     Err(e) if e.is_timeout() => println!("nothing within 3 ms"),
//!     Err(e) => eprintln!("bus error: {e}"),
//! }
//! ```

use std::io;
use std::time::Duration;

use socketcan::{CanFilter, CanSocket, EmbeddedFrame, Socket, SocketOptions};

use super::{BusError, CanBus, Filter};
use crate::CanFrame;

/// `ENOBUFS` (asm-generic/errno.h): what a CAN socket's `write` returns
/// when the interface's transmit queue is full.
const ENOBUFS: i32 = 105;

/// A SocketCAN interface (`can0`, `vcan0`, ...).
#[derive(Debug)]
pub struct SocketCanBus {
    socket: CanSocket,
    iface: String,
}

impl SocketCanBus {
    /// Open `iface`, non-blocking, receiving every frame and every error
    /// class.
    pub fn open(iface: &str) -> Result<Self, BusError> {
        let socket = CanSocket::open(iface).map_err(io_error)?;
        socket.set_nonblocking(true).map_err(io_error)?;
        socket.set_error_filter_accept_all().map_err(io_error)?;
        Ok(SocketCanBus {
            socket,
            iface: iface.to_owned(),
        })
    }

    /// The interface name.
    #[must_use]
    pub fn iface(&self) -> &str {
        &self.iface
    }

    /// The underlying socket, for options this type does not wrap
    /// (timestamps, loopback).
    #[must_use]
    pub fn socket(&self) -> &CanSocket {
        &self.socket
    }
}

/// An I/O error of a socket call; timeouts and would-block are
/// [`BusError::Timeout`].
fn io_error(e: io::Error) -> BusError {
    BusError::from(e)
}

/// What a received SocketCAN frame means to the caller: data and remote
/// frames are frames, error frames are errors. Pure (no socket needed).
pub fn map_received(frame: &socketcan::CanFrame) -> Result<CanFrame, BusError> {
    match frame {
        socketcan::CanFrame::Error(e) => {
            let mut data = [0u8; 8];
            let d = e.data();
            let n = d.len().min(8);
            data[..n].copy_from_slice(&d[..n]);
            Err(BusError::from_error_frame(e.error_bits(), &data))
        }
        other => Ok(CanFrame::from_frame(other)),
    }
}

impl CanBus for SocketCanBus {
    fn send(&mut self, frame: &CanFrame) -> Result<(), BusError> {
        let f: socketcan::CanFrame = frame.to_frame().ok_or(BusError::InvalidFrame)?;
        match self.socket.write_frame(&f) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => Err(BusError::TxQueueFull),
            Err(e) if e.raw_os_error() == Some(ENOBUFS) => Err(BusError::TxQueueFull),
            Err(e) => Err(io_error(e)),
        }
    }

    fn receive(&mut self, timeout: Duration) -> Result<CanFrame, BusError> {
        // read_frame_timeout polls, then reads; on a non-blocking socket a
        // spurious wake-up reads WouldBlock, which maps to Timeout too.
        let f = self.socket.read_frame_timeout(timeout).map_err(io_error)?;
        map_received(&f)
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, BusError> {
        match self.socket.read_frame() {
            Ok(f) => map_received(&f).map(Some),
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => Ok(None),
            Err(e) => Err(io_error(e)),
        }
    }

    fn set_filters(&mut self, filters: &[Filter]) -> Result<(), BusError> {
        if filters.is_empty() {
            return self.socket.set_filter_drop_all().map_err(io_error);
        }
        let fs: Vec<CanFilter> = filters
            .iter()
            .map(|f| {
                let (id, mask) = f.socketcan_words();
                CanFilter::new(id, mask)
            })
            .collect();
        self.socket.set_filters(&fs).map_err(io_error)
    }
}

#[cfg(test)]
mod tests {
    //! The SocketCAN side without a kernel: error frames built with the
    //! socketcan crate's own constructor and constants, mapped by the
    //! function the bus uses.
    use super::*;
    use crate::bus::error_frame as ef;
    use socketcan::errors as sc;
    use socketcan::{CanErrorFrame, ErrorCause};

    fn error(class: u32, data: [u8; 8]) -> socketcan::CanFrame {
        socketcan::CanFrame::Error(CanErrorFrame::new_error(class, &data).unwrap())
    }

    #[test]
    fn our_constants_are_the_kernel_ones() {
        assert_eq!(ef::ERR_TX_TIMEOUT, sc::CAN_ERR_TX_TIMEOUT);
        assert_eq!(ef::ERR_LOSTARB, sc::CAN_ERR_LOSTARB);
        assert_eq!(ef::ERR_CRTL, sc::CAN_ERR_CRTL);
        assert_eq!(ef::ERR_PROT, sc::CAN_ERR_PROT);
        assert_eq!(ef::ERR_TRX, sc::CAN_ERR_TRX);
        assert_eq!(ef::ERR_ACK, sc::CAN_ERR_ACK);
        assert_eq!(ef::ERR_BUSOFF, sc::CAN_ERR_BUSOFF);
        assert_eq!(ef::ERR_BUSERROR, sc::CAN_ERR_BUSERROR);
        assert_eq!(ef::ERR_RESTARTED, sc::CAN_ERR_RESTARTED);
        assert_eq!(ef::ERR_CNT, sc::CAN_ERR_CNT);
        use sc::ControllerProblems as P;
        assert_eq!(ef::CRTL_RX_OVERFLOW, P::RX_OVERFLOW.bits());
        assert_eq!(ef::CRTL_TX_OVERFLOW, P::TX_OVERFLOW.bits());
        assert_eq!(ef::CRTL_RX_WARNING, P::RX_WARNING.bits());
        assert_eq!(ef::CRTL_TX_WARNING, P::TX_WARNING.bits());
        assert_eq!(ef::CRTL_RX_PASSIVE, P::RX_PASSIVE.bits());
        assert_eq!(ef::CRTL_TX_PASSIVE, P::TX_PASSIVE.bits());
        assert_eq!(ef::CRTL_ACTIVE, P::ACTIVE.bits());
        assert_eq!(sc::CAN_ERROR_PASSIVE_THRESHOLD, 128);
        assert_eq!(sc::CAN_ERROR_WARNING_THRESHOLD, 96);
    }

    #[test]
    fn error_frames_become_typed_errors() {
        let cases = [
            (sc::CAN_ERR_BUSOFF, [0; 8], BusError::BusOff),
            (
                sc::CAN_ERR_CRTL | sc::CAN_ERR_CNT,
                [0, 0x30, 0, 0, 0, 0, 136, 0],
                BusError::ErrorPassive,
            ),
            (
                sc::CAN_ERR_CRTL | sc::CAN_ERR_CNT,
                [0, 0x0C, 0, 0, 0, 0, 96, 0],
                BusError::ErrorWarning,
            ),
            (
                sc::CAN_ERR_CRTL,
                [0, 0x01, 0, 0, 0, 0, 0, 0],
                BusError::Overrun,
            ),
            (sc::CAN_ERR_ACK, [0; 8], BusError::NoAck),
            (
                sc::CAN_ERR_PROT | sc::CAN_ERR_BUSERROR,
                [0, 0, 0x04, 0x08, 0, 0, 0, 0],
                BusError::Protocol,
            ),
            (sc::CAN_ERR_RESTARTED, [0; 8], BusError::Restarted),
            (sc::CAN_ERR_TX_TIMEOUT, [0; 8], BusError::TxTimeout),
        ];
        for (class, data, want) in cases {
            let f = error(class, data);
            assert_eq!(
                map_received(&f),
                Err(want),
                "class {class:#x} data {data:02X?}"
            );
        }
    }

    #[test]
    fn mapping_agrees_with_socketcans_own_decoding() {
        // Wherever socketcan decodes bus-off or a passive controller, so do
        // we; our choice of one most-severe error never hides those.
        for class in 0..0x400u32 {
            for crtl in [0u8, 0x01, 0x0C, 0x30, 0x40] {
                let data = [1, crtl, 0x04, 0x08, 0x04, 0, 10, 20];
                let f = CanErrorFrame::new_error(class, &data).unwrap();
                let theirs = f.into_error();
                let ours = map_received(&socketcan::CanFrame::Error(f)).unwrap_err();
                if theirs.is_bus_off() {
                    assert_eq!(ours, BusError::BusOff, "class {class:#x}");
                } else if theirs.causes().any(|c| {
                    matches!(c, ErrorCause::Controller(p) if p.intersects(sc::ControllerProblems::RX_PASSIVE | sc::ControllerProblems::TX_PASSIVE))
                }) {
                    assert_eq!(ours, BusError::ErrorPassive, "class {class:#x}");
                }
            }
        }
    }

    #[test]
    fn data_and_remote_frames_pass_through() {
        let d = socketcan::CanFrame::new(socketcan::StandardId::new(0x211).unwrap(), &[1, 2, 3])
            .unwrap();
        assert_eq!(
            map_received(&d),
            Ok(CanFrame::standard(0x211, &[1, 2, 3]).unwrap())
        );
        let r =
            socketcan::CanFrame::new_remote(socketcan::StandardId::new(0x29).unwrap(), 8).unwrap();
        let ours = map_received(&r).unwrap();
        assert!(embedded_can::Frame::is_remote_frame(&ours));
        assert_eq!(embedded_can::Frame::dlc(&ours), 8);
        // And back.
        let back: socketcan::CanFrame = ours.to_frame().unwrap();
        assert_eq!(back, r);
    }

    #[test]
    fn filters_translate_to_kernel_words() {
        let (id, mask) = Filter::exact(0x211).socketcan_words();
        assert_eq!((id, mask), (0x211, 0x7FF | 0x8000_0000));
        let (id, mask) = Filter::extended(0x1234, 0xFFFF).socketcan_words();
        assert_eq!((id, mask), (0x1234 | 0x8000_0000, 0xFFFF | 0x8000_0000));
        assert_eq!(Filter::ACCEPT_ALL.socketcan_words(), (0, 0));
    }

    #[test]
    fn opening_a_missing_interface_is_an_io_error() {
        match SocketCanBus::open("sbwnosuch0") {
            Err(BusError::Io { .. }) => {}
            other => panic!("expected an I/O error, got {other:?}"),
        }
    }
}
