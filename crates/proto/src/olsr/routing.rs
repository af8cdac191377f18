//! Routing table calculation of RFC 3626 section 10, as a pure function.

use std::collections::{BTreeMap, BTreeSet};

use binc_wire::willingness;

use super::state::Neighbourhood;
use crate::{NodeId, Route, SimTime};

/// The routing table of `me` from a neighbourhood and topology edges valid
/// at `now`, and the time at which the first tuple it used expires (when
/// the table must be recomputed even if no message changes anything).
pub fn routes_from(
    me: NodeId,
    now: SimTime,
    nb: &Neighbourhood,
    topology: impl Iterator<Item = ((NodeId, NodeId), SimTime)>,
) -> (BTreeMap<NodeId, Route>, SimTime) {
    let mut valid_until = SimTime::NEVER;
    let mut sym = BTreeSet::new();
    for (n, l) in nb.links.iter().filter(|(_, l)| l.sym_time >= now) {
        valid_until = valid_until.min(l.sym_time);
        sym.insert(*n);
    }
    let mut two_hop = BTreeSet::new();
    for (&(via, z), &t) in &nb.two_hop {
        if t >= now && sym.contains(&via) && nb.neighbours.get(&via) != Some(&willingness::NEVER) {
            valid_until = valid_until.min(t);
            two_hop.insert((via, z));
        }
    }
    let mut edges = BTreeSet::new();
    for (k, t) in topology {
        valid_until = valid_until.min(t);
        edges.insert(k);
    }
    (compute_routes(me, &sym, &two_hop, &edges), valid_until)
}

/// Computes the routing table of `me` from its symmetric neighbours, its
/// 2-hop pairs (via, two_hop) with `via` symmetric and not WILL_NEVER, and
/// its topology set (last, dest). Entries are found in rounds of increasing
/// hop count (section 10, steps 2-3, topology edges used from 2-hop
/// destinations on); within a round, the lowest-id
/// predecessor wins, so the table is a function of its inputs. Every route
/// has the minimal hop count over the known links.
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
}
