//! Cluster metrics: what the hierarchy looks like over time, measured from
//! what each node's protocol says of itself, and the true hop distance of
//! members from their heads.

use std::collections::{BTreeMap, VecDeque};

use binc_proto::{ClusterRole, ClusterView, Protocol, SimTime};
use glam::DVec2;
use serde::Serialize;

use crate::grid::Grid;
use crate::link_graph::LinkGraph;
use binc_control::starling::{Group, Pattern, neighbour_groups};

/// The average radial difference (the edge-to-edge gap
/// `|D_mk| - R_m - R_k` between neighbouring formations) from true
/// positions: each formation's centre is its UAVs' mean position, its
/// radius the largest distance of one of them from it, its heading their
/// mean velocity (toward `destination` at rest); its neighbours are the
/// nearest formation in each of its 5 observed sectors among those whose
/// centres are within `range`. Returns the mean over (formation,
/// neighbour) pairs and their number.
pub fn radial_difference(
    formations: &BTreeMap<u32, Vec<u32>>,
    pos: &[DVec2],
    vel: &[DVec2],
    range: f64,
    destination: DVec2,
) -> (Option<f64>, usize) {
    let groups: Vec<(Group, DVec2)> = formations
        .iter()
        .map(|(&h, ms)| {
            let k = ms.len() as f64;
            let center = ms.iter().map(|&m| pos[m as usize]).sum::<DVec2>() / k;
            let radius = ms.iter().map(|&m| pos[m as usize].distance(center)).fold(0.0, f64::max);
            let velocity = ms.iter().map(|&m| vel[m as usize]).sum::<DVec2>() / k;
            let heading = velocity.try_normalize().unwrap_or_else(|| (destination - center).normalize_or_zero());
            (Group { id: h, center, radius, velocity }, heading)
        })
        .collect();
    let mut grid = Grid::new(range);
    grid.rebuild(groups.iter().enumerate().map(|(i, (g, _))| (i as u32, g.center)));
    let mut near = Vec::new();
    let (mut sum, mut pairs) = (0.0, 0usize);
    for (me, heading) in &groups {
        near.clear();
        grid.for_each_within(me.center, range, |j, _, _| near.push(groups[j as usize].0));
        for k in neighbour_groups(me, *heading, &near) {
            sum += k.center.distance(me.center) - me.radius - k.radius;
            pairs += 1;
        }
    }
    ((pairs > 0).then(|| sum / pairs as f64), pairs)
}

/// One change in a node's place in the hierarchy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClusterEvent {
    /// The node.
    pub node: u32,
    /// Role before.
    pub old_role: ClusterRole,
    /// Role after.
    pub new_role: ClusterRole,
    /// Head before.
    pub old_head: Option<u32>,
    /// Head after.
    pub new_head: Option<u32>,
}

/// Running cluster statistics.
#[derive(Debug, Clone, Default)]
pub struct ClusterTracker {
    prev: Vec<Option<ClusterView>>,
    /// The last head each node had (kept while it is unclustered).
    last_head: Vec<Option<u32>>,
    switches: Vec<u32>,
    head_changes: u64,
    role_changes: u64,
    samples: u64,
    sum_clusters: f64,
    max_hops_seen: u8,
    /// Members summed over samples, and of those, members more than two
    /// hops from their head.
    member_samples: u64,
    beyond_samples: u64,
    /// Of those, members more than two links from their head on the
    /// links the protocols hold.
    beyond_link_samples: u64,
    peak_clusters: usize,
    leader_changes: u64,
    /// Headships that ended: their number and summed length, s.
    headships_ended: u64,
    headship_s: f64,
    /// With more than two levels, at the last observation: heads that are
    /// tier heads, and heads in no tier cluster.
    tiers_now: Option<(usize, usize)>,
    /// Those summed over samples.
    tier_heads_sum: u64,
    untiered_heads_sum: u64,
    heads_sum: u64,
}

