//! Clustering rounds and maintenance (Sections IV-B-2 and IV-B-3): the
//! degree a node advertises, head election, joining a cluster from a CMN,
//! and the three maintenance cases (split, overlap, merge). The pure rules
//! are in [`super::cluster`].

use std::collections::BTreeMap;

use binc_wire::{HtcRepr, MemberEntry, MessageBody, StateBits};

use super::cluster::{Role, steps_down, switches_to, wins_election};
use super::{Binc, Membership};
use crate::olsr::{Neighbourhood, TopologySet, ttl};
use crate::{NodeId, SimTime};

impl Binc {
    /// The degree this node advertises: symmetric neighbours, or, in the
    /// clustering rounds after the first, its unclustered symmetric
    /// neighbours only.
    pub(super) fn advertised_degree(&self, now: SimTime) -> u16 {
        let n = match self.role {
            Role::Unclustered { round, .. } if round >= 2 => {
                self.short.sym_neighbours(now).filter(|(n, _)| self.is_unclustered_neighbour(*n, now)).count()
            }
            _ => self.short.degree(now),
        };
        u16::try_from(n).unwrap_or(u16::MAX)
    }

    fn is_unclustered_neighbour(&self, n: NodeId, now: SimTime) -> bool {
        self.info_of(n, now).is_some_and(|i| !i.state.is_clustered())
    }

    /// The state bits of the node's role.
    pub(super) fn state_bits(&self) -> StateBits {
        match self.role {
            Role::Unclustered { .. } => StateBits::NONE,
            Role::Member { .. } => StateBits::CLUSTERED,
            Role::Head { .. } => StateBits::CLUSTERED | StateBits::HEAD,
        }
    }

    /// Once per HELLO interval: splitting (no CMN for MAX_WAITING_TIME) and
    /// the election of a round.
    pub(super) fn maintain(&mut self, now: SimTime) {
        match self.role {
            Role::Member { last_cmn, .. } if now > last_cmn + self.params.max_waiting_time => {
                // Splitting: no CMN for MAX_WAITING_TIME starts a new
                // head-selection round that ignores clustered neighbours.
                self.role = Role::Unclustered { round: 2, since: now };
                self.routes.dirty = true;
            }
            Role::Member { .. } if self.params.membership == Membership::Links && !self.head_within_two_hops(now) => {
                // The head left the 2-hop neighbourhood: leave now, and
                // give a head within 2 hops one T_CMN to claim the node
                // before it stands itself.
                self.role = Role::Unclustered { round: 2, since: now + self.params.cmn_interval };
                self.routes.dirty = true;
            }
            Role::Unclustered { round, since } if now >= since => {
                // Round 1 compares with the whole 2-hop neighbourhood; the
                // later rounds ignore clustered nodes (IV-B-2).
                let degree = self.advertised_degree(now);
                let counts = |flags: StateBits| round == 1 || !flags.is_clustered();
                let mut candidates: Vec<(NodeId, u16)> = Vec::new();
                for (n, _) in self.short.sym_neighbours(now) {
                    let Some(i) = self.info_of(n, now) else { continue };
                    if counts(i.state) {
                        candidates.push((n, i.degree));
                    }
                    for &(z, flags, d, _) in &i.entries {
                        if counts(flags) {
                            candidates.push((z, d));
                        }
                    }
                }
                if wins_election(self.id, degree, candidates) {
                    self.role = Role::Head { round, since: now };
                    self.timers.cmn = now;
                    self.timers.c_hello = now;
                    self.routes.dirty = true;
                } else if now >= since + self.params.max_waiting_time {
                    self.role = Role::Unclustered { round: round.saturating_add(1), since: now };
                }
            }
            _ => {}
        }
    }

