//! The simulation engine. Each control step of length dt runs these phases
//! in this order:
//!
//! 1. **deliver**: pop every event before the end of the step (transmission
//!    ends, which deliver packets, and protocol timers) in (time, class,
//!    FIFO) order. Nodes move linearly within the step, so a packet sent at
//!    time t is judged on the distances at t.
//! 2. **control**: each node's controller computes its force from its own
//!    state, its own obstacle sensor and its protocol's neighbour table (in
//!    parallel: each node reads only its own protocol instance).
//! 3. **integrate**: p += v dt, v += f dt (f clamped to a_max, |v| to v_max).
//! 4. **index**: rebuild the spatial grids for the next step.
//! 5. **measure**: obstacle, collision and sampled swarm metrics.

use std::collections::HashSet;
use std::io;

use binc_control::pigeon::Flockmate;
use binc_control::starling::Hazard;
use binc_control::{Inputs, Mission, Neighbour, Obstacle, OwnState, Place, binc_force, boids_force};
use binc_proto::{ClusterRole, Kinematics, Outgoing, Protocol, SimDuration, SimTime};
use glam::DVec2;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

use crate::clusters::{ClusterEvent, ClusterSample, ClusterTracker};
use crate::config::{Config, ControlAlgorithm, Mobility};
use crate::event::{EventClass, EventQueue};
use crate::grid::Grid;
use crate::metrics::{NetStats, Sample, UnionFind, velocity_stats};
use crate::network::build_protocol;
use crate::radio::ChannelModel;
use crate::rng::{Stream, node_stream};
use crate::scenario::InitialState;
use crate::summary::{LostCounts, PacketCounts, RunTotals, Summary};
use crate::traffic::{DataStats, Flow, flows, reach_pairs};

mod mac;

use mac::{Event, Iface, Transmission};
pub use mac::{FrameKind, PacketTap, TxRecord};

/// Receives what the run records as it goes.
pub trait Observer {
    /// A timeseries row.
    fn sample(&mut self, s: &Sample) -> io::Result<()>;
    /// Positions, velocities and cluster heads (`None`: in no cluster, or
    /// a protocol without clusters) of every node at `t`.
    fn snapshot(&mut self, t: SimTime, pos: &[DVec2], vel: &[DVec2], heads: &[Option<u32>]) -> io::Result<()>;
    /// Role and head changes seen at the end of the step ending at `t`.
    fn cluster_events(&mut self, _t: SimTime, _events: &[ClusterEvent]) -> io::Result<()> {
        Ok(())
    }
}

/// An observer that records nothing (benchmarks).
pub struct NullObserver;

impl Observer for NullObserver {
    fn sample(&mut self, _: &Sample) -> io::Result<()> {
        Ok(())
    }
    fn snapshot(&mut self, _: SimTime, _: &[DVec2], _: &[DVec2], _: &[Option<u32>]) -> io::Result<()> {
        Ok(())
    }
}

/// Per-thread scratch space of the control phase.
#[derive(Default)]
struct ControlBufs {
    neighbours: Vec<Neighbour>,
    mates: Vec<Flockmate>,
    strangers: Vec<DVec2>,
}

/// A running simulation.
pub struct Simulation {
    cfg: Config,
    dt: SimDuration,
    steps_total: u64,
    step: u64,
    now: SimTime,
    pos: Vec<DVec2>,
    vel: Vec<DVec2>,
    protocols: Vec<Box<dyn Protocol>>,
    wake: Vec<SimTime>,
    ifaces: Vec<[Iface; 2]>,
    chan_rng: Vec<Pcg64Mcg>,
    long_on: Vec<bool>,
    channels: [ChannelModel; 2],
    grids: [Grid; 2],
    /// Cells of swarm.safety_distance_m, for the close-pair count.
    safety_grid: Grid,
    margin: f64,
    queue: EventQueue<Event>,
    txs: Vec<Option<Transmission>>,
    free_txs: Vec<u32>,
    out_buf: Vec<Outgoing>,
    cand_buf: Vec<(u32, f64)>,
    net: NetStats,
    totals: RunTotals,
    close_pairs: HashSet<u64>,
    ever_inside: Vec<bool>,
    next_sample: SimTime,
    next_snapshot: SimTime,
    last_sample: Option<Sample>,
    flows: Vec<Flow>,
    data: DataStats,
    tap: Option<Box<dyn PacketTap>>,
    tap_error: Option<io::Error>,
    clusters: ClusterTracker,
    last_clusters: Option<ClusterSample>,
    reach_pairs: Vec<(u32, u32)>,
}

