//! Clustering with size limitation (Section IV-B-2) and maintenance
//! (IV-B-3): the role of a node and the pure decisions that change it.

use crate::{NodeId, SimTime};

/// A node's place in the hierarchy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Not in a cluster; waiting for a CMN or for its own election. `round`
    /// started at `since`.
    Unclustered {
        /// Clustering round (1 = the first).
        round: u8,
        /// When the round started.
        since: SimTime,
    },
    /// Member of `head`'s cluster, `hops` away from it.
    Member {
        /// The cluster head.
        head: NodeId,
        /// 1 or 2.
        hops: u8,
        /// Last CMN heard from the head.
        last_cmn: SimTime,
    },
    /// Cluster head, elected in `round`.
    Head {
        /// The round of the election.
        round: u8,
        /// When it became head.
        since: SimTime,
    },
}

impl Role {
    /// The head of the node's cluster (itself for a head).
    pub fn head(&self, me: NodeId) -> Option<NodeId> {
        match *self {
            Role::Unclustered { .. } => None,
            Role::Member { head, .. } => Some(head),
            Role::Head { .. } => Some(me),
        }
    }

    /// Whether the node is a head.
    pub fn is_head(&self) -> bool {
        matches!(self, Role::Head { .. })
    }
}

/// The election rule: a node becomes head when it has the highest
/// connectivity degree among the unclustered nodes of its 2-hop
/// neighbourhood; ties go to the lower node id. `candidates` are the
/// (node, degree) pairs of those unclustered neighbours.
pub fn wins_election(me: NodeId, degree: u16, candidates: impl IntoIterator<Item = (NodeId, u16)>) -> bool {
    candidates.into_iter().all(|(n, d)| n == me || (degree, std::cmp::Reverse(me)) > (d, std::cmp::Reverse(n)))
}

/// The merging rule: of two heads within 2 hops of each other, the one with
/// the lower degree steps down (ties: the higher id steps down).
pub fn steps_down(me: NodeId, my_degree: u16, other: NodeId, other_degree: u16) -> bool {
    (my_degree, std::cmp::Reverse(me)) < (other_degree, std::cmp::Reverse(other))
}

/// The overlapping rule: a member hearing another head switches to it only
/// if it is strictly nearer in hops.
pub fn switches_to(current_hops: u8, other_hops: u8) -> bool {
    other_hops < current_hops
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn election_highest_degree_then_lowest_id() {
        assert!(wins_election(5, 4, [(1, 3), (7, 4), (9, 2)]));
        assert!(!wins_election(5, 4, [(1, 4)]), "an equal degree with a lower id wins");
        assert!(!wins_election(5, 4, [(8, 6)]));
        assert!(wins_election(5, 0, []), "an isolated node heads its own cluster");
        assert!(wins_election(5, 2, [(5, 9)]), "its own entry does not count");
    }

    #[test]
    fn merging_and_overlapping() {
        assert!(steps_down(3, 2, 8, 5));
        assert!(!steps_down(8, 5, 3, 2));
        assert!(steps_down(8, 4, 3, 4), "equal degree: the higher id steps down");
        assert!(!steps_down(3, 4, 8, 4));
        assert!(switches_to(2, 1));
        assert!(!switches_to(1, 1), "a tie stays put");
        assert!(!switches_to(1, 2));
    }
}
