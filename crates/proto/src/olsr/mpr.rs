//! MPR selection by the heuristic of RFC 3626 section 8.3.1, as a pure
//! function of the symmetric neighbourhood.

use std::collections::{BTreeMap, BTreeSet};

use binc_wire::willingness;

use crate::NodeId;

/// Selects the MPR set of node `me`.
///
/// - `n`: the symmetric 1-hop neighbours and their willingness (N).
/// - `two_hop`: pairs (y, z) meaning "z is a symmetric neighbour of y", for
///   y in N, as reported in y's HELLOs.
///
/// N2 is every z reachable through some y in N with willingness other than
/// WILL_NEVER, excluding `me` and the members of N. Ties are broken by the
/// RFC's criteria (willingness, then reachability, then degree D(y)) and
/// finally by the lower node id, so the result is a function of its inputs.
/// The optional redundancy elimination of section 8.3.1 is applied when
/// `remove_redundant` is set.
pub fn select_mprs(
    me: NodeId,
    n: &BTreeMap<NodeId, u8>,
    two_hop: &BTreeSet<(NodeId, NodeId)>,
    remove_redundant: bool,
) -> BTreeSet<NodeId> {
    // Coverage: for each candidate y, the N2 nodes it reaches.
    let mut reach: BTreeMap<NodeId, BTreeSet<NodeId>> = BTreeMap::new();
    // D(y): symmetric neighbours of y, excluding N and me.
    let mut degree: BTreeMap<NodeId, usize> = BTreeMap::new();
    for &(y, z) in two_hop {
        let Some(&will) = n.get(&y) else { continue };
        if z == me || n.contains_key(&z) {
            continue;
        }
        *degree.entry(y).or_default() += 1;
        if will != willingness::NEVER {
            reach.entry(y).or_default().insert(z);
        }
    }
    let n2: BTreeSet<NodeId> = reach.values().flatten().copied().collect();

    // 1. Every WILL_ALWAYS neighbour.
    let mut mprs: BTreeSet<NodeId> = n.iter().filter(|(_, w)| **w == willingness::ALWAYS).map(|(y, _)| *y).collect();
    let mut uncovered: BTreeSet<NodeId> = n2.clone();
    let cover = |mprs: &BTreeSet<NodeId>, uncovered: &mut BTreeSet<NodeId>| {
        for y in mprs {
            if let Some(r) = reach.get(y) {
                for z in r {
                    uncovered.remove(z);
                }
            }
        }
    };
    cover(&mprs, &mut uncovered);

    // 3. Neighbours that are the only way to some N2 node.
    for z in &n2 {
        let via: Vec<NodeId> = reach.iter().filter(|(_, r)| r.contains(z)).map(|(y, _)| *y).collect();
        if let [only] = via.as_slice() {
            mprs.insert(*only);
        }
    }
    cover(&mprs, &mut uncovered);

    // 4. Greedy cover of what is left.
    while !uncovered.is_empty() {
        let best = reach
            .iter()
            .filter(|(y, _)| !mprs.contains(y))
            .map(|(y, r)| (*y, r.intersection(&uncovered).count()))
            .filter(|(_, k)| *k > 0)
            .max_by(|(a, ka), (b, kb)| {
                (n[a], ka, degree.get(a).copied().unwrap_or(0))
                    .cmp(&(n[b], kb, degree.get(b).copied().unwrap_or(0)))
                    .then(b.cmp(a)) // lower id wins a full tie
            });
        let Some((y, _)) = best else { break };
        mprs.insert(y);
        for z in &reach[&y] {
            uncovered.remove(z);
        }
    }

    // 5. Optional: drop MPRs whose coverage others provide, lowest
    //    willingness first (then lowest id).
    if remove_redundant {
        let mut order: Vec<NodeId> = mprs.iter().copied().filter(|y| n[y] != willingness::ALWAYS).collect();
        order.sort_by_key(|y| (n[y], *y));
        for y in order {
            let others_cover = reach.get(&y).is_none_or(|r| {
                r.iter().all(|z| mprs.iter().any(|m| *m != y && reach.get(m).is_some_and(|rm| rm.contains(z))))
            });
            if others_cover {
                mprs.remove(&y);
            }
        }
    }
    mprs
}

#[cfg(test)]
mod tests {
    use super::*;
    use binc_wire::willingness::{ALWAYS, DEFAULT, HIGH, NEVER};

    fn nbrs(list: &[(NodeId, u8)]) -> BTreeMap<NodeId, u8> {
        list.iter().copied().collect()
    }
    fn pairs(list: &[(NodeId, NodeId)]) -> BTreeSet<(NodeId, NodeId)> {
        list.iter().copied().collect()
    }
    fn set(list: &[NodeId]) -> BTreeSet<NodeId> {
        list.iter().copied().collect()
    }

