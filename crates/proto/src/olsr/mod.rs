//! OLSR (RFC 3626) for a node with one OLSR interface on the short channel:
//! link sensing, neighbour detection, the 2-hop set, MPR selection, MPR
//! selectors, TC generation and the topology set, the duplicate set with the
//! default forwarding algorithm, and the routing table. Control data (the
//! node's position and velocity) rides in a BEACON message in the same
//! packet as each HELLO, and is counted as its own message type.
//!
//! State is named after the RFC; see [`state`] for the repositories and
//! their sections. The repositories are components that the clustered
//! protocols reuse.

mod mpr;
mod routing;
pub mod state;

pub use mpr::select_mprs;
pub use routing::{compute_routes, routes_from};

use std::collections::{BTreeMap, BTreeSet};

use binc_wire::{
    HelloRepr, LinkBlock, LinkCode, MessageBody, MessageRepr, PACKET_HEADER_LEN, PacketRepr, TcRepr, addr_to_node,
    decode_vtime, encode_vtime, msg_type, node_to_addr, willingness,
};
use rand::RngExt;
use rand_pcg::Pcg64Mcg;

use self::state::Repositories;
use crate::motion::{BeaconOutcome, beacon_message};
use crate::{
    Channel, Kinematics, NeighbourTable, NextHop, NodeId, Outgoing, Protocol, ProtocolStats, Received, Route,
    RoutingSnapshot, SimDuration, SimTime,
};

/// OLSR constants (RFC 3626 section 18) and binc options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OlsrParams {
    /// HELLO_INTERVAL. Default 2 s (T_HELLO of Table I).
    pub hello_interval: SimDuration,
    /// TC_INTERVAL. Default 5 s (T_TC of Table I).
    pub tc_interval: SimDuration,
    /// NEIGHB_HOLD_TIME: Vtime of HELLOs. Default 3 x HELLO_INTERVAL = 6 s.
    pub neighb_hold: SimDuration,
    /// TOP_HOLD_TIME: Vtime of TCs. Default 3 x TC_INTERVAL = 15 s.
    pub top_hold: SimDuration,
    /// DUP_HOLD_TIME. Default 30 s.
    pub dup_hold: SimDuration,
    /// MAXJITTER (section 3.5): periodic messages come up to this much
    /// early, forwarded messages wait up to this much. Default 0.5 s.
    pub max_jitter: SimDuration,
    /// This node's willingness. Default WILL_DEFAULT (3).
    pub willingness: u8,
    /// Send a BEACON (position, velocity) with every HELLO, as control data
    /// for the controller. Default true.
    pub beacon: bool,
    /// Largest OLSR packet, bytes (an IPv4/UDP MTU of 1500 minus 28).
    /// Default 1472.
    pub max_packet_bytes: usize,
    /// Apply the optional redundant-MPR elimination of section 8.3.1.
    /// Default true.
    pub remove_redundant_mprs: bool,
}

impl Default for OlsrParams {
    fn default() -> Self {
        let s = SimDuration::from_secs_f64;
        OlsrParams {
            hello_interval: s(2.0),
            tc_interval: s(5.0),
            neighb_hold: s(6.0),
            top_hold: s(15.0),
            dup_hold: s(30.0),
            max_jitter: s(0.5),
            willingness: willingness::DEFAULT,
            beacon: true,
            max_packet_bytes: 1472,
            remove_redundant_mprs: true,
        }
    }
}

/// Periodic emission with RFC 3626 section 3.5 jitter, a pending-forward
/// buffer, sequence numbers and packet building: the parts of an OLSR-style
/// node that do not depend on its message set.
#[derive(Debug, Clone)]
pub struct Emitter {
    /// The node's own random stream.
    pub rng: Pcg64Mcg,
    /// MAXJITTER.
    pub max_jitter: SimDuration,
    /// Largest packet, bytes.
    pub max_packet_bytes: usize,
    message_seq: u16,
    packet_seq: [u16; 2],
    forward_at: SimTime,
    forward_queue: [Vec<MessageRepr>; 2],
}

impl Emitter {
    /// A new emitter.
    pub fn new(rng: Pcg64Mcg, max_jitter: SimDuration, max_packet_bytes: usize) -> Emitter {
        Emitter {
            rng,
            max_jitter,
            max_packet_bytes,
            message_seq: 0,
            packet_seq: [0; 2],
            forward_at: SimTime::NEVER,
            forward_queue: [Vec::new(), Vec::new()],
        }
    }

