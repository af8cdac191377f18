//! Topology messages (Section IV-B-4): the intra-cluster TC, which floods
//! a node's MPR selectors of its own cluster inside the cluster, and the
//! HTC, which floods a head's links on the backbone with its member list.
//! A head stepping down sends one empty HTC (see
//! [`Binc::become_member`]).

use std::collections::BTreeSet;

use binc_wire::{HtcRepr, MessageBody, MessageRepr, TcRepr, addr_to_node, decode_vtime, node_to_addr};

use super::Binc;
use rustc_hash::FxHashMap;

use crate::olsr::{AdvertisedSet, TopologySet, ttl};
use crate::{NodeId, SimDuration, SimTime};

/// The topology a node has learnt.
#[derive(Debug, Clone, Default)]
pub(super) struct Topology {
    /// Topology set of the own cluster, from intra-cluster TCs.
    pub intra: TopologySet,
    /// Topology set of the backbone, from HTCs.
    pub heads: TopologySet,
    /// The clusters the backbone's HTCs describe.
    pub clusters: ClusterDirectory,
}

/// The HTC member lists and, per node, the heads whose lists claim it
/// (a head claims itself), kept up to date list by list: finding a
/// destination's cluster costs the few claims on it, and an HTC costs its
/// own list, whatever the number of clusters.
#[derive(Debug, Clone, Default)]
pub(super) struct ClusterDirectory {
    /// Member lists by originating head: (ANSN, expiry, members). A newer
    /// HTC replaces its head's list.
    lists: FxHashMap<NodeId, (u16, SimTime, Vec<NodeId>)>,
    /// Node -> the heads claiming it.
    claims: Claims,
}

/// Node -> the heads claiming it: one or two, nearly always, held in one
/// 12-byte slot (a head holds a slot for every node of the swarm it knows
/// of), with any further heads in a side table.
#[derive(Debug, Clone, Default)]
struct Claims {
    pairs: FxHashMap<NodeId, [NodeId; 2]>,
    more: FxHashMap<NodeId, Vec<NodeId>>,
}

/// An empty place in a pair (no node has this id).
const NONE: NodeId = NodeId::MAX;

impl Claims {
    fn add(&mut self, m: NodeId, head: NodeId) {
        if self.heads(m).any(|h| h == head) {
            return;
        }
        let pair = self.pairs.entry(m).or_insert([NONE; 2]);
        if let Some(free) = pair.iter_mut().find(|h| **h == NONE) {
            *free = head;
        } else {
            self.more.entry(m).or_default().push(head);
        }
    }

    fn remove(&mut self, m: NodeId, head: NodeId) {
        if let Some(more) = self.more.get_mut(&m) {
            more.retain(|h| *h != head);
            if more.is_empty() {
                self.more.remove(&m);
            }
        }
        let Some(pair) = self.pairs.get_mut(&m) else { return };
        for h in pair.iter_mut().filter(|h| **h == head) {
            *h = NONE;
        }
        // Keep the pair filled from the side table, and drop it when empty.
        if let Some(more) = self.more.get_mut(&m) {
            for h in pair.iter_mut().filter(|h| **h == NONE) {
                if let Some(x) = more.pop() {
                    *h = x;
                }
            }
            if more.is_empty() {
                self.more.remove(&m);
            }
        }
        if pair.iter().all(|h| *h == NONE) {
            self.pairs.remove(&m);
        }
    }

    fn heads(&self, m: NodeId) -> impl Iterator<Item = NodeId> + '_ {
        let pair = self.pairs.get(&m).into_iter().flatten().copied().filter(|h| *h != NONE);
        pair.chain(self.more.get(&m).into_iter().flatten().copied())
    }

    fn nodes(&self) -> impl Iterator<Item = NodeId> + '_ {
        self.pairs.keys().copied()
    }

    fn clear(&mut self) {
        self.pairs.clear();
        self.more.clear();
    }
}

impl ClusterDirectory {
    /// Takes `head`'s list from an HTC with `ansn` valid until `expires`,
    /// unless a newer list of that head is held. Returns whether it did.
    pub fn update(&mut self, now: SimTime, head: NodeId, ansn: u16, expires: SimTime, members: Vec<NodeId>) -> bool {
        if let Some((a, t, old)) = self.lists.get_mut(&head)
            && *a == ansn
            && *old == members
        {
            // A periodic repeat: the same list lives on.
            *t = expires;
            return true;
        }
        let newer = self.lists.get(&head).is_none_or(|(a, t, _)| *t < now || !crate::seq_newer(*a, ansn));
        if newer {
            // Only the members that came or went change their claims.
            let mut new: Vec<NodeId> = members.iter().copied().chain(std::iter::once(head)).collect();
            new.sort_unstable();
            new.dedup();
            let mut old: Vec<NodeId> = match self.lists.get(&head) {
                Some((_, _, o)) => o.iter().copied().chain(std::iter::once(head)).collect(),
                None => Vec::new(),
            };
            old.sort_unstable();
            old.dedup();
            for m in old.iter().filter(|m| new.binary_search(m).is_err()) {
                self.unclaim(*m, head);
            }
            for m in new.iter().filter(|m| old.binary_search(m).is_err()) {
                self.claims.add(*m, head);
            }
            self.lists.insert(head, (ansn, expires, members));
        }
        newer
    }

    fn unclaim(&mut self, m: NodeId, head: NodeId) {
        self.claims.remove(m, head);
    }

