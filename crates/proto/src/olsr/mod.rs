//! OLSR (RFC 3626) for a node with one OLSR interface, on the short channel
//! or the long one, or with an interface on each (`OlsrParams::interfaces`,
//! [`interfaces`]: MID messages and the interface association set):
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
mod generation;
pub mod interfaces;
mod mpr;
mod routing;
pub mod state;
mod timing;

pub use advertised::AdvertisedSet;
pub use emitter::{Emitter, ttl};
pub use generation::{link_blocks, link_blocks_of, plain_hello_body};
pub use mpr::select_mprs;
pub use routing::{RouteTable, Search, route_to, routes_from};
pub use state::{DuplicateSet, Neighbourhood, TopologySet};

use self::interfaces::SecondInterface;
pub use timing::OlsrTiming;

use std::collections::BTreeSet;
use std::net::Ipv4Addr;

use binc_wire::{HelloRepr, LinkCode, Message, MessageBody, MessageRepr, MidRepr, Tc, addr_to_node, decode_vtime};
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
    /// The radios the node runs OLSR on. Default the short one.
    pub interfaces: Interfaces,
}

impl Default for OlsrParams {
    fn default() -> Self {
        OlsrParams {
            timing: OlsrTiming::default(),
            beacon: true,
            remove_redundant_mprs: true,
            interfaces: Interfaces::Short,
        }
    }
}

/// The OLSR interfaces of a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interfaces {
    /// One, on the short radio.
    Short,
    /// One, on the long radio.
    Long,
    /// One on each: the short one with the main address, the long one with
    /// the second-interface address, declared in MID messages.
    Both,
}

impl Interfaces {
    /// The radio of the first (or only) interface, whose neighbourhood is
    /// the repositories' `nb`.
    pub fn first(self) -> Channel {
        match self {
            Interfaces::Long => Channel::Long,
            Interfaces::Short | Interfaces::Both => Channel::Short,
        }
    }
}

/// The (neighbour, code) entries of a received HELLO, invalid codes and
/// addresses that are no node dropped.
pub fn hello_entries(h: &HelloRepr) -> Vec<(NodeId, LinkCode)> {
    hello_entries_with(h, addr_to_node)
}

