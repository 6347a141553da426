//! A preallocated single-producer single-consumer ring buffer that never
//! blocks the producer: when it is full, the record is dropped and
//! counted.
//!
//! The 1 kHz loop is the producer; a logger thread is the consumer. The
//! producer's [`push`](Producer::push) is wait-free (two atomic loads, one
//! copy, one atomic store), allocates nothing and takes no lock, so a slow
//! disk or a descheduled logger can cost log records but never a deadline.
//! Loss is never silent: [`Producer::dropped`] and [`Consumer::dropped`]
//! report how many records did not fit.
//!
//! The two halves are separate, non-`Clone` types created together by
//! [`channel`], so "single producer, single consumer" is enforced by the
//! type system rather than by a comment.
//!
//! ```
//! let (mut tx, mut rx) = sbw_can::log::ring::channel::<u32>(4);
//! for i in 0..6 {
//!     tx.push(i); // the last two do not fit
//! }
//! assert_eq!(tx.dropped(), 2);
//! let got: Vec<u32> = std::iter::from_fn(|| rx.pop()).collect();
//! assert_eq!(got, [0, 1, 2, 3]);
//! ```
//!
//! # Memory ordering
//!
//! Lamport's ring with monotonically increasing indices `head` (next slot
//! to read, written only by the consumer) and `tail` (next slot to write,
//! written only by the producer); slot `i` is `i mod capacity`. The
//! producer writes the slot, then publishes it with a `Release` store of
//! `tail`; the consumer's `Acquire` load of `tail` makes that write
//! visible before it reads the slot. Symmetrically, the consumer's
//! `Release` store of `head` after copying a slot out tells the producer
//! (by its `Acquire` load) that the slot may be overwritten. Each slot is
//! thus accessed by at most one side at a time. This is the only module
//! besides `runtime::rt` with `unsafe`.
#![allow(unsafe_code)]

use std::cell::UnsafeCell;
use std::mem::MaybeUninit;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;

/// Keeps `head` and `tail` on separate cache lines, so the two threads do
/// not invalidate each other's line on every push and pop.
#[repr(align(128))]
struct Padded<T>(T);

struct Shared<T> {
    head: Padded<AtomicUsize>,
    tail: Padded<AtomicUsize>,
    dropped: Padded<AtomicU64>,
    slots: Box<[UnsafeCell<MaybeUninit<T>>]>,
}

// SAFETY: the slots are only accessed under the SPSC protocol described in
// the module docs (a slot is owned by exactly one side between the
// Release/Acquire pairs on `head` and `tail`), and `T: Send` values are
// moved, by copy, from the producer's thread to the consumer's.
unsafe impl<T: Send> Sync for Shared<T> {}
// SAFETY: as above; the buffer owns `T`s that may be sent between threads.
unsafe impl<T: Send> Send for Shared<T> {}

/// The writing half (the loop's side).
pub struct Producer<T> {
    shared: Arc<Shared<T>>,
    /// The producer's own copy of `tail` (only it writes `tail`).
    tail: usize,
    /// The last `head` seen: refreshed only when the ring looks full, so
    /// most pushes touch no cache line the consumer writes.
    head_cache: usize,
}

/// The reading half (the logger's side).
pub struct Consumer<T> {
    shared: Arc<Shared<T>>,
    head: usize,
    tail_cache: usize,
}

/// A ring with room for `capacity` records (at least 1), allocated here
/// once.
#[must_use]
pub fn channel<T: Copy + Send>(capacity: usize) -> (Producer<T>, Consumer<T>) {
    let capacity = capacity.max(1);
    let slots = (0..capacity)
        .map(|_| UnsafeCell::new(MaybeUninit::uninit()))
        .collect();
    let shared = Arc::new(Shared {
        head: Padded(AtomicUsize::new(0)),
        tail: Padded(AtomicUsize::new(0)),
        dropped: Padded(AtomicU64::new(0)),
        slots,
    });
    (
        Producer {
            shared: Arc::clone(&shared),
            tail: 0,
            head_cache: 0,
        },
        Consumer {
            shared,
            head: 0,
            tail_cache: 0,
        },
    )
}

