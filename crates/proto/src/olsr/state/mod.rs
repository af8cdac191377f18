//! The information repositories of an OLSR node (RFC 3626 sections 3.4 and
//! 4), for nodes with a single OLSR interface per channel, so that interface
//! and main addresses coincide and the interface association set is empty.
//! Each repository is a component with the RFC's procedures on it, so that
//! flat OLSR and the clustered protocols (one neighbourhood per channel)
//! share them. Expired tuples are treated as absent by every query and
//! removed by `purge`.

use std::collections::{BTreeMap, BTreeSet};

use binc_wire::{LinkCode, LinkType, NeighborType};
use rustc_hash::FxHashMap;
use smallvec::SmallVec;

use super::select_mprs;

mod duplicates;
mod hysteresis;
mod two_hop;
use crate::{NodeId, SimDuration, SimTime, seq_newer};
pub use duplicates::{DuplicateSet, DuplicateTuple};
pub use hysteresis::{Hysteresis, LinkQuality};
pub use two_hop::TwoHopSet;

/// One tuple of the link set.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkTuple {
    /// L_SYM_time: the link is symmetric until then.
    pub sym_time: SimTime,
    /// L_ASYM_time: the neighbour is heard until then.
    pub asym_time: SimTime,
    /// L_time: the tuple expires then.
    pub time: SimTime,
    /// With link hysteresis (section 14): L_link_quality, L_link_pending
    /// and L_LOST_LINK_time. `None`: no hysteresis, every link counts as
    /// established. Boxed, so that a link set without hysteresis stays
    /// small (it is read for every packet).
    pub quality: Option<Box<LinkQuality>>,
}

impl LinkTuple {
    /// The link is symmetric until then: L_SYM_time, and with hysteresis
    /// only while the link is not pending.
    pub fn sym_until(&self) -> SimTime {
        match &self.quality {
            None => self.sym_time,
            Some(q) => self.sym_time.min(before(q.pending_from())),
        }
    }

    /// Whether the link is symmetric at `now` (and, with hysteresis, not
    /// pending).
    pub fn is_sym(&self, now: SimTime) -> bool {
        self.sym_time >= now && self.quality.as_ref().is_none_or(|q| !q.pending(now))
    }

    /// The link type a HELLO advertises at `now` (section 6.2; with
    /// hysteresis section 14.2: LOST while L_LOST_LINK_time lasts, and a
    /// pending link not at all), or `None` if it is not advertised.
    pub fn advertised_type(&self, now: SimTime) -> Option<LinkType> {
        if let Some(q) = &self.quality {
            if q.lost_until(now, self.time) >= now {
                return Some(LinkType::Lost);
            }
            if q.pending(now) {
                return None;
            }
        }
        Some(if self.sym_time >= now {
            LinkType::Sym
        } else if self.asym_time >= now {
            LinkType::Asym
        } else {
            LinkType::Lost
        })
    }
}

fn before(t: SimTime) -> SimTime {
    SimTime(t.0.saturating_sub(1))
}

/// What HELLO processing needs besides the HELLO: NEIGHB_HOLD_TIME, the
/// sender's HELLO interval (its Htime, or the configured interval for
/// HELLO-like messages that carry none) and the hysteresis parameters, if
/// the interface uses link hysteresis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HelloTiming {
    /// NEIGHB_HOLD_TIME.
    pub neighb_hold: SimDuration,
    /// The interval after which the sender's next HELLO is overdue.
    pub interval: SimDuration,
    /// Section 14's parameters; `None`: no hysteresis.
    pub hysteresis: Option<Hysteresis>,
}

