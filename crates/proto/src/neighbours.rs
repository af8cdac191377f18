//! The motion reports a node has received from its neighbours.

use glam::DVec2;

use crate::{NodeId, SimTime};

/// The last report heard from one neighbour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeighbourReport {
    /// Reported position, m.
    pub position: DVec2,
    /// Reported velocity, m/s.
    pub velocity: DVec2,
    /// When the report was received.
    pub heard_at: SimTime,
    /// When the report stops being valid (reception time + the Vtime the
    /// sender put in the message header).
    pub expires_at: SimTime,
    /// Message sequence number of the report.
    pub sequence: u16,
}

impl NeighbourReport {
    /// Age of the report at `now`, s.
    pub fn age_s(&self, now: SimTime) -> f64 {
        now.saturating_since(self.heard_at).as_secs_f64()
    }

    /// Whether the report is still valid at `now`: until and including its
    /// expiry time, the rule of every RFC 3626 tuple (a tuple expires when
    /// its time is earlier than the current time).
    pub fn is_valid(&self, now: SimTime) -> bool {
        self.expires_at >= now
    }

    /// Position extrapolated to `now` from the report: p + v * age.
    pub fn position_at(&self, now: SimTime) -> DVec2 {
        self.position + self.velocity * self.age_s(now)
    }
}

/// Ids a table keeps inside itself before moving them to the heap.
const INLINE_IDS: usize = 12;

/// Neighbour motion reports, kept sorted by node id (small contiguous
/// vectors: iteration order is deterministic and cache-friendly). The ids
/// of a table of up to [`INLINE_IDS`] reports live in the table itself, so
/// a look-up reads no memory of its own before the report it finds; a
/// table that once grew past that keeps its ids on the heap.
#[derive(Debug, Clone, Default)]
pub struct NeighbourTable {
    /// The ids while they fit and the table never spilled: the first
    /// `reports.len()`.
    inline: [NodeId; INLINE_IDS],
    /// Whether the ids are in `spill` rather than `inline`.
    spilled: bool,
    /// The ids of a table that spilled.
    spill: Vec<NodeId>,
    /// The reports, in the order of the ids.
    reports: Vec<NeighbourReport>,
}

