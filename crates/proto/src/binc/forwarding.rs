//! Receiving and forwarding (RFC 3626 section 3.4): every message of a
//! received packet is processed by its type unless the duplicate set says
//! it was processed already, and considered for forwarding through the
//! MPRs of the channel it arrived on. One-hop messages (HELLO, C-HELLO,
//! CLUSTER_STATE, BEACON) are neither recorded nor forwarded.

use binc_wire::{MessageBody, MessageRepr};

use super::Binc;
use crate::{Channel, NodeId, Received, SimTime};

impl Binc {
    /// Processes every message of a received packet.
    pub(super) fn receive(&mut self, now: SimTime, rx: Received<'_>) {
        for m in crate::received_messages(self.id, rx.bytes) {
            let Ok((origin, m)) = m else {
                self.stats.rx_malformed += 1;
                return;
            };
            // One-hop messages come from their originator, or not at all.
            let direct = origin == rx.source;
            match (&m.body, rx.channel) {
                (MessageBody::BincHello(h), Channel::Short) if direct => self.on_hello(now, origin, &m, h),
                (MessageBody::CHello(c), Channel::Long) if direct => self.on_chello(now, origin, &m, c),
                (MessageBody::Hello(h), ch) if direct && (ch == Channel::Short || self.role.is_head()) => {
                    let links = crate::olsr::hello_entries(h);
                    self.sense(ch, now, origin, m.vtime, h.willingness, &links);
                }
                (MessageBody::ClusterState(c), Channel::Short) if direct => self.on_cluster_state(now, origin, &m, c),
                (MessageBody::Beacon(b), Channel::Short) => {
                    self.motion.accept_beacon(now, self.id, &m, b);
                }
                (
                    MessageBody::BincHello(_)
                    | MessageBody::CHello(_)
                    | MessageBody::Hello(_)
                    | MessageBody::ClusterState(_)
                    | MessageBody::Beacon(_),
                    _,
                ) => {}
                (body, _) => {
                    if self.duplicates.processed(now, origin, m.sequence) {
                        self.stats.rx_stale += 1;
                    } else if self.process(now, &rx, origin, &m, body) {
                        self.duplicates.record_processed(now, origin, m.sequence, self.params.timing.dup_hold);
                    }
                    self.consider_forwarding(now, &rx, origin, &m);
                }
            }
        }
    }

    /// Processes a flooded or 2-hop message by its type; returns whether it
    /// was processed (its type's rules may discard it unprocessed: a TC or
    /// HTC from a sender that is not a symmetric neighbour, or from outside
    /// the cluster or the backbone).
    fn process(
        &mut self,
        now: SimTime,
        rx: &Received<'_>,
        origin: NodeId,
        m: &MessageRepr,
        body: &MessageBody,
    ) -> bool {
        let short = rx.channel == Channel::Short;
        match body {
            MessageBody::Cmn(c) if short => {
                self.on_membership(now, origin, m.hop_count, c.degree);
                self.formation_from_cmn(origin, &c.members, Some(c.force));
            }
            MessageBody::Cia(c) if short => {
                self.on_membership(now, origin, m.hop_count, c.degree);
                self.formation_from_cmn(origin, &[], None);
            }
            MessageBody::Tc(tc)
                if short && self.short.is_sym_neighbour(rx.source, now) && self.same_cluster(rx.source, now) =>
            {
                self.on_tc(now, origin, m, tc)
            }
            MessageBody::Htc(h)
                if rx.channel == self.backbone.channel()
                    && self.knows_backbone(now)
                    && self.neighbourhood(rx.channel).is_sym_neighbour(rx.source, now) =>
            {
                self.on_htc(now, origin, m, h)
            }
            _ => return false,
        }
        true
    }

    /// Whether `n` is in the node's own cluster (its head, or a neighbour
    /// naming the same head).
    fn same_cluster(&self, n: NodeId, now: SimTime) -> bool {
        let head = self.my_head();
        head.is_some() && (n == head.unwrap_or(NodeId::MAX) || self.info_of(n, now).is_some_and(|i| i.head == head))
    }

    /// Flooding through the MPRs of the arrival channel's neighbourhood
    /// (RFC 3626 section 3.4.1). Intra-cluster TCs only cross nodes of one
    /// cluster; on a flooding backbone every backbone node relays the first
    /// copy of an HTC, and so do the sender's MPRs, which join the backbone
    /// where a gateway is 2 hops from its head.
    fn consider_forwarding(&mut self, now: SimTime, rx: &Received<'_>, origin: NodeId, m: &MessageRepr) {
        let nb = self.neighbourhood(rx.channel);
        if !nb.is_sym_neighbour(rx.source, now) {
            return;
        }
        if matches!(m.body, MessageBody::Tc(_)) && !self.same_cluster(rx.source, now) {
            return;
        }
        let relay = nb.is_selector(rx.source, now)
            || (matches!(m.body, MessageBody::Htc(_)) && self.backbone.floods() && self.on_backbone(now));
        let hold = self.params.timing.dup_hold;
        if self.duplicates.consider(now, origin, m.sequence, rx.channel, relay, m.ttl, hold) {
            self.emitter.forward(now, rx.channel, m);
        }
    }
}
