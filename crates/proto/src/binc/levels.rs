//! A node's part in a hierarchy of more than the paper's two levels
//! ([`super::BincParams::levels`]): a head runs a [`Tier`] over its
//! symmetric long-channel links, says its TIER_HELLO with each C-HELLO,
//! and takes and relays HTCs only from heads of its own tier cluster.

use binc_wire::{MessageBody, MessageRepr, StateBits, TierEntry, TierHelloRepr, decode_vtime};

use super::Binc;
use super::routing::Backbone;
use super::tier::{Tier, TierReport};
use crate::olsr::ttl;
use crate::{NodeId, SimDuration, SimTime};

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
    /// round after three C-HELLO intervals, when 2-hop degrees are known),
    /// and the tier maintains itself.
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
                p.c_hello_interval + p.c_hello_interval + p.c_hello_interval,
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

    /// Whether head `n` is in the node's tier cluster, as far as the node
    /// knows (always, in a two-level hierarchy).
    pub(super) fn same_tier(&self, n: NodeId, now: SimTime) -> bool {
        if !self.tiered() {
            return true;
        }
        let Some(tier) = &self.tier else { return false };
        let Some(mine) = tier.role().head(self.id) else { return false };
        n == mine || tier.report(n, now).is_some_and(|r| r.head == Some(mine))
    }

    /// The node's tier head, if it has a tier and is clustered in it.
    pub fn tier_head(&self) -> Option<NodeId> {
        self.tier.as_ref().and_then(|t| t.role().head(self.id))
    }
}