/// The 1-hop and 2-hop neighbourhood of one interface: link set (section
/// 4.2.1), neighbor set (4.3.1), 2-hop neighbor set (4.3.2), MPR set (8.3)
/// and MPR selector set (4.3.4).
#[derive(Debug, Clone, Default)]
pub struct Neighbourhood {
    /// Link set: neighbour interface address -> tuple.
    pub links: BTreeMap<NodeId, LinkTuple>,
    /// Neighbor set: neighbour main address -> N_willingness. N_status is
    /// derived from the link set (SYM iff a symmetric link exists), so it
    /// can never disagree with it.
    pub neighbours: BTreeMap<NodeId, u8>,
    /// 2-hop neighbor set: (N_neighbor_main_addr, N_2hop_addr) -> N_time.
    pub two_hop: TwoHopSet,
    /// MPR set, as last advertised.
    pub mprs: BTreeSet<NodeId>,
    /// MPR selector set: MS_main_addr -> MS_time.
    pub mpr_selectors: BTreeMap<NodeId, SimTime>,
    /// Counts the changes HELLO processing and purging made to the inputs
    /// of MPR selection (symmetric neighbours, willingness, 2-hop pairs).
    generation: u64,
    /// The `mprs` were computed at this generation, with this redundancy
    /// option, and stay right until this time (the first expiry among
    /// their inputs).
    mprs_for: Option<(u64, bool, SimTime)>,
    /// When `purge` next runs.
    next_purge: SimTime,
}

impl Neighbourhood {
    /// Whether `n` is a symmetric 1-hop neighbour at `now` (N_status = SYM).
    pub fn is_sym_neighbour(&self, n: NodeId, now: SimTime) -> bool {
        self.links.get(&n).is_some_and(|l| l.is_sym(now))
    }

