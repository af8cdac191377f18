//! Clustering above the paper's two levels (`levels >= 3`): the heads of
//! one level cluster again among themselves with the rules of Section
//! IV-B-2/3 (two hops, highest degree, split, overlap, merge), over the
//! graph of that level instead of the short channel.
//!
//! A [`Tier`] is the clustering state one node keeps at one level. It is a
//! pure state machine: the caller gives it, at every step, the node's
//! symmetric neighbours in the graph of the level below (for the first
//! tier, the heads it holds symmetric long-channel links with) and the
//! reports those neighbours sent (one TIER_HELLO each, docs/messages.md);
//! the tier answers with the report the node sends next.
//!
//! The paper's CMN, relayed once by the head's MPRs so that it reaches two
//! hops, has no counterpart here: every TIER_HELLO names the sender's tier
//! head and its hops to it, so a node learns of a head two hops away from
//! the report of the neighbour between them. A member leaves as soon as
//! its tier head is neither a neighbour nor a neighbour's neighbour (the
//! `links` membership rule of the first level, binc's default).

use std::collections::BTreeMap;

use binc_wire::StateBits;

use super::cluster::{Role, steps_down, switches_to, wins_election};
use crate::{NodeId, SimDuration, SimTime};

/// What a tier neighbour said in its last TIER_HELLO.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TierReport {
    /// Its advertised degree at this tier.
    pub degree: u16,
    /// Its role bits ([`StateBits::CLUSTERED`], [`StateBits::HEAD`]).
    pub state: StateBits,
    /// Its tier head, when clustered.
    pub head: Option<NodeId>,
    /// Its hops to that head (0 for a head).
    pub hops: Option<u8>,
    /// When the report expires.
    pub expires: SimTime,
    /// Its tier neighbours: (id, role bits, plus
    /// [`StateBits::SAME_CLUSTER`] when in the sender's tier cluster;
    /// degree).
    pub entries: Vec<(NodeId, StateBits, u16)>,
}

/// What a node says at one tier: the body of its TIER_HELLO.
#[derive(Debug, Clone, PartialEq)]
pub struct TierSays {
    /// Its advertised degree.
    pub degree: u16,
    /// Its role bits.
    pub state: StateBits,
    /// Its clustering round (0 for a member).
    pub round: u8,
    /// Hops to its tier head (0 head, none unclustered).
    pub hops: Option<u8>,
    /// Its tier head.
    pub head: Option<NodeId>,
    /// Its tier neighbours, as [`TierReport::entries`].
    pub entries: Vec<(NodeId, StateBits, u16)>,
}

/// The clustering state of one node at one tier.
#[derive(Debug, Clone)]
pub struct Tier {
    role: Role,
    /// The neighbours' last reports.
    reports: BTreeMap<NodeId, TierReport>,
    /// The degree the node said last (merging compares what heads said).
    said_degree: u16,
    /// MAX_WAITING_TIME of a round.
    max_wait: SimDuration,
    /// How long a node that left its head waits for another head to claim
    /// it before it stands itself.
    claim_wait: SimDuration,
}

impl Tier {
    /// A node that just joined the level below: unclustered, its first
    /// round starting after `delay` (enough reports for 2-hop degrees).
    pub fn new(now: SimTime, delay: SimDuration, max_wait: SimDuration, claim_wait: SimDuration) -> Tier {
        Tier {
            role: Role::Unclustered { round: 1, since: now + delay },
            reports: BTreeMap::new(),
            said_degree: 0,
            max_wait,
            claim_wait,
        }
    }

    /// The node's role at this tier.
    pub fn role(&self) -> Role {
        self.role
    }

    /// The report of neighbour `n`, if still valid.
    pub fn report(&self, n: NodeId, now: SimTime) -> Option<&TierReport> {
        self.reports.get(&n).filter(|r| r.expires >= now)
    }

