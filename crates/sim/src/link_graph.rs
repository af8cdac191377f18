//! The short-channel links the protocols themselves hold: a link a-b is in
//! the graph when both a and b have the other as a symmetric neighbour
//! (RFC 3626 section 4.3, N_status = SYM), which is what routing over it
//! needs. Rebuilt at each sample from every node's link set, in one
//! compressed adjacency (no allocation per node once warm).

/// Every node's symmetric short-channel neighbours, by id.
#[derive(Debug, Clone, Default)]
pub struct LinkGraph {
    /// `targets[offsets[a]..offsets[a + 1]]`: node a's neighbours, sorted.
    offsets: Vec<u32>,
    targets: Vec<u32>,
}

impl LinkGraph {
    /// Rebuilds the graph of `n` nodes; `fill(a, out)` appends node a's
    /// symmetric neighbours to `out` (in any order).
    pub fn rebuild(&mut self, n: usize, mut fill: impl FnMut(u32, &mut Vec<u32>)) {
        self.offsets.clear();
        self.targets.clear();
        self.offsets.push(0);
        for a in 0..n as u32 {
            let start = self.targets.len();
            fill(a, &mut self.targets);
            self.targets[start..].sort_unstable();
            self.offsets.push(self.targets.len() as u32);
        }
    }

    /// Whether the graph holds no node.
    pub fn is_empty(&self) -> bool {
        self.offsets.len() < 2
    }

    fn listed(&self, a: u32) -> &[u32] {
        let a = a as usize;
        match (self.offsets.get(a), self.offsets.get(a + 1)) {
            (Some(&s), Some(&e)) => &self.targets[s as usize..e as usize],
            _ => &[],
        }
    }

    /// Whether a and b each hold the other as a symmetric neighbour.
    pub fn linked(&self, a: u32, b: u32) -> bool {
        self.listed(a).binary_search(&b).is_ok() && self.listed(b).binary_search(&a).is_ok()
    }

    /// The nodes linked to `a` both ways.
    pub fn neighbours(&self, a: u32) -> impl Iterator<Item = u32> + '_ {
        self.listed(a).iter().copied().filter(move |&b| self.linked(b, a))
    }

    /// Whether `m` is within two links of `head`.
    pub fn within_two(&self, head: u32, m: u32) -> bool {
        head == m || self.linked(head, m) || self.neighbours(head).any(|b| self.linked(b, m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_link_counts_only_when_both_ends_hold_it() {
        // 0-1 and 1-2 both ways; 2 lists 3 but 3 does not list 2.
        let lists: [&[u32]; 4] = [&[1], &[2, 0], &[1, 3], &[]];
        let mut g = LinkGraph::default();
        g.rebuild(4, |a, out| out.extend_from_slice(lists[a as usize]));
        assert!(g.linked(0, 1) && g.linked(1, 0));
        assert!(!g.linked(2, 3), "a one-sided link is not a link");
        assert!(g.within_two(0, 2));
        assert!(!g.within_two(0, 3));
        assert!(!g.within_two(1, 3));
        assert!(g.within_two(2, 2));
        assert!(!g.linked(0, 9), "a node beyond the graph has no links");
    }
}