    #[test]
    fn chain_needs_the_middle_node() {
        // 0 - 1 - 2 - 3, computed at 1: N = {0, 2}; 2 reaches 3 (2 also
        // lists 1 itself, which is excluded).
        let n = nbrs(&[(0, DEFAULT), (2, DEFAULT)]);
        let t = pairs(&[(0, 1), (2, 1), (2, 3)]);
        assert_eq!(select_mprs(1, &n, &t, true), set(&[2]));
        // At the end of the chain, 0: N = {1}, N2 = {2}.
        assert_eq!(select_mprs(0, &nbrs(&[(1, DEFAULT)]), &pairs(&[(1, 0), (1, 2)]), true), set(&[1]));
    }

    #[test]
    fn square_picks_one_of_two_equal_paths() {
        // Square 0-1-2-3-0, at 0: N = {1, 3}, both reach 2. Full tie: the
        // lower id.
        let n = nbrs(&[(1, DEFAULT), (3, DEFAULT)]);
        let t = pairs(&[(1, 0), (1, 2), (3, 0), (3, 2)]);
        assert_eq!(select_mprs(0, &n, &t, true), set(&[1]));
        // Higher willingness wins over the id.
        let n = nbrs(&[(1, DEFAULT), (3, HIGH)]);
        assert_eq!(select_mprs(0, &n, &t, true), set(&[3]));
    }

    #[test]
    fn star_centre_and_leaves() {
        // Star with centre 0 and leaves 1..=4, at the centre: no 2-hop
        // neighbours, no MPR.
        let n = nbrs(&[(1, DEFAULT), (2, DEFAULT), (3, DEFAULT), (4, DEFAULT)]);
        let t = pairs(&[(1, 0), (2, 0), (3, 0), (4, 0)]);
        assert_eq!(select_mprs(0, &n, &t, true), set(&[]));
        // At a leaf: the centre covers the three other leaves.
        let t = pairs(&[(0, 1), (0, 2), (0, 3), (0, 4)]);
        assert_eq!(select_mprs(1, &nbrs(&[(0, DEFAULT)]), &t, true), set(&[0]));
    }

    #[test]
    fn two_disjoint_two_hop_sets_need_both() {
        // 0 has neighbours 1 and 2; 1 reaches {10, 11}, 2 reaches {20, 21}.
        let n = nbrs(&[(1, DEFAULT), (2, DEFAULT)]);
        let t = pairs(&[(1, 10), (1, 11), (2, 20), (2, 21), (1, 0), (2, 0)]);
        assert_eq!(select_mprs(0, &n, &t, true), set(&[1, 2]));
    }

    #[test]
    fn greedy_prefers_the_widest_cover_and_drops_redundant_ones() {
        // 1 reaches {10, 11, 12}; 2 reaches {10}; 3 reaches {12, 13}.
        // Step 3: 13 only via 3, 11 only via 1 -> {1, 3}; 2 is not needed.
        let n = nbrs(&[(1, DEFAULT), (2, DEFAULT), (3, DEFAULT)]);
        let t = pairs(&[(1, 10), (1, 11), (1, 12), (2, 10), (3, 12), (3, 13)]);
        assert_eq!(select_mprs(0, &n, &t, true), set(&[1, 3]));
        // 1 reaches {10, 11}, 2 reaches {11, 12}, 3 reaches {10, 11, 12}:
        // nothing is covered by one neighbour alone; greedy takes 3.
        let t = pairs(&[(1, 10), (1, 11), (2, 11), (2, 12), (3, 10), (3, 11), (3, 12)]);
        assert_eq!(select_mprs(0, &n, &t, true), set(&[3]));
    }

    #[test]
    fn willingness_never_and_always() {
        // 1 is WILL_NEVER and the only way to 10: 10 is not in N2 at all.
        let n = nbrs(&[(1, NEVER), (2, DEFAULT)]);
        let t = pairs(&[(1, 10), (2, 20)]);
        assert_eq!(select_mprs(0, &n, &t, true), set(&[2]));
        // 3 is WILL_ALWAYS: always an MPR, even covering nothing, and never
        // removed as redundant; 2 is still needed for 20.
        let n = nbrs(&[(2, DEFAULT), (3, ALWAYS)]);
        let t = pairs(&[(2, 20)]);
        assert_eq!(select_mprs(0, &n, &t, true), set(&[2, 3]));
        // WILL_ALWAYS covering everything makes others redundant.
        let n = nbrs(&[(2, DEFAULT), (3, ALWAYS)]);
        let t = pairs(&[(2, 20), (3, 20)]);
        assert_eq!(select_mprs(0, &n, &t, true), set(&[3]));
    }

    #[test]
    fn two_hop_nodes_that_are_also_neighbours_are_ignored() {
        // 2 is both a neighbour and listed by 1: it is not in N2.
        let n = nbrs(&[(1, DEFAULT), (2, DEFAULT)]);
        let t = pairs(&[(1, 2), (2, 1)]);
        assert_eq!(select_mprs(0, &n, &t, true), set(&[]));
    }
}
