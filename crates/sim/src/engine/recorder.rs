//! The recorder: traffic counters, running totals, the close-pair set, the
//! cluster tracker, and when the next sample and snapshot are due. Phases
//! **observe clusters** and **measure** of the step, and the run summary.

use std::collections::HashSet;

use binc_proto::{Channel, ClusterRole, ClusterView, NoRouteCause, Protocol, SimDuration, SimTime};
use glam::DVec2;

use super::traffic::Walk;
use super::{NodeState, Observer, SimError, Simulation, Snapshot};
use crate::clusters::{ClusterSample, ClusterTracker};
use crate::link_graph::LinkGraph;
use crate::metrics::{Losses, NetStats, Sample, UnionFind, velocity_stats};
use crate::recovery::{RecoveryPoint, RecoveryTracker, bits};
use crate::summary::{LostByChannel, LostCounts, MacSummary, NoListAges, PacketCounts, RouteWalks, RunTotals, Summary};

/// What the run has measured so far.
pub(super) struct Recorder {
    /// Protocol traffic counters, from the transmitted bytes.
    pub net: NetStats,
    /// Running totals over samples and steps.
    pub totals: RunTotals,
    /// Distinct pairs (a << 32 | b, a < b) that came closer than
    /// swarm.safety_distance_m.
    pub close_pairs: HashSet<u64>,
    /// When the next timeseries row is due.
    pub next_sample: SimTime,
    /// When the next trajectory snapshot is due.
    pub next_snapshot: SimTime,
    /// When the next link snapshot is due (with a trajectory snapshot).
    pub next_links: SimTime,
    /// The last timeseries row.
    pub last_sample: Option<Sample>,
    /// Roles and heads over time.
    pub clusters: ClusterTracker,
    /// Cluster statistics of the last sample.
    pub last_clusters: Option<ClusterSample>,
    /// The protocols' short-channel links at the last sample.
    pub short_links: LinkGraph,
    /// The protocols' long-channel links at the last sample.
    pub long_links: LinkGraph,
    /// Scratch: every node's state for a snapshot.
    nodes: Vec<NodeState>,
    /// Scratch: the links of a link snapshot, per radio.
    links: [Vec<(u32, u32)>; 2],
    /// Scratch: one node's neighbours.
    neighbours: Vec<u32>,
    /// Every node's component in the graph of the radios on, as of the
    /// last sample (a data packet's endpoints are connected if equal).
    pub component: Vec<u32>,
    /// How the reachability walks of every sample so far ended.
    pub walks: RouteWalks,
    /// Recovery from each fault.
    pub recovery: RecoveryTracker,
}

impl Recorder {
    /// Nothing recorded yet, for `n` nodes.
    pub fn new(n: usize, faults: usize) -> Recorder {
        Recorder {
            net: NetStats::default(),
            totals: RunTotals::default(),
            close_pairs: HashSet::new(),
            next_sample: SimTime::ZERO,
            next_snapshot: SimTime::ZERO,
            next_links: SimTime::ZERO,
            last_sample: None,
            clusters: ClusterTracker::new(n),
            last_clusters: None,
            short_links: LinkGraph::default(),
            long_links: LinkGraph::default(),
            nodes: Vec::with_capacity(n),
            links: [Vec::new(), Vec::new()],
            neighbours: Vec::new(),
            component: (0..n as u32).collect(),
            walks: RouteWalks::default(),
            recovery: RecoveryTracker::new(faults),
        }
    }

    /// Fault `k` started (or ended) at `t`, taking `targets`.
    pub fn fault_phase(&mut self, k: usize, end: bool, t: SimTime, targets: &[u32], lost: bool, pairs: &[(u32, u32)]) {
        if end {
            self.recovery.end(k, t.as_secs_f64());
        } else {
            self.recovery.start(k, t.as_secs_f64(), targets, lost, pairs);
        }
    }
}

impl Simulation {
    /// Phase **observe clusters**: role and head changes the deliver phase
    /// caused, reported as of `end`.
    pub(super) fn observe_clusters(&mut self, end: SimTime, obs: &mut dyn Observer) -> Result<(), SimError> {
        let events = self.recorder.clusters.observe(self.now, &self.protocols, &|i| self.faults.node_up(i));
        if !events.is_empty() {
            obs.cluster_events(end, &events)?;
        }
        Ok(())
    }

