//! The 2-hop neighbor set (RFC 3626 section 4.3.2), stored per
//! N_neighbor_main_addr: a HELLO from a neighbour touches only its own
//! list, in one lookup, and the lists come out in (neighbour, 2-hop)
//! order. The lists are a vector sorted by neighbour (a node has tens of
//! neighbours at most; an ordered map's nodes would hold eleven lists
//! however few there are).

#[cfg(test)]
use std::collections::BTreeMap;

use smallvec::SmallVec;

use crate::{NodeId, SimTime};

/// One neighbour's 2-hop tuples: (N_2hop_addr, N_time), by address.
type List = SmallVec<[(NodeId, SimTime); 3]>;

/// 2-hop neighbor set: (N_neighbor_main_addr, N_2hop_addr) -> N_time.
#[derive(Debug, Clone, Default)]
pub struct TwoHopSet {
    by_via: Vec<(NodeId, List)>,
    len: usize,
}

impl TwoHopSet {
    /// Where the list of `via` is, made empty if there was none.
    fn list_at(&mut self, via: NodeId) -> usize {
        self.by_via.binary_search_by_key(&via, |e| e.0).unwrap_or_else(|k| {
            self.by_via.insert(k, (via, List::new()));
            k
        })
    }

    /// Records (via, z) until `time`; returns the time it replaced.
    #[cfg(test)]
    pub fn insert(&mut self, (via, z): (NodeId, NodeId), time: SimTime) -> Option<SimTime> {
        let i = self.list_at(via);
        let list = &mut self.by_via[i].1;
        match list.binary_search_by_key(&z, |e| e.0) {
            Ok(k) => Some(std::mem::replace(&mut list[k].1, time)),
            Err(k) => {
                list.insert(k, (z, time));
                self.len += 1;
                None
            }
        }
    }

    /// Section 8.2.1 for one HELLO of `via`: each `(z, true)` records
    /// (via, z) until `time`, each `(z, false)` removes it, in order.
    /// Returns whether the valid set or an expiry moved earlier: a tuple
    /// added or revived, one removed, or one shortened.
    pub fn update(
        &mut self,
        via: NodeId,
        now: SimTime,
        time: SimTime,
        entries: impl Iterator<Item = (NodeId, bool)>,
    ) -> bool {
        let i = self.list_at(via);
        let list = &mut self.by_via[i].1;
        let before = list.len();
        let mut changed = false;
        // A refresh is a change if the tuple had expired or now expires
        // earlier.
        let refresh = |old: &mut SimTime| {
            let old = std::mem::replace(old, time);
            old < now || time < old
        };
        // The common case: the HELLO repeats the list, in order; only the
        // times move.
        let mut entries = entries.peekable();
        let mut k = 0;
        while k < list.len() && entries.next_if(|&(z, add)| add && z == list[k].0).is_some() {
            changed |= refresh(&mut list[k].1);
            k += 1;
        }
        for (z, add) in entries {
            match (list.binary_search_by_key(&z, |e| e.0), add) {
                (Ok(k), true) => changed |= refresh(&mut list[k].1),
                (Err(k), true) => {
                    list.insert(k, (z, time));
                    changed = true;
                }
                (Ok(k), false) => {
                    list.remove(k);
                    changed = true;
                }
                (Err(_), false) => {}
            }
        }
        let after = list.len();
        self.len = self.len + after - before;
        if after == 0 {
            self.by_via.remove(i);
        }
        changed
    }

    /// Removes every tuple whose neighbour is `via` (section 8.5).
    pub fn remove_via(&mut self, via: NodeId) {
        if let Ok(i) = self.by_via.binary_search_by_key(&via, |e| e.0) {
            self.len -= self.by_via.remove(i).1.len();
        }
    }

    /// Every neighbour with its tuples, by neighbour address.
    pub fn lists(&self) -> impl Iterator<Item = (NodeId, &[(NodeId, SimTime)])> + '_ {
        self.by_via.iter().map(|(v, l)| (*v, l.as_slice()))
    }

    /// Every tuple ((via, z), time), in (via, z) order.
    pub fn iter(&self) -> impl Iterator<Item = ((NodeId, NodeId), SimTime)> + '_ {
        self.by_via.iter().flat_map(|&(via, ref l)| l.iter().map(move |&(z, t)| ((via, z), t)))
    }

    /// Keeps the tuples `keep` accepts.
    pub fn retain(&mut self, mut keep: impl FnMut((NodeId, NodeId), SimTime) -> bool) {
        let mut len = 0;
        self.by_via.retain_mut(|(via, l)| {
            let via = *via;
            l.retain(|e| keep((via, e.0), e.1));
            len += l.len();
            !l.is_empty()
        });
        self.len = len;
    }

    /// Number of tuples held, valid or not.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if no tuple is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// `update` is section 8.2.1 done entry by entry on one ordered
        /// map of (via, z) -> time, with the same change rule.
        #[test]
        fn update_is_the_entry_by_entry_reference(
            hellos in proptest::collection::vec(
                (0u32..4, proptest::collection::vec((0u32..10, proptest::bool::weighted(0.8)), 0..8), 0u64..3, 1u64..6),
                0..40,
            ),
        ) {
            let mut set = TwoHopSet::default();
            let mut map: BTreeMap<(NodeId, NodeId), SimTime> = BTreeMap::new();
            let mut now = SimTime::ZERO;
            for (via, mut entries, dt, v) in hellos {
                now = SimTime(now.0 + dt * 1_000_000);
                let time = SimTime(now.0 + v * 1_000_000);
                // Mostly sorted, as HELLOs are written; sometimes not.
                if v % 2 == 0 {
                    entries.sort_unstable();
                }
                let mut want = false;
                for &(z, add) in &entries {
                    if add {
                        want |= map.insert((via, z), time).is_none_or(|t| t < now || time < t);
                    } else {
                        want |= map.remove(&(via, z)).is_some();
                    }
                }
                let got = set.update(via, now, time, entries.iter().copied());
                proptest::prop_assert_eq!(got, want);
                let all: Vec<_> = set.iter().collect();
                let reference: Vec<_> = map.iter().map(|(k, t)| (*k, *t)).collect();
                proptest::prop_assert_eq!(all, reference);
                proptest::prop_assert_eq!(set.len(), map.len());
            }
        }
    }
}
