//! Hierarchical routing (Section IV-B-4): routes inside the cluster (and
//! the 2-hop neighbourhood) from the short channel and intra-cluster TCs;
//! routes between clusters over the backbone from HTCs; the cluster of a
//! destination from the HTC member lists.

use std::collections::{BTreeMap, BTreeSet};

use super::Binc;
use super::cluster::Role;
use crate::olsr::{RouteTable, routes_from};
use crate::{Channel, NextHop, NoRouteCause, NodeId, Route, RoutingSnapshot, SimTime};

/// How clusters are linked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Backbone {
    /// Heads only, over the long channel; an HTC advertises the head's
    /// long-channel MPR selectors and floods through long-channel MPRs
    /// (BINC, HOLSR).
    HeadGraph,
    /// Heads and gateways (members with a symmetric neighbour in another
    /// cluster) on the short channel; an HTC lists every symmetric link of
    /// its sender, usable both ways, and every backbone node relays its
    /// first copy; every node keeps the view, only the backbone relays
    /// (CLSR).
    SingleChannel,
}

impl Backbone {
    /// The channel of the inter-cluster layer.
    pub(super) fn channel(self) -> Channel {
        match self {
            Backbone::HeadGraph => Channel::Long,
            Backbone::SingleChannel => Channel::Short,
        }
    }

    /// Whether every node, not only the backbone, keeps the inter-cluster
    /// topology and member lists.
    pub(super) fn everyone_keeps_view(self) -> bool {
        self == Backbone::SingleChannel
    }

    /// Whether every backbone node relays the first copy of an HTC (beside
    /// the MPR rule).
    pub(super) fn floods(self) -> bool {
        self == Backbone::SingleChannel
    }

    /// Whether an advertised backbone link is usable in both directions.
    pub(super) fn links_both_ways(self) -> bool {
        self == Backbone::SingleChannel
    }

    /// The links a backbone node advertises in its HTC.
    pub(super) fn advertised_links(self, node: &Binc, now: SimTime) -> BTreeSet<NodeId> {
        match self {
            Backbone::HeadGraph => node.long.selectors(now).collect(),
            Backbone::SingleChannel => node.short.sym_neighbours(now).map(|(n, _)| n).collect(),
        }
    }

    /// Whether `node` is on the backbone: heads, and gateways where they
    /// join it.
    pub(super) fn carries(self, node: &Binc, now: SimTime) -> bool {
        match node.role {
            Role::Head { .. } => true,
            Role::Member { head, .. } if self == Backbone::SingleChannel => node
                .short
                .sym_neighbours(now)
                .any(|(n, _)| node.info_of(n, now).and_then(|i| i.head).is_some_and(|h| h != head)),
            _ => false,
        }
    }
}

/// A node's routing tables.
#[derive(Debug, Clone)]
pub(super) struct Routes {
    /// Routes over the short channel and the intra-cluster topology.
    pub intra: RouteTable,
    /// Routes to backbone nodes over the backbone channel.
    pub heads: RouteTable,
    /// An input of the tables changed since they were computed.
    pub dirty: bool,
    /// The tables are valid until the first tuple they used expires.
    pub valid_until: SimTime,
}

impl Default for Routes {
    fn default() -> Self {
        Routes { intra: RouteTable::default(), heads: RouteTable::default(), dirty: false, valid_until: SimTime::NEVER }
    }
}

impl Binc {
    /// Whether the node carries inter-cluster routing.
    pub(super) fn on_backbone(&self, now: SimTime) -> bool {
        self.backbone.carries(self, now)
    }

    /// Whether the node keeps the inter-cluster topology and member lists.
    pub(super) fn knows_backbone(&self, now: SimTime) -> bool {
        self.backbone.everyone_keeps_view() || self.on_backbone(now)
    }

    pub(super) fn refresh_routes(&mut self, now: SimTime) {
        if !self.routes.dirty && now <= self.routes.valid_until {
            return;
        }
        let (intra, a) = routes_from(self.id, now, &self.short, &self.topology.intra, false);
        let (heads, b) = if self.knows_backbone(now) {
            let upper = self.neighbourhood(self.backbone.channel());
            routes_from(self.id, now, upper, &self.topology.heads, self.backbone.links_both_ways())
        } else {
            (RouteTable::default(), SimTime::NEVER)
        };
        self.routes.intra = intra;
        self.routes.heads = heads;
        self.routes.dirty = false;
        self.routes.valid_until = a.min(b);
    }

