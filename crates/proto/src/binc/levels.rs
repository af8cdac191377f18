//! A node's part in a hierarchy of more than the paper's two levels
//! ([`super::BincParams::levels`]): a head runs a [`Tier`] over its
//! symmetric long-channel links, says its TIER_HELLO with each C-HELLO,
//! and takes and relays HTCs only from heads of its own tier cluster.

use std::collections::{BTreeMap, BTreeSet};

use binc_wire::{MessageBody, MessageRepr, StateBits, TierEntry, TierHelloRepr, TierHtcRepr, decode_vtime};
use rustc_hash::FxHashMap;

use super::Binc;
use super::routing::Backbone;
use super::tier::{Tier, TierReport};
use super::topology::ClusterDirectory;
use crate::olsr::{TopologySet, ttl};
use crate::{Channel, NextHop, NoRouteCause, NodeId, Route, SimDuration, SimTime};

/// The level of the first tier: heads clustering among themselves.
const FIRST_TIER: u8 = 3;

impl Binc {
    /// Whether the node's hierarchy has tiers above the heads.
    pub(super) fn tiered(&self) -> bool {
        self.params.levels >= FIRST_TIER && self.backbone == Backbone::HeadGraph
    }

    /// The graph of the first tier: the heads the node holds symmetric
    /// long-channel links with, by id.
    fn tier_neighbours(&self, now: SimTime) -> Vec<NodeId> {
        let mut v: Vec<NodeId> = self.long.sym_neighbours(now).map(|(n, _)| n).collect();
        v.sort_unstable();
        v
    }

    /// Once per HELLO round: a head without a tier starts one (its first
    /// round once 2-hop degrees are known: as many C-HELLO intervals as a
    /// new long link needs to pass hysteresis, plus two, as for the first
    /// level), and the tier maintains itself.
    pub(super) fn maintain_tier(&mut self, now: SimTime) {
        if !self.tiered() || !self.role.is_head() {
            self.tier = None;
            return;
        }
        let nbrs = self.tier_neighbours(now);
        let (me, p) = (self.id, self.params);
        let tier = self.tier.get_or_insert_with(|| {
            Tier::new(
                now,
                SimDuration(
                    p.c_hello_interval.0 * u64::from(p.timing.hysteresis[1].map_or(1, |h| h.hellos_to_establish()) + 2),
                ),
                p.max_waiting_time,
                p.c_hello_interval,
            )
        });
        let before = tier.role().head(me);
        tier.maintain(me, now, &nbrs);
        self.routes.dirty |= tier.role().head(me) != before;
    }

    /// The node's TIER_HELLO, sent with its C-HELLO.
    pub(super) fn tier_hello(&mut self, now: SimTime) -> Option<MessageRepr> {
        let nbrs = self.tier_neighbours(now);
        let me = self.id;
        let says = self.tier.as_mut()?.says(me, now, &nbrs);
        let body = TierHelloRepr {
            level: FIRST_TIER,
            state: says.state,
            round: says.round,
            hops: says.hops,
            degree: says.degree,
            head: says.head,
            entries: says
                .entries
                .iter()
                .map(|&(neighbour, state, degree)| TierEntry { neighbour, degree, state })
                .collect(),
        };
        Some(self.emitter.message(ttl::ONE_HOP, self.params.timing.neighb_hold, MessageBody::TierHello(body)))
    }

    /// A TIER_HELLO heard directly from its originator on the long channel.
    pub(super) fn on_tier_hello(&mut self, now: SimTime, from: NodeId, m: &MessageRepr, t: &TierHelloRepr) {
        if t.level != FIRST_TIER || !self.long.is_sym_neighbour(from, now) {
            return;
        }
        let nbrs = self.tier_neighbours(now);
        let me = self.id;
        let Some(tier) = self.tier.as_mut() else { return };
        let before = tier.role().head(me);
        let report = TierReport {
            degree: t.degree,
            state: StateBits(t.state.0 & (StateBits::CLUSTERED.0 | StateBits::HEAD.0)),
            head: t.head.filter(|_| t.state.is_clustered()),
            hops: t.hops,
            expires: now + SimDuration::from_secs_f64(decode_vtime(m.vtime)),
            entries: t
                .entries
                .iter()
                .filter(|e| e.neighbour != from)
                .map(|e| (e.neighbour, e.state, e.degree))
                .collect(),
        };
        tier.on_report(me, now, from, report, &nbrs);
        self.routes.dirty |= tier.role().head(me) != before;
    }

