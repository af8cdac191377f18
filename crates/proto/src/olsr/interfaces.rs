//! A node with two OLSR interfaces (RFC 3626 sections 5 and 6.2), for flat
//! OLSR on both radios: the short radio's interface has the main address
//! (`10.0.0.0 + id + 1`), the long radio's the second-interface address
//! (`100.64.0.0 + id + 1`). The node declares the second one in MID
//! messages; every node keeps the interface association set of the MIDs it
//! receives, and uses it to read the interface addresses its neighbours'
//! HELLOs list as the nodes they belong to.
//!
//! Each interface has its own link set (a [`Neighbourhood`]); what the RFC
//! keeps per node (the neighbour set's status, the MPR set, the MPR
//! selector set) is the union over both. A node has exactly one interface
//! per radio, so a link tuple is keyed by its neighbour's node id on that
//! radio, which names the neighbour's interface address there.

use std::collections::{BTreeMap, BTreeSet};
use std::net::Ipv4Addr;

use binc_wire::{LinkCode, LinkType, NeighborType, addr_to_node, node_to_addr, second_iface_addr};
use rustc_hash::FxHashMap;

use super::select_mprs;
use super::state::Neighbourhood;
use crate::{Channel, NodeId, SimDuration, SimTime};

/// The address of node `id`'s OLSR interface on `channel`.
pub fn iface_addr(id: NodeId, channel: Channel) -> Ipv4Addr {
    match channel {
        Channel::Short => node_to_addr(id),
        Channel::Long => second_iface_addr(id),
    }
}

/// Interface association set (section 4.1): I_iface_addr -> (I_main_addr,
/// I_time), from received MID messages.
#[derive(Debug, Clone, Default)]
pub struct InterfaceAssociationSet {
    by_iface: FxHashMap<Ipv4Addr, (NodeId, SimTime)>,
    next_purge: SimTime,
}

impl InterfaceAssociationSet {
    /// MID processing (section 5.4) of a MID from `origin` listing
    /// `ifaces`, valid for `validity` (the caller has checked the sender).
    pub fn process_mid(&mut self, now: SimTime, origin: NodeId, ifaces: &[Ipv4Addr], validity: SimDuration) {
        for &a in ifaces {
            self.by_iface.insert(a, (origin, now + validity));
        }
    }

    /// The main address (node) of interface address `addr`, if a MID that
    /// is still valid declared it.
    pub fn main_of(&self, now: SimTime, addr: Ipv4Addr) -> Option<NodeId> {
        self.by_iface.get(&addr).filter(|(_, t)| *t >= now).map(|(n, _)| *n)
    }

    /// Number of tuples held, valid or not.
    pub fn len(&self) -> usize {
        self.by_iface.len()
    }

    /// True if no tuple is held.
    pub fn is_empty(&self) -> bool {
        self.by_iface.is_empty()
    }

    /// Removes expired tuples, at most once per `hold` (expired ones
    /// already count as absent).
    pub fn purge(&mut self, now: SimTime, hold: SimDuration) {
        if now >= self.next_purge {
            self.next_purge = now + hold;
            self.by_iface.retain(|_, (_, t)| *t >= now);
        }
    }
}

/// What a node with a second (long-radio) interface keeps besides its
/// first interface's repositories.
#[derive(Debug, Clone, Default)]
pub struct SecondInterface {
    /// The long interface's link set, neighbour and 2-hop sets, and the MPR
    /// selectors heard on it.
    pub nb: Neighbourhood,
    /// Interface association set.
    pub associations: InterfaceAssociationSet,
    /// When the next MID is due.
    pub next_mid: SimTime,
}

/// The node that `addr`, listed in a HELLO received by `me` at `now`,
/// belongs to: `me` for either of its own addresses, a main address's
/// node, or the main address a MID associated with it. An interface
/// address no valid MID has declared yet stands for itself, as the RFC
/// treats it (as if it were a main address): its key is the address's
/// value, above every node id ([`is_node`]), so that MPR selection covers
/// it until the MID comes; routes are never made to it. Addresses in
/// 0.0.0.0/8 are no one's.
pub fn listed_node(me: NodeId, now: SimTime, assoc: &InterfaceAssociationSet, addr: Ipv4Addr) -> Option<NodeId> {
    if addr == node_to_addr(me) || addr == second_iface_addr(me) {
        return Some(me);
    }
    let undeclared = || Some(u32::from(addr)).filter(|&a| a >= 1 << 24);
    addr_to_node(addr).or_else(|| assoc.main_of(now, addr)).or_else(undeclared)
}

/// Whether a key of the neighbourhood sets is a node (not an undeclared
/// interface address, see [`listed_node`]).
pub fn is_node(key: NodeId) -> bool {
    key < binc_wire::MAX_NODES
}

/// Whether `n` is a symmetric neighbour on either interface.
pub fn sym_on_either(nbs: [&Neighbourhood; 2], n: NodeId, now: SimTime) -> bool {
    nbs.iter().any(|nb| nb.is_sym_neighbour(n, now))
}

/// The node's MPR set over both interfaces: the symmetric neighbours of
/// either, covering the strict 2-hop neighbours that either interface's
/// HELLOs reported (section 8.3: any set that covers every strict 2-hop
/// neighbour; the heuristic of 8.3.1 applied to the union).
pub fn joint_mprs(me: NodeId, now: SimTime, nbs: [&Neighbourhood; 2], remove_redundant: bool) -> BTreeSet<NodeId> {
    let n: BTreeMap<NodeId, u8> = nbs.iter().flat_map(|nb| nb.sym_neighbours(now)).collect();
    let two_hop: BTreeSet<(NodeId, NodeId)> = nbs.iter().flat_map(|nb| nb.two_hop_pairs(now)).collect();
    let n: Vec<(NodeId, u8)> = n.into_iter().collect();
    let two_hop: Vec<(NodeId, NodeId)> = two_hop.into_iter().collect();
    select_mprs(me, &n, &two_hop, remove_redundant)
}

/// The entries of the HELLO sent on interface `on` (section 6.2): its
/// links under the neighbours' interface addresses on that radio, then
/// every neighbour of the other interface that has no link here, under its
/// main address with UNSPEC_LINK. Neighbour types come from the node-level
/// status and MPR set.
pub fn iface_hello_entries(
    now: SimTime,
    on: Channel,
    nbs: [&Neighbourhood; 2],
    mprs: &BTreeSet<NodeId>,
) -> Vec<(Ipv4Addr, LinkCode)> {
    let (here, other) = (nbs[on.index()], nbs[1 - on.index()]);
    let sym = |n: NodeId, _: &_| sym_on_either(nbs, n, now);
    let mut entries: Vec<(Ipv4Addr, LinkCode)> =
        here.link_entries(now, mprs, sym).map(|(n, code)| (iface_addr(n, on), code)).collect();
    for (&n, _) in other.neighbours.iter() {
        let advertised =
            |nb: &Neighbourhood| nb.links.get(&n).is_some_and(|l| l.time >= now && l.advertised_type(now).is_some());
        // Listed here already, or not a neighbour the other radio would
        // advertise (expired, or pending under hysteresis).
        if advertised(here) || !advertised(other) {
            continue;
        }
        let neighbour = if mprs.contains(&n) {
            NeighborType::MprNeigh
        } else if sym_on_either(nbs, n, now) {
            NeighborType::SymNeigh
        } else {
            NeighborType::NotNeigh
        };
        entries.push((node_to_addr(n), LinkCode::new(LinkType::Unspec, neighbour)));
    }
    entries
}
