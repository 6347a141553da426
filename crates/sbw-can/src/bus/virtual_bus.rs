//! An in-process CAN bus: several nodes, simulated time, seeded faults.
//!
//! * **Broadcast without echo.** A frame sent by one node is queued for
//!   every *other* node whose acceptance filters match, as on a real bus
//!   (and as SocketCAN with `CAN_RAW_RECV_OWN_MSGS` off).
//! * **Deterministic.** No threads, no wall clock: time is the injected
//!   [`SimClock`]. A frame is delivered when the clock reaches its due time
//!   (send time + injected delay); frames due at the same time arrive in
//!   send order. Random faults draw from a per-node [`SplitMix64`] seeded from
//!   the bus seed and the node's index, and every frame subject to faults
//!   draws the same five numbers whatever the settings, so the same seed
//!   and the same sequence of calls give the same result, and changing one
//!   probability does not reshuffle the others' outcomes.
//! * **Faults on the sending side.** [`Faults`] model a faulty transmitter
//!   or wire segment: they act on the frames a node *sends*, optionally
//!   only those matching a [`Filter`] (e.g. only the feedback frame), and
//!   every receiver sees the same outcome. One-shot faults
//!   ([`VirtualBus::drop_next`], [`corrupt_next`](VirtualBus::corrupt_next),
//!   [`duplicate_next`](VirtualBus::duplicate_next)) act on the next N
//!   matching frames; [`set_bus_off`](VirtualBus::set_bus_off) takes a node
//!   off the bus.
//! * **Waiting in simulated time.** Nobody else runs while a node waits, so
//!   [`CanBus::receive`] with a timeout moves the shared clock forward: to
//!   the due time of the next frame for that node if it comes within the
//!   timeout, else by the whole timeout. [`CanBus::try_receive`] never
//!   moves the clock.
//!
//! ```
//! use std::time::Duration;
//! use sbw_can::bus::{CanBus, Faults, Filter, VirtualBus};
//! use sbw_can::clock::{Clock, SimClock};
//! use sbw_can::CanFrame;
//!
//! let clock = SimClock::new();
//! let bus = VirtualBus::new(clock.clone(), 42);
//! let mut wheel = bus.add_node("wheel");
//! let mut host = bus.add_node("host");
//!
//! // The wheel's feedback frames arrive 2 ms late; other frames on time.
//! bus.set_faults(wheel.index(), Faults {
//!     only: Some(Filter::exact(0x211)),
//!     delay: Duration::from_millis(2),
//!     ..Faults::NONE
//! });
//! wheel.send(&CanFrame::standard(0x211, &[0; 8]).unwrap()).unwrap();
//! assert_eq!(host.try_receive().unwrap(), None);
//! let f = host.receive(Duration::from_millis(5)).unwrap(); // waits 2 ms
//! assert_eq!((f.raw_id(), clock.now()), (0x211, Duration::from_millis(2)));
//! ```

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use super::{BusError, CanBus, Filter};
use crate::clock::{Clock, SimClock};
use crate::CanFrame;
use sbw_core::rng::SplitMix64;

/// Frames a node can have queued before new ones are dropped (and the
/// node's next receive reports [`BusError::Overrun`]), like a socket's
/// receive buffer.
pub const DEFAULT_RX_CAPACITY: usize = 1024;

/// The faults a node's transmissions suffer (all off by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Faults {
    /// Act only on frames matching this filter (`None`: on every frame).
    pub only: Option<Filter>,
    /// Probability that a frame is lost (for every receiver).
    pub drop_probability: f64,
    /// Probability that one data byte of a frame is corrupted (XOR with a
    /// random non-zero mask; frames without data are left intact).
    pub corrupt_probability: f64,
    /// Probability that a frame is delivered twice.
    pub duplicate_probability: f64,
    /// Extra latency before a frame is delivered.
    pub delay: Duration,
}

impl Faults {
    /// No fault.
    pub const NONE: Faults = Faults {
        only: None,
        drop_probability: 0.0,
        corrupt_probability: 0.0,
        duplicate_probability: 0.0,
        delay: Duration::ZERO,
    };

    fn applies_to(&self, frame: &CanFrame) -> bool {
        self.only.is_none_or(|f| f.matches(frame))
    }
}

impl Default for Faults {
    fn default() -> Self {
        Self::NONE
    }
}

/// A node's counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NodeStats {
    /// Frames this node sent successfully (including lost ones).
    pub sent: u64,
    /// Frames this node received.
    pub received: u64,
    /// Frames sent by this node that were lost by a fault.
    pub dropped: u64,
    /// Frames sent by this node that were corrupted by a fault.
    pub corrupted: u64,
    /// Frames sent by this node that were duplicated by a fault.
    pub duplicated: u64,
    /// Frames for this node discarded because its queue was full.
    pub overflowed: u64,
}

/// A node's index on its bus (to address it in fault injection).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodeIndex(pub usize);

#[derive(Clone, Copy, Debug)]
struct Pending {
    due: Duration,
    seq: u64,
    frame: CanFrame,
}