    /// A uniformly random start within `interval`.
    pub fn first(&mut self, interval: SimDuration) -> SimTime {
        SimTime(self.rng.random_range(0..interval.0.max(1)))
    }

    /// The next emission time: `interval` minus a jitter in [0, MAXJITTER].
    pub fn next_after(&mut self, now: SimTime, interval: SimDuration) -> SimTime {
        let j = SimDuration(self.rng.random_range(0..=self.max_jitter.0.min(interval.0)));
        now + (interval - j)
    }

    /// A fresh message sequence number (one counter for every message the
    /// node originates).
    pub fn next_seq(&mut self) -> u16 {
        self.message_seq = self.message_seq.wrapping_add(1);
        self.message_seq
    }

    /// Queues a message for forwarding on `channel` after a jitter.
    pub fn forward(&mut self, now: SimTime, channel: Channel, m: MessageRepr) {
        if self.forward_queue.iter().all(Vec::is_empty) {
            self.forward_at = now + SimDuration(self.rng.random_range(0..=self.max_jitter.0));
        }
        self.forward_queue[channel.index()].push(m);
    }

    /// When pending forwards are due.
    pub fn forward_at(&self) -> SimTime {
        self.forward_at
    }

    /// Sends `own[c]` on each channel c, with the pending forwards if they
    /// are due or if something goes out on their channel anyway.
    pub fn flush(&mut self, now: SimTime, mut own: [Vec<MessageRepr>; 2], out: &mut Vec<Outgoing>) {
        let due = now >= self.forward_at;
        for ch in Channel::ALL {
            let c = ch.index();
            if due || !own[c].is_empty() {
                own[c].append(&mut self.forward_queue[c]);
            }
        }
        if self.forward_queue.iter().all(Vec::is_empty) {
            self.forward_at = SimTime::NEVER;
        }
        for ch in Channel::ALL {
            let messages = std::mem::take(&mut own[ch.index()]);
            self.packets(ch, messages, out);
        }
    }

    /// Packs messages into packets of at most `max_packet_bytes`.
    fn packets(&mut self, ch: Channel, messages: Vec<MessageRepr>, out: &mut Vec<Outgoing>) {
        let mut current: Vec<MessageRepr> = Vec::new();
        let mut size = PACKET_HEADER_LEN;
        for m in messages {
            let len = m.buffer_len();
            if !current.is_empty() && size + len > self.max_packet_bytes {
                self.emit_packet(ch, std::mem::take(&mut current), out);
                size = PACKET_HEADER_LEN;
            }
            size += len;
            current.push(m);
        }
        if !current.is_empty() {
            self.emit_packet(ch, current, out);
        }
    }

    fn emit_packet(&mut self, ch: Channel, messages: Vec<MessageRepr>, out: &mut Vec<Outgoing>) {
        let seq = &mut self.packet_seq[ch.index()];
        *seq = seq.wrapping_add(1);
        let bytes = PacketRepr { sequence: *seq, messages }.to_bytes().expect("packets fit 64 KiB");
        out.push(Outgoing { channel: ch, bytes });
    }
}

/// The link blocks of a HELLO: one block per link code, codes and addresses
/// in increasing order.
pub fn link_blocks(entries: &[(NodeId, LinkCode)]) -> Vec<LinkBlock> {
    let mut blocks: BTreeMap<LinkCode, Vec<NodeId>> = BTreeMap::new();
    for &(n, code) in entries {
        blocks.entry(code).or_default().push(n);
    }
    blocks
        .into_iter()
        .map(|(code, mut ns)| {
            ns.sort_unstable();
            LinkBlock { code, addrs: ns.into_iter().map(node_to_addr).collect() }
        })
        .collect()
}

/// The (neighbour, code) entries of a received HELLO, invalid codes and
/// addresses that are no node dropped.
pub fn hello_entries(h: &HelloRepr) -> Vec<(NodeId, LinkCode)> {
    h.blocks
        .iter()
        .filter(|b| b.code.is_valid())
        .flat_map(|b| b.addrs.iter().filter_map(|a| addr_to_node(*a)).map(move |n| (n, b.code)))
        .collect()
}

