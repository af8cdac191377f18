//! Routing table calculation of RFC 3626 section 10. The RFC gives the
//! result (shortest-hop routes found in rounds of increasing hop count);
//! the data structures are binc's: a breadth-first search over the
//! neighbourhood and the per-originator topology set, with visited marks in
//! a per-thread array indexed by node id (ids are dense), and the table as
//! a vector sorted by destination.

use std::cell::RefCell;
#[cfg(test)]
use std::collections::{BTreeMap, BTreeSet};

use binc_wire::willingness;

use super::state::{Neighbourhood, TopologySet};
use crate::{NodeId, Route, SimTime};

/// A routing table: one route per reachable destination, by increasing
/// destination.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RouteTable {
    routes: Vec<Route>,
}

impl RouteTable {
    /// The route to `dest`, if any.
    pub fn get(&self, dest: NodeId) -> Option<&Route> {
        self.routes.binary_search_by_key(&dest, |r| r.destination).ok().map(|k| &self.routes[k])
    }

    /// Whether there is a route to `dest`.
    pub fn contains(&self, dest: NodeId) -> bool {
        self.get(dest).is_some()
    }

    /// Every route, by increasing destination.
    pub fn iter(&self) -> impl Iterator<Item = &Route> + '_ {
        self.routes.iter()
    }

    /// Number of routes.
    pub fn len(&self) -> usize {
        self.routes.len()
    }

    /// True if there is no route.
    pub fn is_empty(&self) -> bool {
        self.routes.is_empty()
    }
}

/// Visited marks for one search: `marks[id] == epoch` once `id` is reached,
/// and where in its round's list the route to `id` is. One array per
/// thread, reused by every node's search, so memory is two words per node
/// id however many nodes search.
#[derive(Default)]
struct Marks {
    epoch: u32,
    marks: Vec<u32>,
    slots: Vec<u32>,
}

impl Marks {
    fn start(&mut self) {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.marks.iter_mut().for_each(|m| *m = 0);
            self.epoch = 1;
        }
    }

    /// Marks `id`; returns whether it was not marked yet.
    fn visit(&mut self, id: NodeId) -> bool {
        let i = id as usize;
        if i >= self.marks.len() {
            self.marks.resize(i + 1, 0);
            self.slots.resize(i + 1, 0);
        }
        let fresh = self.marks[i] != self.epoch;
        self.marks[i] = self.epoch;
        fresh
    }

    /// Records where the route to `id` (marked) is in its round.
    fn set_slot(&mut self, id: NodeId, k: usize) {
        self.slots[id as usize] = k as u32;
    }

    /// Where the route to `id` (marked) was put, if in some round.
    fn slot(&self, id: NodeId) -> Option<usize> {
        self.slots.get(id as usize).map(|&k| k as usize)
    }
}

thread_local! {
    static MARKS: RefCell<Marks> = RefCell::new(Marks::default());
}

/// The routing table of `me` from a neighbourhood and a topology set valid
/// at `now` (its edges used both ways with `both_ways`), and the time at
/// which the first tuple it read expires (when the table must be
/// recomputed even if no message changes anything; a tuple the search
/// never reads cannot change the table).
///
/// Entries are found in rounds of increasing hop count (section 10): the
/// symmetric neighbours; the 2-hop neighbours through symmetric neighbours
/// that are not WILL_NEVER (the lowest-id neighbour wins); then, from h = 2
/// on, the topology set's destinations of each h-hop route's last hop, the
/// lowest-id last hop first, so the table is a function of its inputs and
/// every route has the minimal hop count over the known links.
pub fn routes_from(
    me: NodeId,
    now: SimTime,
    nb: &Neighbourhood,
    topology: &TopologySet,
    both_ways: bool,
) -> (RouteTable, SimTime) {
    let mut s = Search::default();
    s.run(me, now, &[nb], topology, both_ways, None);
    let valid_until = s.valid_until;
    (s.into_table(), valid_until)
}