/// Cluster state at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ClusterSample {
    /// Cluster heads.
    pub clusters: usize,
    /// Nodes in no cluster.
    pub unclustered: usize,
    /// Mean UAVs per cluster, head included.
    pub mean_cluster_size: f64,
    /// Largest cluster.
    pub max_cluster_size: usize,
    /// Members whose head is no longer a head (waiting out
    /// MAX_WAITING_TIME); not counted in any cluster.
    pub detached: usize,
    /// Largest true hop distance (short-channel disk graph) of a member
    /// from its head; 5 means "more than 4".
    pub max_head_hops: u8,
    /// Members more than two true hops from their head (the cluster
    /// invariant broken).
    pub members_beyond_two_hops: usize,
    /// Members more than two links from their head on the links the
    /// protocols hold ([`LinkGraph`]: symmetric at both ends), the graph
    /// routing uses.
    pub members_beyond_two_link_hops: usize,
    /// Cluster switches so far (all nodes).
    pub cumulative_switches: u64,
    /// Times a head named a different leader, so far.
    pub cumulative_leader_changes: u64,
    /// Heads in the collective pattern.
    pub collective: usize,
    /// Heads in the evasion pattern.
    pub evasion: usize,
    /// Heads in the local-following pattern.
    pub following: usize,
    /// Mean edge-to-edge gap `|D_mk| - R_m - R_k` between neighbouring
    /// formations, m (true positions; see [`radial_difference`]); `None`
    /// when no formation has a neighbour.
    pub mean_radial_difference_m: Option<f64>,
    /// Neighbouring formation pairs the mean is over.
    pub radial_pairs: usize,
}

/// The clustering section of summary.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClusterSummary {
    /// Clusters at the end.
    pub final_clusters: usize,
    /// Clusters averaged over samples.
    pub mean_clusters: f64,
    /// Most clusters at any sample.
    pub peak_clusters: usize,
    /// Unclustered nodes at the end.
    pub final_unclustered: usize,
    /// Mean cluster size at the end.
    pub final_mean_cluster_size: f64,
    /// Largest cluster at the end.
    pub final_max_cluster_size: usize,
    /// Times a node's head changed after it first joined a cluster.
    pub cluster_switches: u64,
    /// cluster_switches / N.
    pub cluster_switches_per_node: f64,
    /// cluster_switches / mean_clusters (the paper's "averaged over clusters").
    pub cluster_switches_per_cluster: f64,
    /// Nodes becoming or ceasing to be heads.
    pub head_changes: u64,
    /// All role changes.
    pub role_changes: u64,
    /// Times a head named a different formation leader.
    pub leader_changes: u64,
    /// Largest true head-to-member hop distance seen at any sample (5 =
    /// more than 4).
    pub max_head_hops_seen: u8,
    /// Share of member-samples (member-seconds at a 1 s sample interval)
    /// spent more than two true hops from the own head.
    pub member_time_beyond_two_hops_share: f64,
    /// The same on the links the protocols hold ([`LinkGraph`]).
    pub member_time_beyond_two_link_hops_share: f64,
    /// Mean time a node stayed head, s: every headship of the run, those
    /// still on at the end counted to the end.
    pub mean_head_lifetime_s: f64,
    /// With more than two levels (`network.binc_levels`): tier heads,
    /// averaged over samples; absent with two.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_tier_heads: Option<f64>,
    /// With more than two levels: the share of head-samples in which the
    /// head was in no tier cluster (a new head, before its tier round).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub head_time_without_tier_head_share: Option<f64>,
}

impl ClusterTracker {
    /// A tracker for `n` nodes.
    pub fn new(n: usize) -> Self {
        ClusterTracker { prev: vec![None; n], last_head: vec![None; n], switches: vec![0; n], ..Default::default() }
    }

