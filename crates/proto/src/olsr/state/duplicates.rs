//! Duplicate set (RFC 3626 section 3.4) and the default forwarding
//! algorithm's bookkeeping (section 3.4.1).

use rustc_hash::FxHashMap;

use crate::{NodeId, SimDuration, SimTime};

/// One tuple of the duplicate set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DuplicateTuple {
    /// D_retransmitted.
    pub retransmitted: bool,
    /// D_iface_list: the channels (bit [`crate::Channel::index`]) on which
    /// the message was considered for forwarding. A node has one OLSR
    /// interface per channel.
    pub ifaces: u8,
    /// D_time.
    pub time: SimTime,
}

/// A duplicate tuple packed into one word: D_time in the low 60 bits
/// (microseconds: 36,000 years), D_iface_list in bits 60-61,
/// D_retransmitted in bit 62. A node holds thousands of tuples in a
/// connected network, so their size is most of its memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Packed(u64);

impl Packed {
    const TIME: u64 = (1 << 60) - 1;

    pub(super) fn new(t: DuplicateTuple) -> Packed {
        debug_assert!(t.time.0 <= Self::TIME && t.ifaces < 4);
        Packed(t.time.0.min(Self::TIME) | u64::from(t.ifaces & 3) << 60 | u64::from(t.retransmitted) << 62)
    }

    pub(super) fn get(self) -> DuplicateTuple {
        DuplicateTuple {
            retransmitted: self.0 >> 62 & 1 == 1,
            ifaces: (self.0 >> 60 & 3) as u8,
            time: SimTime(self.0 & Self::TIME),
        }
    }
}

/// The key (D_addr, D_seq_num) in one word.
pub(super) fn dup_key(origin: NodeId, seq: u16) -> u64 {
    u64::from(origin) << 16 | u64::from(seq)
}

/// Duplicate set (section 3.4): (D_addr, D_seq_num) -> tuple, hashed (it is
/// only ever looked up by key) and packed into two words a tuple. A tuple
/// is made when a message is processed (step 3) or considered for
/// forwarding (section 3.4.1), whichever comes first, so that a message is
/// processed once whoever relays it, and relayed at most once per
/// interface. Expired tuples count as absent; `purge` drops them at most
/// four times per DUP_HOLD_TIME.
#[derive(Debug, Clone, Default)]
pub struct DuplicateSet {
    tuples: FxHashMap<u64, Packed>,
    next_purge: SimTime,
}

impl DuplicateSet {
    /// Section 3.4 step 3.1: whether (origin, seq) has been processed and
    /// is still remembered.
    pub fn processed(&self, now: SimTime, origin: NodeId, seq: u16) -> bool {
        self.tuples.get(&dup_key(origin, seq)).is_some_and(|d| d.get().time >= now)
    }

    /// Looks (origin, seq) up only to bring its slot into the cache: a
    /// packet's messages are warmed in one tight pass before any is
    /// processed, so that their cache misses overlap instead of coming one
    /// after another. Returns a value the caller must use (so the lookup is
    /// not optimised away); it changes nothing.
    pub fn warm(&self, origin: NodeId, seq: u16) -> u64 {
        self.tuples.get(&dup_key(origin, seq)).map_or(0, |d| d.0)
    }

    /// Section 3.4 step 3.2: records that (origin, seq) was processed, for
    /// `hold`. A message its type's rules discard unprocessed (a TC from a
    /// sender that is not a symmetric neighbour, section 9.5 step 1) is not
    /// recorded, so a copy relayed by a symmetric neighbour is still
    /// processed.
    pub fn record_processed(&mut self, now: SimTime, origin: NodeId, seq: u16, hold: SimDuration) {
        let fresh = Packed::new(DuplicateTuple { retransmitted: false, ifaces: 0, time: now + hold });
        let d = self.tuples.entry(dup_key(origin, seq)).or_insert(fresh);
        if d.get().time < now {
            *d = fresh;
        }
    }

    /// The default forwarding algorithm (section 3.4.1), steps 2-4, for a
    /// message received on `channel` from a symmetric neighbour: it is
    /// considered once per interface and never after it was retransmitted;
    /// it is retransmitted if it came from an MPR selector with TTL > 1.
    /// Returns whether to retransmit.
    #[allow(clippy::too_many_arguments)]
    pub fn consider(
        &mut self,
        now: SimTime,
        origin: NodeId,
        seq: u16,
        channel: crate::Channel,
        from_selector: bool,
        ttl: u8,
        hold: SimDuration,
    ) -> bool {
        let bit = 1u8 << channel.index();
        let unseen = Packed::new(DuplicateTuple { retransmitted: false, ifaces: 0, time: now });
        let slot = self.tuples.entry(dup_key(origin, seq)).or_insert(unseen);
        let d = slot.get();
        let live = d.time >= now;
        if live && (d.retransmitted || d.ifaces & bit != 0) {
            return false;
        }
        let retransmit = from_selector && ttl > 1;
        let ifaces = if live { d.ifaces } else { 0 } | bit;
        *slot = Packed::new(DuplicateTuple { retransmitted: retransmit, ifaces, time: now + hold });
        retransmit
    }

    /// Number of tuples held, valid or not.
    pub fn len(&self) -> usize {
        self.tuples.len()
    }

    /// True if no tuple is held.
    pub fn is_empty(&self) -> bool {
        self.tuples.is_empty()
    }

    /// Removes expired tuples, at most four times per `hold`: expired
    /// tuples already count as absent, so this only bounds memory (to 1.25
    /// hold times' worth of tuples).
    pub fn purge(&mut self, now: SimTime, hold: SimDuration) {
        if now < self.next_purge {
            return;
        }
        self.tuples.retain(|_, d| d.get().time >= now);
        self.next_purge = now + SimDuration(hold.0 / 4);
    }
}
