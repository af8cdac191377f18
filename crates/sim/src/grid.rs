//! A uniform spatial grid, rebuilt every step, for neighbour queries in
//! O(N log N) build and O(neighbours) query, whatever the extent of the swarm.
//! A rebuild from positions ([`Grid::rebuild_positions`]) starts from the
//! previous order, which the nodes have barely left in one step, so its
//! sort costs about O(N).
//!
//! Nodes are sorted by (cell row, cell column, node id). The cells of one
//! row are contiguous in that order, so a disc query does one binary search
//! per row of cells it touches. There is no dense cell array, so a swarm
//! spread over any area costs memory proportional to N only.
//!
//! `CellMap` is the grid initial placement fills one node at a time
//! (scenario.rs: the minimum spacing and the braking rule).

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
    /// Scratch of [`Grid::rebuild_positions`]: which nodes are indexed.
    present: Vec<bool>,
}

/// `floor(x / cell)` clamped to the i32 range (NaN: 0), without a call to
/// the library's `floor`: the saturating truncation, one lower when it
/// rounded a negative quotient up.
fn cell_coord(x: f64, cell: f64) -> i32 {
    let q = x / cell;
    let t = q as i32;
    if t != i32::MIN && f64::from(t) > q { t - 1 } else { t }
}

fn key(cx: i32, cy: i32) -> u64 {
    // Flip the sign bit so that unsigned order equals signed order.
    (u64::from(cy as u32 ^ 0x8000_0000) << 32) | u64::from(cx as u32 ^ 0x8000_0000)
}

/// Sorts nearly sorted entries by (key, node) with at most `budget` moves
/// (the order of a step ago, which few nodes have left); false, leaving
/// them some permutation, when they needed more.
fn insertion_sort(entries: &mut [Entry], mut budget: usize) -> bool {
    for i in 1..entries.len() {
        let e = entries[i];
        let mut j = i;
        while j > 0 && (entries[j - 1].key, entries[j - 1].node) > (e.key, e.node) {
            if budget == 0 {
                entries[j] = e;
                return false;
            }
            budget -= 1;
            entries[j] = entries[j - 1];
            j -= 1;
        }
        entries[j] = e;
    }
    true
}

