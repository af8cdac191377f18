//! OLSR (RFC 3626) for a node with one OLSR interface, on the short channel
//! or (`OlsrParams::channel`) the long one:
//! link sensing, neighbour detection, the 2-hop set, MPR selection, MPR
//! selectors, TC generation and the topology set, the duplicate set with the
//! default forwarding algorithm, and the routing table. Control data (the
//! node's position and velocity) rides in a BEACON message in the same
//! packet as each HELLO, and is counted as its own message type.
//!
//! State is named after the RFC; see [`state`] for the repositories and
//! their sections. The repositories are components that the clustered
//! protocols reuse.

mod advertised;
mod emitter;
mod mpr;
mod routing;
pub mod state;
mod timing;

pub use advertised::AdvertisedSet;
pub use emitter::{Emitter, ttl};
pub use mpr::select_mprs;
pub use routing::{RouteTable, Search, route_to, routes_from};
pub use state::{DuplicateSet, Neighbourhood, TopologySet};
pub use timing::OlsrTiming;

use std::collections::{BTreeMap, BTreeSet};

use binc_wire::{
    HelloRepr, LinkBlock, LinkCode, Message, MessageBody, MessageRepr, Tc, TcRepr, addr_to_node, decode_vtime,
    encode_vtime, node_to_addr,
};
use rand_pcg::Pcg64Mcg;

use self::state::Repositories;
use crate::motion::{BeaconOutcome, beacon_body};
use crate::received::{Incoming, IncomingBody};
use crate::{
    Channel, Kinematics, NeighbourTable, NextHop, NodeId, Outgoing, Protocol, ProtocolStats, Received, Route,
    RoutingSnapshot, SimDuration, SimTime,
};

/// Flat OLSR's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OlsrParams {
    /// RFC 3626 timing, willingness and MTU (defaults in [`OlsrTiming`]).
    pub timing: OlsrTiming,
    /// Send a BEACON (position, velocity) with every HELLO, as control data
    /// for the controller. Default true.
    pub beacon: bool,
    /// Apply the optional redundant-MPR elimination of section 8.3.1.
    /// Default true.
    pub remove_redundant_mprs: bool,
    /// The radio of the node's one OLSR interface. Default the short one.
    pub channel: Channel,
}

impl Default for OlsrParams {
    fn default() -> Self {
        OlsrParams { timing: OlsrTiming::default(), beacon: true, remove_redundant_mprs: true, channel: Channel::Short }
    }
}

/// The body of an RFC 3626 HELLO (section 6.1) with `entries`, from the
/// node's timing (Htime, willingness).
pub fn plain_hello_body(t: &OlsrTiming, entries: &[(NodeId, LinkCode)]) -> MessageBody {
    MessageBody::Hello(HelloRepr {
        htime: encode_vtime(t.hello_interval.as_secs_f64()),
        willingness: t.willingness,
        blocks: link_blocks(entries),
    })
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
    /// The MPR selectors last advertised in a TC (section 9.3).
    advertised: AdvertisedSet<BTreeSet<NodeId>>,
    routes: RouteTable,
    /// A message changed the repositories since the table (or the search
    /// under way) read them.
    routes_dirty: bool,
    /// The routing table is valid until the first tuple it used expires.
    routes_valid_until: SimTime,
    /// The table is being rebuilt lazily: a search done as far as lookups
    /// needed (section 10's rounds up to the farthest destination asked
    /// for). While it is under way `routes` is stale.
    search: Option<Search>,
    stats: ProtocolStats,
}

/// What the link set says of a packet's sender.
#[derive(Debug, Clone, Copy)]
struct Sender {
    /// A symmetric 1-hop neighbour (section 9.5 step 1, section 3.4.1).
    symmetric: bool,
    /// It has selected this node as MPR (section 3.4.1 step 4).
    selector: bool,
}

