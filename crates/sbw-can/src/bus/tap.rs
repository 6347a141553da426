//! A bus wrapper that remembers every frame sent and received since the
//! last [`Tap::drain`], in a fixed-capacity buffer (no allocation, O(1) per
//! frame), so a 1 kHz loop can hand its raw traffic to the logging thread
//! (`/can/rx`, `/can/tx`, candump) once per period.
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::bus::{CanBus, Tap, VirtualBus};
//! use sbw_can::clock::SimClock;
//! use sbw_can::CanFrame;
//!
//! let bus = VirtualBus::new(SimClock::new(), 1);
//! let (mut a, mut b) = (Tap::<_, 8>::new(bus.add_node("a")), bus.add_node("b"));
//! a.send(&CanFrame::standard(0x201, &[1, 2]).unwrap()).unwrap();
//! b.send(&CanFrame::standard(0x211, &[3]).unwrap()).unwrap();
//! let _ = a.receive(Duration::from_millis(1)).unwrap();
//! let mut seen = Vec::new();
//! let lost = a.drain(|sent, f| seen.push((sent, f.to_string())));
//! assert_eq!(lost, 0);
//! assert_eq!(seen, [(true, "201#0102".to_string()), (false, "211#03".to_string())]);
//! ```

use core::time::Duration;

use super::{BusError, CanBus, Filter};
use crate::{CanFrame, StandardId};

/// A [`CanBus`] that records its traffic, up to `N` frames between drains
/// (more are counted, not kept).
#[derive(Debug)]
pub struct Tap<B: CanBus, const N: usize> {
    inner: B,
    frames: [(bool, CanFrame); N],
    len: usize,
    lost: u64,
}

impl<B: CanBus, const N: usize> Tap<B, N> {
    /// Wrap `inner`.
    pub fn new(inner: B) -> Self {
        Tap {
            inner,
            frames: [(false, CanFrame::from_array(StandardId::ZERO, [])); N],
            len: 0,
            lost: 0,
        }
    }

    /// The wrapped bus.
    #[must_use]
    pub fn inner(&self) -> &B {
        &self.inner
    }

    /// The wrapped bus, mutably.
    pub fn inner_mut(&mut self) -> &mut B {
        &mut self.inner
    }

    fn record(&mut self, sent: bool, f: &CanFrame) {
        if self.len < N {
            self.frames[self.len] = (sent, *f);
            self.len += 1;
        } else {
            self.lost += 1;
        }
    }

    /// Hand every recorded frame to `f(sent, frame)` in order (`sent`:
    /// transmitted by this node, otherwise received) and forget them;
    /// returns how many did not fit since the last drain.
    pub fn drain(&mut self, mut f: impl FnMut(bool, &CanFrame)) -> u64 {
        for (sent, frame) in &self.frames[..self.len] {
            f(*sent, frame);
        }
        self.len = 0;
        core::mem::take(&mut self.lost)
    }
}

impl<B: CanBus, const N: usize> CanBus for Tap<B, N> {
    fn send(&mut self, frame: &CanFrame) -> Result<(), BusError> {
        let r = self.inner.send(frame);
        if r.is_ok() {
            self.record(true, frame);
        }
        r
    }

    fn receive(&mut self, timeout: Duration) -> Result<CanFrame, BusError> {
        let f = self.inner.receive(timeout)?;
        self.record(false, &f);
        Ok(f)
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, BusError> {
        let f = self.inner.try_receive()?;
        if let Some(f) = &f {
            self.record(false, f);
        }
        Ok(f)
    }

    fn set_filters(&mut self, filters: &[Filter]) -> Result<(), BusError> {
        self.inner.set_filters(filters)
    }
}