    /// Phase **measure**: obstacle, collision and (when due) sampled swarm
    /// metrics and snapshots.
    pub(super) fn measure(&mut self, obs: &mut dyn Observer) -> Result<(), SimError> {
        if !self.faults.pending.is_empty() {
            let events = std::mem::take(&mut self.faults.pending);
            obs.fault_events(&events)?;
        }
        let cfg = &self.cfg;
        let rec = &mut self.recorder;
        if cfg.obstacle.enabled {
            let (min, inside) = self.world.obstacle_check(DVec2::from(cfg.obstacle.center_m), cfg.obstacle.radius_m);
            rec.totals.min_obstacle_distance_m = rec.totals.min_obstacle_distance_m.min(min);
            if self.step > 0 {
                rec.totals.intrusion_uav_s += inside as f64 * cfg.sim.dt_s;
            }
        }
        let safety = cfg.swarm.safety_distance_m;
        if safety > 0.0 {
            let g = &mut self.world.safety_grid;
            let present = &self.world.present;
            g.rebuild_positions(&self.world.pos, |i| present[i]);
            let pairs = &mut rec.close_pairs;
            let mut now = 0u64;
            g.for_each_pair_within(safety, |a, b, d| {
                if d < safety {
                    pairs.insert((u64::from(a) << 32) | u64::from(b));
                    now += 1;
                }
            });
            if self.step > 0 {
                rec.totals.close_pair_s += now as f64 * cfg.sim.dt_s;
            }
        }
        if self.now >= rec.next_snapshot && cfg.output.trajectory_interval_s > 0.0 {
            let links_due = cfg.output.links_interval_s > 0.0 && self.now >= rec.next_links;
            let (now, nb) = (self.now, &mut rec.neighbours);
            rec.nodes.clear();
            for p in &self.protocols {
                nb.clear();
                p.symmetric_neighbours(now, Channel::Short, nb);
                let view = p.cluster();
                let clustered = view.filter(|v| v.role != ClusterRole::Unclustered);
                rec.nodes.push(NodeState {
                    role: view.map(|v| v.role),
                    head: clustered.and_then(|v| v.head),
                    leader: clustered.and_then(|v| v.leader),
                    level: clustered.map(|v| v.level).filter(|l| *l != u8::MAX),
                    neighbours: nb.len() as u32,
                });
            }
            if links_due {
                for (c, links) in Channel::ALL.into_iter().zip(rec.links.iter_mut()) {
                    links.clear();
                    for (a, p) in self.protocols.iter().enumerate() {
                        nb.clear();
                        p.symmetric_neighbours(now, c, nb);
                        let a = a as u32;
                        links.extend(nb.iter().filter(|b| **b != a).map(|&b| (a.min(b), a.max(b))));
                    }
                    links.sort_unstable();
                    links.dedup();
                }
                while rec.next_links <= now {
                    rec.next_links += SimDuration::from_secs_f64(cfg.output.links_interval_s);
                }
            }
            let w = &self.world;
            let snap = Snapshot {
                time: now,
                pos: &w.pos,
                vel: &w.vel,
                nodes: &rec.nodes,
                links: links_due.then_some(&rec.links),
            };
            obs.snapshot(&snap)?;
            rec.next_snapshot += SimDuration::from_secs_f64(cfg.output.trajectory_interval_s);
        }
        if self.now >= self.recorder.next_sample || self.finished() {
            let s = self.sample();
            let rec = &mut self.recorder;
            rec.totals.add_sample(&s);
            obs.sample(&s)?;
            rec.last_sample = Some(s);
            while rec.next_sample <= self.now {
                rec.next_sample += SimDuration::from_secs_f64(self.cfg.output.sample_interval_s);
            }
        }
        Ok(())
    }