    /// The degree the node advertises: its tier neighbours, or, in the
    /// rounds after the first, its unclustered ones only.
    fn degree(&self, now: SimTime, nbrs: &[NodeId]) -> u16 {
        let n = match self.role {
            Role::Unclustered { round, .. } if round >= 2 => {
                nbrs.iter().filter(|n| self.report(**n, now).is_some_and(|r| !r.state.is_clustered())).count()
            }
            _ => nbrs.len(),
        };
        u16::try_from(n).unwrap_or(u16::MAX)
    }

    /// Whether the node's tier head is a neighbour or a neighbour's
    /// neighbour.
    fn head_within_two_hops(&self, me: NodeId, now: SimTime, nbrs: &[NodeId]) -> bool {
        let Some(head) = self.role.head(me) else { return false };
        head == me
            || nbrs.contains(&head)
            || nbrs.iter().any(|n| self.report(*n, now).is_some_and(|r| r.entries.iter().any(|e| e.0 == head)))
    }

    /// Once per report interval: leaving a head beyond two hops, and the
    /// election of a round. `nbrs` are the node's symmetric neighbours in
    /// the graph of the level below, by id.
    pub fn maintain(&mut self, me: NodeId, now: SimTime, nbrs: &[NodeId]) {
        self.reports.retain(|_, r| r.expires >= now);
        match self.role {
            Role::Member { .. }
                if !self.head_within_two_hops(me, now, nbrs) || self.head_stepped_down(me, now, nbrs) =>
            {
                self.role = Role::Unclustered { round: 2, since: now + self.claim_wait };
            }
            Role::Unclustered { round, since } if now >= since => {
                let degree = self.degree(now, nbrs);
                let counts = |s: StateBits| round == 1 || !s.is_clustered();
                let mut candidates: Vec<(NodeId, u16)> = Vec::new();
                for n in nbrs {
                    let Some(r) = self.report(*n, now) else { continue };
                    if counts(r.state) {
                        candidates.push((*n, r.degree));
                    }
                    candidates.extend(r.entries.iter().filter(|e| counts(e.1)).map(|e| (e.0, e.2)));
                }
                if wins_election(me, degree, candidates) {
                    self.role = Role::Head { round, since: now };
                } else if now >= since + self.max_wait {
                    self.role = Role::Unclustered { round: round.saturating_add(1), since: now };
                }
            }
            _ => {}
        }
    }

    /// A neighbour's TIER_HELLO: recorded, and the heads it names offered
    /// to the node (the neighbour itself, one hop away, and the heads among
    /// its neighbours, two hops away): joining, switching to a strictly
    /// nearer head, or merging into a stronger one.
    pub fn on_report(&mut self, me: NodeId, now: SimTime, from: NodeId, report: TierReport, nbrs: &[NodeId]) {
        let mut offers: Vec<(NodeId, u8, u16)> = Vec::new();
        if report.state.is_head() {
            offers.push((from, 1, report.degree));
        }
        offers.extend(report.entries.iter().filter(|e| e.1.is_head() && e.0 != me).map(|e| (e.0, 2, e.2)));
        self.reports.insert(from, report);
        for (head, hops, head_degree) in offers {
            self.offered(me, now, head, if nbrs.contains(&head) { 1 } else { hops }, head_degree, nbrs);
        }
    }

    fn offered(&mut self, me: NodeId, now: SimTime, head: NodeId, hops: u8, head_degree: u16, nbrs: &[NodeId]) {
        match self.role {
            Role::Unclustered { .. } => self.role = Role::Member { head, hops, last_cmn: now },
            Role::Member { head: h, hops: current, .. } if h == head => {
                self.role = Role::Member { head, hops: hops.min(current), last_cmn: now };
            }
            Role::Member { hops: current, .. } => {
                let current = if self.head_within_two_hops(me, now, nbrs) { current } else { u8::MAX };
                if switches_to(current, hops) {
                    self.role = Role::Member { head, hops, last_cmn: now };
                }
            }
            Role::Head { .. } => {
                if steps_down(me, self.said_degree, head, head_degree) {
                    self.role = Role::Member { head, hops, last_cmn: now };
                }
            }
        }
    }