/// One OLSR node.
#[derive(Debug, Clone)]
pub struct Olsr {
    id: NodeId,
    params: OlsrParams,
    emitter: Emitter,
    repo: Repositories,
    motion: NeighbourTable,
    next_hello: SimTime,
    next_tc: SimTime,
    ansn: u16,
    advertised: BTreeSet<NodeId>,
    empty_tc_until: SimTime,
    routes: BTreeMap<NodeId, Route>,
    routes_dirty: bool,
    /// The routing table is valid until the first tuple it used expires.
    routes_valid_until: SimTime,
    stats: ProtocolStats,
}

impl Olsr {
    /// A new node with its own random stream. Its first HELLO and TC timers
    /// fire at uniformly random times within their first interval.
    pub fn new(id: NodeId, params: OlsrParams, rng: Pcg64Mcg) -> Olsr {
        let mut emitter = Emitter::new(rng, params.max_jitter, params.max_packet_bytes);
        let next_hello = emitter.first(params.hello_interval);
        let next_tc = emitter.first(params.tc_interval);
        Olsr {
            id,
            params,
            emitter,
            repo: Repositories::default(),
            motion: NeighbourTable::new(),
            next_hello,
            next_tc,
            ansn: 0,
            advertised: BTreeSet::new(),
            empty_tc_until: SimTime::ZERO,
            routes: BTreeMap::new(),
            routes_dirty: false,
            routes_valid_until: SimTime::NEVER,
            stats: ProtocolStats::default(),
        }
    }

    /// The information repositories (read-only), for tests and inspection.
    pub fn repositories(&self) -> &Repositories {
        &self.repo
    }

    /// The MPR set as the next HELLO would advertise it.
    pub fn mpr_set(&self, now: SimTime) -> BTreeSet<NodeId> {
        self.repo.nb.compute_mprs(self.id, now, self.params.remove_redundant_mprs)
    }

    // ---- section 6.2: HELLO generation ------------------------------------

    fn hello_message(&mut self, now: SimTime) -> MessageRepr {
        let entries = self.repo.nb.hello_entries(self.id, now, self.params.remove_redundant_mprs);
        let hello = HelloRepr {
            htime: encode_vtime(self.params.hello_interval.as_secs_f64()),
            willingness: self.params.willingness,
            blocks: link_blocks(&entries),
        };
        MessageRepr {
            msg_type: msg_type::HELLO,
            vtime: encode_vtime(self.params.neighb_hold.as_secs_f64()),
            originator: node_to_addr(self.id),
            ttl: 1,
            hop_count: 0,
            sequence: self.emitter.next_seq(),
            body: MessageBody::Hello(hello),
        }
    }

    // ---- section 9.3: TC generation ---------------------------------------

    fn tc_message(&mut self, now: SimTime) -> Option<MessageRepr> {
        let selectors: BTreeSet<NodeId> = self.repo.nb.selectors(now).collect();
        if selectors != self.advertised {
            self.ansn = self.ansn.wrapping_add(1);
            if selectors.is_empty() {
                // Keep announcing the empty set so that others drop ours.
                self.empty_tc_until = now + self.params.top_hold;
            }
            self.advertised = selectors;
        }
        if self.advertised.is_empty() && now >= self.empty_tc_until {
            return None;
        }
        Some(MessageRepr {
            msg_type: msg_type::TC,
            vtime: encode_vtime(self.params.top_hold.as_secs_f64()),
            originator: node_to_addr(self.id),
            ttl: 255,
            hop_count: 0,
            sequence: self.emitter.next_seq(),
            body: MessageBody::Tc(TcRepr {
                ansn: self.ansn,
                advertised: self.advertised.iter().copied().map(node_to_addr).collect(),
            }),
        })
    }

    // ---- HELLO (7.1.1, 8.1.1, 8.2.1, 8.4.1) and TC (9.5) processing -------

    fn process_hello(&mut self, now: SimTime, from: NodeId, vtime: u8, hello: &HelloRepr) {
        let validity = SimDuration::from_secs_f64(decode_vtime(vtime));
        let entries = hello_entries(hello);
        let nb = &mut self.repo.nb;
        let changed =
            nb.process_hello(self.id, now, from, validity, self.params.neighb_hold, hello.willingness, &entries);
        // Refreshed times alone do not change routes; expiry is caught by
        // `routes_valid_until`.
        self.routes_dirty |= changed;
    }