    /// One timeseries row, now.
    fn sample(&mut self) -> Sample {
        let walks = self.reachability_walks();
        let (world, medium, rec, cfg) = (&self.world, &self.medium, &mut self.recorder, &self.cfg);
        let n = world.len();
        let (pos, vel) = (&world.pos, &world.vel);
        let short_range = medium.channels[0].range();
        let destination = DVec2::from(cfg.mission.destination_m);
        // The links the protocols hold, only where there are clusters.
        let clustered = self.protocols.first().is_some_and(|p| p.cluster().is_some());
        if clustered {
            held_links(&self.protocols, self.now, Channel::Short, &mut rec.short_links);
            held_links(&self.protocols, self.now, Channel::Long, &mut rec.long_links);
        }
        let cl = rec.clusters.sample(
            (pos, vel),
            &rec.short_links,
            &world.grids[0],
            short_range,
            medium.channels[1].range(),
            destination,
        );
        rec.last_clusters = cl;
        let mut uf = UnionFind::new(n);
        // The graph of the radios that are on, over links whose reception
        // probability is at least `output.reach_min_link_probability`: short
        // links, and long links between nodes whose long radio is on (grid 1
        // holds only those).
        let mut usable = UnionFind::new(n);
        let link_range = medium.link_range;
        let mut links = 0u64;
        // A low probability threshold can reach beyond R (on the fading
        // channel below p = 0.41 for m = 2): the usable graph looks that far,
        // the degree and components stay those of the nominal disk.
        world.grids[0].for_each_pair_within(short_range.max(link_range[0]), |a, b, d| {
            if d <= short_range {
                links += 1;
                uf.union(a, b);
            }
            if d <= link_range[0] {
                usable.union(a, b);
            }
        });
        let (components, largest) = uf.components();
        // The long links alone, as the channel offers them and as the
        // protocols hold them (for where the backbone failed).
        let mut long_usable = UnionFind::new(n);
        world.grids[1].for_each_pair_within(link_range[1], |a, b, _| {
            usable.union(a, b);
            long_usable.union(a, b);
        });
        let mut long_sensed = UnionFind::new(n);
        if clustered {
            for a in 0..n as u32 {
                for b in rec.long_links.neighbours(a) {
                    long_sensed.union(a, b);
                }
            }
        }
        rec.component.clear();
        rec.component.extend((0..n as u32).map(|i| usable.find(i)));
        // Pairs with an endpoint a fault holds down are left out (without
        // faults, every pair counts).
        let faults = &self.faults;
        let alive = |(a, b): (u32, u32)| faults.node_up(a) && faults.node_up(b);
        let pairs = &self.traffic.reach_pairs;
        let counted = pairs.iter().filter(|p| alive(**p)).count();
        let connected = pairs
            .iter()
            .filter(|(a, b)| alive((*a, *b)) && rec.component[*a as usize] == rec.component[*b as usize])
            .count();
        let share = |k: usize| if counted == 0 { 0.0 } else { k as f64 / counted as f64 };
        let connected_share = share(connected);
        let w = &mut rec.walks;
        for (&(a, b), &(end, at, via)) in pairs.iter().zip(&walks) {
            if !alive((a, b)) {
                continue;
            }
            if matches!(end, Walk::NoRouteAtSource | Walk::NoRouteOnTheWay)
                && rec.component[a as usize] == rec.component[b as usize]
            {
                let roles = &mut w.no_route_by_role;
                *match self.protocols[at as usize].cluster().map(|v| v.role) {
                    None => &mut roles.flat,
                    Some(ClusterRole::Unclustered) => &mut roles.unclustered,
                    Some(ClusterRole::Member) => &mut roles.member,
                    Some(ClusterRole::Head) => &mut roles.head,
                } += 1;
                let dest = self.protocols[b as usize].cluster();
                let dest_head = dest.filter(|v| v.role != ClusterRole::Unclustered).and_then(|v| v.head);
                let cause = self.protocols[at as usize].no_route_cause(self.now, b, via, dest_head);
                let causes = &mut w.no_route_cause;
                let unknown = matches!(
                    cause,
                    Some(NoRouteCause::DestinationNotInItsHeadsList | NoRouteCause::NoListFromDestinationsHead)
                );
                if unknown && dest_head.is_none() {
                    causes.destination_unclustered += 1;
                }
                if cause == Some(NoRouteCause::NoListFromDestinationsHead) {
                    let now = self.now.as_secs_f64();
                    let age = |v: Option<ClusterView>| {
                        v.filter(|v| v.role == ClusterRole::Head).map(|v| NoListAges::bin(now - v.since.as_secs_f64()))
                    };
                    let ages = &mut w.no_list_by_head_age;
                    if let Some(k) = age(self.protocols[at as usize].cluster()) {
                        ages.at_head_s[k] += 1;
                    }
                    if let Some(t) = dest_head {
                        match age(self.protocols[t as usize].cluster()) {
                            Some(k) => ages.destination_head_s[k] += 1,
                            None => ages.destination_head_gone += 1,
                        }
                    }
                }
                let at_head = self.protocols[at as usize].cluster().is_some_and(|v| v.role == ClusterRole::Head);
                if let Some(t) = dest_head.filter(|_| at_head)
                    && matches!(
                        cause,
                        Some(NoRouteCause::NoListFromDestinationsHead | NoRouteCause::DestinationHeadUnreachable)
                    )
                {
                    let g = &mut w.head_failures_by_backbone;
                    *if long_usable.find(at) != long_usable.find(t) {
                        &mut g.heads_apart
                    } else if long_sensed.find(at) != long_sensed.find(t) {
                        &mut g.links_not_sensed
                    } else {
                        &mut g.links_sensed
                    } += 1;
                }
                *match cause {
                    None => &mut causes.not_given,
                    Some(NoRouteCause::DestinationNotInItsHeadsList) => &mut causes.destination_not_in_its_heads_list,
                    Some(NoRouteCause::NoListFromDestinationsHead) => &mut causes.no_list_from_destinations_head,
                    Some(NoRouteCause::DestinationHeadUnreachable) => &mut causes.destination_head_unreachable,
                    Some(NoRouteCause::OwnHeadUnreachable) => &mut causes.own_head_unreachable,
                    Some(NoRouteCause::HeadSteppedDown) => &mut causes.head_stepped_down,
                    Some(NoRouteCause::Unclustered) => &mut causes.unclustered,
                } += 1;
            }
            let counter = match end {
                Walk::Reached => &mut w.reached,
                _ if rec.component[a as usize] != rec.component[b as usize] => &mut w.unconnected,
                Walk::NoRouteAtSource => &mut w.no_route_at_source,
                Walk::NoRouteOnTheWay => &mut w.no_route_on_the_way,
                Walk::WeakLink => &mut w.weak_link,
                Walk::RadioOff => &mut w.radio_off,
                Walk::Looped => &mut w.looped,
                Walk::TooLong => &mut w.too_long,
            };
            *counter += 1;
        }
        let reached = pairs.iter().zip(&walks).filter(|(p, e)| alive(**p) && e.0 == Walk::Reached).count();
        let reachability = share(reached);
        if !cfg.faults.is_empty() {
            let mut point = recovery_point(&self.protocols, faults, self.now.as_secs_f64(), reachability);
            point.counted = bits(pairs.len(), |q| alive(pairs[q]));
            point.reached = bits(pairs.len(), |q| alive(pairs[q]) && walks[q].0 == Walk::Reached);
            rec.recovery.sample(&point);
        }
        let (var, pol) = velocity_stats(vel);
        let centroid = pos.iter().copied().sum::<DVec2>() / n as f64;
        let min_obstacle_distance_m = cfg.obstacle.enabled.then(|| {
            let c = DVec2::from(cfg.obstacle.center_m);
            pos.iter().map(|p| p.distance(c)).fold(f64::INFINITY, f64::min)
        });
        Sample {
            time_s: self.now.as_secs_f64(),
            velocity_variance: var,
            polarization: pol,
            mean_speed_mps: vel.iter().map(|v| v.length()).sum::<f64>() / n as f64,
            mean_degree: 2.0 * links as f64 / n as f64,
            components,
            largest_component_fraction: largest as f64 / n as f64,
            centroid_x_m: centroid.x,
            centroid_y_m: centroid.y,
            min_obstacle_distance_m,
            cumulative_overhead_kbit: rec.net.total_bytes() as f64 * 8.0 / 1000.0,
            cumulative_overhead_short_kbit: rec.net.bytes_sent[0] as f64 * 8.0 / 1000.0,
            cumulative_overhead_long_kbit: rec.net.bytes_sent[1] as f64 * 8.0 / 1000.0,
            cumulative_packets_lost: Losses::sum(&rec.net.lost).total(),
            route_reachability: reachability,
            route_connected_share: connected_share,
            cumulative_data_delivered: self.traffic.data.delivered,
            clusters: cl.map(|c| c.clusters),
            unclustered: cl.map(|c| c.unclustered),
            mean_cluster_size: cl.map(|c| c.mean_cluster_size),
            max_cluster_size: cl.map(|c| c.max_cluster_size),
            detached_members: cl.map(|c| c.detached),
            max_head_hops: cl.map(|c| c.max_head_hops),
            members_beyond_two_hops: cl.map(|c| c.members_beyond_two_hops),
            members_beyond_two_link_hops: cl.map(|c| c.members_beyond_two_link_hops),
            cumulative_cluster_switches: cl.map(|c| c.cumulative_switches),
            cumulative_leader_changes: cl.map(|c| c.cumulative_leader_changes),
            pattern_collective: cl.map(|c| c.collective),
            pattern_evasion: cl.map(|c| c.evasion),
            pattern_following: cl.map(|c| c.following),
            mean_radial_difference_m: cl.and_then(|c| c.mean_radial_difference_m),
            cumulative_intrusion_uav_s: cfg.obstacle.enabled.then_some(rec.totals.intrusion_uav_s),
            cumulative_close_pairs: rec.close_pairs.len(),
        }
    }