    /// Joins `head`'s cluster, `hops` away. A head stepping down says one
    /// last, empty HTC to the other heads, so that its cluster is gone from
    /// their view; then its long channel and what it taught go.
    pub(super) fn become_member(&mut self, head: NodeId, hops: u8, now: SimTime) {
        if self.role.is_head() {
            self.advertised.htc.withdraw();
            let body = HtcRepr { ansn: self.advertised.htc.ansn(), heads: Vec::new(), members: Vec::new() };
            let hold = self.params.timing.top_hold;
            self.farewell = Some(self.emitter.message(ttl::NETWORK, hold, MessageBody::Htc(body)));
            self.long = Neighbourhood::default();
            if !self.backbone.everyone_keeps_view() {
                // Only heads keep the inter-cluster view.
                self.topology.heads = TopologySet::default();
                self.topology.clusters.clear();
            }
            self.formation.groups.clear();
            self.tier = None;
        }
        self.role = Role::Member { head, hops, last_cmn: now };
        self.formation.reset();
        self.routes.dirty = true;
    }

    /// A CMN (or CIA) from `head`, `relayed_hops` hops on its way: joining
    /// an unclustered node, refreshing or switching a member (overlap:
    /// only to a strictly nearer head), merging a head into a stronger one.
    pub(super) fn on_membership(&mut self, now: SimTime, head: NodeId, relayed_hops: u8, head_degree: u16) {
        // A head that is a symmetric neighbour is 1 hop away even when a
        // relayed copy of its CMN arrived first.
        let hops = if self.short.is_sym_neighbour(head, now) { 1 } else { relayed_hops.saturating_add(1) };
        if hops > ttl::MAX_CLUSTER_HOPS {
            return;
        }
        match self.role {
            Role::Unclustered { .. } => self.become_member(head, hops, now),
            Role::Member { head: h, .. } if h == head => self.role = Role::Member { head, hops, last_cmn: now },
            Role::Member { hops: current, .. } => {
                // On the links routing uses, a head that left the 2-hop
                // neighbourhood is no nearer than any other.
                let current = match self.params.membership {
                    Membership::Links if !self.head_within_two_hops(now) => u8::MAX,
                    _ => current,
                };
                if switches_to(current, hops) {
                    self.become_member(head, hops, now);
                }
            }
            Role::Head { .. } => {
                if steps_down(self.id, self.last_cmn_degree, head, head_degree) {
                    self.become_member(head, hops, now);
                }
            }
        }
    }

    /// Whether the node's head is within 2 hops on its short-channel
    /// links: a symmetric neighbour, or in the 2-hop set through one.
    pub(super) fn head_within_two_hops(&self, now: SimTime) -> bool {
        let Some(head) = self.my_head() else { return false };
        head == self.id
            || self.short.is_sym_neighbour(head, now)
            || self.short.two_hop_pairs(now).any(|(_, z)| z == head)
    }

    /// The head's members and their hops: 1-hop symmetric neighbours that
    /// name it as head, and the neighbours those report in the same cluster.
    pub(super) fn members(&self, now: SimTime) -> BTreeMap<NodeId, u8> {
        let mut m = BTreeMap::new();
        for (n, _) in self.short.sym_neighbours(now) {
            let Some(i) = self.info_of(n, now).filter(|i| i.head == Some(self.id)) else { continue };
            m.insert(n, 1);
            for &(z, flags, _, _) in &i.entries {
                if flags.same_cluster() && z != self.id {
                    m.entry(z).or_insert(2);
                }
            }
        }
        m
    }

    /// A head's membership list with each member's rank (social level,
    /// 255 for none), its short-channel degree (remembered: merging
    /// compares the degrees heads sent) and its round.
    pub(super) fn membership_list(
        &mut self,
        now: SimTime,
        members: BTreeMap<NodeId, u8>,
        levels: &BTreeMap<NodeId, u8>,
    ) -> (u16, u8, Vec<MemberEntry>) {
        let Role::Head { round, .. } = self.role else { unreachable!("only heads announce members") };
        let members = members
            .into_iter()
            .map(|(n, hops)| MemberEntry { member: n, hops, rank: levels.get(&n).copied() })
            .collect();
        let degree = u16::try_from(self.short.degree(now)).unwrap_or(u16::MAX);
        self.last_cmn_degree = degree;
        (degree, round, members)
    }
}
