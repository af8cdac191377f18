//! A uniform spatial grid, rebuilt every step, for neighbour queries in
//! O(N log N) build and O(neighbours) query, whatever the extent of the swarm.
//!
//! Nodes are sorted by (cell row, cell column, node id). The cells of one
//! row are contiguous in that order, so a disc query does one binary search
//! per row of cells it touches. There is no dense cell array, so a swarm
//! spread over any area costs memory proportional to N only.

use glam::DVec2;

#[derive(Debug, Clone, Copy)]
struct Entry {
    key: u64,
    node: u32,
    pos: DVec2,
}

/// Spatial index of node positions.
#[derive(Debug, Clone)]
pub struct Grid {
    cell: f64,
    entries: Vec<Entry>,
}

fn cell_coord(x: f64, cell: f64) -> i32 {
    (x / cell).floor().clamp(i32::MIN as f64, i32::MAX as f64) as i32
}

fn key(cx: i32, cy: i32) -> u64 {
    // Flip the sign bit so that unsigned order equals signed order.
    (u64::from(cy as u32 ^ 0x8000_0000) << 32) | u64::from(cx as u32 ^ 0x8000_0000)
}

impl Grid {
    /// An empty grid with square cells of side `cell` m.
    pub fn new(cell: f64) -> Self {
        assert!(cell > 0.0 && cell.is_finite(), "grid cell must be positive");
        Grid { cell, entries: Vec::new() }
    }

    /// Cell side, m.
    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// Replaces the contents with the given nodes and positions.
    pub fn rebuild(&mut self, nodes: impl Iterator<Item = (u32, DVec2)>) {
        let cell = self.cell;
        self.entries.clear();
        self.entries.extend(nodes.map(|(node, pos)| Entry {
            key: key(cell_coord(pos.x, cell), cell_coord(pos.y, cell)),
            node,
            pos,
        }));
        self.entries.sort_unstable_by_key(|e| (e.key, e.node));
    }

    /// Number of indexed nodes.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True if no node is indexed.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Calls `f(node, position, distance)` for every indexed node within
    /// `radius` of `center` (inclusive), in a deterministic order.
    pub fn for_each_within(&self, center: DVec2, radius: f64, mut f: impl FnMut(u32, DVec2, f64)) {
        let r2 = radius * radius;
        let (x0, x1) = (cell_coord(center.x - radius, self.cell), cell_coord(center.x + radius, self.cell));
        let (y0, y1) = (cell_coord(center.y - radius, self.cell), cell_coord(center.y + radius, self.cell));
        for cy in y0..=y1 {
            let lo = key(x0, cy);
            let hi = key(x1, cy);
            let start = self.entries.partition_point(|e| e.key < lo);
            for e in &self.entries[start..] {
                if e.key > hi {
                    break;
                }
                let d2 = e.pos.distance_squared(center);
                if d2 <= r2 {
                    f(e.node, e.pos, d2.sqrt());
                }
            }
        }
    }

    /// Calls `f(a, b, distance)` once for every unordered pair of indexed
    /// nodes within `radius` of each other, with `a < b`.
    pub fn for_each_pair_within(&self, radius: f64, mut f: impl FnMut(u32, u32, f64)) {
        for e in &self.entries {
            self.for_each_within(e.pos, radius, |other, _, d| {
                if other > e.node {
                    f(e.node, other, d);
                }
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn query_matches_brute_force(
            pts in proptest::collection::vec((-2000.0f64..2000.0, -2000.0f64..2000.0), 0..120),
            cx in -2000.0f64..2000.0, cy in -2000.0f64..2000.0,
            radius in 0.0f64..900.0, cell in 10.0f64..500.0,
        ) {
            let mut g = Grid::new(cell);
            g.rebuild(pts.iter().enumerate().map(|(i, &(x, y))| (i as u32, DVec2::new(x, y))));
            let c = DVec2::new(cx, cy);
            let mut got = Vec::new();
            g.for_each_within(c, radius, |n, _, _| got.push(n));
            got.sort();
            let want: Vec<u32> = pts.iter().enumerate()
                .filter(|(_, p)| DVec2::new(p.0, p.1).distance(c) <= radius)
                .map(|(i, _)| i as u32).collect();
            prop_assert_eq!(got, want);

            let mut pairs = Vec::new();
            g.for_each_pair_within(radius, |a, b, _| pairs.push((a, b)));
            pairs.sort();
            let mut want = Vec::new();
            for i in 0..pts.len() {
                for j in i + 1..pts.len() {
                    let (a, b) = (DVec2::from(pts[i]), DVec2::from(pts[j]));
                    if a.distance(b) <= radius {
                        want.push((i as u32, j as u32));
                    }
                }
            }
            prop_assert_eq!(pairs, want);
        }
    }

    #[test]
    fn negative_coordinates_and_far_apart_nodes() {
        let mut g = Grid::new(200.0);
        g.rebuild([(0, DVec2::new(-1.0, -1.0)), (1, DVec2::new(1.0, 1.0)), (2, DVec2::new(1e9, -1e9))].into_iter());
        let mut got = Vec::new();
        g.for_each_within(DVec2::ZERO, 5.0, |n, _, _| got.push(n));
        assert_eq!(got, vec![0, 1]);
    }
}