impl Olsr {
    /// A new node with its own random stream. Its first HELLO and TC timers
    /// fire at uniformly random times within their first interval.
    pub fn new(id: NodeId, params: OlsrParams, rng: Pcg64Mcg) -> Olsr {
        let t = params.timing;
        let mut emitter = Emitter::new(id, rng, t.max_jitter, t.max_packet_bytes);
        let next_hello = emitter.first(t.hello_interval);
        let next_tc = emitter.first(t.tc_interval);
        Olsr {
            id,
            params,
            emitter,
            repo: Repositories::default(),
            motion: NeighbourTable::new(),
            next_hello,
            next_tc,
            advertised: AdvertisedSet::default(),
            routes: RouteTable::default(),
            routes_dirty: false,
            routes_valid_until: SimTime::NEVER,
            search: None,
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
        let t = self.params.timing;
        let entries = self.repo.nb.hello_entries(self.id, now, self.params.remove_redundant_mprs);
        self.emitter.message(ttl::ONE_HOP, t.neighb_hold, plain_hello_body(&t, &entries))
    }

    // ---- section 9.3: TC generation ---------------------------------------

    fn tc_message(&mut self, now: SimTime) -> Option<MessageRepr> {
        let selectors: BTreeSet<NodeId> = self.repo.nb.selectors(now).collect();
        let hold = self.params.timing.top_hold;
        let empty = selectors.is_empty();
        self.advertised.update(now, selectors, empty, hold);
        if !self.advertised.must_send(now, self.advertised.content().is_empty()) {
            return None;
        }
        let body = TcRepr {
            ansn: self.advertised.ansn(),
            advertised: self.advertised.content().iter().copied().map(node_to_addr).collect(),
        };
        Some(self.emitter.message(ttl::NETWORK, hold, MessageBody::Tc(body)))
    }

    // ---- HELLO (7.1.1, 8.1.1, 8.2.1, 8.4.1) and TC (9.5) processing -------

    fn process_hello(&mut self, now: SimTime, from: NodeId, vtime: u8, hello: &HelloRepr) {
        let validity = SimDuration::from_secs_f64(decode_vtime(vtime));
        let entries = hello_entries(hello);
        let nb = &mut self.repo.nb;
        let htime = SimDuration::from_secs_f64(decode_vtime(hello.htime));
        let timing = self.params.timing.hello_timing(self.params.channel, htime);
        let changed = nb.process_hello(self.id, now, from, validity, timing, hello.willingness, &entries);
        // Refreshed times alone do not change routes; expiry is caught by
        // `routes_valid_until`.
        self.routes_dirty |= changed;
    }

    fn process_tc(&mut self, now: SimTime, sender: Sender, origin: NodeId, m: &Message<&[u8]>, tc: &Tc<&[u8]>) {
        // Section 9.5 step 1: only from a symmetric neighbour; otherwise
        // discarded unprocessed.
        if !sender.symmetric {
            return;
        }
        self.repo.duplicates.record_processed(now, origin, m.sequence(), self.params.timing.dup_hold);
        let validity = SimDuration::from_secs_f64(decode_vtime(m.vtime()));
        let advertised = tc.advertised().filter_map(addr_to_node);
        self.routes_dirty |= self.repo.topology.process_tc(now, origin, tc.ansn(), advertised, validity);
    }

    // ---- section 3.4.1: default forwarding --------------------------------

    fn consider_forwarding(&mut self, now: SimTime, sender: Sender, origin: NodeId, m: &Message<&[u8]>) {
        if !sender.symmetric {
            return;
        }
        let from_selector = sender.selector;
        let hold = self.params.timing.dup_hold;
        let (seq, ttl) = (m.sequence(), m.ttl());
        let channel = self.params.channel;
        if self.repo.duplicates.consider(now, origin, seq, channel, from_selector, ttl, hold) {
            self.emitter.forward_raw(now, channel, m.as_bytes());
        }
    }

    /// Brings the duplicate and topology tuples of a packet's TCs into the
    /// cache in one pass, so that their misses overlap (a node's sets are
    /// far larger than the cache in a connected network). Reads only.
    fn warm(&self, bytes: &[u8]) {
        let Ok(p) = binc_wire::Packet::new_checked(bytes) else { return };
        let mut sink = 0u64;
        for m in p.messages().map_while(Result::ok) {
            if m.message_type() == binc_wire::msg_type::TC
                && let Some(origin) = addr_to_node(m.originator())
            {
                sink ^= self.repo.duplicates.warm(origin, m.sequence()) ^ self.repo.topology.warm(origin) as u64;
            }
        }
        std::hint::black_box(sink);
    }

    /// Recomputes the routing table (section 10) if a message changed the
    /// repositories or a tuple it used has expired since.
    fn refresh(&mut self, now: SimTime) {
        if !self.routes_fresh(now) {
            self.search_for(now, None);
        }
    }

    fn routes_fresh(&self, now: SimTime) -> bool {
        self.search.is_none() && !self.routes_dirty && now <= self.routes_valid_until
    }

    /// The route to `dest` (or, with `None`, the whole table) from the
    /// search under way, which goes on only as far as it must. A search
    /// whose inputs changed or expired starts again. Once every round is
    /// done, it is the routing table.
    fn search_for(&mut self, now: SimTime, dest: Option<NodeId>) -> Option<Route> {
        let usable = self.search.as_ref().is_some_and(|s| !self.routes_dirty && now <= s.valid_until());
        if !usable {
            self.search = None;
            self.routes_dirty = false;
        }
        let s = self.search.get_or_insert_with(Search::default);
        let found = match dest.and_then(|d| s.find(d)) {
            Some(r) => Some(r),
            None => s.run(self.id, now, &self.repo.nb, &self.repo.topology, false, dest),
        };
        if s.is_done()
            && let Some(s) = self.search.take()
        {
            self.routes_valid_until = s.valid_until();
            self.routes = s.into_table();
        }
        found
    }
}

impl Protocol for Olsr {
    fn on_timer(&mut self, now: SimTime, own: &Kinematics, out: &mut Vec<Outgoing>) {
        let mut messages = Vec::new();
        if now >= self.next_hello {
            // Expired tuples are ignored by every query; dropping them once
            // per HELLO interval bounds the memory they hold.
            if self.repo.purge(now, &self.params.timing) {
                self.routes_dirty = true;
            }
            messages.push(self.hello_message(now));
            if self.params.beacon {
                messages.push(self.emitter.message(ttl::ONE_HOP, self.params.timing.neighb_hold, beacon_body(own)));
            }
            self.motion.expire(now);
            self.next_hello = self.emitter.next_after(now, self.params.timing.hello_interval);
        }
        if now >= self.next_tc {
            messages.extend(self.tc_message(now));
            self.next_tc = self.emitter.next_after(now, self.params.timing.tc_interval);
        }
        let mut own = [Vec::new(), Vec::new()];
        own[self.params.channel.index()] = messages;
        self.emitter.flush(now, own, out);
    }

