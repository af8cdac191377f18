//! Receiving and forwarding (RFC 3626 section 3.4): every message of a
//! received packet is processed by its type unless the duplicate set says
//! it was processed already, and considered for forwarding through the
//! MPRs of the channel it arrived on. One-hop messages (HELLO, C-HELLO,
//! CLUSTER_STATE, BEACON) are neither recorded nor forwarded.

use binc_wire::{Message, MessageBody, MessageRepr, msg_type};

use super::{Binc, Directory, Membership};
use crate::received::{Incoming, IncomingBody};
use crate::{Channel, NodeId, Received, SimDuration, SimTime};

impl Binc {
    /// Processes every message of a received packet. A flooded message is
    /// decoded only if it is processed (a TC that is a duplicate is only
    /// checked), and relayed as it was received.
    pub(super) fn receive(&mut self, now: SimTime, rx: Received<'_>) {
        for m in crate::incoming_messages(self.id, rx.bytes) {
            let Ok(Incoming { origin, message, body }) = m else {
                self.stats.rx_malformed += 1;
                return;
            };
            let decoded = match body {
                IncomingBody::Decoded(m) => {
                    if self.one_hop(now, &rx, origin, &m) {
                        continue;
                    }
                    Some(m)
                }
                IncomingBody::Tc(_) => None,
            };
            if self.duplicates.processed(now, origin, message.sequence()) {
                self.stats.rx_stale += 1;
            } else {
                // A TC was checked by the walk: decoding it cannot fail.
                let m = match decoded {
                    Some(m) => m,
                    None => MessageRepr::parse(&message).expect("a checked TC decodes"),
                };
                if self.process(now, &rx, origin, &m, &m.body) {
                    self.duplicates.record_processed(now, origin, m.sequence, self.params.timing.dup_hold);
                }
            }
            self.consider_forwarding(now, &rx, origin, &message);
        }
    }

    /// Handles `m` if it is a one-hop message (HELLO, C-HELLO,
    /// CLUSTER_STATE, BEACON): processed if it came from its originator on
    /// its channel, never recorded or forwarded. Returns whether it was one.
    fn one_hop(&mut self, now: SimTime, rx: &Received<'_>, origin: NodeId, m: &MessageRepr) -> bool {
        let direct = origin == rx.source;
        match (&m.body, rx.channel) {
            (MessageBody::BincHello(h), Channel::Short) if direct => self.on_hello(now, origin, m, h),
            (MessageBody::CHello(c), Channel::Long) if direct => self.on_chello(now, origin, m, c),
            (MessageBody::Hello(h), ch) if direct && (ch == Channel::Short || self.role.is_head()) => {
                let links = crate::olsr::hello_entries(h);
                let interval = SimDuration::from_secs_f64(binc_wire::decode_vtime(h.htime));
                self.sense(ch, now, origin, m.vtime, interval, h.willingness, &links);
            }
            (MessageBody::ClusterState(c), Channel::Short) if direct => self.on_cluster_state(now, origin, m, c),
            (MessageBody::TierHello(t), Channel::Long) if direct => self.on_tier_hello(now, origin, m, t),
            (MessageBody::Beacon(b), Channel::Short) => {
                self.motion.accept_beacon(now, self.id, m, b);
            }
            (
                MessageBody::BincHello(_)
                | MessageBody::CHello(_)
                | MessageBody::Hello(_)
                | MessageBody::ClusterState(_)
                | MessageBody::TierHello(_)
                | MessageBody::Beacon(_),
                _,
            ) => {}
            _ => return false,
        }
        true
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
        // Unless membership is the paper's, a CMN or CIA counts only over
        // a symmetric link, as a TC does (section 9.5).
        let linked = self.params.membership == Membership::Paper || self.short.is_sym_neighbour(rx.source, now);
        match body {
            MessageBody::Cmn(c) if short && linked => {
                self.on_membership(now, origin, m.hop_count, c.degree);
                self.formation_from_cmn(origin, &c.members, Some(c.force));
            }
            MessageBody::Cia(c) if short && linked => {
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
                    && self.same_tier(rx.source, now)
                    && (self.params.directory == Directory::Heard
                        || self.neighbourhood(rx.channel).is_sym_neighbour(rx.source, now)) =>
            {
                self.on_htc(now, origin, m, h)
            }
            MessageBody::TierHtc(t) if rx.channel == Channel::Long && self.long.is_sym_neighbour(rx.source, now) => {
                return self.on_tier_htc(now, origin, m, t);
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
    fn consider_forwarding(&mut self, now: SimTime, rx: &Received<'_>, origin: NodeId, m: &Message<&[u8]>) {
        let nb = self.neighbourhood(rx.channel);
        if !nb.is_sym_neighbour(rx.source, now) {
            return;
        }
        let kind = m.message_type();
        if kind == msg_type::TC && !self.same_cluster(rx.source, now) {
            return;
        }
        // With tiers, an HTC stays inside the tier cluster.
        if kind == msg_type::HTC && !self.same_tier(rx.source, now) {
            return;
        }
        let relay = nb.is_selector(rx.source, now)
            || (kind == msg_type::HTC && self.backbone.floods() && self.on_backbone(now));
        let hold = self.params.timing.dup_hold;
        if self.duplicates.consider(now, origin, m.sequence(), rx.channel, relay, m.ttl(), hold) {
            self.emitter.forward_raw(now, rx.channel, m.as_bytes());
        }
    }
}