    /// Whether the node's tier head is known to have stepped down: its own
    /// report says so, or, two hops away, every neighbour listing it does.
    fn head_stepped_down(&self, me: NodeId, now: SimTime, nbrs: &[NodeId]) -> bool {
        let Some(head) = self.role.head(me).filter(|h| *h != me) else { return false };
        if nbrs.contains(&head) {
            return self.report(head, now).is_some_and(|r| !r.state.is_head());
        }
        let mut said = nbrs
            .iter()
            .filter_map(|n| self.report(*n, now))
            .flat_map(|r| r.entries.iter().filter(|e| e.0 == head).map(|e| e.1.is_head()))
            .peekable();
        said.peek().is_some() && said.all(|is_head| !is_head)
    }

    /// The tier head's members and their hops: neighbours that name it, and
    /// the neighbours those report in the same tier cluster.
    pub fn members(&self, me: NodeId, now: SimTime, nbrs: &[NodeId]) -> BTreeMap<NodeId, u8> {
        let mut m = BTreeMap::new();
        if !self.role.is_head() {
            return m;
        }
        for n in nbrs {
            let Some(r) = self.report(*n, now).filter(|r| r.head == Some(me)) else { continue };
            m.insert(*n, 1);
            for e in r.entries.iter().filter(|e| e.1.same_cluster() && e.0 != me) {
                m.entry(e.0).or_insert(2);
            }
        }
        m
    }