    /// Whether the node takes and relays HTCs transmitted by head `n`:
    /// `n` is in the node's tier cluster as far as the node knows, or in
    /// none (a new head, before its tier round: its cluster is adopted by
    /// the tier clusters around it until it joins one). Always, in a
    /// two-level hierarchy.
    pub(super) fn same_tier(&self, n: NodeId, now: SimTime) -> bool {
        if !self.tiered() {
            return true;
        }
        let Some(tier) = &self.tier else { return false };
        let Some(mine) = tier.role().head(self.id) else { return false };
        n == mine || tier.report(n, now).is_none_or(|r| r.head == Some(mine) || !r.state.is_clustered())
    }

    /// The node's tier head, if it has a tier and is clustered in it.
    pub fn tier_head(&self) -> Option<NodeId> {
        self.tier.as_ref().and_then(|t| t.role().head(self.id))
    }
}

/// What a tier head knows of the other tier clusters, from their
/// TIER_HTCs: the directory of the tier level and its topology.
#[derive(Debug, Clone, Default)]
pub(super) struct TierView {
    /// Which tier cluster each UAV (and head) is in: the TIER_HTC lists.
    pub directory: ClusterDirectory,
    /// Tier head -> the tier heads whose clusters border its own.
    pub borders: TopologySet,
    /// Tier head -> (expiry, the heads of its tier cluster).
    pub heads: FxHashMap<NodeId, (SimTime, Vec<NodeId>)>,
}

impl TierView {
    fn purge(&mut self, now: SimTime, hold: SimDuration) -> bool {
        self.directory.purge(now);
        let before = self.heads.len();
        self.heads.retain(|_, (t, _)| *t >= now);
        self.borders.purge(now, hold) | (self.heads.len() != before)
    }
}

impl Binc {
    /// A tier head's TIER_HTC: the tier clusters bordering its own, the
    /// heads of its own (its tier members and itself) and their UAVs.
    pub(super) fn tier_htc(&mut self, now: SimTime) -> Option<MessageRepr> {
        let me = self.id;
        let tier = self.tier.as_ref().filter(|t| t.role().is_head())?;
        let nbrs = self.tier_neighbours(now);
        let mut heads: Vec<NodeId> = tier.members(me, now, &nbrs).into_keys().collect();
        heads.push(me);
        heads.sort_unstable();
        // The UAVs of its tier members' clusters and of the clusters of
        // its tier neighbours that are in no tier cluster (adopted until
        // they join one): not those of lists it still holds from heads
        // that left, which another tier cluster now claims.
        let adopted: Vec<NodeId> =
            nbrs.iter().copied().filter(|n| tier.report(*n, now).is_some_and(|r| !r.state.is_clustered())).collect();
        let mut uavs: Vec<NodeId> = self.members(now).into_keys().collect();
        for h in heads.iter().filter(|h| **h != me).chain(&adopted) {
            uavs.push(*h);
            uavs.extend(self.topology.clusters.list_of(*h, now).iter().copied().filter(|u| *u != me));
        }
        uavs.sort_unstable();
        uavs.dedup();
        uavs.retain(|u| heads.binary_search(u).is_err());
        self.refresh_routes(now);
        let tiers: Vec<NodeId> = self.bordering_tiers(now).into_iter().collect();
        let hold = self.params.timing.top_hold;
        let a = &mut self.tier_advertised;
        a.update(now, (tiers, heads, uavs), false, hold);
        let (tiers, heads, uavs) = a.content().clone();
        let body = TierHtcRepr { ansn: a.ansn(), tiers, heads, uavs };
        Some(self.emitter.message(ttl::NETWORK, hold, MessageBody::TierHtc(body)))
    }

    /// The tier clusters that border the node's own: those with a head
    /// the node's backbone routes reach (its own tier cluster's HTCs
    /// advertise the links out of it).
    fn bordering_tiers(&self, now: SimTime) -> BTreeSet<NodeId> {
        let Some(view) = &self.tier_view else { return BTreeSet::new() };
        let me = self.id;
        view.heads
            .iter()
            .filter(|(t, (exp, heads))| {
                **t != me && *exp >= now && heads.iter().any(|h| self.routes.heads.contains(*h))
            })
            .map(|(t, _)| *t)
            .collect()
    }