    fn process_tc(&mut self, now: SimTime, sender: NodeId, origin: NodeId, vtime: u8, tc: &TcRepr) {
        // Section 9.5 step 1: only from a symmetric neighbour.
        if !self.repo.nb.is_sym_neighbour(sender, now) {
            return;
        }
        let validity = SimDuration::from_secs_f64(decode_vtime(vtime));
        let advertised = tc.advertised.iter().filter_map(|a| addr_to_node(*a));
        self.routes_dirty |= self.repo.topology.process_tc(now, origin, tc.ansn, advertised, validity);
    }

    // ---- section 3.4.1: default forwarding --------------------------------

    fn consider_forwarding(&mut self, now: SimTime, sender: NodeId, origin: NodeId, m: &MessageRepr) {
        if !self.repo.nb.is_sym_neighbour(sender, now) {
            return;
        }
        let from_selector = self.repo.nb.is_selector(sender, now);
        if self.repo.duplicates.consider(now, origin, m.sequence, from_selector, m.ttl, self.params.dup_hold) {
            let mut copy = m.clone();
            copy.ttl -= 1;
            copy.hop_count = copy.hop_count.saturating_add(1);
            self.emitter.forward(now, Channel::Short, copy);
        }
    }

    /// Recomputes the routing table (section 10) if a message changed the
    /// repositories or a tuple it used has expired since.
    fn refresh(&mut self, now: SimTime) {
        if !self.routes_dirty && now <= self.routes_valid_until {
            return;
        }
        let (routes, valid_until) = routes_from(self.id, now, &self.repo.nb, self.repo.topology.edges(now));
        self.routes = routes;
        self.routes_dirty = false;
        self.routes_valid_until = valid_until;
    }
}

impl Protocol for Olsr {
    fn on_timer(&mut self, now: SimTime, own: &Kinematics, out: &mut Vec<Outgoing>) {
        let mut messages = Vec::new();
        if now >= self.next_hello {
            // Expired tuples are ignored by every query; dropping them once
            // per HELLO interval bounds the memory they hold.
            if self.repo.purge(now) {
                self.routes_dirty = true;
            }
            messages.push(self.hello_message(now));
            if self.params.beacon {
                let seq = self.emitter.next_seq();
                messages.push(beacon_message(self.id, seq, self.params.neighb_hold, own));
            }
            self.motion.expire(now);
            self.next_hello = self.emitter.next_after(now, self.params.hello_interval);
        }
        if now >= self.next_tc {
            messages.extend(self.tc_message(now));
            self.next_tc = self.emitter.next_after(now, self.params.tc_interval);
        }
        self.emitter.flush(now, [messages, Vec::new()], out);
    }

    fn on_receive(&mut self, now: SimTime, rx: Received<'_>, _own: &Kinematics, _out: &mut Vec<Outgoing>) {
        for m in crate::received_messages(self.id, rx.bytes) {
            let Ok((origin, m)) = m else {
                self.stats.rx_malformed += 1;
                return;
            };
            match &m.body {
                // One-hop messages: never forwarded, no duplicate record.
                // A HELLO comes from its originator, or it is not one.
                MessageBody::Hello(h) if origin == rx.source => self.process_hello(now, origin, m.vtime, h),
                MessageBody::Hello(_) => {}
                MessageBody::Beacon(b) => {
                    if self.motion.accept_beacon(now, self.id, &m, b) == BeaconOutcome::Stale {
                        self.stats.rx_stale += 1;
                    }
                }
                body => {
                    if self.repo.duplicates.seen(now, origin, m.sequence) {
                        self.stats.rx_stale += 1;
                    } else if let MessageBody::Tc(tc) = body {
                        self.process_tc(now, rx.source, origin, m.vtime, tc);
                    }
                    self.consider_forwarding(now, rx.source, origin, &m);
                }
            }
        }
    }

    fn poll_at(&self) -> SimTime {
        self.next_hello.min(self.next_tc).min(self.emitter.forward_at())
    }

    fn neighbours(&self) -> &NeighbourTable {
        &self.motion
    }

    fn next_hop(&mut self, now: SimTime, dest: NodeId) -> Option<NextHop> {
        self.refresh(now);
        self.routes.get(&dest).map(|r| NextHop { node: r.next_hop, channel: Channel::Short })
    }

    fn routing_snapshot(&mut self, now: SimTime) -> RoutingSnapshot {
        self.refresh(now);
        RoutingSnapshot {
            mprs: self.mpr_set(now).into_iter().collect(),
            routes: self.routes.values().copied().collect(),
        }
    }

    fn stats(&self) -> ProtocolStats {
        self.stats
    }
}

#[cfg(test)]
mod tests;