impl Simulation {
    /// Sets up a run from a resolved configuration and its initial state.
    pub fn new(cfg: Config, init: InitialState) -> Simulation {
        let protocols = (0..cfg.swarm.n).map(|i| build_protocol(&cfg, i)).collect();
        Self::with_protocols(cfg, init, protocols)
    }

    /// Sets up a run with protocol instances supplied by the caller (one per
    /// node, in node order): for tests and for protocols outside this crate.
    pub fn with_protocols(cfg: Config, init: InitialState, protocols: Vec<Box<dyn Protocol>>) -> Simulation {
        let n = init.positions.len();
        assert_eq!(n, cfg.swarm.n as usize, "initial state and swarm.n disagree");
        assert_eq!(n, protocols.len(), "one protocol instance per node");
        let dt = SimDuration::from_secs_f64(cfg.sim.dt_s);
        let steps_total = (cfg.sim.duration_s / cfg.sim.dt_s).round() as u64;
        let channels = [ChannelModel::new(&cfg.radio.short), ChannelModel::new(&cfg.radio.long)];
        // Both ends move at most v_max during a step.
        let margin = 2.0 * cfg.swarm.v_max_mps * cfg.sim.dt_s;
        let grids = [Grid::new(channels[0].reach() + margin), Grid::new(channels[1].reach() + margin)];
        let mut sim = Simulation {
            dt,
            steps_total,
            step: 0,
            now: SimTime::ZERO,
            pos: init.positions,
            vel: init.velocities,
            wake: vec![SimTime::NEVER; n],
            ifaces: (0..n).map(|_| Default::default()).collect(),
            chan_rng: (0..n as u32).map(|i| node_stream(cfg.seed, i, Stream::Channel)).collect(),
            long_on: vec![false; n],
            protocols,
            channels,
            grids,
            safety_grid: Grid::new(if cfg.swarm.safety_distance_m > 0.0 { cfg.swarm.safety_distance_m } else { 1.0 }),
            margin,
            queue: EventQueue::new(),
            txs: Vec::new(),
            free_txs: Vec::new(),
            out_buf: Vec::new(),
            cand_buf: Vec::new(),
            net: NetStats::default(),
            totals: RunTotals::default(),
            close_pairs: HashSet::new(),
            ever_inside: vec![false; n],
            next_sample: SimTime::ZERO,
            next_snapshot: SimTime::ZERO,
            last_sample: None,
            flows: flows(&cfg),
            data: DataStats::default(),
            tap: None,
            tap_error: None,
            clusters: ClusterTracker::new(n),
            last_clusters: None,
            reach_pairs: reach_pairs(&cfg),
            cfg,
        };
        for i in 0..n as u32 {
            sim.reschedule(i, SimTime::ZERO);
        }
        for f in 0..sim.flows.len() as u32 {
            sim.queue.push(sim.flows[f as usize].first, EventClass::Timer, Event::FlowTick(f));
        }
        sim.index();
        sim
    }

    /// The configuration of this run.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// Steps in the whole run.
    pub fn steps_total(&self) -> u64 {
        self.steps_total
    }

    /// Steps done.
    pub fn steps_done(&self) -> u64 {
        self.step
    }

    /// Current simulated time.
    pub fn now(&self) -> SimTime {
        self.now
    }

    /// Node positions now, m.
    pub fn positions(&self) -> &[DVec2] {
        &self.pos
    }

    /// Node velocities now, m/s.
    pub fn velocities(&self) -> &[DVec2] {
        &self.vel
    }