    /// A TIER_HTC (the caller checked that it came over a symmetric long
    /// link): kept by tier heads only.
    pub(super) fn on_tier_htc(&mut self, now: SimTime, origin: NodeId, m: &MessageRepr, t: &TierHtcRepr) -> bool {
        if !self.tier.as_ref().is_some_and(|t| t.role().is_head()) || origin == self.id {
            return false;
        }
        let v = SimDuration::from_secs_f64(decode_vtime(m.vtime));
        let view = self.tier_view.get_or_insert_with(TierView::default);
        let members: Vec<NodeId> = t.heads.iter().chain(&t.uavs).copied().collect();
        view.directory.update(now, origin, t.ansn, now + v, members);
        view.borders.process_tc(now, origin, t.ansn, t.tiers.iter().copied(), v);
        view.heads.insert(origin, (now + v, t.heads.clone()));
        self.routes.dirty = true;
        true
    }

    /// Drops expired tier-level state; a node that is no tier head keeps
    /// none.
    pub(super) fn purge_tier_view(&mut self, now: SimTime) {
        if !self.tier.as_ref().is_some_and(|t| t.role().is_head()) {
            self.tier_view = None;
            return;
        }
        let hold = self.params.timing.top_hold;
        if let Some(v) = self.tier_view.as_mut() {
            self.routes.dirty |= v.purge(now, hold);
        }
    }

    /// Routing above the tier cluster, for a head whose directory has no
    /// cluster for `dest`: a head sends the packet to its tier head; the
    /// tier head looks up the destination's tier cluster, takes the next
    /// tier cluster on a shortest path of bordering ones, and names in
    /// `via` the head of that cluster it reaches first, to which the heads
    /// on the way carry the packet.
    pub(super) fn tier_route(
        &mut self,
        now: SimTime,
        dest: NodeId,
        via: &mut Option<NodeId>,
    ) -> Result<NextHop, NoRouteCause> {
        let long = |r: &Route| NextHop { node: r.next_hop, channel: Channel::Long };
        let me = self.id;
        let Some(tier_head) = self.tier_head() else { return Err(NoRouteCause::NoListFromDestinationsHead) };
        if tier_head != me {
            return self.routes.heads.get(tier_head).map(long).ok_or(NoRouteCause::DestinationHeadUnreachable);
        }
        let view = self.tier_view.as_ref().ok_or(NoRouteCause::NoListFromDestinationsHead)?;
        let target = view.directory.cluster_of(dest, now).ok_or(NoRouteCause::NoListFromDestinationsHead)?;
        let next = self.next_tier(now, target).ok_or(NoRouteCause::DestinationHeadUnreachable)?;
        let view = self.tier_view.as_ref().ok_or(NoRouteCause::NoListFromDestinationsHead)?;
        let heads = view.heads.get(&next).map(|(_, h)| h.as_slice()).unwrap_or_default();
        // Not a head that has since joined the node's own tier cluster (the
        // list is up to TOP_HOLD_TIME old): from there the packet would
        // come straight back.
        let nbrs = self.tier_neighbours(now);
        let own = self.tier.as_ref().map(|t| t.members(me, now, &nbrs)).unwrap_or_default();
        let entry = heads
            .iter()
            .filter(|h| **h != me && !own.contains_key(h))
            .filter_map(|h| self.routes.heads.get(*h).map(|r| (r.hops, *h)))
            .min()
            .ok_or(NoRouteCause::DestinationHeadUnreachable)?;
        *via = Some(entry.1);
        self.routes.heads.get(entry.1).map(long).ok_or(NoRouteCause::DestinationHeadUnreachable)
    }

    /// The first tier cluster (by its tier head) on a shortest path of
    /// bordering tier clusters from the node's to `target`'s.
    fn next_tier(&self, now: SimTime, target: NodeId) -> Option<NodeId> {
        let view = self.tier_view.as_ref()?;
        let me = self.id;
        let mut first: BTreeMap<NodeId, NodeId> = BTreeMap::new();
        let mut frontier: Vec<NodeId> = Vec::new();
        for t in self.bordering_tiers(now) {
            first.insert(t, t);
            frontier.push(t);
        }
        while !frontier.is_empty() && !first.contains_key(&target) {
            let mut next = Vec::new();
            for x in frontier {
                let via = first[&x];
                for tuple in view.borders.from_last(x).iter().filter(|t| t.time >= now) {
                    if tuple.dest != me && !first.contains_key(&tuple.dest) {
                        first.insert(tuple.dest, via);
                        next.push(tuple.dest);
                    }
                }
            }
            next.sort_unstable();
            frontier = next;
        }
        first.get(&target).copied()
    }
}
