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

/// Neighbour motion reports, kept sorted by node id (a small contiguous
/// vector: iteration order is deterministic and cache-friendly).
#[derive(Debug, Clone, Default)]
pub struct NeighbourTable {
    ids: Vec<NodeId>,
    reports: Vec<NeighbourReport>,
}

impl NeighbourTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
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
        match self.ids.binary_search(&id) {
            Ok(k) => match decide(Some(&self.reports[k])) {
                Some(r) => {
                    self.reports[k] = r;
                    true
                }
                None => false,
            },
            Err(k) => match decide(None) {
                Some(r) => {
                    self.ids.insert(k, id);
                    self.reports.insert(k, r);
                    true
                }
                None => false,
            },
        }
    }

    /// The stored report of `id`, valid or not.
    pub fn get(&self, id: NodeId) -> Option<&NeighbourReport> {
        self.ids.binary_search(&id).ok().map(|k| &self.reports[k])
    }

    /// Drops every report no longer valid at `now`.
    pub fn expire(&mut self, now: SimTime) {
        let mut keep = 0;
        for k in 0..self.ids.len() {
            if self.reports[k].is_valid(now) {
                self.ids[keep] = self.ids[k];
                self.reports[keep] = self.reports[k];
                keep += 1;
            }
        }
        self.ids.truncate(keep);
        self.reports.truncate(keep);
    }

    /// Reports still valid at `now`, by increasing node id.
    pub fn valid_at(&self, now: SimTime) -> impl Iterator<Item = (NodeId, &NeighbourReport)> + '_ {
        self.ids.iter().zip(&self.reports).filter(move |(_, r)| r.is_valid(now)).map(|(id, r)| (*id, r))
    }

    /// Number of stored reports, valid or not.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// True if no report is stored.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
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
}
