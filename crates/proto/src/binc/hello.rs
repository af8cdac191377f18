//! The BINC HELLO (Section IV-B-1): link sensing entries fused with each
//! neighbour's clustering state, degree and position, and the sender's own
//! clustering state, formation fields and motion. Its processing feeds the
//! short-channel neighbourhood (RFC 3626 sections 7-8), the neighbour
//! information the election and membership read, and the motion table the
//! controller reads.

use binc_wire::{BincHelloRepr, HelloEntry, LinkCode, LinkType, MessageBody, MessageRepr, StateBits, decode_vtime};
use smallvec::SmallVec;

use super::cluster::Role;
use super::{Binc, f32x2};
use crate::olsr::ttl;
use crate::{Channel, Kinematics, NodeId, SimDuration, SimTime};

/// What a node learnt from a neighbour's last BINC HELLO (or CLUSTER_STATE).
#[derive(Debug, Clone, PartialEq, Default)]
pub(super) struct NeighbourInfo {
    /// Its advertised degree.
    pub degree: u16,
    /// Its state bits.
    pub state: StateBits,
    /// Its head, if it is clustered.
    pub head: Option<NodeId>,
    /// Its social level (255: unassigned or not reported).
    pub level: u8,
    /// When this information expires.
    pub expires: SimTime,
    /// Its symmetric neighbours: (id, flags, degree, position).
    pub entries: Vec<(NodeId, StateBits, u16, [f32; 2])>,
}

impl Binc {
    /// The information of neighbour `n`, if still valid.
    pub(super) fn info_of(&self, n: NodeId, now: SimTime) -> Option<&NeighbourInfo> {
        self.info.get(&n).filter(|i| i.expires >= now)
    }

    pub(super) fn hello(&mut self, now: SimTime, own: &Kinematics) -> MessageRepr {
        let body = self.hello_body(now, own);
        self.emitter.message(ttl::ONE_HOP, self.params.timing.neighb_hold, MessageBody::BincHello(body))
    }

    /// The body of the node's HELLO (its link sensing entries recomputed).
    pub(super) fn hello_body(&mut self, now: SimTime, own: &Kinematics) -> BincHelloRepr {
        let my_head = self.my_head();
        let links = self.short.hello_entries(self.id, now, true);
        let entries = links
            .iter()
            .map(|&(n, code)| {
                let (mut flags, degree, head) =
                    self.info_of(n, now).map_or((StateBits::NONE, 0, None), |i| (i.state.role(), i.degree, i.head));
                if head.is_some() && head == my_head {
                    flags |= StateBits::SAME_CLUSTER;
                }
                let position = self.motion.get(n).map_or([0.0; 2], |r| f32x2(r.position_at(now)));
                HelloEntry { neighbour: n, code, flags, degree, position }
            })
            .collect();
        let (round, hops) = match self.role {
            Role::Unclustered { round, .. } => (round, None),
            Role::Member { hops, .. } => (0, Some(hops)),
            Role::Head { round, .. } => (round, Some(0)),
        };
        BincHelloRepr {
            degree: self.advertised_degree(now),
            state: self.state_bits(),
            round,
            willingness: self.params.timing.willingness,
            hops_to_head: hops,
            social_level: Some(self.formation.level).filter(|&l| l != u8::MAX),
            head: my_head,
            leader: self.formation.leader,
            follow: self.follow_tag(),
            position: f32x2(own.position),
            velocity: f32x2(own.velocity),
            entries,
        }
    }

    pub(super) fn on_hello(&mut self, now: SimTime, from: NodeId, m: &MessageRepr, h: &BincHelloRepr) {
        let links: SmallVec<[(NodeId, LinkCode); 32]> =
            h.entries.iter().filter(|e| e.code.is_valid()).map(|e| (e.neighbour, e.code)).collect();
        // A BINC HELLO carries no Htime: nodes share T_HELLO.
        let interval = self.params.timing.hello_interval;
        self.sense(Channel::Short, now, from, m.vtime, interval, h.willingness, &links);
        let me = self.id;
        let entries = h
            .entries
            .iter()
            .filter(|e| e.neighbour != me && e.code.link_type() == LinkType::Sym)
            .map(|e| (e.neighbour, e.flags, e.degree, e.position));
        self.record_info(now, from, m.vtime, (h.degree, h.state, h.head, h.social_level.unwrap_or(u8::MAX)), entries);
        self.motion.accept_report(now, self.id, m, h.position, h.velocity);
    }

    /// Link sensing, 2-hop set and MPR selectors of one channel.
    /// `interval` is the sender's HELLO interval (its Htime).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn sense(
        &mut self,
        ch: Channel,
        now: SimTime,
        from: NodeId,
        vtime: u8,
        interval: SimDuration,
        will: u8,
        links: &[(NodeId, LinkCode)],
    ) {
        let validity = SimDuration::from_secs_f64(decode_vtime(vtime));
        let timing = self.params.timing.hello_timing(ch, interval);
        let me = self.id;
        let changed = self.neighbourhood_mut(ch).process_hello(me, now, from, validity, timing, will, links);
        self.routes.dirty |= changed;
    }

    /// What a neighbour said of its own clustering state and neighbours.
    pub(super) fn record_info(
        &mut self,
        now: SimTime,
        from: NodeId,
        vtime: u8,
        (degree, state, head, level): (u16, StateBits, Option<NodeId>, u8),
        entries: impl Iterator<Item = (NodeId, StateBits, u16, [f32; 2])>,
    ) {
        let validity = SimDuration::from_secs_f64(decode_vtime(vtime));
        let head = head.filter(|_| state.is_clustered());
        let expires = now + validity;
        // A neighbour's previous record is overwritten in place (its entry
        // list keeps its allocation); a new neighbour, or a new head, is a
        // routing change.
        let info = match self.info.entry(from) {
            std::collections::btree_map::Entry::Occupied(o) => {
                let info = o.into_mut();
                self.routes.dirty |= info.head != head;
                info
            }
            std::collections::btree_map::Entry::Vacant(v) => {
                self.routes.dirty = true;
                v.insert(NeighbourInfo::default())
            }
        };
        let mut list = std::mem::take(&mut info.entries);
        list.clear();
        list.extend(entries);
        *info = NeighbourInfo { degree, state, head, level, expires, entries: list };
    }
}