    fn on_receive(&mut self, now: SimTime, rx: Received<'_>, _own: &Kinematics, _out: &mut Vec<Outgoing>) {
        if rx.channel != self.params.channel {
            return; // not the radio of its OLSR interface
        }
        // What the link set says of the sender, looked up once a packet
        // (again after a HELLO, which may change it).
        let mut sender: Option<Sender> = None;
        self.warm(rx.bytes);
        for m in crate::incoming_messages(self.id, rx.bytes) {
            let Ok(Incoming { origin, message, body }) = m else {
                self.stats.rx_malformed += 1;
                return;
            };
            let tc = match body {
                IncomingBody::Tc(tc) => Some(tc),
                IncomingBody::Decoded(m) => match &m.body {
                    // One-hop messages: never forwarded, no duplicate
                    // record. A HELLO comes from its originator, or it is
                    // not one.
                    MessageBody::Hello(h) if origin == rx.source => {
                        self.process_hello(now, origin, m.vtime, h);
                        sender = None;
                        continue;
                    }
                    MessageBody::Hello(_) => continue,
                    MessageBody::Beacon(b) => {
                        if self.motion.accept_beacon(now, self.id, &m, b) == BeaconOutcome::Stale {
                            self.stats.rx_stale += 1;
                        }
                        continue;
                    }
                    _ => None,
                },
            };
            // Flooded messages: processed once (TCs), forwarded as received.
            let nb = &self.repo.nb;
            let from = *sender.get_or_insert_with(|| Sender {
                symmetric: nb.is_sym_neighbour(rx.source, now),
                selector: nb.is_selector(rx.source, now),
            });
            if self.repo.duplicates.processed(now, origin, message.sequence()) {
                self.stats.rx_stale += 1;
            } else if let Some(tc) = tc {
                self.process_tc(now, from, origin, &message, &tc);
            }
            self.consider_forwarding(now, from, origin, &message);
        }
    }

    fn poll_at(&self) -> SimTime {
        self.next_hello.min(self.next_tc).min(self.emitter.forward_at())
    }

    fn neighbours(&self) -> &NeighbourTable {
        &self.motion
    }

    fn long_channel_enabled(&self) -> bool {
        self.params.channel == Channel::Long
    }

    fn next_hop(&mut self, now: SimTime, dest: NodeId) -> Option<NextHop> {
        // A node asked for a few destinations between changes (the
        // reachability metric, a passing flow) searches only as far as the
        // farthest of them.
        let route =
            if self.routes_fresh(now) { self.routes.get(dest).copied() } else { self.search_for(now, Some(dest)) };
        route.map(|r| NextHop { node: r.next_hop, channel: self.params.channel })
    }

    fn routing_snapshot(&mut self, now: SimTime) -> RoutingSnapshot {
        self.refresh(now);
        RoutingSnapshot { mprs: self.mpr_set(now).into_iter().collect(), routes: self.routes.iter().copied().collect() }
    }

    fn stats(&self) -> ProtocolStats {
        self.stats
    }
}

#[cfg(test)]
mod tests;