    /// Symmetric 1-hop neighbours with their willingness, by id.
    pub fn sym_neighbours(&self, now: SimTime) -> impl Iterator<Item = (NodeId, u8)> + '_ {
        self.neighbours.iter().filter(move |(n, _)| self.is_sym_neighbour(**n, now)).map(|(n, w)| (*n, *w))
    }

    /// Number of symmetric 1-hop neighbours (the connectivity degree).
    pub fn degree(&self, now: SimTime) -> usize {
        self.links.values().filter(|l| l.is_sym(now)).count()
    }

    /// 2-hop pairs (via, two_hop) valid at `now` whose first hop is a
    /// symmetric neighbour.
    pub fn two_hop_pairs(&self, now: SimTime) -> impl Iterator<Item = (NodeId, NodeId)> + '_ {
        self.two_hop
            .lists()
            .filter(move |(via, _)| self.is_sym_neighbour(*via, now))
            .flat_map(move |(via, l)| l.iter().filter(move |e| e.1 >= now).map(move |e| (via, e.0)))
    }

    /// MPR selectors valid at `now` (a selector whose link is no longer
    /// symmetric is lost, section 8.5).
    pub fn selectors(&self, now: SimTime) -> impl Iterator<Item = NodeId> + '_ {
        self.mpr_selectors.iter().filter(move |(n, t)| **t >= now && self.is_sym_neighbour(**n, now)).map(|(n, _)| *n)
    }

    /// Whether `n` currently selects this node as MPR.
    pub fn is_selector(&self, n: NodeId, now: SimTime) -> bool {
        self.mpr_selectors.get(&n).is_some_and(|t| *t >= now) && self.is_sym_neighbour(n, now)
    }

    /// The MPR set over the current symmetric neighbourhood (section 8.3.1).
    pub fn compute_mprs(&self, me: NodeId, now: SimTime, remove_redundant: bool) -> BTreeSet<NodeId> {
        let n: Vec<(NodeId, u8)> = self.sym_neighbours(now).collect();
        let two_hop: Vec<(NodeId, NodeId)> = self.two_hop_pairs(now).collect();
        select_mprs(me, &n, &two_hop, remove_redundant)
    }

    /// HELLO processing (sections 7.1.1, 8.1.1, 8.2.1, 8.4.1, and 14.3
    /// with `hello.hysteresis`) of a HELLO from `from` valid for
    /// `validity`, whose (neighbour, link code) entries are `entries`
    /// (invalid codes already dropped). Returns whether the symmetric
    /// neighbourhood or 2-hop set changed.
    #[allow(clippy::too_many_arguments)]
    pub fn process_hello(
        &mut self,
        me: NodeId,
        now: SimTime,
        from: NodeId,
        validity: SimDuration,
        hello: HelloTiming,
        willingness: u8,
        entries: &[(NodeId, LinkCode)],
    ) -> bool {
        let neighb_hold = hello.neighb_hold;
        let was_sym = self.is_sym_neighbour(from, now);
        let mut changed = false;
        // 7.1.1 link sensing.
        let l = self.links.entry(from).or_insert(LinkTuple {
            sym_time: before(now),
            asym_time: now + validity,
            time: now + validity,
            quality: hello.hysteresis.map(|_| Box::new(LinkQuality::new(now, neighb_hold))),
        });
        let (sym_until_before, time_before) = (l.sym_until(), l.time);
        l.asym_time = now + validity;
        for (_, code) in entries.iter().filter(|(n, _)| *n == me) {
            match code.link_type() {
                // The neighbour is lost now: so are its 2-hop and selector
                // tuples (section 8.5), below.
                LinkType::Lost => l.sym_time = before(now),
                LinkType::Sym | LinkType::Asym => {
                    // A shorter validity than before moves an expiry the
                    // caches (MPR set, routes) rely on: a change.
                    changed |= now + validity < l.sym_time;
                    l.sym_time = now + validity;
                    l.time = l.sym_time + neighb_hold;
                }
                LinkType::Unspec => {}
            }
        }
        l.time = l.time.max(l.asym_time);
        // 14.3 link quality.
        if let (Some(q), Some(h)) = (l.quality.as_mut(), hello.hysteresis.as_ref()) {
            q.on_hello(now, hello.interval, h, [time_before, l.time]);
            // A link usable for less long than before changes the caches'
            // inputs, as a shorter validity does.
            changed |= sym_until_before >= now && l.sym_until() < sym_until_before;
        }
        // 8.1.1 neighbour set.
        changed |= self.neighbours.insert(from, willingness) != Some(willingness);
        changed |= was_sym != self.is_sym_neighbour(from, now);
        if was_sym && !self.is_sym_neighbour(from, now) {
            self.two_hop.remove_via(from);
            self.mpr_selectors.remove(&from);
        }
        // 8.2.1 2-hop set, only from a symmetric neighbour.
        if self.is_sym_neighbour(from, now) {
            let updates = entries.iter().filter_map(|&(z, code)| match code.neighbor_type() {
                NeighborType::SymNeigh | NeighborType::MprNeigh if z != me => Some((z, true)),
                NeighborType::NotNeigh => Some((z, false)),
                _ => None,
            });
            changed |= self.two_hop.update(from, now, now + validity, updates);
        }
        // 8.4.1 MPR selector set.
        if entries.iter().any(|(n, c)| *n == me && c.neighbor_type() == NeighborType::MprNeigh) {
            self.mpr_selectors.insert(from, now + validity);
        }
        if changed {
            self.generation += 1;
        }
        changed
    }

    /// The (neighbour, link code) entries of the next HELLO (section 6.2),
    /// after recomputing the MPR set. Neighbours whose link tuple expired
    /// are left out.
    pub fn hello_entries(&mut self, me: NodeId, now: SimTime, remove_redundant: bool) -> Vec<(NodeId, LinkCode)> {
        // Section 8.3: the MPR set is recomputed when the neighbourhood
        // changes; between changes (and before an input expires) it is the
        // same set, so it is kept.
        let fresh =
            self.mprs_for.is_some_and(|(g, r, until)| g == self.generation && r == remove_redundant && now <= until);
        if !fresh {
            self.mprs = self.compute_mprs(me, now, remove_redundant);
            let sym_until = self.links.values().map(LinkTuple::sym_until).filter(|t| *t >= now);
            let two_hop_until = self
                .two_hop
                .lists()
                .filter(|(via, _)| self.is_sym_neighbour(*via, now))
                .flat_map(|(_, l)| l.iter().map(|e| e.1))
                .filter(|t| *t >= now);
            let until = sym_until.chain(two_hop_until).min().unwrap_or(SimTime::NEVER);
            self.mprs_for = Some((self.generation, remove_redundant, until));
        }
        self.link_entries(now, &self.mprs, |_, l| l.is_sym(now)).collect()
    }

    /// The (neighbour, link code) entries of this interface's links in a
    /// HELLO (section 6.2): each unexpired link with its advertised link
    /// type, and the neighbour type from the node's MPR set `mprs` and
    /// `sym(neighbour, link)`, whether the node has the neighbour as
    /// symmetric (on some interface).
    pub fn link_entries<'a>(
        &'a self,
        now: SimTime,
        mprs: &'a BTreeSet<NodeId>,
        sym: impl Fn(NodeId, &LinkTuple) -> bool + 'a,
    ) -> impl Iterator<Item = (NodeId, LinkCode)> + 'a {
        self.links.iter().filter(move |(_, l)| l.time >= now).filter_map(move |(&n, l)| {
            let link = l.advertised_type(now)?;
            let neighbour = if mprs.contains(&n) {
                NeighborType::MprNeigh
            } else if sym(n, l) {
                NeighborType::SymNeigh
            } else {
                NeighborType::NotNeigh
            };
            Some((n, LinkCode::new(link, neighbour)))
        })
    }

    /// Removes expired tuples, at most once per `hold` (every query
    /// treats an expired tuple as absent, so this only bounds memory). A
    /// neighbour whose link is no longer symmetric is lost: its 2-hop and
    /// MPR selector tuples go (section 8.5); its neighbour tuple goes with
    /// its link tuple. Returns whether links or 2-hop tuples went.
    pub fn purge(&mut self, now: SimTime, hold: SimDuration) -> bool {
        if now < self.next_purge {
            return false;
        }
        self.next_purge = now + hold;
        let before = (self.links.len(), self.two_hop.len());
        self.links.retain(|_, l| l.time >= now);
        let links = &self.links;
        let sym = |n: &NodeId| links.get(n).is_some_and(|l| l.is_sym(now));
        self.neighbours.retain(|n, _| links.contains_key(n));
        self.two_hop.retain(|(via, _), t| t >= now && sym(&via));
        self.mpr_selectors.retain(|n, t| *t >= now && sym(n));
        let changed = before != (self.links.len(), self.two_hop.len());
        if changed {
            self.generation += 1;
        }
        changed
    }
}

