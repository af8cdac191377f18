//! OLSR (RFC 3626) for a node with one OLSR interface on the short channel:
//! link sensing, neighbour detection, the 2-hop set, MPR selection, MPR
//! selectors, TC generation and the topology set, the duplicate set with the
//! default forwarding algorithm, and the routing table. Control data (the
//! node's position and velocity) rides in a BEACON message in the same
//! packet as each HELLO, and is counted as its own message type.
//!
//! State is named after the RFC; see [`state`] for the repositories and
//! their sections.

mod mpr;
mod routing;
pub mod state;

pub use mpr::select_mprs;
pub use routing::compute_routes;

use std::collections::{BTreeMap, BTreeSet};

use binc_wire::{
    HelloRepr, LinkBlock, LinkCode, LinkType, MessageBody, MessageRepr, NeighborType, PACKET_HEADER_LEN, Packet,
    PacketRepr, TcRepr, addr_to_node, decode_vtime, encode_vtime, msg_type, node_to_addr, willingness,
};
use rand::RngExt;
use rand_pcg::Pcg64Mcg;

use self::state::{DuplicateTuple, LinkTuple, Repositories, TopologyTuple};
use crate::motion::{BeaconOutcome, beacon_message};
use crate::{
    Channel, Kinematics, NeighbourTable, NextHop, NodeId, Outgoing, Protocol, ProtocolStats, Received, Route,
    RoutingSnapshot, SimDuration, SimTime, seq_newer,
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

/// One OLSR node.
#[derive(Debug, Clone)]
pub struct Olsr {
    id: NodeId,
    params: OlsrParams,
    rng: Pcg64Mcg,
    repo: Repositories,
    motion: NeighbourTable,
    next_hello: SimTime,
    next_tc: SimTime,
    forward_at: SimTime,
    forward_queue: Vec<MessageRepr>,
    ansn: u16,
    advertised: BTreeSet<NodeId>,
    empty_tc_until: SimTime,
    message_seq: u16,
    packet_seq: u16,
    routes: BTreeMap<NodeId, Route>,
    routes_dirty: bool,
    /// The routing table is valid until the first tuple it used expires.
    routes_valid_until: SimTime,
    stats: ProtocolStats,
}

fn before(t: SimTime) -> SimTime {
    SimTime(t.0.saturating_sub(1))
}

impl Olsr {
    /// A new node with its own random stream. Its first HELLO and TC timers
    /// fire at uniformly random times within their first interval.
    pub fn new(id: NodeId, params: OlsrParams, mut rng: Pcg64Mcg) -> Olsr {
        let next_hello = SimTime(rng.random_range(0..params.hello_interval.0.max(1)));
        let next_tc = SimTime(rng.random_range(0..params.tc_interval.0.max(1)));
        Olsr {
            id,
            params,
            rng,
            repo: Repositories::default(),
            motion: NeighbourTable::new(),
            next_hello,
            next_tc,
            forward_at: SimTime::NEVER,
            forward_queue: Vec::new(),
            ansn: 0,
            advertised: BTreeSet::new(),
            empty_tc_until: SimTime::ZERO,
            message_seq: 0,
            packet_seq: 0,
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

    /// The MPR set as the next HELLO would advertise it (section 8.3.1 over
    /// the current symmetric neighbourhood).
    pub fn mpr_set(&self, now: SimTime) -> BTreeSet<NodeId> {
        let n: BTreeMap<NodeId, u8> = self.repo.sym_neighbours(now).collect();
        let two_hop: BTreeSet<(NodeId, NodeId)> = self.repo.two_hop_pairs(now).collect();
        select_mprs(self.id, &n, &two_hop, self.params.remove_redundant_mprs)
    }

    fn jitter(&mut self) -> SimDuration {
        SimDuration(self.rng.random_range(0..=self.params.max_jitter.0))
    }

    fn next_seq(&mut self) -> u16 {
        self.message_seq = self.message_seq.wrapping_add(1);
        self.message_seq
    }

    // ---- section 6.2: HELLO generation ------------------------------------

    fn hello_message(&mut self, now: SimTime) -> MessageRepr {
        self.repo.mprs = self.mpr_set(now);
        let mut blocks: BTreeMap<LinkCode, Vec<NodeId>> = BTreeMap::new();
        for (&n, l) in &self.repo.links {
            if l.time < now {
                continue;
            }
            let link = if l.sym_time >= now {
                LinkType::Sym
            } else if l.asym_time >= now {
                LinkType::Asym
            } else {
                LinkType::Lost
            };
            let neighbour = if self.repo.mprs.contains(&n) {
                NeighborType::MprNeigh
            } else if self.repo.is_sym_neighbour(n, now) {
                NeighborType::SymNeigh
            } else {
                NeighborType::NotNeigh
            };
            blocks.entry(LinkCode::new(link, neighbour)).or_default().push(n);
        }
        let hello = HelloRepr {
            htime: encode_vtime(self.params.hello_interval.as_secs_f64()),
            willingness: self.params.willingness,
            blocks: blocks
                .into_iter()
                .map(|(code, ns)| LinkBlock { code, addrs: ns.into_iter().map(node_to_addr).collect() })
                .collect(),
        };
        MessageRepr {
            msg_type: msg_type::HELLO,
            vtime: encode_vtime(self.params.neighb_hold.as_secs_f64()),
            originator: node_to_addr(self.id),
            ttl: 1,
            hop_count: 0,
            sequence: self.next_seq(),
            body: MessageBody::Hello(hello),
        }
    }

    // ---- section 9.3: TC generation ---------------------------------------

    fn tc_message(&mut self, now: SimTime) -> Option<MessageRepr> {
        let selectors: BTreeSet<NodeId> = self.repo.selectors(now).collect();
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
            sequence: self.next_seq(),
            body: MessageBody::Tc(TcRepr {
                ansn: self.ansn,
                advertised: self.advertised.iter().copied().map(node_to_addr).collect(),
            }),
        })
    }

    // ---- sections 7.1.1, 8.1.1, 8.2.1, 8.4.1: HELLO processing -----------

    fn process_hello(&mut self, now: SimTime, from: NodeId, vtime: u8, hello: &HelloRepr) {
        let validity = SimDuration::from_secs_f64(decode_vtime(vtime));
        let me = node_to_addr(self.id);
        let was_sym = self.repo.is_sym_neighbour(from, now);
        let mut changed = false;
        let hold = self.params.neighb_hold;
        // 7.1.1 link sensing.
        let l = self.repo.links.entry(from).or_insert(LinkTuple {
            sym_time: before(now),
            asym_time: now + validity,
            time: now + validity,
        });
        l.asym_time = now + validity;
        for b in hello.blocks.iter().filter(|b| b.code.is_valid()) {
            if b.addrs.contains(&me) {
                match b.code.link_type() {
                    LinkType::Lost => l.sym_time = before(now),
                    LinkType::Sym | LinkType::Asym => {
                        l.sym_time = now + validity;
                        l.time = l.sym_time + hold;
                    }
                    LinkType::Unspec => {}
                }
            }
        }
        l.time = l.time.max(l.asym_time);
        // 8.1.1 neighbour set.
        changed |= self.repo.neighbours.insert(from, hello.willingness) != Some(hello.willingness);
        changed |= was_sym != self.repo.is_sym_neighbour(from, now);
        // 8.2.1 2-hop set, only from a symmetric neighbour.
        if self.repo.is_sym_neighbour(from, now) {
            for b in hello.blocks.iter().filter(|b| b.code.is_valid()) {
                for z in b.addrs.iter().filter_map(|a| addr_to_node(*a)) {
                    match b.code.neighbor_type() {
                        NeighborType::SymNeigh | NeighborType::MprNeigh if z != self.id => {
                            let old = self.repo.two_hop.insert((from, z), now + validity);
                            changed |= old.is_none_or(|t| t < now);
                        }
                        NeighborType::NotNeigh => {
                            changed |= self.repo.two_hop.remove(&(from, z)).is_some();
                        }
                        _ => {}
                    }
                }
            }
        }
        // 8.4.1 MPR selector set.
        let selected = hello
            .blocks
            .iter()
            .any(|b| b.code.is_valid() && b.code.neighbor_type() == NeighborType::MprNeigh && b.addrs.contains(&me));
        if selected {
            self.repo.mpr_selectors.insert(from, now + validity);
        }
        // Refreshed times alone do not change routes; expiry is caught by
        // `routes_valid_until`.
        self.routes_dirty |= changed;
    }

    // ---- section 9.5: TC processing ---------------------------------------

    fn process_tc(&mut self, now: SimTime, sender: NodeId, origin: NodeId, vtime: u8, tc: &TcRepr) {
        if !self.repo.is_sym_neighbour(sender, now) {
            return;
        }
        let last = (origin, NodeId::MIN)..=(origin, NodeId::MAX);
        if self.repo.topology.range(last.clone()).any(|(_, t)| t.time >= now && seq_newer(t.seq, tc.ansn)) {
            return; // out of order
        }
        let stale: Vec<_> =
            self.repo.topology.range(last).filter(|(_, t)| seq_newer(tc.ansn, t.seq)).map(|(k, _)| *k).collect();
        let mut changed = !stale.is_empty();
        for k in stale {
            self.repo.topology.remove(&k);
        }
        let time = now + SimDuration::from_secs_f64(decode_vtime(vtime));
        for dest in tc.advertised.iter().filter_map(|a| addr_to_node(*a)) {
            let old = self.repo.topology.insert((origin, dest), TopologyTuple { seq: tc.ansn, time });
            changed |= old.is_none_or(|t| t.time < now);
        }
        self.routes_dirty |= changed;
    }

    // ---- section 3.4.1: default forwarding --------------------------------

    fn consider_forwarding(&mut self, now: SimTime, sender: NodeId, origin: NodeId, m: &MessageRepr) {
        if !self.repo.is_sym_neighbour(sender, now) {
            return;
        }
        let key = (origin, m.sequence);
        let time = now + self.params.dup_hold;
        if let Some(d) = self.repo.duplicates.get_mut(&key).filter(|d| d.time >= now) {
            // Already received on this (the only) interface.
            d.time = time;
            return;
        }
        let retransmit = self.repo.is_selector(sender, now) && m.ttl > 1;
        self.repo.duplicates.insert(key, DuplicateTuple { retransmitted: retransmit, time });
        if retransmit {
            let mut copy = m.clone();
            copy.ttl -= 1;
            copy.hop_count = copy.hop_count.saturating_add(1);
            if self.forward_queue.is_empty() {
                self.forward_at = now + self.jitter();
            }
            self.forward_queue.push(copy);
        }
    }

    fn already_processed(&self, now: SimTime, origin: NodeId, seq: u16) -> bool {
        self.repo.duplicates.get(&(origin, seq)).is_some_and(|d| d.time >= now)
    }

    /// Recomputes the routing table (section 10) if a message changed the
    /// repositories or a tuple it used has expired since.
    fn refresh(&mut self, now: SimTime) {
        if !self.routes_dirty && now <= self.routes_valid_until {
            return;
        }
        let r = &self.repo;
        let mut valid_until = SimTime::NEVER;
        let sym: BTreeSet<NodeId> = r
            .links
            .iter()
            .filter(|(_, l)| l.sym_time >= now)
            .map(|(n, l)| {
                valid_until = valid_until.min(l.sym_time);
                *n
            })
            .collect();
        let two_hop: BTreeSet<(NodeId, NodeId)> = r
            .two_hop
            .iter()
            .filter(|((via, _), t)| {
                **t >= now && sym.contains(via) && r.neighbours.get(via) != Some(&willingness::NEVER)
            })
            .map(|(k, t)| {
                valid_until = valid_until.min(*t);
                *k
            })
            .collect();
        let topology: BTreeSet<(NodeId, NodeId)> = r
            .topology
            .iter()
            .filter(|(_, t)| t.time >= now)
            .map(|(k, t)| {
                valid_until = valid_until.min(t.time);
                *k
            })
            .collect();
        self.routes = compute_routes(self.id, &sym, &two_hop, &topology);
        self.routes_dirty = false;
        self.routes_valid_until = valid_until;
    }

    /// Packs messages into packets of at most `max_packet_bytes`.
    fn packets(&mut self, messages: Vec<MessageRepr>, out: &mut Vec<Outgoing>) {
        let mut current: Vec<MessageRepr> = Vec::new();
        let mut size = PACKET_HEADER_LEN;
        for m in messages {
            let len = m.buffer_len();
            if !current.is_empty() && size + len > self.params.max_packet_bytes {
                self.emit_packet(std::mem::take(&mut current), out);
                size = PACKET_HEADER_LEN;
            }
            size += len;
            current.push(m);
        }
        if !current.is_empty() {
            self.emit_packet(current, out);
        }
    }

    fn emit_packet(&mut self, messages: Vec<MessageRepr>, out: &mut Vec<Outgoing>) {
        self.packet_seq = self.packet_seq.wrapping_add(1);
        let bytes = PacketRepr { sequence: self.packet_seq, messages }.to_bytes().expect("packets fit 64 KiB");
        out.push(Outgoing { channel: Channel::Short, bytes });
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
                let seq = self.next_seq();
                messages.push(beacon_message(self.id, seq, self.params.neighb_hold, own));
            }
            self.motion.expire(now);
            self.next_hello = now + (self.params.hello_interval - self.jitter());
        }
        if now >= self.next_tc {
            messages.extend(self.tc_message(now));
            self.next_tc = now + (self.params.tc_interval - self.jitter());
        }
        // Pending forwards leave with whatever goes out now, or at their
        // own jittered time.
        if now >= self.forward_at || (!messages.is_empty() && !self.forward_queue.is_empty()) {
            messages.append(&mut self.forward_queue);
            self.forward_at = SimTime::NEVER;
        }
        if !messages.is_empty() {
            self.packets(messages, out);
        }
    }

    fn on_receive(&mut self, now: SimTime, rx: Received<'_>, _own: &Kinematics, _out: &mut Vec<Outgoing>) {
        let Ok(packet) = Packet::new_checked(rx.bytes) else {
            self.stats.rx_malformed += 1;
            return;
        };
        for m in packet.messages() {
            let Ok(m) = m.and_then(|m| MessageRepr::parse(&m)) else {
                self.stats.rx_malformed += 1;
                return;
            };
            let Some(origin) = addr_to_node(m.originator) else { continue };
            if m.ttl == 0 || origin == self.id {
                continue;
            }
            match &m.body {
                // One-hop messages: never forwarded, no duplicate record.
                MessageBody::Hello(h) => self.process_hello(now, origin, m.vtime, h),
                MessageBody::Beacon(b) => {
                    if self.motion.accept_beacon(now, self.id, &m, b) == BeaconOutcome::Stale {
                        self.stats.rx_stale += 1;
                    }
                }
                body => {
                    if self.already_processed(now, origin, m.sequence) {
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
        self.next_hello.min(self.next_tc).min(self.forward_at)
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

    fn route_count(&mut self, now: SimTime) -> usize {
        self.refresh(now);
        self.routes.len()
    }

    fn stats(&self) -> ProtocolStats {
        self.stats
    }
}

#[cfg(test)]
mod tests;