    /// Compares every node's view with the last one; returns the changes.
    /// A node that is not `up` (a fault holds it down) is in no cluster.
    pub fn observe(
        &mut self,
        now: SimTime,
        protocols: &[Box<dyn Protocol>],
        up: &dyn Fn(u32) -> bool,
    ) -> Vec<ClusterEvent> {
        let mut events = Vec::new();
        let (mut tier_heads, mut untiered, mut tiered) = (0, 0, false);
        for (i, p) in protocols.iter().enumerate() {
            let Some(v) = p.cluster() else { continue };
            if let Some(t) = p.tier_head() {
                tiered = true;
                tier_heads += usize::from(t == i as u32);
            } else if v.role == ClusterRole::Head && p.tiered() {
                tiered = true;
                untiered += 1;
            }
            let was_head = self.prev[i].filter(|o| o.role == ClusterRole::Head);
            if let Some(o) = was_head
                && (!up(i as u32) || v.role != ClusterRole::Head || v.since != o.since)
            {
                self.headships_ended += 1;
                self.headship_s += now.saturating_since(o.since).as_secs_f64();
            }
            if !up(i as u32) {
                self.prev[i] = None;
                continue;
            }
            let old = self.prev[i].unwrap_or(ClusterView::unclustered(SimTime::ZERO));
            let both_head = old.role == ClusterRole::Head && v.role == ClusterRole::Head;
            if both_head && old.leader.is_some() && v.leader != old.leader {
                self.leader_changes += 1;
            }
            if old.role != v.role || old.head != v.head {
                if old.role != v.role {
                    self.role_changes += 1;
                    if old.role == ClusterRole::Head || v.role == ClusterRole::Head {
                        self.head_changes += 1;
                    }
                }
                // A switch: a head other than the last one the node had,
                // directly or after a spell unclustered.
                if let Some(h) = v.head {
                    if self.last_head[i].is_some_and(|last| last != h) {
                        self.switches[i] += 1;
                    }
                    self.last_head[i] = Some(h);
                }
                events.push(ClusterEvent {
                    node: i as u32,
                    old_role: old.role,
                    new_role: v.role,
                    old_head: old.head,
                    new_head: v.head,
                });
            }
            self.prev[i] = Some(v);
        }
        self.tiers_now = tiered.then_some((tier_heads, untiered));
        events
    }