#[derive(Debug)]
struct Node {
    name: String,
    filters: Vec<Filter>,
    queue: VecDeque<Pending>,
    capacity: usize,
    overflow_pending: bool,
    bus_off: bool,
    faults: Faults,
    rng: SplitMix64,
    drop_next: u32,
    corrupt_next: u32,
    duplicate_next: u32,
    stats: NodeStats,
}

#[derive(Debug)]
struct Shared {
    seed: u64,
    seq: u64,
    nodes: Vec<Node>,
}

/// The bus: a handle shared by its nodes (clones are the same bus).
#[derive(Clone, Debug)]
pub struct VirtualBus {
    shared: Arc<Mutex<Shared>>,
    clock: SimClock,
}

/// One node's view of a [`VirtualBus`]; implements [`CanBus`].
#[derive(Debug)]
pub struct VirtualNode {
    shared: Arc<Mutex<Shared>>,
    clock: SimClock,
    index: NodeIndex,
}

fn lock(m: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    // A panic while holding the lock leaves plain data behind, which is
    // still consistent enough for a test to report; never propagate it.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl VirtualBus {
    /// A bus without nodes, on `clock`, with fault randomness from `seed`.
    #[must_use]
    pub fn new(clock: SimClock, seed: u64) -> Self {
        VirtualBus {
            shared: Arc::new(Mutex::new(Shared {
                seed,
                seq: 0,
                nodes: Vec::new(),
            })),
            clock,
        }
    }

    /// The bus's clock.
    #[must_use]
    pub fn clock(&self) -> &SimClock {
        &self.clock
    }

    /// Attach a node (accepting every frame, no faults).
    #[must_use]
    pub fn add_node(&self, name: &str) -> VirtualNode {
        let mut s = lock(&self.shared);
        let index = s.nodes.len();
        // Distinct, well-mixed streams per node: the golden-ratio increment
        // times the index, passed once through the generator.
        let mut mix = SplitMix64::new(s.seed ^ (index as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
        let rng = SplitMix64::new(mix.next_u64());
        s.nodes.push(Node {
            name: name.to_owned(),
            filters: vec![Filter::ACCEPT_ALL],
            queue: VecDeque::new(),
            capacity: DEFAULT_RX_CAPACITY,
            overflow_pending: false,
            bus_off: false,
            faults: Faults::NONE,
            rng,
            drop_next: 0,
            corrupt_next: 0,
            duplicate_next: 0,
            stats: NodeStats::default(),
        });
        VirtualNode {
            shared: Arc::clone(&self.shared),
            clock: self.clock.clone(),
            index: NodeIndex(index),
        }
    }

    fn with_node<R>(&self, node: NodeIndex, f: impl FnOnce(&mut Node) -> R) -> Option<R> {
        lock(&self.shared).nodes.get_mut(node.0).map(f)
    }

    /// Set the faults of `node`'s transmissions (ignored for an unknown
    /// index).
    pub fn set_faults(&self, node: NodeIndex, faults: Faults) {
        self.with_node(node, |n| n.faults = faults);
    }

    /// Lose the next `n` frames `node` sends that match its
    /// [`Faults::only`] filter: a burst of `n` consecutive losses.
    pub fn drop_next(&self, node: NodeIndex, n: u32) {
        self.with_node(node, |x| x.drop_next = x.drop_next.saturating_add(n));
    }

    /// Corrupt one byte of each of the next `n` matching frames `node` sends.
    pub fn corrupt_next(&self, node: NodeIndex, n: u32) {
        self.with_node(node, |x| x.corrupt_next = x.corrupt_next.saturating_add(n));
    }

    /// Deliver each of the next `n` matching frames `node` sends twice.
    pub fn duplicate_next(&self, node: NodeIndex, n: u32) {
        self.with_node(node, |x| {
            x.duplicate_next = x.duplicate_next.saturating_add(n)
        });
    }

    /// Take `node` off the bus (`true`) or restart it (`false`). While
    /// bus-off a node's sends and receives fail with
    /// [`BusError::BusOff`], and frames sent meanwhile are lost to it; its
    /// queue is flushed, as a controller reset does.
    pub fn set_bus_off(&self, node: NodeIndex, off: bool) {
        self.with_node(node, |n| {
            n.bus_off = off;
            if off {
                n.queue.clear();
            }
        });
    }

    /// Set how many frames `node` may have queued.
    pub fn set_rx_capacity(&self, node: NodeIndex, capacity: usize) {
        self.with_node(node, |n| n.capacity = capacity);
    }

    /// `node`'s counters (zero for an unknown index).
    #[must_use]
    pub fn stats(&self, node: NodeIndex) -> NodeStats {
        self.with_node(node, |n| n.stats).unwrap_or_default()
    }

    /// Frames queued for `node`, due or not.
    #[must_use]
    pub fn pending(&self, node: NodeIndex) -> usize {
        self.with_node(node, |n| n.queue.len()).unwrap_or(0)
    }

    /// `node`'s name.
    #[must_use]
    pub fn name(&self, node: NodeIndex) -> Option<String> {
        self.with_node(node, |n| n.name.clone())
    }
}

impl VirtualNode {
    /// This node's index on its bus.
    #[must_use]
    pub fn index(&self) -> NodeIndex {
        self.index
    }

    /// The bus this node is on.
    #[must_use]
    pub fn bus(&self) -> VirtualBus {
        VirtualBus {
            shared: Arc::clone(&self.shared),
            clock: self.clock.clone(),
        }
    }

    /// Pop the next frame due by `now`, or report this node's error.
    fn pop_due(s: &mut Shared, me: usize, now: Duration) -> Result<Option<CanFrame>, BusError> {
        let node = &mut s.nodes[me];
        if node.bus_off {
            return Err(BusError::BusOff);
        }
        if node.overflow_pending {
            node.overflow_pending = false;
            return Err(BusError::Overrun);
        }
        match node.queue.front() {
            Some(p) if p.due <= now => {
                let frame = p.frame;
                node.queue.pop_front();
                node.stats.received += 1;
                Ok(Some(frame))
            }
            _ => Ok(None),
        }
    }
}

impl CanBus for VirtualNode {
    fn send(&mut self, frame: &CanFrame) -> Result<(), BusError> {
        let now = self.clock.now();
        let mut guard = lock(&self.shared);
        let s = &mut *guard;
        let me = self.index.0;
        let sender = &mut s.nodes[me];
        if sender.bus_off {
            return Err(BusError::BusOff);
        }
        sender.stats.sent += 1;

        let mut frame = *frame;
        let mut copies = 1;
        let mut due = now;
        if sender.faults.applies_to(&frame) {
            // Always the same five draws, whatever is enabled (see the
            // module docs on determinism).
            let r = &mut sender.rng;
            let (u_drop, u_corrupt, u_dup) = (r.uniform(), r.uniform(), r.uniform());
            let (r_byte, r_mask) = (r.next_u64(), r.next_u64());
            let f = sender.faults;

            let drop = if sender.drop_next > 0 {
                sender.drop_next -= 1;
                true
            } else {
                u_drop < f.drop_probability
            };
            if drop {
                sender.stats.dropped += 1;
                return Ok(());
            }
            let corrupt = if sender.corrupt_next > 0 {
                sender.corrupt_next -= 1;
                true
            } else {
                u_corrupt < f.corrupt_probability
            };
            let len = frame.data().len();
            if corrupt && len > 0 {
                let byte = (r_byte % len as u64) as usize;
                // 1..=255: a corruption always changes the byte.
                let mask = (r_mask % 255) as u8 + 1;
                frame.data_mut()[byte] ^= mask;
                sender.stats.corrupted += 1;
            }
            let duplicate = if sender.duplicate_next > 0 {
                sender.duplicate_next -= 1;
                true
            } else {
                u_dup < f.duplicate_probability
            };
            if duplicate {
                copies = 2;
                sender.stats.duplicated += 1;
            }
            due = now.saturating_add(f.delay);
        }

        for (i, node) in s.nodes.iter_mut().enumerate() {
            if i == me || node.bus_off || !node.filters.iter().any(|f| f.matches(&frame)) {
                continue;
            }
            for _ in 0..copies {
                if node.queue.len() >= node.capacity {
                    node.overflow_pending = true;
                    node.stats.overflowed += 1;
                    continue;
                }
                s.seq += 1;
                let p = Pending {
                    due,
                    seq: s.seq,
                    frame,
                };
                // Keep the queue ordered by (due, seq): a delayed frame is
                // overtaken by later undelayed ones, as on a real link with
                // a delay element.
                let at = node
                    .queue
                    .iter()
                    .rposition(|q| (q.due, q.seq) <= (p.due, p.seq))
                    .map_or(0, |i| i + 1);
                node.queue.insert(at, p);
            }
        }
        Ok(())
    }

    fn receive(&mut self, timeout: Duration) -> Result<CanFrame, BusError> {
        let now = self.clock.now();
        let mut s = lock(&self.shared);
        if let Some(f) = Self::pop_due(&mut s, self.index.0, now)? {
            return Ok(f);
        }
        let deadline = now.saturating_add(timeout);
        match s.nodes[self.index.0].queue.front() {
            Some(p) if p.due <= deadline => {
                let due = p.due;
                self.clock.advance_to(due);
                Self::pop_due(&mut s, self.index.0, due)?.ok_or(BusError::Timeout)
            }
            _ => {
                self.clock.advance_to(deadline);
                Err(BusError::Timeout)
            }
        }
    }

    fn try_receive(&mut self) -> Result<Option<CanFrame>, BusError> {
        let now = self.clock.now();
        let mut s = lock(&self.shared);
        Self::pop_due(&mut s, self.index.0, now)
    }

    fn set_filters(&mut self, filters: &[Filter]) -> Result<(), BusError> {
        let mut s = lock(&self.shared);
        s.nodes[self.index.0].filters = filters.to_vec();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        // First outputs for seed 0 (reference implementation by Vigna).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        let x = SplitMix64::new(1).uniform();
        assert!((0.0..1.0).contains(&x));
    }
}