    /// The run summary (call when finished).
    pub fn summary(&self, wall_time_s: f64) -> Summary {
        let rec = &self.recorder;
        let last = rec.last_sample.as_ref().expect("the run has been measured");
        let n = self.world.len();
        let secs = self.now.as_secs_f64();
        let k = rec.totals.samples.max(1) as f64;
        Summary {
            n,
            seed: self.cfg.seed,
            scenario: self.cfg.scenario.name().to_string(),
            protocol: format!("{:?}", self.cfg.network.protocol).to_lowercase(),
            control: format!("{:?}", self.cfg.control.algorithm).to_lowercase(),
            sim_time_s: secs,
            wall_time_s,
            steps: self.step,
            events: self.queue.popped(),
            mean_degree: rec.totals.sum_degree / k,
            initial_mean_degree: rec.totals.initial_degree,
            final_mean_degree: last.mean_degree,
            largest_component_fraction: rec.totals.sum_lcf / k,
            initial_largest_component_fraction: rec.totals.initial_lcf,
            final_largest_component_fraction: last.largest_component_fraction,
            final_components: last.components,
            overhead_kbps_per_node: rec.net.overhead_kbps_per_node(n, secs),
            packets: PacketCounts {
                sent_short: rec.net.packets_sent[0],
                sent_long: rec.net.packets_sent[1],
                receptions: rec.net.receptions,
                malformed_tx: rec.net.malformed_tx,
                malformed_rx: self.protocols.iter().map(|p| p.stats().rx_malformed).sum(),
            },
            packets_lost: LostCounts::from(Losses::sum(&rec.net.lost)),
            packets_lost_by_channel: LostByChannel { short: rec.net.lost[0].into(), long: rec.net.lost[1].into() },
            mac: MacSummary { kind: self.cfg.radio.mac.name(), counters: rec.net.mac },
            messages_by_type: rec.net.messages_by_type(),
            data: self.traffic.data.summary(self.cfg.traffic.flows),
            final_route_reachability: last.route_reachability,
            final_route_connected_share: last.route_connected_share,
            route_walks: rec.walks,
            clustering: rec.clusters.summary(self.now, rec.last_clusters.as_ref()),
            min_obstacle_distance_m: self.cfg.obstacle.enabled.then_some(rec.totals.min_obstacle_distance_m),
            obstacle_intrusions: rec.totals.intrusion_uav_s,
            obstacle_intruders: self.world.ever_inside.iter().filter(|b| **b).count(),
            collisions: rec.close_pairs.len(),
            collision_pair_s: rec.totals.close_pair_s,
            final_velocity_variance: last.velocity_variance,
            final_polarization: last.polarization,
            final_mean_speed_mps: last.mean_speed_mps,
            initial_centroid_m: rec.totals.initial_centroid,
            final_centroid_m: [last.centroid_x_m, last.centroid_y_m],
            faults: rec.recovery.summary(&self.cfg.faults, &self.traffic.by_second, self.now.as_secs_f64()),
        }
    }
}