/// The route [`routes_from`] would give to `dest`, found by the same
/// search stopped where it reaches `dest` (about half the work of a whole
/// table on average).
pub fn route_to(
    me: NodeId,
    now: SimTime,
    nb: &Neighbourhood,
    topology: &TopologySet,
    both_ways: bool,
    dest: NodeId,
) -> Option<Route> {
    Search::default().run(me, now, &[nb], topology, both_ways, Some(dest))
}

/// The search of [`routes_from`], done as far as it was asked: it can stop
/// at the round that reaches a destination and go on from there later.
/// Going on is right only while the inputs are unchanged and no tuple it
/// read has expired ([`Search::valid_until`]): the rounds already done are
/// then what a new search would do.
#[derive(Debug, Clone, Default)]
pub struct Search {
    /// The routes found, round by round.
    routes: Vec<Route>,
    /// `routes[round..]` is the last round done (the next one's last hops).
    round: usize,
    /// The first expiry among the tuples read so far.
    valid_until: SimTime,
    started: bool,
    done: bool,
}

impl Search {
    /// The route to `dest` among those found so far.
    pub fn find(&self, dest: NodeId) -> Option<Route> {
        self.routes.iter().find(|r| r.destination == dest).copied()
    }

    /// Whether every round is done (the routes are the whole table).
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The first expiry among the tuples read so far.
    pub fn valid_until(&self) -> SimTime {
        self.valid_until
    }

    /// The whole table, once every round is done.
    pub fn into_table(mut self) -> RouteTable {
        debug_assert!(self.done);
        self.routes.sort_unstable_by_key(|r| r.destination);
        RouteTable { routes: self.routes }
    }

    /// Runs rounds until the one that reaches `stop` is done (returning
    /// its route) or every round is. `stop` must not be among the routes
    /// found already. `nbs` are the neighbourhoods of the node's OLSR
    /// interfaces (one, or the short then the long one), read in that
    /// order: a neighbour or 2-hop neighbour that several of them reach
    /// takes the first one's route.
    pub fn run(
        &mut self,
        me: NodeId,
        now: SimTime,
        nbs: &[&Neighbourhood],
        topology: &TopologySet,
        both_ways: bool,
        stop: Option<NodeId>,
    ) -> Option<Route> {
        if self.done {
            return None;
        }
        // With both_ways, the edges of each node in either direction, sorted.
        let mut undirected: Vec<(NodeId, NodeId)> = Vec::new();
        if both_ways {
            for ((a, b), _) in topology.edges(now) {
                undirected.push((a, b));
                undirected.push((b, a));
            }
            undirected.sort_unstable();
            undirected.dedup();
        }
        MARKS.with_borrow_mut(|marks| {
            marks.start();
            marks.visit(me);
            if self.started {
                for r in &self.routes {
                    marks.visit(r.destination);
                }
            } else {
                self.started = true;
                self.valid_until = if both_ways { topology.first_expiry(now) } else { SimTime::NEVER };
                self.first_two_rounds(me, now, nbs, marks);
                if let Some(r) = stop.and_then(|d| self.find(d)) {
                    return Some(r);
                }
            }
            // Each round extends the routes of h hops to h + 1. A
            // destination reached from several last hops of the round takes
            // the next hop of the lowest-id one (what visiting the last hops
            // in id order would give), so the round needs no sorting.
            let mut next: Vec<Route> = Vec::new();
            let mut parent: Vec<NodeId> = Vec::new();
            while self.round < self.routes.len() {
                if !both_ways {
                    // Every last hop of the round is known: their tuples are
                    // loaded in one tight pass, so that the cache misses
                    // overlap.
                    let warm = self.routes[self.round..].iter().map(|r| topology.warm(r.destination));
                    std::hint::black_box(warm.fold(0, usize::wrapping_add));
                }
                for r in &self.routes[self.round..] {
                    let mut reach = |dest: NodeId| {
                        if marks.visit(dest) {
                            marks.set_slot(dest, next.len());
                            next.push(Route { destination: dest, next_hop: r.next_hop, hops: r.hops + 1 });
                            parent.push(r.destination);
                        } else if let Some(k) =
                            marks.slot(dest).filter(|&k| next.get(k).is_some_and(|n| n.destination == dest))
                            && r.destination < parent[k]
                        {
                            parent[k] = r.destination;
                            next[k].next_hop = r.next_hop;
                        }
                    };
                    if both_ways {
                        let lo = undirected.partition_point(|e| e.0 < r.destination);
                        for &(_, dest) in undirected[lo..].iter().take_while(|e| e.0 == r.destination) {
                            reach(dest);
                        }
                    } else {
                        for t in topology.from_last(r.destination).iter().filter(|t| t.time >= now) {
                            self.valid_until = self.valid_until.min(t.time);
                            reach(t.dest);
                        }
                    }
                }
                self.round = self.routes.len();
                self.routes.append(&mut next);
                parent.clear();
                if let Some(dest) = stop
                    && let Some(found) = self.routes[self.round..].iter().find(|n| n.destination == dest)
                {
                    return Some(*found);
                }
            }
            self.done = true;
            None
        })
    }