/// One tuple of the topology set, stored under its T_last_addr.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopologyTuple {
    /// T_dest_addr.
    pub dest: NodeId,
    /// T_seq: the ANSN of the TC that carried it.
    pub seq: u16,
    /// T_time.
    pub time: SimTime,
}

/// Topology set (section 4.4), stored the way TC processing and the
/// route calculation use it: per originator (T_last_addr), its tuples
/// sorted by T_dest_addr. A TC touches only its originator's tuples; the
/// route calculation reads a last hop's destinations in one lookup.
#[derive(Debug, Clone, Default)]
pub struct TopologySet {
    /// Up to three tuples of an originator live in its map slot (64 bytes,
    /// one cache line), so that a TC costs one cache miss, not two.
    by_last: FxHashMap<NodeId, SmallVec<[TopologyTuple; 3]>>,
    len: usize,
    next_purge: SimTime,
}

impl TopologySet {
    /// TC processing steps 2-4 of section 9.5 (the caller has checked the
    /// sender): rejects out-of-order ANSNs, drops older tuples of `origin`,
    /// records the advertised ones. Returns whether the edge set changed.
    pub fn process_tc(
        &mut self,
        now: SimTime,
        origin: NodeId,
        ansn: u16,
        advertised: impl Iterator<Item = NodeId>,
        validity: SimDuration,
    ) -> bool {
        let tuples = self.by_last.entry(origin).or_default();
        if tuples.iter().any(|t| t.time >= now && seq_newer(t.seq, ansn)) {
            return false; // out of order
        }
        let time = now + validity;
        // The common case, a periodic TC repeating the last one: same ANSN,
        // same destinations in the same (increasing) order; only the times
        // move.
        let mut advertised = advertised.peekable();
        if tuples.first().is_some_and(|t| t.seq == ansn) {
            let mut k = 0;
            let mut changed = false;
            while k < tuples.len() && tuples[k].seq == ansn && advertised.next_if_eq(&tuples[k].dest).is_some() {
                changed |= tuples[k].time < now || time < tuples[k].time;
                tuples[k].time = time;
                k += 1;
            }
            if k == tuples.len() && advertised.peek().is_none() {
                return changed;
            }
            // Not a plain repeat: the general procedure below, from the
            // tuples refreshed so far (their refresh is what it would do).
            return changed | self.process_tc_general(now, origin, ansn, advertised, time);
        }
        self.process_tc_general(now, origin, ansn, advertised, time)
    }