impl NeighbourTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// The ids, by increasing value.
    fn ids(&self) -> &[NodeId] {
        if self.spilled { &self.spill } else { &self.inline[..self.reports.len()] }
    }

    /// Inserts `id` at place `k` of the ids (its report follows).
    fn insert_id(&mut self, k: usize, id: NodeId) {
        let len = self.reports.len();
        if self.spilled {
            self.spill.insert(k, id);
        } else if len < INLINE_IDS {
            self.inline.copy_within(k..len, k + 1);
            self.inline[k] = id;
        } else {
            let mut spill = Vec::with_capacity(2 * INLINE_IDS);
            spill.extend_from_slice(&self.inline[..k]);
            spill.push(id);
            spill.extend_from_slice(&self.inline[k..len]);
            self.spill = spill;
            self.spilled = true;
        }
    }

    /// Stores a report, replacing any older one from the same node.
    pub fn insert(&mut self, id: NodeId, report: NeighbourReport) {
        self.upsert(id, |_| Some(report));
    }

    /// Looks `id` up once and lets `decide` see the stored report (if any)
    /// and return the report to store, or `None` to leave the table as it
    /// is. Returns whether a report was stored.
    pub fn upsert(
        &mut self,
        id: NodeId,
        decide: impl FnOnce(Option<&NeighbourReport>) -> Option<NeighbourReport>,
    ) -> bool {
        match self.ids().binary_search(&id) {
            Ok(k) => match decide(Some(&self.reports[k])) {
                Some(r) => {
                    self.reports[k] = r;
                    true
                }
                None => false,
            },
            Err(k) => match decide(None) {
                Some(r) => {
                    self.insert_id(k, id);
                    self.reports.insert(k, r);
                    true
                }
                None => false,
            },
        }
    }

    /// The stored report of `id`, valid or not.
    pub fn get(&self, id: NodeId) -> Option<&NeighbourReport> {
        self.ids().binary_search(&id).ok().map(|k| &self.reports[k])
    }

    /// Drops every report no longer valid at `now`.
    pub fn expire(&mut self, now: SimTime) {
        let len = self.reports.len();
        let ids = if self.spilled { &mut self.spill[..] } else { &mut self.inline[..len] };
        let mut keep = 0;
        for k in 0..len {
            if self.reports[k].is_valid(now) {
                ids[keep] = ids[k];
                self.reports[keep] = self.reports[k];
                keep += 1;
            }
        }
        self.spill.truncate(keep);
        self.reports.truncate(keep);
    }

    /// Reports still valid at `now`, by increasing node id.
    pub fn valid_at(&self, now: SimTime) -> impl Iterator<Item = (NodeId, &NeighbourReport)> + '_ {
        self.ids().iter().zip(&self.reports).filter(move |(_, r)| r.is_valid(now)).map(|(id, r)| (*id, r))
    }

    /// Number of stored reports, valid or not.
    pub fn len(&self) -> usize {
        self.reports.len()
    }

    /// True if no report is stored.
    pub fn is_empty(&self) -> bool {
        self.reports.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(heard: u64, expires: u64) -> NeighbourReport {
        NeighbourReport {
            position: DVec2::new(10.0, 0.0),
            velocity: DVec2::new(2.0, -1.0),
            heard_at: SimTime(heard),
            expires_at: SimTime(expires),
            sequence: 0,
        }
    }

    #[test]
    fn extrapolates_and_expires() {
        let mut t = NeighbourTable::new();
        t.insert(7, report(1_000_000, 7_000_000));
        t.insert(3, report(0, 2_000_000));
        let r = t.get(7).unwrap();
        assert_eq!(r.position_at(SimTime(3_500_000)), DVec2::new(15.0, -2.5));
        let ids: Vec<_> = t.valid_at(SimTime(2_000_000)).map(|(id, _)| id).collect();
        assert_eq!(ids, vec![3, 7], "valid at its expiry time");
        let ids: Vec<_> = t.valid_at(SimTime(2_000_001)).map(|(id, _)| id).collect();
        assert_eq!(ids, vec![7]);
        t.expire(SimTime(7_000_000));
        assert_eq!(t.len(), 1);
        t.expire(SimTime(7_000_001));
        assert!(t.is_empty());
    }

    /// Past the inline ids and back: the table is a map sorted by id, and
    /// expiry keeps the valid reports in order.
    #[test]
    fn many_reports_in_id_order_through_the_spill() {
        let mut t = NeighbourTable::new();
        let mut want = std::collections::BTreeMap::new();
        for step in 0..200u32 {
            let id = (step * 37) % 53;
            let r = report(u64::from(step), u64::from(1000 + (id % 7) * 10));
            t.insert(id, r);
            want.insert(id, r);
            let got: Vec<_> = t.valid_at(SimTime(0)).map(|(id, r)| (id, *r)).collect();
            let exp: Vec<_> = want.iter().map(|(id, r)| (*id, *r)).collect();
            assert_eq!(got, exp);
            assert_eq!(t.get(id), Some(&r));
        }
        t.expire(SimTime(1035));
        want.retain(|_, r| r.is_valid(SimTime(1035)));
        let got: Vec<_> = t.valid_at(SimTime(0)).map(|(id, _)| id).collect();
        assert_eq!(got, want.keys().copied().collect::<Vec<_>>());
        assert_eq!(t.len(), want.len());
        let mut small = NeighbourTable::new();
        for id in [9, 3, 7, 1, 5] {
            small.insert(id, report(0, 10));
        }
        small.insert(4, report(0, 20));
        small.expire(SimTime(15));
        assert_eq!(small.valid_at(SimTime(0)).map(|(id, _)| id).collect::<Vec<_>>(), vec![4]);
        small.insert(2, report(0, 20));
        assert_eq!(small.valid_at(SimTime(0)).map(|(id, _)| id).collect::<Vec<_>>(), vec![2, 4]);
    }
}