/// What the sample says about recovery: survivors outside a cluster, and
/// clusters whose leader is unnamed or down.
fn recovery_point(
    protocols: &[Box<dyn binc_proto::Protocol>],
    faults: &super::faults::Faults,
    time_s: f64,
    reachability: f64,
) -> RecoveryPoint {
    let up = |i: u32| faults.node_up(i);
    let view = |i: u32| protocols[i as usize].cluster();
    let is_head = |h: u32| up(h) && view(h).is_some_and(|v| v.role == ClusterRole::Head);
    let n = protocols.len() as u32;
    let clustered = |i: u32| match view(i) {
        Some(v) if v.role == ClusterRole::Head => true,
        Some(v) if v.role == ClusterRole::Member => v.head.is_some_and(is_head),
        _ => false,
    };
    let unclustered_survivors = view(0).map(|_| (0..n).filter(|&i| up(i) && !clustered(i)).count());
    let heads: Vec<_> = (0..n).filter(|&h| is_head(h)).filter_map(view).collect();
    let leaders_named = heads.iter().any(|v| v.leader.is_some());
    let leaderless = unclustered_survivors.map(|_| heads.iter().filter(|v| !v.leader.is_some_and(up)).count());
    RecoveryPoint {
        time_s,
        reachability,
        unclustered_survivors,
        leaderless,
        leaders_named,
        counted: Vec::new(),
        reached: Vec::new(),
    }
}

/// Rebuilds `graph` from the symmetric neighbours every protocol holds on
/// `channel`.
fn held_links(protocols: &[Box<dyn Protocol>], now: SimTime, channel: Channel, graph: &mut LinkGraph) {
    let mut buf = Vec::new();
    graph.rebuild(protocols.len(), |a, out| {
        buf.clear();
        protocols[a as usize].symmetric_neighbours(now, channel, &mut buf);
        out.extend_from_slice(&buf);
    });
}