impl<T: Copy + Send> Producer<T> {
    /// Append `value`; `false` (and one more [`dropped`](Self::dropped)) if
    /// the ring is full. Never blocks, never allocates.
    pub fn push(&mut self, value: T) -> bool {
        let cap = self.shared.slots.len();
        if self.tail.wrapping_sub(self.head_cache) >= cap {
            self.head_cache = self.shared.head.0.load(Ordering::Acquire);
            if self.tail.wrapping_sub(self.head_cache) >= cap {
                self.shared.dropped.0.fetch_add(1, Ordering::Relaxed);
                return false;
            }
        }
        let slot = &self.shared.slots[self.tail % cap];
        // SAFETY: `tail - head < capacity`, so this slot is not one the
        // consumer may be reading (those are in `head..tail`), and only this
        // producer writes slots; the consumer sees the write only after the
        // Release store below.
        unsafe { (*slot.get()).write(value) };
        self.tail = self.tail.wrapping_add(1);
        self.shared.tail.0.store(self.tail, Ordering::Release);
        true
    }

    /// Records dropped because the ring was full, since creation.
    #[must_use]
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.0.load(Ordering::Relaxed)
    }

    /// The capacity.
    #[must_use]
    pub fn capacity(&self) -> usize {
        self.shared.slots.len()
    }

    /// Free slots now (a snapshot: the consumer may free more meanwhile).
    /// A producer that may wait — a run in simulated time, not a real-time
    /// loop — checks it before pushing so that nothing is dropped.
    #[must_use]
    pub fn free(&self) -> usize {
        let head = self.shared.head.0.load(Ordering::Acquire);
        self.shared.slots.len() - self.tail.wrapping_sub(head)
    }
}

impl<T: Copy + Send> Consumer<T> {
    /// Take the oldest record, if any.
    pub fn pop(&mut self) -> Option<T> {
        if self.head == self.tail_cache {
            self.tail_cache = self.shared.tail.0.load(Ordering::Acquire);
            if self.head == self.tail_cache {
                return None;
            }
        }
        let cap = self.shared.slots.len();
        let slot = &self.shared.slots[self.head % cap];
        // SAFETY: `head < tail` (Acquire-loaded), so the producer finished
        // writing this slot before publishing `tail`, and it will not write
        // it again until the Release store of `head` below; `T: Copy`, so
        // copying it out leaves nothing to drop.
        let value = unsafe { (*slot.get()).assume_init_read() };
        self.head = self.head.wrapping_add(1);
        self.shared.head.0.store(self.head, Ordering::Release);
        Some(value)
    }

    /// Records waiting (a snapshot: the producer may add more meanwhile).
    #[must_use]
    pub fn len(&self) -> usize {
        self.shared
            .tail
            .0
            .load(Ordering::Acquire)
            .wrapping_sub(self.head)
    }

    /// No record waiting (a snapshot).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Records the producer dropped because the ring was full.
    #[must_use]
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.0.load(Ordering::Relaxed)
    }

    /// Whether the producer half still exists.
    #[must_use]
    pub fn producer_alive(&self) -> bool {
        Arc::strong_count(&self.shared) > 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_around_many_times_in_order() {
        let (mut tx, mut rx) = channel::<u64>(3);
        let mut next = 0;
        for i in 0..1000u64 {
            assert!(tx.push(i));
            if i % 2 == 1 {
                while let Some(v) = rx.pop() {
                    assert_eq!(v, next);
                    next += 1;
                }
            }
        }
        assert_eq!(tx.dropped(), 0);
        assert_eq!(next, 1000);
        assert!(rx.is_empty());
    }

    #[test]
    fn full_ring_drops_and_counts_then_recovers() {
        let (mut tx, mut rx) = channel::<u8>(2);
        assert!(tx.push(1));
        assert!(tx.push(2));
        assert!(!tx.push(3));
        assert_eq!(rx.dropped(), 1);
        assert_eq!(rx.len(), 2);
        assert_eq!(rx.pop(), Some(1));
        assert!(tx.push(4));
        assert_eq!(rx.pop(), Some(2));
        assert_eq!(rx.pop(), Some(4));
        assert_eq!(rx.pop(), None);
        assert!(rx.producer_alive());
        drop(tx);
        assert!(!rx.producer_alive());
    }
}
