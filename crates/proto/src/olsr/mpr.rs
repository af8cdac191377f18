//! MPR selection by the heuristic of RFC 3626 section 8.3.1, as a pure
//! function of the symmetric neighbourhood.

use std::collections::BTreeSet;

use binc_wire::willingness;

use crate::NodeId;

/// Selects the MPR set of node `me`.
///
/// - `n`: the symmetric 1-hop neighbours and their willingness (N), by
///   increasing id, each once.
/// - `two_hop`: pairs (y, z) meaning "z is a symmetric neighbour of y", for
///   y in N, as reported in y's HELLOs, in increasing order, each once.
///
/// N2 is every z reachable through some y in N with willingness other than
/// WILL_NEVER, excluding `me` and the members of N. Ties are broken by the
/// RFC's criteria (willingness, then reachability, then degree D(y)) and
/// finally by the lower node id, so the result is a function of its inputs.
/// The optional redundancy elimination of section 8.3.1 is applied when
/// `remove_redundant` is set.
///
/// The sets are dense arrays: neighbours and N2 nodes are numbered by
/// rank, and each neighbour's coverage is a run of N2 ranks.
pub fn select_mprs(
    me: NodeId,
    n: &[(NodeId, u8)],
    two_hop: &[(NodeId, NodeId)],
    remove_redundant: bool,
) -> BTreeSet<NodeId> {
    debug_assert!(n.windows(2).all(|w| w[0].0 < w[1].0));
    debug_assert!(two_hop.windows(2).all(|w| w[0] < w[1]));
    let rank = |y: NodeId| n.binary_search_by_key(&y, |e| e.0).ok();
    let strict_two_hop = |z: NodeId| z != me && rank(z).is_none();
    // D(y): symmetric neighbours of y, excluding N and me. Coverage: the
    // N2 nodes a neighbour with willingness other than WILL_NEVER reaches.
    let mut degree = vec![0u32; n.len()];
    let mut pairs: Vec<(usize, NodeId)> = Vec::with_capacity(two_hop.len());
    for &(y, z) in two_hop {
        let Some(i) = rank(y) else { continue };
        if !strict_two_hop(z) {
            continue;
        }
        degree[i] += 1;
        if n[i].1 != willingness::NEVER {
            pairs.push((i, z));
        }
    }
    let mut n2: Vec<NodeId> = pairs.iter().map(|p| p.1).collect();
    n2.sort_unstable();
    n2.dedup();
    // Coverage runs, in neighbour order (the pairs come sorted by y).
    let mut cover: Vec<u32> = Vec::with_capacity(pairs.len());
    let mut span = vec![(0u32, 0u32); n.len()];
    for (k, &(i, z)) in pairs.iter().enumerate() {
        if k == 0 || pairs[k - 1].0 != i {
            span[i].0 = cover.len() as u32;
        }
        cover.push(n2.binary_search(&z).expect("z is in N2") as u32);
        span[i].1 = cover.len() as u32;
    }
    let reach = |i: usize| &cover[span[i].0 as usize..span[i].1 as usize];

    let mut is_mpr = vec![false; n.len()];
    let mut uncovered = vec![true; n2.len()];
    let mut left = n2.len();
    let take = |i: usize, is_mpr: &mut [bool], uncovered: &mut [bool], left: &mut usize| {
        is_mpr[i] = true;
        for &j in reach(i) {
            if std::mem::take(&mut uncovered[j as usize]) {
                *left -= 1;
            }
        }
    };
    // 1. Every WILL_ALWAYS neighbour.
    for (i, _) in n.iter().enumerate().filter(|(_, e)| e.1 == willingness::ALWAYS) {
        take(i, &mut is_mpr, &mut uncovered, &mut left);
    }
    // 3. Neighbours that are the only way to some N2 node.
    let mut via_count = vec![0u32; n2.len()];
    let mut only = vec![0usize; n2.len()];
    for i in 0..n.len() {
        for &j in reach(i) {
            via_count[j as usize] += 1;
            only[j as usize] = i;
        }
    }
    for j in 0..n2.len() {
        if via_count[j] == 1 {
            take(only[j], &mut is_mpr, &mut uncovered, &mut left);
        }
    }
    // 4. Greedy cover of what is left: the largest (willingness,
    //    reachability, D(y)); in a full tie the lower id, which comes
    //    first.
    while left > 0 {
        let mut best: Option<(usize, (u8, usize, u32))> = None;
        for i in 0..n.len() {
            if is_mpr[i] {
                continue;
            }
            let k = reach(i).iter().filter(|&&j| uncovered[j as usize]).count();
            let key = (n[i].1, k, degree[i]);
            if k > 0 && best.is_none_or(|(_, b)| key > b) {
                best = Some((i, key));
            }
        }
        let Some((i, _)) = best else { break };
        take(i, &mut is_mpr, &mut uncovered, &mut left);
    }

    // 5. Optional: drop MPRs whose coverage others provide, lowest
    //    willingness first (then lowest id).
    if remove_redundant {
        let mut mpr_count = vec![0u32; n2.len()];
        for i in (0..n.len()).filter(|&i| is_mpr[i]) {
            for &j in reach(i) {
                mpr_count[j as usize] += 1;
            }
        }
        let mut order: Vec<usize> = (0..n.len()).filter(|&i| is_mpr[i] && n[i].1 != willingness::ALWAYS).collect();
        order.sort_by_key(|&i| (n[i].1, n[i].0));
        for i in order {
            if reach(i).iter().all(|&j| mpr_count[j as usize] >= 2) {
                is_mpr[i] = false;
                for &j in reach(i) {
                    mpr_count[j as usize] -= 1;
                }
            }
        }
    }
    (0..n.len()).filter(|&i| is_mpr[i]).map(|i| n[i].0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use binc_wire::willingness::{ALWAYS, DEFAULT, HIGH, NEVER};
    use std::collections::BTreeMap;

    fn nbrs(list: &[(NodeId, u8)]) -> Vec<(NodeId, u8)> {
        let mut v = list.to_vec();
        v.sort_unstable();
        v
    }
    fn pairs(list: &[(NodeId, NodeId)]) -> Vec<(NodeId, NodeId)> {
        let mut v = list.to_vec();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// The selection as it was first written, over ordered sets: the
    /// dense version must agree with it on every input.
    fn reference(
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
        let mut mprs: BTreeSet<NodeId> =
            n.iter().filter(|(_, w)| **w == willingness::ALWAYS).map(|(y, _)| *y).collect();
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

    proptest::proptest! {
        #[test]
        fn dense_selection_is_the_reference(
            n in proptest::collection::btree_map(1u32..14, proptest::sample::select(vec![NEVER, 1, DEFAULT, HIGH, ALWAYS]), 0..10),
            two_hop in proptest::collection::btree_set((0u32..14, 0u32..24), 0..60),
            remove_redundant in proptest::bool::ANY,
        ) {
            let dense_n: Vec<(NodeId, u8)> = n.iter().map(|(a, b)| (*a, *b)).collect();
            let dense_t: Vec<(NodeId, NodeId)> = two_hop.iter().copied().collect();
            proptest::prop_assert_eq!(
                select_mprs(0, &dense_n, &dense_t, remove_redundant),
                reference(0, &n, &two_hop, remove_redundant)
            );
        }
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