    fn process_tc_general(
        &mut self,
        now: SimTime,
        origin: NodeId,
        ansn: u16,
        advertised: impl Iterator<Item = NodeId>,
        time: SimTime,
    ) -> bool {
        let tuples = self.by_last.entry(origin).or_default();
        let before = tuples.len();
        tuples.retain(|t| !seq_newer(ansn, t.seq));
        let mut changed = tuples.len() != before;
        for dest in advertised {
            match tuples.binary_search_by_key(&dest, |t| t.dest) {
                Ok(k) => {
                    changed |= tuples[k].time < now || time < tuples[k].time;
                    tuples[k] = TopologyTuple { dest, seq: ansn, time };
                }
                Err(k) => {
                    tuples.insert(k, TopologyTuple { dest, seq: ansn, time });
                    changed = true;
                }
            }
        }
        let after = tuples.len();
        if after == 0 {
            self.by_last.remove(&origin);
        }
        self.len = self.len + after - before;
        changed
    }

    /// Loads `origin`'s tuples into the cache ahead of use (see
    /// [`DuplicateSet::warm`]); returns their number.
    pub fn warm(&self, origin: NodeId) -> usize {
        self.by_last.get(&origin).map_or(0, |v| v.first().map_or(0, |t| t.dest as usize))
    }

    /// The tuples whose T_last_addr is `last`, valid or not, by
    /// destination.
    pub fn from_last(&self, last: NodeId) -> &[TopologyTuple] {
        self.by_last.get(&last).map_or(&[], |v| v.as_slice())
    }

    /// Valid (last, dest) edges with their expiry, in no particular order.
    pub fn edges(&self, now: SimTime) -> impl Iterator<Item = ((NodeId, NodeId), SimTime)> + '_ {
        self.by_last.iter().flat_map(move |(&last, ts)| {
            ts.iter().filter(move |t| t.time >= now).map(move |t| ((last, t.dest), t.time))
        })
    }

    /// The earliest expiry of a valid tuple (`SimTime::NEVER` if none).
    pub fn first_expiry(&self, now: SimTime) -> SimTime {
        self.by_last.values().flatten().map(|t| t.time).filter(|t| *t >= now).min().unwrap_or(SimTime::NEVER)
    }

    /// Number of tuples held, valid or not.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if no tuple is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Removes expired tuples, at most once per `hold` (expired tuples
    /// already count as absent: this only bounds memory); returns whether
    /// any went.
    pub fn purge(&mut self, now: SimTime, hold: SimDuration) -> bool {
        if now < self.next_purge {
            return false;
        }
        self.next_purge = now + hold;
        let before = self.len;
        let mut len = 0;
        self.by_last.retain(|_, ts| {
            ts.retain(|t| t.time >= now);
            len += ts.len();
            !ts.is_empty()
        });
        self.len = len;
        before != len
    }
}

/// All state of flat OLSR: sections 3.4 and 4.
#[derive(Debug, Clone, Default)]
pub struct Repositories {
    /// Link, neighbor, 2-hop, MPR and MPR selector sets.
    pub nb: Neighbourhood,
    /// Topology set.
    pub topology: TopologySet,
    /// Duplicate set.
    pub duplicates: DuplicateSet,
}

impl Repositories {
    /// Removes expired tuples (only to bound memory: the neighbourhood once
    /// per NEIGHB_HOLD_TIME, the duplicate set four times per
    /// DUP_HOLD_TIME, the topology set once per TOP_HOLD_TIME); returns
    /// whether routing inputs changed.
    pub fn purge(&mut self, now: SimTime, t: &super::OlsrTiming) -> bool {
        self.duplicates.purge(now, t.dup_hold);
        let a = self.nb.purge(now, t.neighb_hold);
        let b = self.topology.purge(now, t.top_hold);
        a || b
    }
}

#[cfg(test)]
mod tests;
