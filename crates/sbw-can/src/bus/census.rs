//! A bus wrapper that counts what it receives, by identifier, in a fixed
//! table (no allocation, a short linear search per frame), so that a
//! failed bring-up can say what *was* on the bus ("0x210 ×0, but 0x211
//! ×1182": a filter, a wrong node id, a drive in another mode), and a run
//! can report the frames it did not expect.
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::bus::{CanBus, Census, VirtualBus};
//! use sbw_can::clock::SimClock;
//! use sbw_can::CanFrame;
//!
//! let bus = VirtualBus::new(SimClock::new(), 1);
//! let (mut a, mut b) = (Census::<_, 4>::new(bus.add_node("a")), bus.add_node("b"));
//! for id in [0x211, 0x211, 0x0F0] {
//!     b.send(&CanFrame::standard(id, &[0; 4]).unwrap()).unwrap();
//! }
//! while a.receive(Duration::from_millis(1)).is_ok() {}
//! assert_eq!(a.frames(), 3);
//! assert_eq!(a.to_string(), "3 frames: 0x211 ×2, 0x0F0 ×1");
//! ```

use core::fmt;
use core::time::Duration;

use super::{BusError, CanBus, Filter};
use crate::CanFrame;

/// A [`CanBus`] that counts received frames per identifier (the first `N`
/// distinct identifiers; frames of further ones are counted as `others`)
/// and received bus errors.
#[derive(Debug)]
pub struct Census<B: CanBus, const N: usize> {
    inner: B,
    /// `(raw id | EFF flag, count)`, in order of first appearance.
    ids: [(u32, u64); N],
    len: usize,
    others: u64,
    frames: u64,
    errors: u64,
    last_error: Option<BusError>,
}

/// The extended-format bit of a table key (as in SocketCAN's id word).
const EXTENDED: u32 = 0x8000_0000;

impl<B: CanBus, const N: usize> Census<B, N> {
    /// Wrap `inner`, nothing counted.
    pub fn new(inner: B) -> Self {
        Census {
            inner,
            ids: [(0, 0); N],
            len: 0,
            others: 0,
            frames: 0,
            errors: 0,
            last_error: None,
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

    /// Forget every count.
    pub fn clear(&mut self) {
        self.len = 0;
        self.others = 0;
        self.frames = 0;
        self.errors = 0;
        self.last_error = None;
    }

    /// Frames received since the last [`clear`](Self::clear).
    #[must_use]
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Bus errors (error frames, I/O errors; not timeouts) received.
    #[must_use]
    pub fn errors(&self) -> u64 {
        self.errors
    }

    /// How many frames with standard id `id` were received.
    #[must_use]
    pub fn count(&self, id: u16) -> u64 {
        self.seen()
            .find(|&(i, ext, _)| !ext && i == u32::from(id))
            .map_or(0, |(_, _, n)| n)
    }

    /// `(raw id, extended, count)` for every identifier in the table, in
    /// order of first appearance.
    pub fn seen(&self) -> impl Iterator<Item = (u32, bool, u64)> + '_ {
        self.ids[..self.len]
            .iter()
            .map(|&(key, n)| (key & !EXTENDED, key & EXTENDED != 0, n))
    }

    fn record(&mut self, f: &CanFrame) {
        self.frames += 1;
        let key = f.raw_id() | if f.is_extended() { EXTENDED } else { 0 };
        if let Some(e) = self.ids[..self.len].iter_mut().find(|e| e.0 == key) {
            e.1 += 1;
        } else if self.len < N {
            self.ids[self.len] = (key, 1);
            self.len += 1;
        } else {
            self.others += 1;
        }
    }

    fn note<T>(&mut self, r: &Result<T, BusError>) {
        if let Err(e) = r {
            if !e.is_timeout() {
                self.errors += 1;
                self.last_error = Some(*e);
            }
        }
    }
}

impl<B: CanBus, const N: usize> fmt::Display for Census<B, N> {
    /// `3 frames: 0x211 ×2, 0x0F0 ×1` (extended ids with 8 digits), then
    /// other ids and bus errors where there were any; `no frames` when
    /// nothing came.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.frames == 0 {
            f.write_str("no frames")?;
        } else {
            write!(f, "{} frames:", self.frames)?;
            for (k, (id, ext, n)) in self.seen().enumerate() {
                let sep = if k == 0 { " " } else { ", " };
                if ext {
                    write!(f, "{sep}0x{id:08X} ×{n}")?;
                } else {
                    write!(f, "{sep}0x{id:03X} ×{n}")?;
                }
            }
            if self.others > 0 {
                write!(f, ", {} of other ids", self.others)?;
            }
        }
        if let Some(e) = self.last_error {
            write!(f, "; {} bus errors (last: {e})", self.errors)?;
        }
        Ok(())
    }
}

impl<B: CanBus, const N: usize> CanBus for Census<B, N> {
    fn send(&mut self, frame: &CanFrame) -> Result<(), BusError> {
        self.inner.send(frame)
    }

    fn receive(&mut self, timeout: Duration) -> Result<CanFrame, BusError> {
        let r = self.inner.receive(timeout);
        self.note(&r);
        if let Ok(f) = &r {
            self.record(f);
        }
        r
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, BusError> {
        let r = self.inner.try_receive();
        self.note(&r);
        if let Ok(Some(f)) = &r {
            self.record(f);
        }
        r
    }

    fn set_filters(&mut self, filters: &[Filter]) -> Result<(), BusError> {
        self.inner.set_filters(filters)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bus::VirtualBus;
    use crate::clock::SimClock;

    #[test]
    fn full_table_counts_the_rest_and_extended_ids_are_apart() {
        let bus = VirtualBus::new(SimClock::new(), 1);
        let mut a = Census::<_, 2>::new(bus.add_node("a"));
        let mut b = bus.add_node("b");
        b.send(&CanFrame::standard(0x10, &[]).unwrap()).unwrap();
        b.send(&CanFrame::extended(0x10, &[]).unwrap()).unwrap();
        b.send(&CanFrame::standard(0x20, &[]).unwrap()).unwrap();
        while let Ok(Some(_)) = a.try_receive() {}
        assert_eq!(a.frames(), 3);
        assert_eq!(a.count(0x10), 1);
        assert_eq!(a.count(0x20), 0, "beyond the table");
        assert_eq!(
            a.to_string(),
            "3 frames: 0x010 ×1, 0x00000010 ×1, 1 of other ids"
        );
        a.clear();
        assert_eq!(a.to_string(), "no frames");
    }
}