impl Grid {
    /// An empty grid with square cells of side `cell` m.
    pub fn new(cell: f64) -> Self {
        assert!(cell > 0.0 && cell.is_finite(), "grid cell must be positive");
        Grid { cell, entries: Vec::new(), present: Vec::new() }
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

    /// Replaces the contents with the nodes `i` of `pos` for which
    /// `include(i)` holds, at `pos[i]`: the same grid as [`Grid::rebuild`]
    /// of those nodes, sorted from the previous order (a run-adaptive sort
    /// of nearly sorted keys). The (cell, node) keys are distinct, so the
    /// order is the same whatever the sort.
    pub fn rebuild_positions(&mut self, pos: &[DVec2], include: impl Fn(usize) -> bool) {
        let cell = self.cell;
        let present = &mut self.present;
        present.clear();
        present.resize(pos.len(), false);
        self.entries.retain_mut(|e| {
            let i = e.node as usize;
            if i < pos.len() && include(i) {
                present[i] = true;
                e.pos = pos[i];
                e.key = key(cell_coord(e.pos.x, cell), cell_coord(e.pos.y, cell));
                true
            } else {
                false
            }
        });
        for (i, p) in pos.iter().enumerate() {
            if !present[i] && include(i) {
                self.entries.push(Entry {
                    key: key(cell_coord(p.x, cell), cell_coord(p.y, cell)),
                    node: i as u32,
                    pos: *p,
                });
            }
        }
        if !insertion_sort(&mut self.entries, 4 * pos.len() + 64) {
            self.entries.sort_unstable_by_key(|e| (e.key, e.node));
        }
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
    /// nodes within `radius` of each other, with `a < b`, in a deterministic
    /// order: by the first node's place in the grid, then as
    /// [`Grid::for_each_within`] visits the second.
    pub fn for_each_pair_within(&self, radius: f64, mut f: impl FnMut(u32, u32, f64)) {
        if radius.is_nan() || radius > self.cell {
            // Queries may span more than the three rows and columns around
            // a node's cell: one binary search per row.
            for e in &self.entries {
                self.for_each_within(e.pos, radius, |other, _, d| {
                    if other > e.node {
                        f(e.node, other, d);
                    }
                });
            }
            return;
        }
        let r2 = radius * radius;
        // cursor[k]: the first entry at or after cell (cx - 1, cy + k - 1) of
        // the current entry's cell (cx, cy). Those cells only grow as the
        // entries are walked in order, so each cursor only moves forward.
        let mut cursor = [0usize; 3];
        let mut cell_key = None;
        for e in &self.entries {
            let c = e.pos;
            let (cx, cy) = (cell_coord(c.x, self.cell), cell_coord(c.y, self.cell));
            let (x0, x1) = (cell_coord(c.x - radius, self.cell), cell_coord(c.x + radius, self.cell));
            let (y0, y1) = (cell_coord(c.y - radius, self.cell), cell_coord(c.y + radius, self.cell));
            let near = cx > i32::MIN + 1
                && cy > i32::MIN + 1
                && cy < i32::MAX - 1
                && x0 >= cx - 1
                && y0 >= cy - 1
                && y1 <= cy + 1;
            if !near {
                self.for_each_within(c, radius, |other, _, d| {
                    if other > e.node {
                        f(e.node, other, d);
                    }
                });
                continue;
            }
            if cell_key != Some(e.key) {
                cell_key = Some(e.key);
                for (k, cur) in cursor.iter_mut().enumerate() {
                    let lo = key(cx - 1, cy + k as i32 - 1);
                    while *cur < self.entries.len() && self.entries[*cur].key < lo {
                        *cur += 1;
                    }
                }
            }
            for cy2 in y0..=y1 {
                let lo = key(x0, cy2);
                let hi = key(x1, cy2);
                let mut start = cursor[(cy2 - cy + 1) as usize];
                while start < self.entries.len() && self.entries[start].key < lo {
                    start += 1;
                }
                for o in &self.entries[start..] {
                    if o.key > hi {
                        break;
                    }
                    let d2 = o.pos.distance_squared(c);
                    if d2 <= r2 && o.node > e.node {
                        f(e.node, o.node, d2.sqrt());
                    }
                }
            }
        }
    }
}

/// Points placed one at a time, each with a payload, in square cells of
/// side `cell` keyed by their floored coordinates: what initial placement
/// queries between two inserts, where [`Grid`], built whole, would have to
/// be rebuilt for every node. The 3 x 3 cells around a point hold every
/// placed point within `cell` of it.
#[derive(Debug, Clone)]
pub(crate) struct CellMap<T> {
    cell: f64,
    cells: std::collections::HashMap<(i64, i64), Vec<T>>,
}

impl<T> CellMap<T> {
    /// An empty map with square cells of side `cell` m.
    pub fn new(cell: f64) -> CellMap<T> {
        CellMap { cell, cells: std::collections::HashMap::new() }
    }

    fn key(&self, p: DVec2) -> (i64, i64) {
        ((p.x / self.cell).floor() as i64, (p.y / self.cell).floor() as i64)
    }

    /// Places `item` at `p`.
    pub fn insert(&mut self, p: DVec2, item: T) {
        let k = self.key(p);
        self.cells.entry(k).or_default().push(item);
    }

    /// The items placed in the 3 x 3 cells around `p`.
    pub fn near(&self, p: DVec2) -> impl Iterator<Item = &T> {
        let (cx, cy) = self.key(p);
        (-1..=1).flat_map(move |dx| (-1..=1).filter_map(move |dy| self.cells.get(&(cx + dx, cy + dy)))).flatten()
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

        /// A rebuild from positions, after any earlier contents, is the
        /// grid a fresh rebuild makes: the same visiting order of queries
        /// and pairs.
        #[test]
        fn rebuild_from_previous_order_is_a_fresh_rebuild(
            a in proptest::collection::vec((-900.0f64..900.0, -900.0f64..900.0), 0..80),
            b in proptest::collection::vec((-900.0f64..900.0, -900.0f64..900.0), 0..80),
            keep in proptest::collection::vec(proptest::bool::ANY, 80),
            radius in 0.0f64..400.0, cell in 10.0f64..300.0,
        ) {
            let pa: Vec<DVec2> = a.iter().map(|&p| DVec2::from(p)).collect();
            let pb: Vec<DVec2> = b.iter().map(|&p| DVec2::from(p)).collect();
            let mut g = Grid::new(cell);
            g.rebuild_positions(&pa, |_| true);
            g.rebuild_positions(&pb, |i| keep[i]);
            let mut fresh = Grid::new(cell);
            fresh.rebuild(pb.iter().enumerate().filter(|(i, _)| keep[*i]).map(|(i, p)| (i as u32, *p)));
            let pairs = |g: &Grid| {
                let mut v = Vec::new();
                g.for_each_pair_within(radius, |x, y, d| v.push((x, y, d.to_bits())));
                v
            };
            prop_assert_eq!(pairs(&g), pairs(&fresh));
            for c in pb.iter().take(5) {
                let (mut x, mut y) = (Vec::new(), Vec::new());
                g.for_each_within(*c, radius, |n, _, d| x.push((n, d.to_bits())));
                fresh.for_each_within(*c, radius, |n, _, d| y.push((n, d.to_bits())));
                prop_assert_eq!(x, y);
            }
        }

        /// The pair walk visits pairs in the order of one disc query per
        /// node, whatever the radius relative to the cell.
        #[test]
        fn pair_walk_order_matches_disc_queries(
            pts in proptest::collection::vec((-600.0f64..600.0, -600.0f64..600.0), 0..100),
            radius in 0.0f64..300.0, cell in 10.0f64..300.0,
        ) {
            let mut g = Grid::new(cell);
            g.rebuild(pts.iter().enumerate().map(|(i, &p)| (i as u32, DVec2::from(p))));
            let mut got = Vec::new();
            g.for_each_pair_within(radius, |a, b, d| got.push((a, b, d.to_bits())));
            let mut want = Vec::new();
            for e in &g.entries {
                g.for_each_within(e.pos, radius, |o, _, d| if o > e.node { want.push((e.node, o, d.to_bits())) });
            }
            prop_assert_eq!(got, want);
        }
    }

    #[test]
    fn cell_coordinates_are_the_clamped_floor() {
        let floor = |x: f64, c: f64| (x / c).floor().clamp(i32::MIN as f64, i32::MAX as f64) as i32;
        let xs = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            199.999,
            -199.999,
            200.0,
            -200.0,
            1e12,
            -1e12,
            4.3e11,
            -4.3e11,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            -2147483648.5,
            -2147483647.5,
            2147483647.5,
        ];
        for x in xs {
            for c in [1.0, 0.1, 200.0, 607.3] {
                assert_eq!(cell_coord(x, c), floor(x, c), "x {x} cell {c}");
            }
        }
        let mut rng = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..100_000 {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            let x = f64::from_bits(rng);
            assert_eq!(cell_coord(x, 1.0), floor(x, 1.0), "x {x}");
            let y = (rng as i64 % 10_000_000) as f64 / 1000.0;
            assert_eq!(cell_coord(y, 0.7), floor(y, 0.7), "y {y}");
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