    /// The symmetric neighbours, then the 2-hop neighbours through
    /// neighbours that are not WILL_NEVER (the lowest-id neighbour wins).
    fn first_two_rounds(&mut self, me: NodeId, now: SimTime, nbs: &[&Neighbourhood], marks: &mut Marks) {
        for nb in nbs {
            for (n, l) in nb.links.iter().filter(|(_, l)| l.is_sym(now)) {
                self.valid_until = self.valid_until.min(l.sym_until());
                if marks.visit(*n) {
                    self.routes.push(Route { destination: *n, next_hop: *n, hops: 1 });
                }
            }
        }
        // Section 10 step 3 extends routes from h = 2: a TC edge from a
        // 1-hop neighbour never overrides what the 2-hop set says.
        self.round = self.routes.len();
        for nb in nbs {
            for ((via, z), t) in nb.two_hop.iter() {
                let usable = t >= now
                    && nb.links.get(&via).is_some_and(|l| l.is_sym(now))
                    && nb.neighbours.get(&via) != Some(&willingness::NEVER);
                if !usable {
                    continue;
                }
                self.valid_until = self.valid_until.min(t);
                // A 2-hop key that is no node (an interface address no MID
                // has declared yet) gets no route.
                if via != me && super::interfaces::is_node(z) && marks.visit(z) {
                    self.routes.push(Route { destination: z, next_hop: via, hops: 2 });
                }
            }
        }
    }
}