    /// Node `i`'s protocol instance.
    pub fn protocol(&self, i: u32) -> &dyn Protocol {
        self.protocols[i as usize].as_ref()
    }

    /// Node `i`'s protocol instance, mutably (to ask it for routes).
    pub fn protocol_mut(&mut self, i: u32) -> &mut dyn Protocol {
        self.protocols[i as usize].as_mut()
    }

    /// Cluster statistics of the last sample, for clustered protocols.
    pub fn last_cluster_sample(&self) -> Option<ClusterSample> {
        self.last_clusters
    }

    /// Traffic counters so far.
    pub fn net_stats(&self) -> &NetStats {
        &self.net
    }

    /// Data traffic counters so far.
    pub fn data_stats(&self) -> &DataStats {
        &self.data
    }

    /// Sees every transmitted frame from now on (for `--pcap`).
    pub fn set_packet_tap(&mut self, tap: Box<dyn PacketTap>) {
        self.tap = Some(tap);
    }

    /// Takes the packet tap back (to finish writing it).
    pub fn take_packet_tap(&mut self) -> Option<Box<dyn PacketTap>> {
        self.tap.take()
    }

    /// Every node's routing state (MPR set and routing table), by node.
    pub fn routing_snapshots(&mut self) -> Vec<binc_proto::RoutingSnapshot> {
        let now = self.now;
        self.protocols.iter_mut().map(|p| p.routing_snapshot(now)).collect()
    }

    /// Events processed so far.
    pub fn events_processed(&self) -> u64 {
        self.queue.popped()
    }

    /// True when every step has run.
    pub fn finished(&self) -> bool {
        self.step >= self.steps_total
    }

    /// Runs every remaining step, calling `progress` after each.
    pub fn run(&mut self, obs: &mut dyn Observer, mut progress: impl FnMut(&Simulation)) -> io::Result<()> {
        if self.step == 0 {
            self.measure(obs)?;
        }
        while !self.finished() {
            self.step_once(obs)?;
            progress(self);
        }
        Ok(())
    }

    /// Runs one control step (all five phases).
    pub fn step_once(&mut self, obs: &mut dyn Observer) -> io::Result<()> {
        let end = self.now + self.dt;
        self.deliver(end);
        if let Some(e) = self.tap_error.take() {
            return Err(e);
        }
        let events = self.clusters.observe(&self.protocols);
        if !events.is_empty() {
            obs.cluster_events(end, &events)?;
        }
        let forces = self.control(end);
        self.integrate(&forces);
        self.now = end;
        self.step += 1;
        self.index();
        self.measure(obs)
    }

