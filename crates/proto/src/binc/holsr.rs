//! The HOLSR-style message set of the baselines: a plain RFC 3626 HELLO on
//! each channel, the clustering fields in a CLUSTER_STATE message beside
//! it, a BEACON for position and velocity, and a CIA (cluster members and
//! hops, no formation data) instead of the CMN.

use binc_wire::{
    CiaMember, CiaRepr, ClusterStateEntry, ClusterStateRepr, LinkCode, LinkType, MessageBody, MessageRepr,
};

use super::Binc;
use super::message_set::MessageSet;
use crate::motion::beacon_body;
use crate::olsr::{plain_hello_body, ttl};
use crate::{Channel, Kinematics, NodeId, SimTime};

/// The HOLSR-style message set.
#[derive(Debug)]
pub(crate) struct HolsrMessages;

impl MessageSet for HolsrMessages {
    fn hello_round(&self, node: &mut Binc, now: SimTime, own: &Kinematics) -> Vec<MessageRepr> {
        let [hello, state] = node.plain_hello_and_state(now, own);
        let hold = node.params.timing.neighb_hold;
        let beacon = node.emitter.message(ttl::ONE_HOP, hold, beacon_body(own));
        vec![hello, state, beacon]
    }

    fn membership(&self, node: &mut Binc, now: SimTime, _own: &Kinematics) -> MessageRepr {
        node.cia(now)
    }

    fn head_hello(&self, node: &mut Binc, now: SimTime, _own: &Kinematics) -> MessageRepr {
        node.plain_hello(Channel::Long, now)
    }
}

impl Binc {
    /// A plain RFC 3626 HELLO on `ch` from that channel's neighbourhood.
    fn plain_hello(&mut self, ch: Channel, now: SimTime) -> MessageRepr {
        let me = self.id;
        let entries = self.neighbourhood_mut(ch).hello_entries(me, now, true);
        let t = self.params.timing;
        self.emitter.message(ttl::ONE_HOP, t.neighb_hold, plain_hello_body(&t, &entries))
    }

    /// The pair for one HELLO interval: a plain HELLO and the
    /// CLUSTER_STATE, from one computation of the link entries.
    fn plain_hello_and_state(&mut self, now: SimTime, own: &Kinematics) -> [MessageRepr; 2] {
        let h = self.hello_body(now, own);
        let links: Vec<(NodeId, LinkCode)> = h.entries.iter().map(|e| (e.neighbour, e.code)).collect();
        let t = self.params.timing;
        let hello = plain_hello_body(&t, &links);
        let state = ClusterStateRepr {
            degree: h.degree,
            state: h.state,
            round: h.round,
            hops_to_head: h.hops_to_head,
            head: h.head,
            entries: h
                .entries
                .iter()
                .filter(|e| e.code.link_type() == LinkType::Sym)
                .map(|e| ClusterStateEntry { neighbour: e.neighbour, flags: e.flags, degree: e.degree })
                .collect(),
        };
        [
            self.emitter.message(ttl::ONE_HOP, t.neighb_hold, hello),
            self.emitter.message(ttl::ONE_HOP, t.neighb_hold, MessageBody::ClusterState(state)),
        ]
    }

    /// A head's CIA: its members and their hops.
    fn cia(&mut self, now: SimTime) -> MessageRepr {
        let members = self.members(now);
        let (degree, round, members) = self.membership_list(now, members, &Default::default());
        let body = CiaRepr {
            degree,
            round,
            members: members.iter().map(|m| CiaMember { member: m.member, hops: m.hops }).collect(),
        };
        self.emitter.message(ttl::CLUSTER, self.params.timing.neighb_hold, MessageBody::Cia(body))
    }

    /// What a neighbour's CLUSTER_STATE says of its clustering state and
    /// neighbours (it carries no positions or levels).
    pub(super) fn on_cluster_state(&mut self, now: SimTime, from: NodeId, m: &MessageRepr, c: &ClusterStateRepr) {
        let me = self.id;
        let entries =
            c.entries.iter().filter(|e| e.neighbour != me).map(|e| (e.neighbour, e.flags, e.degree, [0.0; 2]));
        self.record_info(now, from, m.vtime, (c.degree, c.state, c.head, u8::MAX), entries);
    }
}
