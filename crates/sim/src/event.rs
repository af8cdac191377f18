//! The deterministic event queue: events pop in order of (time, class,
//! insertion sequence), so equal-time events of one class come out first in,
//! first out.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use binc_proto::SimTime;

/// Priority of an event among events at the same instant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum EventClass {
    /// A transmission ends: its receptions complete first, so a reception
    /// ending at `t` never overlaps a transmission starting at `t`.
    TxEnd = 0,
    /// A protocol timer.
    Timer = 1,
}

#[derive(Debug)]
struct Item<E> {
    time: SimTime,
    class: EventClass,
    seq: u64,
    event: E,
}

impl<E> Item<E> {
    fn key(&self) -> (SimTime, EventClass, u64) {
        (self.time, self.class, self.seq)
    }
}

impl<E> PartialEq for Item<E> {
    fn eq(&self, other: &Self) -> bool {
        self.key() == other.key()
    }
}
impl<E> Eq for Item<E> {}
impl<E> PartialOrd for Item<E> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl<E> Ord for Item<E> {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap is a max-heap: reverse for earliest first.
        other.key().cmp(&self.key())
    }
}

/// A min-queue of events with FIFO tie-breaks.
#[derive(Debug)]
pub struct EventQueue<E> {
    heap: BinaryHeap<Item<E>>,
    next_seq: u64,
    popped: u64,
}

impl<E> Default for EventQueue<E> {
    fn default() -> Self {
        EventQueue { heap: BinaryHeap::new(), next_seq: 0, popped: 0 }
    }
}

impl<E> EventQueue<E> {
    /// An empty queue.
    pub fn new() -> Self {
        Self::default()
    }

    /// Schedules `event` at `time`.
    pub fn push(&mut self, time: SimTime, class: EventClass, event: E) {
        let seq = self.next_seq;
        self.next_seq += 1;
        self.heap.push(Item { time, class, seq, event });
    }

    /// Removes and returns the earliest event if it is before `limit`.
    pub fn pop_before(&mut self, limit: SimTime) -> Option<(SimTime, E)> {
        if self.heap.peek()?.time >= limit {
            return None;
        }
        let item = self.heap.pop()?;
        self.popped += 1;
        Some((item.time, item.event))
    }

    /// Events waiting.
    pub fn len(&self) -> usize {
        self.heap.len()
    }

    /// True when nothing waits.
    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    /// Events popped so far.
    pub fn popped(&self) -> u64 {
        self.popped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orders_by_time_then_class_then_fifo() {
        let mut q = EventQueue::new();
        q.push(SimTime(5), EventClass::Timer, "t5-timer-a");
        q.push(SimTime(5), EventClass::TxEnd, "t5-txend");
        q.push(SimTime(1), EventClass::Timer, "t1");
        q.push(SimTime(5), EventClass::Timer, "t5-timer-b");
        q.push(SimTime(9), EventClass::TxEnd, "t9");
        let mut out = Vec::new();
        while let Some((_, e)) = q.pop_before(SimTime(9)) {
            out.push(e);
        }
        assert_eq!(out, ["t1", "t5-txend", "t5-timer-a", "t5-timer-b"]);
        assert_eq!(q.len(), 1);
        assert_eq!(q.popped(), 4);
        assert_eq!(q.pop_before(SimTime(10)), Some((SimTime(9), "t9")));
    }

    proptest::proptest! {
        #[test]
        fn pops_are_sorted_and_stable(times in proptest::collection::vec(0u64..20, 0..200)) {
            let mut q = EventQueue::new();
            for (i, t) in times.iter().enumerate() {
                q.push(SimTime(*t), EventClass::Timer, i);
            }
            let mut expected: Vec<(u64, usize)> = times.iter().copied().zip(0..).collect();
            expected.sort();
            let mut got = Vec::new();
            while let Some((t, i)) = q.pop_before(SimTime::NEVER) {
                got.push((t.0, i));
            }
            proptest::prop_assert_eq!(got, expected);
        }
    }
}