/// The entries of a received HELLO, each listed address mapped to a node by
/// `node` (`None`: dropped), invalid codes dropped.
pub fn hello_entries_with(h: &HelloRepr, node: impl Fn(Ipv4Addr) -> Option<NodeId>) -> Vec<(NodeId, LinkCode)> {
    h.blocks
        .iter()
        .filter(|b| b.code.is_valid())
        .flat_map(|b| b.addrs.iter().filter_map(|a| node(*a)).map(move |n| (n, b.code)))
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
    /// The second interface (`Interfaces::Both`).
    second: Option<Box<SecondInterface>>,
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
        let second = (params.interfaces == Interfaces::Both)
            .then(|| Box::new(SecondInterface { next_mid: emitter.first(t.tc_interval), ..Default::default() }));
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
            second,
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

    /// The second interface's state (`Interfaces::Both`), for tests and
    /// inspection.
    pub fn second_interface(&self) -> Option<&SecondInterface> {
        self.second.as_deref()
    }

    /// The MPR set as the next HELLO would advertise it.
    pub fn mpr_set(&self, now: SimTime) -> BTreeSet<NodeId> {
        let rr = self.params.remove_redundant_mprs;
        match &self.second {
            None => self.repo.nb.compute_mprs(self.id, now, rr),
            Some(s) => interfaces::joint_mprs(self.id, now, [&self.repo.nb, &s.nb], rr),
        }
    }

    /// The neighbourhood of the interface on `channel`.
    fn nb(&self, channel: Channel) -> &Neighbourhood {
        match &self.second {
            Some(s) if channel == Channel::Long => &s.nb,
            _ => &self.repo.nb,
        }
    }

    /// The radios the node's interfaces are on.
    fn channels(&self) -> &'static [Channel] {
        match self.params.interfaces {
            Interfaces::Short => &[Channel::Short],
            Interfaces::Long => &[Channel::Long],
            Interfaces::Both => &Channel::ALL,
        }
    }

    // ---- HELLO (7.1.1, 8.1.1, 8.2.1, 8.4.1) and TC (9.5) processing -------

    fn process_hello(&mut self, now: SimTime, channel: Channel, from: NodeId, vtime: u8, hello: &HelloRepr) {
        let validity = SimDuration::from_secs_f64(decode_vtime(vtime));
        let me = self.id;
        let (entries, nb) = match &mut self.second {
            None => (hello_entries(hello), &mut self.repo.nb),
            Some(s) => {
                let entries = hello_entries_with(hello, |a| interfaces::listed_node(me, now, &s.associations, a));
                (entries, if channel == Channel::Long { &mut s.nb } else { &mut self.repo.nb })
            }
        };
        let htime = SimDuration::from_secs_f64(decode_vtime(hello.htime));
        let timing = self.params.timing.hello_timing(channel, htime);
        let changed = nb.process_hello(me, now, from, validity, timing, hello.willingness, &entries);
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

    /// Section 5.4: a MID from a symmetric neighbour updates the interface
    /// association set (only a node with two interfaces keeps one).
    fn process_mid(&mut self, now: SimTime, sender: Sender, origin: NodeId, m: &Message<&[u8]>, mid: &MidRepr) {
        let Some(s) = self.second.as_mut().filter(|_| sender.symmetric) else { return };
        self.repo.duplicates.record_processed(now, origin, m.sequence(), self.params.timing.dup_hold);
        let validity = SimDuration::from_secs_f64(decode_vtime(m.vtime()));
        s.associations.process_mid(now, origin, &mid.interfaces, validity);
    }

    // ---- section 3.4.1: default forwarding --------------------------------

    /// A message received on `channel` is retransmitted on every
    /// interface.
    fn consider_forwarding(
        &mut self,
        now: SimTime,
        channel: Channel,
        sender: Sender,
        origin: NodeId,
        m: &Message<&[u8]>,
    ) {
        if !sender.symmetric {
            return;
        }
        let from_selector = sender.selector;
        let hold = self.params.timing.dup_hold;
        let (seq, ttl) = (m.sequence(), m.ttl());
        if self.repo.duplicates.consider(now, origin, seq, channel, from_selector, ttl, hold) {
            for &c in self.channels() {
                self.emitter.forward_raw(now, c, m.as_bytes());
            }
        }
    }

    /// The radio to reach neighbour `n` on: the only one with a single
    /// interface; with two, the one on which `n` is a symmetric neighbour,
    /// and where it is on both, the link of higher L_link_quality (link
    /// hysteresis' estimate of the share of HELLOs that arrive), the short
    /// radio on a tie or without hysteresis.
    fn radio_to(&self, now: SimTime, n: NodeId) -> Channel {
        let Some(second) = &self.second else { return self.params.interfaces.first() };
        fn sym(nb: &Neighbourhood, n: NodeId, now: SimTime) -> Option<&state::LinkTuple> {
            nb.links.get(&n).filter(|l| l.is_sym(now))
        }
        let (short, long) = match (sym(&self.repo.nb, n, now), sym(&second.nb, n, now)) {
            (Some(s), Some(l)) => (s, l),
            (None, Some(_)) => return Channel::Long,
            _ => return Channel::Short,
        };
        let quality = |l: &state::LinkTuple, c: Channel| {
            let h = self.params.timing.hysteresis[c.index()];
            l.quality.as_ref().zip(h.as_ref()).map_or(1.0, |(q, h)| q.quality_at(now, h))
        };
        if quality(long, Channel::Long) > quality(short, Channel::Short) { Channel::Long } else { Channel::Short }
    }

    /// What the link set of the interface on `channel` says of `source`,
    /// and whether it selects this node as MPR (on either interface).
    fn sender(&self, now: SimTime, channel: Channel, source: NodeId) -> Sender {
        let nb = self.nb(channel);
        let selector =
            nb.is_selector(source, now) || self.second.as_ref().is_some_and(|s| s.nb.is_selector(source, now));
        Sender { symmetric: nb.is_sym_neighbour(source, now), selector }
    }

    /// Brings the duplicate and topology tuples of a packet's TCs into the
    /// cache in one pass, so that their misses overlap (a node's sets are
    /// far larger than the cache in a connected network). Reads only.
    fn warm(&self, bytes: &[u8]) {
        let Ok(p) = binc_wire::Packet::new_checked(bytes) else { return };
        let mut sink = 0u64;
        for m in p.messages().map_while(Result::ok) {
            let Some(origin) = addr_to_node(m.originator()) else { continue };
            match m.message_type() {
                binc_wire::msg_type::TC => {
                    sink ^= self.repo.duplicates.warm(origin, m.sequence()) ^ self.repo.topology.warm(origin) as u64;
                }
                // Flooded as often as TCs with two interfaces.
                binc_wire::msg_type::MID => sink ^= self.repo.duplicates.warm(origin, m.sequence()),
                _ => {}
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
            None => match &self.second {
                None => s.run(self.id, now, &[&self.repo.nb], &self.repo.topology, false, dest),
                Some(second) => s.run(self.id, now, &[&self.repo.nb, &second.nb], &self.repo.topology, false, dest),
            },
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
        let t = self.params.timing;
        // Messages for each radio; flooded ones go on every interface.
        let mut msgs: [Vec<MessageRepr>; 2] = [Vec::new(), Vec::new()];
        let channels = self.channels();
        if now >= self.next_hello {
            // Expired tuples are ignored by every query; dropping them once
            // per HELLO interval bounds the memory they hold.
            if self.repo.purge(now, &t) {
                self.routes_dirty = true;
            }
            match self.second.take() {
                None => msgs[self.params.interfaces.first().index()].push(self.hello_message(now)),
                Some(mut s) => {
                    if s.nb.purge(now, t.neighb_hold) {
                        self.routes_dirty = true;
                    }
                    s.associations.purge(now, t.top_hold);
                    let [short, long] = self.hello_messages(now, &s);
                    msgs[0].push(short);
                    msgs[1].push(long);
                    self.second = Some(s);
                }
            }
            if self.params.beacon {
                let beacon = self.emitter.message(ttl::ONE_HOP, t.neighb_hold, beacon_body(own));
                channels.iter().for_each(|c| msgs[c.index()].push(beacon.clone()));
            }
            self.motion.expire(now);
            self.next_hello = self.emitter.next_after(now, t.hello_interval);
        }
        if now >= self.next_tc {
            if let Some(tc) = self.tc_message(now) {
                channels.iter().for_each(|c| msgs[c.index()].push(tc.clone()));
            }
            self.next_tc = self.emitter.next_after(now, t.tc_interval);
        }
        if self.second.as_ref().is_some_and(|s| now >= s.next_mid) {
            let mid = self.mid_message();
            channels.iter().for_each(|c| msgs[c.index()].push(mid.clone()));
            let next = self.emitter.next_after(now, t.tc_interval);
            self.second.as_mut().expect("checked").next_mid = next;
        }
        self.emitter.flush(now, msgs, out);
    }

    fn on_receive(&mut self, now: SimTime, rx: Received<'_>, _own: &Kinematics, _out: &mut Vec<Outgoing>) {
        if !self.channels().contains(&rx.channel) {
            return; // not the radio of an OLSR interface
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
            let mut mid = None;
            let tc = match body {
                IncomingBody::Tc(tc) => Some(tc),
                IncomingBody::Decoded(m) => match m.body {
                    // One-hop messages: never forwarded, no duplicate
                    // record. A HELLO comes from its originator, or it is
                    // not one.
                    MessageBody::Hello(h) if origin == rx.source => {
                        self.process_hello(now, rx.channel, origin, m.vtime, &h);
                        sender = None;
                        continue;
                    }
                    MessageBody::Hello(_) => continue,
                    MessageBody::Beacon(ref b) => {
                        if self.motion.accept_beacon(now, self.id, &m, b) == BeaconOutcome::Stale {
                            self.stats.rx_stale += 1;
                        }
                        continue;
                    }
                    MessageBody::Mid(x) => {
                        mid = Some(x);
                        None
                    }
                    _ => None,
                },
            };
            // Flooded messages: processed once (TCs, MIDs), forwarded as
            // received.
            let from = match sender {
                Some(s) => s,
                None => {
                    let s = self.sender(now, rx.channel, rx.source);
                    *sender.insert(s)
                }
            };
            if self.repo.duplicates.processed(now, origin, message.sequence()) {
                self.stats.rx_stale += 1;
            } else if let Some(tc) = tc {
                self.process_tc(now, from, origin, &message, &tc);
            } else if let Some(mid) = &mid {
                self.process_mid(now, from, origin, &message, mid);
            }
            self.consider_forwarding(now, rx.channel, from, origin, &message);
        }
    }

    fn poll_at(&self) -> SimTime {
        let mid = self.second.as_ref().map_or(SimTime::NEVER, |s| s.next_mid);
        self.next_hello.min(self.next_tc).min(self.emitter.forward_at()).min(mid)
    }

    fn neighbours(&self) -> &NeighbourTable {
        &self.motion
    }

    fn long_channel_enabled(&self) -> bool {
        self.params.interfaces != Interfaces::Short
    }

    fn next_hop(&mut self, now: SimTime, dest: NodeId) -> Option<NextHop> {
        // A node asked for a few destinations between changes (the
        // reachability metric, a passing flow) searches only as far as the
        // farthest of them.
        let route =
            if self.routes_fresh(now) { self.routes.get(dest).copied() } else { self.search_for(now, Some(dest)) };
        route.map(|r| NextHop { node: r.next_hop, channel: self.radio_to(now, r.next_hop) })
    }

    fn routing_snapshot(&mut self, now: SimTime) -> RoutingSnapshot {
        self.refresh(now);
        RoutingSnapshot { mprs: self.mpr_set(now).into_iter().collect(), routes: self.routes.iter().copied().collect() }
    }

    fn symmetric_neighbours(&self, now: SimTime, channel: Channel, out: &mut Vec<NodeId>) {
        if self.channels().contains(&channel) {
            out.extend(self.nb(channel).sym_neighbours(now).map(|(n, _)| n));
        }
    }

    fn stats(&self) -> ProtocolStats {
        self.stats
    }
}

#[cfg(test)]
mod tests;