    /// The cluster state now; `grid` indexes the positions with cells of at
    /// least `range`, and `links` holds the protocols' short-channel links.
    /// Formations whose centres are within `neighbour_range` may be
    /// neighbours; a formation at rest looks toward `destination`.
    pub fn sample(
        &mut self,
        (pos, vel): (&[DVec2], &[DVec2]),
        links: &LinkGraph,
        grid: &Grid,
        range: f64,
        neighbour_range: f64,
        destination: DVec2,
    ) -> Option<ClusterSample> {
        if self.prev.iter().all(Option::is_none) {
            return None;
        }
        let heads: Vec<u32> = self
            .prev
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_some_and(|v| v.role == ClusterRole::Head))
            .map(|(i, _)| i as u32)
            .collect();
        // Each formation: its head first, then its members by id.
        let mut formations: BTreeMap<u32, Vec<u32>> = heads.iter().map(|h| (*h, vec![*h])).collect();
        let mut unclustered = 0;
        let mut detached = 0;
        for (i, v) in self.prev.iter().enumerate() {
            match v {
                Some(ClusterView { role: ClusterRole::Unclustered, .. }) => unclustered += 1,
                Some(ClusterView { role: ClusterRole::Member, head: Some(h), .. }) => match formations.get_mut(h) {
                    Some(f) => f.push(i as u32),
                    None => detached += 1,
                },
                _ => {}
            }
        }
        let (max_head_hops, beyond) = member_hops(&formations, pos, grid, range);
        self.member_samples += formations.values().map(|f| f.len() as u64 - 1).sum::<u64>();
        self.beyond_samples += beyond as u64;
        let beyond_links: usize =
            formations.iter().map(|(&h, f)| f[1..].iter().filter(|&&m| !links.within_two(h, m)).count()).sum();
        self.beyond_link_samples += beyond_links as u64;
        self.max_hops_seen = self.max_hops_seen.max(max_head_hops);
        let clusters = heads.len();
        if let Some((t, u)) = self.tiers_now {
            self.tier_heads_sum += t as u64;
            self.untiered_heads_sum += u as u64;
            self.heads_sum += clusters as u64;
        }
        self.samples += 1;
        self.sum_clusters += clusters as f64;
        self.peak_clusters = self.peak_clusters.max(clusters);
        let members: usize = formations.values().map(Vec::len).sum();
        let (radial, radial_pairs) = radial_difference(&formations, pos, vel, neighbour_range, destination);
        let pattern =
            |f: fn(&Pattern) -> bool| self.prev.iter().flatten().filter(|v| v.pattern.as_ref().is_some_and(f)).count();
        Some(ClusterSample {
            clusters,
            unclustered,
            mean_cluster_size: if clusters > 0 { members as f64 / clusters as f64 } else { 0.0 },
            max_cluster_size: formations.values().map(Vec::len).max().unwrap_or(0),
            detached,
            max_head_hops,
            members_beyond_two_hops: beyond,
            members_beyond_two_link_hops: beyond_links,
            cumulative_switches: self.switches.iter().map(|s| u64::from(*s)).sum(),
            cumulative_leader_changes: self.leader_changes,
            collective: pattern(|p| *p == Pattern::Collective),
            evasion: pattern(|p| *p == Pattern::Evasion),
            following: pattern(|p| matches!(p, Pattern::LocalFollowing(_))),
            mean_radial_difference_m: radial,
            radial_pairs,
        })
    }

    /// The summary at `now`, if any node reported a cluster view.
    pub fn summary(&self, now: SimTime, last: Option<&ClusterSample>) -> Option<ClusterSummary> {
        let last = last?;
        let on: Vec<SimTime> =
            self.prev.iter().flatten().filter(|v| v.role == ClusterRole::Head).map(|v| v.since).collect();
        let headships = self.headships_ended + on.len() as u64;
        let lived = self.headship_s + on.iter().map(|&t| now.saturating_since(t).as_secs_f64()).sum::<f64>();
        let total: u64 = self.switches.iter().map(|s| u64::from(*s)).sum();
        let mean_clusters = self.sum_clusters / self.samples.max(1) as f64;
        let share = |k: u64| if self.member_samples > 0 { k as f64 / self.member_samples as f64 } else { 0.0 };
        Some(ClusterSummary {
            final_clusters: last.clusters,
            mean_clusters,
            peak_clusters: self.peak_clusters,
            final_unclustered: last.unclustered,
            final_mean_cluster_size: last.mean_cluster_size,
            final_max_cluster_size: last.max_cluster_size,
            cluster_switches: total,
            cluster_switches_per_node: total as f64 / self.prev.len().max(1) as f64,
            cluster_switches_per_cluster: if mean_clusters > 0.0 { total as f64 / mean_clusters } else { 0.0 },
            head_changes: self.head_changes,
            role_changes: self.role_changes,
            leader_changes: self.leader_changes,
            max_head_hops_seen: self.max_hops_seen,
            member_time_beyond_two_hops_share: share(self.beyond_samples),
            member_time_beyond_two_link_hops_share: share(self.beyond_link_samples),
            mean_head_lifetime_s: if headships > 0 { lived / headships as f64 } else { 0.0 },
            mean_tier_heads: (self.heads_sum > 0).then(|| self.tier_heads_sum as f64 / self.samples.max(1) as f64),
            head_time_without_tier_head_share: (self.heads_sum > 0)
                .then(|| self.untiered_heads_sum as f64 / self.heads_sum as f64),
        })
    }
}

/// Breadth-first search from each head of `formations` (head first, then
/// members), at most 4 hops deep, over the true short-channel graph;
/// members not reached count as 5. Returns the largest hop count and the
/// members more than two hops away.
fn member_hops(formations: &BTreeMap<u32, Vec<u32>>, pos: &[DVec2], grid: &Grid, range: f64) -> (u8, usize) {
    let mut worst = 0u8;
    let mut beyond = 0usize;
    let mut dist: BTreeMap<u32, u8> = BTreeMap::new();
    let mut queue = VecDeque::new();
    for (&h, f) in formations.iter().filter(|(_, f)| f.len() > 1) {
        dist.clear();
        dist.insert(h, 0);
        queue.push_back(h);
        while let Some(a) = queue.pop_front() {
            let d = dist[&a];
            if d == 4 {
                continue;
            }
            grid.for_each_within(pos[a as usize], range, |b, _, _| {
                if let std::collections::btree_map::Entry::Vacant(e) = dist.entry(b) {
                    e.insert(d + 1);
                    queue.push_back(b);
                }
            });
        }
        for m in &f[1..] {
            let hops = dist.get(m).copied().unwrap_or(5);
            worst = worst.max(hops);
            beyond += usize::from(hops > 2);
        }
    }
    (worst, beyond)
}