    /// The run summary (call when finished).
    pub fn summary(&self, wall_time_s: f64) -> Summary {
        let last = self.last_sample.as_ref().expect("the run has been measured");
        let n = self.pos.len();
        let secs = self.now.as_secs_f64();
        let k = self.totals.samples.max(1) as f64;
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
            mean_degree: self.totals.sum_degree / k,
            initial_mean_degree: self.totals.initial_degree,
            final_mean_degree: last.mean_degree,
            largest_component_fraction: self.totals.sum_lcf / k,
            initial_largest_component_fraction: self.totals.initial_lcf,
            final_largest_component_fraction: last.largest_component_fraction,
            final_components: last.components,
            overhead_kbps_per_node: self.net.overhead_kbps_per_node(n, secs),
            packets: PacketCounts {
                sent_short: self.net.packets_sent[0],
                sent_long: self.net.packets_sent[1],
                receptions: self.net.receptions,
                malformed_tx: self.net.malformed_tx,
                malformed_rx: self.protocols.iter().map(|p| p.stats().rx_malformed).sum(),
            },
            packets_lost: LostCounts::from(self.net.lost),
            messages_by_type: self.net.messages_by_type(),
            data: self.data.summary(self.cfg.traffic.flows),
            final_route_reachability: last.route_reachability,
            clustering: self.clusters.summary(self.last_clusters.as_ref()),
            min_obstacle_distance_m: self.cfg.obstacle.enabled.then_some(self.totals.min_obstacle_distance_m),
            obstacle_intrusions: self.totals.intrusion_uav_s,
            obstacle_intruders: self.ever_inside.iter().filter(|b| **b).count(),
            collisions: self.close_pairs.len(),
            final_velocity_variance: last.velocity_variance,
            final_polarization: last.polarization,
            final_mean_speed_mps: last.mean_speed_mps,
            initial_centroid_m: self.totals.initial_centroid,
            final_centroid_m: [last.centroid_x_m, last.centroid_y_m],
        }
    }

    // ---- phase 1: deliver (see mac.rs) -----------------------------------

    /// Node `i`'s own position and velocity at `t` within the current step.
    fn kinematics(&self, i: u32, t: SimTime) -> Kinematics {
        let i = i as usize;
        let age = t.saturating_since(self.now).as_secs_f64();
        let position = self.pos[i] + self.vel[i] * age;
        Kinematics { position, velocity: self.vel[i], hazard: self.sensed(position) }
    }

    /// The obstacle a UAV at `position` senses: its edge within the
    /// sensing range.
    fn sensed(&self, position: DVec2) -> Option<Hazard> {
        let o = &self.cfg.obstacle;
        let center = DVec2::from(o.center_m);
        (o.enabled && position.distance(center) - o.radius_m <= self.cfg.sensing.obstacle_range_m)
            .then_some(Hazard { center, avoid_radius: o.avoid_radius_m })
    }

    // ---- phase 2: control ------------------------------------------------

    fn control(&self, at: SimTime) -> Vec<DVec2> {
        match self.cfg.swarm.mobility {
            Mobility::Static => return Vec::new(),
            Mobility::Ballistic => return vec![DVec2::ZERO; self.pos.len()],
            Mobility::Controlled => {}
        }
        let dt = self.cfg.sim.dt_s;
        let mission = Mission {
            destination: Some(DVec2::from(self.cfg.mission.destination_m)),
            cruise_speed: self.cfg.swarm.v_max_mps,
        };
        let algorithm = self.cfg.control.algorithm;
        (0..self.pos.len())
            .into_par_iter()
            .map_init(ControlBufs::default, |bufs: &mut ControlBufs, i| {
                let own = OwnState { position: self.pos[i] + self.vel[i] * dt, velocity: self.vel[i] };
                match algorithm {
                    ControlAlgorithm::Boids => self.boids_control(i, at, &own, &mut bufs.neighbours, &mission),
                    ControlAlgorithm::Binc => self.binc_control(i as u32, at, &own, bufs, &mission),
                }
            })
            .collect()
    }

    /// One UAV's Boids input, from its protocol's neighbour table and the
    /// obstacle its own sensor sees.
    fn boids_control(&self, i: usize, at: SimTime, own: &OwnState, buf: &mut Vec<Neighbour>, m: &Mission) -> DVec2 {
        buf.clear();
        buf.extend(
            self.protocols[i]
                .neighbours()
                .valid_at(at)
                .map(|(_, r)| Neighbour { position: r.position_at(at), velocity: r.velocity }),
        );
        let seen = self.sensed(own.position).map(|h| Obstacle { center: h.center, radius: self.cfg.obstacle.radius_m });
        boids_force(&self.cfg.control.boids, own, buf, seen.as_slice(), m)
    }

    /// One UAV's BINC control input, from what its protocol received: its
    /// place in the formation (CMN), F_m (CMN) and its neighbours with
    /// their formations and levels (HELLO).
    fn binc_control(&self, i: u32, at: SimTime, own: &OwnState, bufs: &mut ControlBufs, m: &Mission) -> DVec2 {
        let p = self.protocols[i as usize].as_ref();
        let view = p.cluster().filter(|v| v.role != ClusterRole::Unclustered);
        let ControlBufs { mates, strangers, .. } = bufs;
        mates.clear();
        strangers.clear();
        for (n, r) in p.neighbours().valid_at(at) {
            let (position, velocity) = (r.position_at(at), r.velocity);
            match view.map(|_| p.formation_level(n, at)) {
                Some(Some(level)) => mates.push(Flockmate { position, velocity, level }),
                Some(None) => strangers.push(position),
                None => mates.push(Flockmate { position, velocity, level: u8::MAX }),
            }
        }
        let place = match view {
            Some(v) if v.leader == Some(i) => Place::Leader { group_force: v.group_force },
            Some(v) if v.level != u8::MAX && v.level > 0 => Place::Follower { level: v.level },
            // A member without a level yet: one below the best it hears.
            Some(_) => match mates.iter().map(|f| f.level).filter(|l| *l != u8::MAX).min() {
                Some(l) => Place::Follower { level: l.saturating_add(1) },
                None => Place::Alone,
            },
            None => Place::Alone,
        };
        let hazard = self.sensed(own.position);
        let input = Inputs { own, mates, strangers, hazards: hazard.as_slice(), mission: m };
        binc_force(&self.cfg.control.binc, &self.cfg.control.pigeon, place, &input)
    }

    // ---- phase 3: integrate ----------------------------------------------

    fn integrate(&mut self, forces: &[DVec2]) {
        if forces.is_empty() {
            return;
        }
        let dt = self.cfg.sim.dt_s;
        let (a_max, v_max) = (self.cfg.swarm.a_max_mps2, self.cfg.swarm.v_max_mps);
        for ((p, v), f) in self.pos.iter_mut().zip(self.vel.iter_mut()).zip(forces) {
            *p += *v * dt;
            *v = (*v + f.clamp_length_max(a_max) * dt).clamp_length_max(v_max);
        }
    }

    // ---- phase 4: index --------------------------------------------------

    fn index(&mut self) {
        for (i, p) in self.protocols.iter().enumerate() {
            self.long_on[i] = p.long_channel_enabled();
        }
        let pos = &self.pos;
        self.grids[0].rebuild(pos.iter().enumerate().map(|(i, p)| (i as u32, *p)));
        let long_on = &self.long_on;
        self.grids[1].rebuild(pos.iter().enumerate().filter(|(i, _)| long_on[*i]).map(|(i, p)| (i as u32, *p)));
    }

    // ---- phase 5: measure ------------------------------------------------

    fn measure(&mut self, obs: &mut dyn Observer) -> io::Result<()> {
        if self.cfg.obstacle.enabled {
            let c = DVec2::from(self.cfg.obstacle.center_m);
            let r = self.cfg.obstacle.radius_m;
            let mut min = f64::INFINITY;
            let mut inside = 0u64;
            for (i, p) in self.pos.iter().enumerate() {
                let d = p.distance(c);
                min = min.min(d);
                if d < r {
                    inside += 1;
                    self.ever_inside[i] = true;
                }
            }
            self.totals.min_obstacle_distance_m = self.totals.min_obstacle_distance_m.min(min);
            if self.step > 0 {
                self.totals.intrusion_uav_s += inside as f64 * self.cfg.sim.dt_s;
            }
        }
        let safety = self.cfg.swarm.safety_distance_m;
        if safety > 0.0 {
            let g = &mut self.safety_grid;
            g.rebuild(self.pos.iter().enumerate().map(|(i, p)| (i as u32, *p)));
            let pairs = &mut self.close_pairs;
            g.for_each_pair_within(safety, |a, b, d| {
                if d < safety {
                    pairs.insert((u64::from(a) << 32) | u64::from(b));
                }
            });
        }
        if self.now >= self.next_snapshot && self.cfg.output.trajectory_interval_s > 0.0 {
            let heads: Vec<Option<u32>> = self
                .protocols
                .iter()
                .map(|p| p.cluster().filter(|v| v.role != binc_proto::ClusterRole::Unclustered).and_then(|v| v.head))
                .collect();
            obs.snapshot(self.now, &self.pos, &self.vel, &heads)?;
            self.next_snapshot += SimDuration::from_secs_f64(self.cfg.output.trajectory_interval_s);
        }
        if self.now >= self.next_sample || self.finished() {
            let s = self.sample();
            self.totals.add_sample(&s);
            obs.sample(&s)?;
            self.last_sample = Some(s);
            while self.next_sample <= self.now {
                self.next_sample += SimDuration::from_secs_f64(self.cfg.output.sample_interval_s);
            }
        }
        Ok(())
    }

    fn sample(&mut self) -> Sample {
        let n = self.pos.len();
        let reachability = self.reachability();
        let cl = self.clusters.sample(
            (&self.pos, &self.vel),
            &self.grids[0],
            self.channels[0].range(),
            self.channels[1].range(),
            DVec2::from(self.cfg.mission.destination_m),
        );
        self.last_clusters = cl;
        let range = self.channels[0].range();
        let mut uf = UnionFind::new(n);
        let mut links = 0u64;
        self.grids[0].for_each_pair_within(range, |a, b, _| {
            links += 1;
            uf.union(a, b);
        });
        let (components, largest) = uf.components();
        let (var, pol) = velocity_stats(&self.vel);
        let centroid = self.pos.iter().copied().sum::<DVec2>() / n as f64;
        let min_obstacle_distance_m = self.cfg.obstacle.enabled.then(|| {
            let c = DVec2::from(self.cfg.obstacle.center_m);
            self.pos.iter().map(|p| p.distance(c)).fold(f64::INFINITY, f64::min)
        });
        Sample {
            time_s: self.now.as_secs_f64(),
            velocity_variance: var,
            polarization: pol,
            mean_speed_mps: self.vel.iter().map(|v| v.length()).sum::<f64>() / n as f64,
            mean_degree: 2.0 * links as f64 / n as f64,
            components,
            largest_component_fraction: largest as f64 / n as f64,
            centroid_x_m: centroid.x,
            centroid_y_m: centroid.y,
            min_obstacle_distance_m,
            cumulative_overhead_kbit: self.net.total_bytes() as f64 * 8.0 / 1000.0,
            cumulative_packets_lost: self.net.lost.total(),
            route_reachability: reachability,
            cumulative_data_delivered: self.data.delivered,
            clusters: cl.map(|c| c.clusters),
            unclustered: cl.map(|c| c.unclustered),
            mean_cluster_size: cl.map(|c| c.mean_cluster_size),
            max_cluster_size: cl.map(|c| c.max_cluster_size),
            detached_members: cl.map(|c| c.detached),
            max_head_hops: cl.map(|c| c.max_head_hops),
            cumulative_cluster_switches: cl.map(|c| c.cumulative_switches),
            cumulative_leader_changes: cl.map(|c| c.cumulative_leader_changes),
            pattern_collective: cl.map(|c| c.collective),
            pattern_evasion: cl.map(|c| c.evasion),
            pattern_following: cl.map(|c| c.following),
            mean_radial_difference_m: cl.and_then(|c| c.mean_radial_difference_m),
            cumulative_intrusion_uav_s: self.cfg.obstacle.enabled.then_some(self.totals.intrusion_uav_s),
            cumulative_close_pairs: self.close_pairs.len(),
        }
    }

    /// The fraction of the sampled pairs (a, b) for which following each
    /// node's own next hop from a reaches b, loop-free within 64 hops, over
    /// links no longer than the channel's nominal range.
    fn reachability(&mut self) -> f64 {
        if self.reach_pairs.is_empty() {
            return 0.0;
        }
        let now = self.now;
        let mut ok = 0usize;
        let mut path = Vec::with_capacity(64);
        for k in 0..self.reach_pairs.len() {
            let (src, dst) = self.reach_pairs[k];
            path.clear();
            let mut at = src;
            for _ in 0..64 {
                if at == dst {
                    ok += 1;
                    break;
                }
                path.push(at);
                let Some(h) = self.protocols[at as usize].next_hop(now, dst) else { break };
                if h.node as usize >= self.pos.len() {
                    break;
                }
                let c = h.channel.index();
                let d = self.pos[at as usize].distance(self.pos[h.node as usize]);
                let radios = c == 0 || (self.long_on[at as usize] && self.long_on[h.node as usize]);
                if d > self.channels[c].range() || !radios || path.contains(&h.node) {
                    break;
                }
                at = h.node;
            }
        }
        ok as f64 / self.reach_pairs.len() as f64
    }
}