    /// Hierarchical routing: inside the cluster (and the 2-hop
    /// neighbourhood) directly; a member sends everything else to its head;
    /// a head looks the destination's cluster up in the HTC member lists
    /// and routes to its head over the backbone.
    pub(super) fn route(&mut self, now: SimTime, dest: NodeId) -> Option<NextHop> {
        self.decide(now, dest, None, &mut None).ok()
    }

    /// [`Binc::route`] for a packet that names a head to reach first
    /// (`via`, set by a tier head upstream with more than two levels): the
    /// head it names clears it, and a tier head may set it.
    pub(super) fn route_via(&mut self, now: SimTime, dest: NodeId, via: &mut Option<NodeId>) -> Option<NextHop> {
        self.decide(now, dest, None, via).ok()
    }

    /// Why [`Binc::route_via`] finds nothing for `dest` with waypoint
    /// `via` (`None` if it finds a next hop); `dest_head` is the head the
    /// destination believes it has (inspection only).
    pub(super) fn route_failure(
        &mut self,
        now: SimTime,
        dest: NodeId,
        mut via: Option<NodeId>,
        dest_head: Option<NodeId>,
    ) -> Option<NoRouteCause> {
        self.decide(now, dest, dest_head, &mut via).err()
    }

    /// The next hop of [`Binc::route`], or why there is none; `dest_head`
    /// only refines the cause.
    fn decide(
        &mut self,
        now: SimTime,
        dest: NodeId,
        dest_head: Option<NodeId>,
        via: &mut Option<NodeId>,
    ) -> Result<NextHop, NoRouteCause> {
        self.refresh_routes(now);
        let short = |r: &Route| NextHop { node: r.next_hop, channel: Channel::Short };
        if let Some(r) = self.routes.intra.get(dest) {
            return Ok(short(r));
        }
        if self.knows_backbone(now) {
            let upper = self.backbone.channel();
            if let Some(w) = *via {
                if w == self.id {
                    *via = None;
                } else {
                    let r = self.routes.heads.get(w).ok_or(NoRouteCause::DestinationHeadUnreachable)?;
                    return Ok(NextHop { node: r.next_hop, channel: upper });
                }
            }
            let hop = match self.topology.clusters.cluster_of(dest, now) {
                None if self.tiered() => self.tier_route(now, dest, via),
                None if dest_head.is_some_and(|h| self.topology.clusters.has_list(h, now)) => {
                    Err(NoRouteCause::DestinationNotInItsHeadsList)
                }
                None => Err(NoRouteCause::NoListFromDestinationsHead),
                Some(t) => self
                    .routes
                    .heads
                    .get(t)
                    .map(|r| NextHop { node: r.next_hop, channel: upper })
                    .ok_or(NoRouteCause::DestinationHeadUnreachable),
            };
            if hop.is_ok() || self.role.is_head() {
                return hop;
            }
        }
        match self.role {
            Role::Unclustered { .. } => Err(NoRouteCause::Unclustered),
            // A head knows the backbone, so it has returned above.
            Role::Head { .. } => Err(NoRouteCause::DestinationHeadUnreachable),
            Role::Member { head, .. } => {
                // A head that stepped down says so in its HELLO: while the
                // member waits out MAX_WAITING_TIME, traffic goes to the
                // head its old head now names, not back through it.
                let stepped_down = self.info_of(head, now).filter(|i| !i.state.is_head());
                let via = match stepped_down.and_then(|i| i.head) {
                    Some(h) if self.routes.intra.contains(h) => h,
                    _ if stepped_down.is_some() => return Err(NoRouteCause::HeadSteppedDown),
                    _ => head,
                };
                self.routes.intra.get(via).map(short).ok_or(NoRouteCause::OwnHeadUnreachable)
            }
        }
    }

    /// The MPR set and every route, inter-cluster ones included.
    pub(super) fn snapshot(&mut self, now: SimTime) -> RoutingSnapshot {
        self.refresh_routes(now);
        let mut routes: BTreeMap<NodeId, Route> = self.routes.intra.iter().map(|r| (r.destination, *r)).collect();
        if self.knows_backbone(now) {
            for (dest, head) in self.topology.clusters.entries(now) {
                if routes.contains_key(&dest) || dest == self.id {
                    continue;
                }
                if let Some(r) = self.routes.heads.get(head) {
                    let hops = if dest == head { r.hops } else { r.hops + 1 };
                    routes.insert(dest, Route { destination: dest, next_hop: r.next_hop, hops });
                }
            }
        }
        let mprs = self.short.compute_mprs(self.id, now, true).into_iter().collect();
        RoutingSnapshot { mprs, routes: routes.into_values().collect() }
    }
}