    fn withdraw(&mut self, head: NodeId) {
        let Some((_, _, old)) = self.lists.remove(&head) else { return };
        for &m in old.iter().chain(std::iter::once(&head)) {
            self.unclaim(m, head);
        }
    }

    /// Whether a valid member list from `head` is held.
    pub fn has_list(&self, head: NodeId, now: SimTime) -> bool {
        self.lists.get(&head).is_some_and(|(_, t, _)| *t >= now)
    }

    /// The cluster head of `node`: of the heads whose valid lists claim
    /// it, the highest id.
    pub fn cluster_of(&self, node: NodeId, now: SimTime) -> Option<NodeId> {
        let valid = |h: &NodeId| self.lists.get(h).is_some_and(|(_, t, _)| *t >= now);
        self.claims.heads(node).filter(valid).max()
    }

    /// The valid member list of `head` (empty if none is held).
    pub fn list_of(&self, head: NodeId, now: SimTime) -> &[NodeId] {
        self.lists.get(&head).filter(|(_, t, _)| *t >= now).map(|(_, _, m)| m.as_slice()).unwrap_or_default()
    }

    /// Every node some valid list claims, with its cluster head, by id.
    pub fn entries(&self, now: SimTime) -> impl Iterator<Item = (NodeId, NodeId)> + '_ {
        let mut nodes: Vec<NodeId> = self.claims.nodes().collect();
        nodes.sort_unstable();
        nodes.into_iter().filter_map(move |n| self.cluster_of(n, now).map(|h| (n, h)))
    }

    /// Drops expired lists.
    pub fn purge(&mut self, now: SimTime) {
        let expired: Vec<NodeId> = self.lists.iter().filter(|(_, (_, t, _))| *t < now).map(|(h, _)| *h).collect();
        for h in expired {
            self.withdraw(h);
        }
    }

    /// Forgets every list.
    pub fn clear(&mut self) {
        self.lists.clear();
        self.claims.clear();
    }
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

    /// Whether a triggered HTC is due ([`super::BincParams::htc_trigger`]):
    /// the node is on the backbone, what its HTC would say differs from
    /// what it last said, and the last HTC is at least the trigger's
    /// interval old.
    pub(super) fn htc_triggered(&self, now: SimTime) -> bool {
        let Some(gap) = self.params.htc_trigger else { return false };
        if !self.on_backbone(now) || self.timers.last_htc.is_some_and(|t| now < t + gap) {
            return false;
        }
        let links = self.backbone.advertised_links(self, now);
        let members: Vec<NodeId> = self.members(now).into_keys().collect();
        let (said_links, said_members) = self.advertised.htc.content();
        links != *said_links || members != *said_members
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
        self.topology.clusters.update(now, origin, h.ansn, now + v, h.members.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testnet::secs;

    #[test]
    fn the_directory_names_the_highest_valid_claim_and_forgets_replaced_and_expired_lists() {
        let mut d = ClusterDirectory::default();
        assert!(d.update(secs(0.0), 10, 1, secs(15.0), vec![1, 2]));
        assert!(d.update(secs(1.0), 20, 1, secs(5.0), vec![2, 3]));
        assert_eq!(d.cluster_of(1, secs(2.0)), Some(10));
        assert_eq!(d.cluster_of(2, secs(2.0)), Some(20), "two claims: the higher head id");
        assert_eq!(d.cluster_of(20, secs(2.0)), Some(20), "a head is in its own cluster");
        // 20's list expires at 5 s: from then on it claims nothing, purged
        // or not.
        assert_eq!(d.cluster_of(2, secs(5.0)), Some(20));
        assert_eq!(d.cluster_of(2, secs(5.1)), Some(10));
        assert_eq!(d.cluster_of(3, secs(5.1)), None);
        // An older ANSN does not replace a list; a newer one does, whole.
        assert!(!d.update(secs(6.0), 10, 0, secs(30.0), vec![9]));
        assert!(d.update(secs(6.0), 10, 2, secs(30.0), vec![3]));
        assert_eq!(d.cluster_of(1, secs(6.0)), None);
        assert_eq!(d.cluster_of(3, secs(6.0)), Some(10));
        d.purge(secs(6.0));
        let all: Vec<(NodeId, NodeId)> = d.entries(secs(6.0)).collect();
        assert_eq!(all, vec![(3, 10), (10, 10)]);
        let claimed: Vec<NodeId> = d.claims.nodes().collect();
        assert!(
            claimed.iter().all(|&m| d.claims.heads(m).all(|h| d.lists.contains_key(&h))),
            "no claim outlives its list"
        );
    }

    #[test]
    fn a_node_claimed_by_more_than_two_heads_keeps_every_claim() {
        let mut d = ClusterDirectory::default();
        for head in [30, 10, 40, 20] {
            assert!(d.update(secs(0.0), head, 1, secs(15.0), vec![5]));
        }
        assert_eq!(d.cluster_of(5, secs(1.0)), Some(40));
        assert!(d.update(secs(1.0), 40, 2, secs(15.0), vec![6]));
        assert_eq!(d.cluster_of(5, secs(1.0)), Some(30));
        assert!(d.update(secs(1.0), 30, 2, secs(15.0), vec![]));
        assert_eq!(d.cluster_of(5, secs(1.0)), Some(20));
        let mut heads: Vec<NodeId> = d.claims.heads(5).collect();
        heads.sort_unstable();
        assert_eq!(heads, vec![10, 20]);
    }
}
