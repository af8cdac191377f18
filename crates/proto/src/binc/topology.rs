//! Topology messages (Section IV-B-4): the intra-cluster TC, which floods
//! a node's MPR selectors of its own cluster inside the cluster, and the
//! HTC, which floods a head's links on the backbone with its member list.
//! A head stepping down sends one empty HTC (see
//! [`Binc::become_member`]).

use std::collections::{BTreeMap, BTreeSet};

use binc_wire::{HtcRepr, MessageBody, MessageRepr, TcRepr, addr_to_node, decode_vtime, node_to_addr};

use super::Binc;
use crate::olsr::{AdvertisedSet, TopologySet, ttl};
use crate::{NodeId, SimDuration, SimTime};

/// The topology a node has learnt.
#[derive(Debug, Clone, Default)]
pub(super) struct Topology {
    /// Topology set of the own cluster, from intra-cluster TCs.
    pub intra: TopologySet,
    /// Topology set of the backbone, from HTCs.
    pub heads: TopologySet,
    /// HTC member lists by originating head: (ANSN, expiry, members). A
    /// newer HTC replaces its head's list.
    pub htc_members: BTreeMap<NodeId, (u16, SimTime, Vec<NodeId>)>,
}

/// What the node last advertised.
#[derive(Debug, Clone, Default)]
pub(super) struct Advertised {
    /// In its intra-cluster TC: MPR selectors of its cluster.
    pub tc: AdvertisedSet<BTreeSet<NodeId>>,
    /// In its HTC: backbone links and members.
    pub htc: AdvertisedSet<(BTreeSet<NodeId>, Vec<NodeId>)>,
}

impl Binc {
    /// Intra-cluster TC: the MPR selectors of the node's own cluster.
    pub(super) fn tc(&mut self, now: SimTime) -> Option<MessageRepr> {
        let head = self.my_head();
        let selectors: BTreeSet<NodeId> = self
            .short
            .selectors(now)
            .filter(|s| head.is_some() && self.info_of(*s, now).is_some_and(|i| i.head == head))
            .collect();
        let hold = self.params.timing.top_hold;
        let empty = selectors.is_empty();
        let a = &mut self.advertised.tc;
        a.update(now, selectors, empty, hold);
        if !a.must_send(now, a.content().is_empty()) {
            return None;
        }
        let body = TcRepr { ansn: a.ansn(), advertised: a.content().iter().copied().map(node_to_addr).collect() };
        Some(self.emitter.message(ttl::NETWORK, hold, MessageBody::Tc(body)))
    }

    /// HTC: the backbone links ([`super::routing::Backbone::advertised_links`])
    /// and the member list.
    pub(super) fn htc(&mut self, now: SimTime) -> MessageRepr {
        let links = self.backbone.advertised_links(self, now);
        let members: Vec<NodeId> = self.members(now).into_keys().collect();
        let hold = self.params.timing.top_hold;
        let a = &mut self.advertised.htc;
        let empty = links.is_empty() && members.is_empty();
        a.update(now, (links, members), empty, hold);
        let (links, members) = a.content();
        let body = HtcRepr { ansn: a.ansn(), heads: links.iter().copied().collect(), members: members.to_vec() };
        self.emitter.message(ttl::NETWORK, hold, MessageBody::Htc(body))
    }

    /// An intra-cluster TC (the caller checked the sender: a symmetric
    /// neighbour of the own cluster).
    pub(super) fn on_tc(&mut self, now: SimTime, origin: NodeId, m: &MessageRepr, tc: &TcRepr) {
        let v = SimDuration::from_secs_f64(decode_vtime(m.vtime));
        let adv = tc.advertised.iter().filter_map(|a| addr_to_node(*a));
        self.routes.dirty |= self.topology.intra.process_tc(now, origin, tc.ansn, adv, v);
    }

    /// An HTC (the caller checked that the node keeps the backbone view and
    /// that the sender is a symmetric backbone neighbour).
    pub(super) fn on_htc(&mut self, now: SimTime, origin: NodeId, m: &MessageRepr, h: &HtcRepr) {
        let v = SimDuration::from_secs_f64(decode_vtime(m.vtime));
        let adv = h.heads.iter().copied();
        self.routes.dirty |= self.topology.heads.process_tc(now, origin, h.ansn, adv, v);
        let newer = self
            .topology
            .htc_members
            .get(&origin)
            .is_none_or(|(ansn, t, _)| *t < now || !crate::seq_newer(*ansn, h.ansn));
        if newer {
            let members = h.members.clone();
            self.topology.htc_members.insert(origin, (h.ansn, now + v, members));
            self.routes.cluster_of_dirty = true;
        }
    }
}
