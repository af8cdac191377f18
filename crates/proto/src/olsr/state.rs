//! The information repositories of an OLSR node (RFC 3626 sections 3.4 and
//! 4), for a node with a single OLSR interface, so that interface and main
//! addresses coincide and the MID/interface association set is empty.
//! Expired tuples are treated as absent by every query and removed by
//! [`Repositories::purge`].

use std::collections::{BTreeMap, BTreeSet};

use crate::{NodeId, SimTime};

/// One tuple of the link set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LinkTuple {
    /// L_SYM_time: the link is symmetric until then.
    pub sym_time: SimTime,
    /// L_ASYM_time: the neighbour is heard until then.
    pub asym_time: SimTime,
    /// L_time: the tuple expires then.
    pub time: SimTime,
}

/// One tuple of the duplicate set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DuplicateTuple {
    /// D_retransmitted.
    pub retransmitted: bool,
    /// D_time.
    pub time: SimTime,
}

/// One tuple of the topology set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopologyTuple {
    /// T_seq: the ANSN of the TC that carried it.
    pub seq: u16,
    /// T_time.
    pub time: SimTime,
}

/// All state of section 4 plus the duplicate set of section 3.4.
#[derive(Debug, Clone, Default)]
pub struct Repositories {
    /// Link set (section 4.2.1): neighbour interface address -> tuple.
    pub links: BTreeMap<NodeId, LinkTuple>,
    /// Neighbor set (section 4.3.1): neighbour main address -> N_willingness.
    /// N_status is derived from the link set (SYM iff a symmetric link
    /// exists), so it can never disagree with it.
    pub neighbours: BTreeMap<NodeId, u8>,
    /// 2-hop neighbor set (section 4.3.2): (N_neighbor_main_addr,
    /// N_2hop_addr) -> N_time.
    pub two_hop: BTreeMap<(NodeId, NodeId), SimTime>,
    /// MPR set (section 4.3.3 / 8.3): the neighbours selected as MPRs.
    pub mprs: BTreeSet<NodeId>,
    /// MPR selector set (section 4.3.4): MS_main_addr -> MS_time.
    pub mpr_selectors: BTreeMap<NodeId, SimTime>,
    /// Topology set (section 4.4): (T_last_addr, T_dest_addr) -> tuple.
    pub topology: BTreeMap<(NodeId, NodeId), TopologyTuple>,
    /// Duplicate set (section 3.4): (D_addr, D_seq_num) -> tuple.
    pub duplicates: BTreeMap<(NodeId, u16), DuplicateTuple>,
}

impl Repositories {
    /// Whether `n` is a symmetric 1-hop neighbour at `now` (N_status = SYM).
    pub fn is_sym_neighbour(&self, n: NodeId, now: SimTime) -> bool {
        self.links.get(&n).is_some_and(|l| l.sym_time >= now)
    }

    /// Symmetric 1-hop neighbours with their willingness, by id.
    pub fn sym_neighbours(&self, now: SimTime) -> impl Iterator<Item = (NodeId, u8)> + '_ {
        self.neighbours.iter().filter(move |(n, _)| self.is_sym_neighbour(**n, now)).map(|(n, w)| (*n, *w))
    }

    /// 2-hop pairs (via, two_hop) valid at `now` whose first hop is a
    /// symmetric neighbour.
    pub fn two_hop_pairs(&self, now: SimTime) -> impl Iterator<Item = (NodeId, NodeId)> + '_ {
        self.two_hop.iter().filter(move |((via, _), t)| **t >= now && self.is_sym_neighbour(*via, now)).map(|(k, _)| *k)
    }

    /// MPR selectors valid at `now`.
    pub fn selectors(&self, now: SimTime) -> impl Iterator<Item = NodeId> + '_ {
        self.mpr_selectors.iter().filter(move |(_, t)| **t >= now).map(|(n, _)| *n)
    }

    /// Whether `n` currently selects this node as MPR.
    pub fn is_selector(&self, n: NodeId, now: SimTime) -> bool {
        self.mpr_selectors.get(&n).is_some_and(|t| *t >= now)
    }

    /// Removes every expired tuple (sections 4 and 3.4). A neighbour whose
    /// link tuple is gone is lost: its neighbour tuple, 2-hop tuples and MPR
    /// selector tuple go with it (section 8.5). Returns whether the
    /// symmetric neighbourhood, 2-hop set or topology changed.
    pub fn purge(&mut self, now: SimTime) -> bool {
        let before = (self.links.len(), self.two_hop.len(), self.topology.len(), self.mpr_selectors.len());
        self.links.retain(|_, l| l.time >= now);
        let links = &self.links;
        self.neighbours.retain(|n, _| links.contains_key(n));
        self.two_hop.retain(|(via, _), t| *t >= now && links.contains_key(via));
        self.mpr_selectors.retain(|n, t| *t >= now && links.contains_key(n));
        self.topology.retain(|_, t| t.time >= now);
        self.duplicates.retain(|_, d| d.time >= now);
        before != (self.links.len(), self.two_hop.len(), self.topology.len(), self.mpr_selectors.len())
    }
}