/// The reference the search must agree with: the table of `me` from its
/// symmetric neighbours, its
/// 2-hop pairs (via, two_hop) with `via` symmetric and not WILL_NEVER, and
/// its topology set (last, dest). Entries are found in rounds of increasing
/// hop count (section 10, steps 2-3, topology edges used from 2-hop
/// destinations on); within a round, the lowest-id
/// predecessor wins, so the table is a function of its inputs. Every route
/// has the minimal hop count over the known links.
#[cfg(test)]
pub fn compute_routes(
    me: NodeId,
    sym_neighbours: &BTreeSet<NodeId>,
    two_hop: &BTreeSet<(NodeId, NodeId)>,
    topology: &BTreeSet<(NodeId, NodeId)>,
) -> BTreeMap<NodeId, Route> {
    let mut table: BTreeMap<NodeId, Route> = BTreeMap::new();
    for &n in sym_neighbours {
        if n != me {
            table.insert(n, Route { destination: n, next_hop: n, hops: 1 });
        }
    }
    for &(via, z) in two_hop {
        if z == me || table.contains_key(&z) {
            continue;
        }
        if let Some(r) = table.get(&via).filter(|r| r.hops == 1).copied() {
            table.insert(z, Route { destination: z, next_hop: r.next_hop, hops: 2 });
        }
    }
    // Topology edges by their last hop, for the breadth-first rounds.
    let mut from: BTreeMap<NodeId, Vec<NodeId>> = BTreeMap::new();
    for &(last, dest) in topology {
        from.entry(last).or_default().push(dest);
    }
    // Section 10 step 3 extends routes from h = 2: a TC edge from a 1-hop
    // neighbour never overrides what the 2-hop set says.
    let mut frontier: Vec<Route> = table.values().copied().filter(|r| r.hops >= 2).collect();
    let mut h = 2;
    while !frontier.is_empty() {
        // Routes of h hops reached so far extend to h + 1.
        let mut next = Vec::new();
        frontier.sort();
        for r in frontier.iter().filter(|r| r.hops == h) {
            for &dest in from.get(&r.destination).map(Vec::as_slice).unwrap_or(&[]) {
                if dest != me && !table.contains_key(&dest) {
                    let route = Route { destination: dest, next_hop: r.next_hop, hops: h + 1 };
                    table.insert(dest, route);
                    next.push(route);
                }
            }
        }
        frontier.retain(|r| r.hops > h);
        frontier.extend(next);
        h += 1;
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s<T: Ord + Copy>(v: &[T]) -> BTreeSet<T> {
        v.iter().copied().collect()
    }

    #[test]
    fn a_tc_edge_from_a_neighbour_does_not_make_a_two_hop_route() {
        // 1's TC still lists 2, but 1's HELLO no longer does (the 2-hop set
        // is empty): no route to 2 (section 10 extends from h = 2).
        let t = compute_routes(0, &s(&[1]), &s(&[]), &s(&[(1, 2)]));
        assert_eq!(t.keys().copied().collect::<Vec<_>>(), vec![1]);
    }

    #[test]
    fn routes_over_neighbours_two_hops_and_topology() {
        // 0 - 1 - 2 - 3 - 4, at 0: neighbour 1, 2-hop 2 via 1, and TCs:
        // 3 advertises 2 and 4 (last 3 -> dest 2, 4), 2 advertises 1 and 3.
        let t = compute_routes(0, &s(&[1]), &s(&[(1, 2)]), &s(&[(3, 2), (3, 4), (2, 1), (2, 3)]));
        let hops: Vec<(NodeId, NodeId, u32)> = t.values().map(|r| (r.destination, r.next_hop, r.hops)).collect();
        assert_eq!(hops, vec![(1, 1, 1), (2, 1, 2), (3, 1, 3), (4, 1, 4)]);
    }

    #[test]
    fn shortest_path_wins_over_a_longer_one() {
        // Two ways to 6: 0-1-5-6 (1 reaches 5; 5 advertises 6) and
        // 0-2-3-4-6. The route must be 3 hops, through 1.
        let topo = s(&[(5, 6), (3, 4), (4, 6)]);
        let t = compute_routes(0, &s(&[1, 2]), &s(&[(1, 5), (2, 3)]), &topo);
        assert_eq!(t[&6], Route { destination: 6, next_hop: 1, hops: 3 });
        assert_eq!(t[&4], Route { destination: 4, next_hop: 2, hops: 3 });
    }

    #[test]
    fn unreachable_and_self_are_absent() {
        let t = compute_routes(0, &s(&[1]), &s(&[(1, 0)]), &s(&[(7, 8), (1, 0)]));
        assert_eq!(t.keys().copied().collect::<Vec<_>>(), vec![1]);
    }

    proptest::proptest! {
        /// The search agrees with the reference on random neighbourhoods
        /// and topologies, one way and both ways, including the expiry.
        #[test]
        fn the_search_is_the_reference(
            links in proptest::collection::vec((1u32..30, 0u64..30, proptest::bool::weighted(0.1)), 0..10),
            two_hop in proptest::collection::vec((1u32..30, 0u32..30, 0u64..30), 0..40),
            tcs in proptest::collection::vec((0u32..30, proptest::collection::vec(0u32..30, 0..8), 1u64..30), 0..60),
            now in 0u64..8,
            both_ways in proptest::bool::ANY,
            asks in proptest::collection::vec(0u32..32, 0..8),
        ) {
            use crate::SimDuration;
            use crate::olsr::state::LinkTuple;
            let t = |s: u64| SimTime(s * 1_000_000);
            let mut nb = Neighbourhood::default();
            for &(n, sym, never) in &links {
                nb.links.insert(n, LinkTuple { sym_time: t(sym), asym_time: t(sym), time: t(sym + 6), quality: None });
                nb.neighbours.insert(n, if never { willingness::NEVER } else { willingness::DEFAULT });
            }
            for &(via, z, until) in &two_hop {
                nb.two_hop.insert((via, z), t(until));
            }
            let mut topo = TopologySet::default();
            for (k, (origin, adv, v)) in tcs.iter().enumerate() {
                topo.process_tc(t(0), *origin, k as u16, adv.iter().copied(), SimDuration(*v * 1_000_000));
            }
            let now = t(now);
            let (table, until) = routes_from(0, now, &nb, &topo, both_ways);
            // The reference, as the table used to be computed, at `at`.
            let reference = |at: SimTime| {
                let sym: BTreeSet<NodeId> =
                    nb.links.iter().filter(|(_, l)| l.sym_time >= at).map(|(n, _)| *n).collect();
                let pairs: BTreeSet<(NodeId, NodeId)> = nb
                    .two_hop
                    .iter()
                    .filter(|((via, _), tt)| {
                        *tt >= at && sym.contains(via) && nb.neighbours.get(via) != Some(&willingness::NEVER)
                    })
                    .map(|(k, _)| k)
                    .collect();
                let mut edges: BTreeSet<(NodeId, NodeId)> = topo.edges(at).map(|(e, _)| e).collect();
                if both_ways {
                    let rev: Vec<_> = edges.iter().map(|&(a, b)| (b, a)).collect();
                    edges.extend(rev);
                }
                compute_routes(0, &sym, &pairs, &edges).into_values().collect::<Vec<Route>>()
            };
            let got: Vec<Route> = table.iter().copied().collect();
            proptest::prop_assert_eq!(&got, &reference(now));
            // The stopped search finds each route of the table, and no other.
            for d in 0..32 {
                proptest::prop_assert_eq!(route_to(0, now, &nb, &topo, both_ways, d), table.get(d).copied());
            }
            // One search stopped and resumed for destination after
            // destination, later each time but while nothing it read has
            // expired, answers each as a new search then would, and ends as
            // the table a new search then gives.
            let mut resumed = Search::default();
            let mut at = now;
            for &d in &asks {
                let got = match resumed.find(d) {
                    Some(r) => Some(r),
                    None => resumed.run(0, at, &[&nb], &topo, both_ways, Some(d)),
                };
                proptest::prop_assert_eq!(got, route_to(0, at, &nb, &topo, both_ways, d));
                at = SimTime((at.0 + 700_000).min(resumed.valid_until().0));
            }
            resumed.run(0, at, &[&nb], &topo, both_ways, None);
            proptest::prop_assert!(resumed.is_done());
            proptest::prop_assert_eq!(resumed.into_table(), routes_from(0, at, &nb, &topo, both_ways).0);
            // The table stays right until the expiry it names, and that
            // expiry is a real one (not later than every input's).
            let last = if until == SimTime::NEVER { t(100) } else { until };
            proptest::prop_assert!(last >= now);
            proptest::prop_assert_eq!(&got, &reference(last));
        }
    }
}