    /// What the node says next at this tier.
    pub fn says(&mut self, me: NodeId, now: SimTime, nbrs: &[NodeId]) -> TierSays {
        let my_head = self.role.head(me);
        let entries = nbrs
            .iter()
            .map(|&n| {
                let (mut flags, degree, head) =
                    self.report(n, now).map_or((StateBits::NONE, 0, None), |r| (r.state.role(), r.degree, r.head));
                if head.is_some() && head == my_head {
                    flags |= StateBits::SAME_CLUSTER;
                }
                (n, flags, degree)
            })
            .collect();
        let (state, round, hops) = match self.role {
            Role::Unclustered { round, .. } => (StateBits::NONE, round, None),
            Role::Member { hops, .. } => (StateBits::CLUSTERED, 0, Some(hops)),
            Role::Head { round, .. } => (StateBits::CLUSTERED | StateBits::HEAD, round, Some(0)),
        };
        let degree = self.degree(now, nbrs);
        self.said_degree = degree;
        TierSays { degree, state, round, hops, head: my_head, entries }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testnet::secs;

    /// A graph of tier neighbours, each node with its own tier.
    struct Net {
        adj: BTreeMap<NodeId, Vec<NodeId>>,
        tiers: BTreeMap<NodeId, Tier>,
    }

    impl Net {
        fn new(edges: &[(NodeId, NodeId)]) -> Net {
            let mut adj: BTreeMap<NodeId, Vec<NodeId>> = BTreeMap::new();
            for &(a, b) in edges {
                adj.entry(a).or_default().push(b);
                adj.entry(b).or_default().push(a);
            }
            for v in adj.values_mut() {
                v.sort_unstable();
            }
            let tiers =
                adj.keys().map(|&n| (n, Tier::new(secs(0.0), secs_d(4.0), secs_d(10.0), secs_d(2.0)))).collect();
            Net { adj, tiers }
        }

        fn link(&mut self, a: NodeId, b: NodeId, up: bool) {
            for (x, y) in [(a, b), (b, a)] {
                let v = self.adj.entry(x).or_default();
                v.retain(|n| *n != y);
                if up {
                    v.push(y);
                    v.sort_unstable();
                }
            }
        }

        /// Every node reports to its neighbours, then maintains: one
        /// 2-second round.
        fn round(&mut self, t: f64) {
            let now = secs(t);
            let ids: Vec<NodeId> = self.tiers.keys().copied().collect();
            let mut said = Vec::new();
            for &n in &ids {
                let nbrs = self.adj[&n].clone();
                said.push((n, self.tiers.get_mut(&n).unwrap().says(n, now, &nbrs)));
            }
            for (from, s) in said {
                for to in self.adj[&from].clone() {
                    let r = TierReport {
                        degree: s.degree,
                        state: s.state,
                        head: s.head,
                        hops: s.hops,
                        expires: now + secs_d(6.0),
                        entries: s.entries.clone(),
                    };
                    let nbrs = self.adj[&to].clone();
                    self.tiers.get_mut(&to).unwrap().on_report(to, now, from, r, &nbrs);
                }
            }
            for &n in &ids {
                let nbrs = self.adj[&n].clone();
                self.tiers.get_mut(&n).unwrap().maintain(n, now, &nbrs);
            }
        }

        fn run(&mut self, from: f64, to: f64) {
            let mut t = from;
            while t <= to {
                self.round(t);
                t += 2.0;
            }
        }

        fn head_of(&self, n: NodeId) -> Option<NodeId> {
            self.tiers[&n].role().head(n)
        }
    }

    fn secs_d(s: f64) -> SimDuration {
        SimDuration::from_secs_f64(s)
    }

    #[test]
    fn the_highest_degree_head_of_the_level_below_heads_the_tier_and_a_member_keeps_the_nearer_head() {
        // Heads of the level below, linked on the long channel: 5 is linked
        // to 1, 2, 3 and 4; 6 hangs off 4 (two hops from 5), 7 off 6 (three
        // hops).
        let mut net = Net::new(&[(5, 1), (5, 2), (5, 3), (5, 4), (4, 6), (6, 7)]);
        net.run(0.0, 10.0);
        // Round 1: 5 has the highest degree of its 2-hop neighbourhood; its
        // neighbours join it at once and 6, two hops out, a round later.
        assert_eq!(net.tiers[&5].role(), Role::Head { round: 1, since: secs(4.0) });
        for n in [1, 2, 3, 4] {
            assert!(matches!(net.tiers[&n].role(), Role::Member { head: 5, hops: 1, .. }), "{n}");
        }
        assert!(matches!(net.tiers[&6].role(), Role::Member { head: 5, hops: 2, .. }));
        assert!(matches!(net.tiers[&7].role(), Role::Unclustered { round: 1, .. }), "three hops from 5");
        // Round 2 (after MAX_WAITING_TIME) ignores clustered nodes: 7 heads
        // its own cluster, and 6, one hop from it, switches (overlap).
        net.run(12.0, 30.0);
        assert_eq!(net.tiers[&7].role(), Role::Head { round: 2, since: secs(16.0) });
        assert!(matches!(net.tiers[&6].role(), Role::Member { head: 7, hops: 1, .. }));
        let m = net.tiers[&5].members(5, secs(30.0), &net.adj[&5]);
        assert_eq!(m, BTreeMap::from([(1, 1), (2, 1), (3, 1), (4, 1)]));
        assert_eq!(net.tiers[&7].members(7, secs(30.0), &net.adj[&7]), BTreeMap::from([(6, 1)]));
    }

    #[test]
    fn a_member_whose_tier_head_moves_beyond_two_hops_leaves_and_a_lower_degree_head_merges() {
        let mut net = Net::new(&[(5, 1), (5, 2), (5, 3), (5, 4), (4, 6), (6, 7)]);
        net.run(0.0, 30.0);
        // 4 loses its link to 5: 4 and 6 are cut off from 5, leave it and
        // join 7, the head next to them.
        net.link(4, 5, false);
        net.run(32.0, 60.0);
        assert_eq!((net.head_of(4), net.head_of(6), net.head_of(7)), (Some(7), Some(7), Some(7)));
        assert!(matches!(net.tiers[&4].role(), Role::Member { head: 7, hops: 2, .. }));
        // A link from 6 to 5 puts 5 two hops from 7: 7, with the lower
        // degree, steps down and joins 5; its members, seeing it is no head
        // any more, follow.
        net.link(6, 5, true);
        net.run(62.0, 90.0);
        for n in [1, 2, 3, 4, 6, 7] {
            assert_eq!(net.head_of(n), Some(5), "{n}");
        }
        assert!(matches!(net.tiers[&7].role(), Role::Member { head: 5, hops: 2, .. }));
        assert!(matches!(net.tiers[&4].role(), Role::Member { head: 5, hops: 2, .. }));
    }
}
