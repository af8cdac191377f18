//! The simulation engine. A [`Simulation`] is four parts, one module each,
//! around one event queue and the nodes' protocol instances:
//!
//! - the **world** ([`world`]): the bodies (positions, velocities), the
//!   spatial grids, the obstacle bookkeeping;
//! - the **medium** ([`medium`]): the two channels, every node's radio
//!   interfaces, the transmissions on air, the packet tap;
//! - **traffic** ([`traffic`]): the data flows, their counters, the pairs
//!   route reachability is measured on;
//! - the **recorder** ([`recorder`]): traffic counters, running totals,
//!   the close-pair set, the cluster tracker, when samples are due.
//!
//! One queue orders every event (protocol timers, transmission ends, flow
//! ticks) by (time, class, FIFO), so the radio and the flows cannot have
//! queues of their own. Each control step of length dt runs these phases,
//! always in this order:
//!
//! 1. **deliver** ([`medium`], [`traffic`]): pop every event before the
//!    end of the step in (time, class, FIFO) order: timers (protocols send),
//!    transmission ends (packets are delivered, data frames forwarded or
//!    retried) and flow ticks (data packets originate). Nodes move linearly
//!    within the step, so a packet sent at time t is judged on the distances
//!    at t. The first error of the packet tap ends the step here.
//! 2. **observe clusters** ([`recorder`]): role and head changes the
//!    delivered packets caused, reported to the observer as of the step's
//!    end.
//! 3. **control** ([`control`]): each node's controller computes its force
//!    from its own state, its own obstacle sensor and its protocol's
//!    neighbour table (in parallel: each node reads only its own protocol
//!    instance).
//! 4. **integrate** ([`world`]): p += v dt, v += f dt (f clamped to a_max,
//!    |v| to v_max); the clock moves to the end of the step.
//! 5. **index** ([`world`]): read which long radios are on and rebuild the
//!    spatial grids for the next step.
//! 6. **measure** ([`recorder`]): obstacle, collision and, when due,
//!    sampled swarm metrics and trajectory snapshots.
//!
//! Before the first step, phases index and measure run once (t = 0).

use binc_proto::{ClusterRole, Protocol, SimDuration, SimTime};
use glam::DVec2;

use crate::clusters::{ClusterEvent, ClusterSample};
use crate::config::Config;
use crate::event::{EventClass, EventQueue};
use crate::metrics::{NetStats, Sample};
use crate::network::build_protocol;
use crate::scenario::InitialState;
use crate::traffic::DataStats;

mod control;
mod error;
mod faults;
mod frame;
mod mac;
mod medium;
mod recorder;
mod traffic;
mod world;

pub use error::SimError;
pub use faults::FaultEvent;
use faults::Faults;
pub use frame::FrameKind;
use medium::Medium;
pub use medium::{PacketTap, TxRecord};
use recorder::Recorder;
use traffic::Traffic;
use world::World;

/// Receives what the run records as it goes.
pub trait Observer {
    /// A timeseries row.
    fn sample(&mut self, s: &Sample) -> Result<(), SimError>;
    /// Every node's motion and place in the hierarchy at one instant
    /// (trajectories.csv, links.csv).
    fn snapshot(&mut self, s: &Snapshot<'_>) -> Result<(), SimError>;
    /// Role and head changes seen at the end of the step ending at `t`.
    fn cluster_events(&mut self, _t: SimTime, _events: &[ClusterEvent]) -> Result<(), SimError> {
        Ok(())
    }
    /// Faults that started or ended during the step (faults.csv).
    fn fault_events(&mut self, _events: &[FaultEvent]) -> Result<(), SimError> {
        Ok(())
    }
}

/// One node's place in the hierarchy at a snapshot, as the node itself
/// holds it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeState {
    /// Its role; `None` for a protocol without clusters.
    pub role: Option<ClusterRole>,
    /// Its cluster head (itself for a head; `None` when unclustered).
    pub head: Option<u32>,
    /// The formation leader its head named.
    pub leader: Option<u32>,
    /// Its social level, hops from the leader (`None`: unassigned).
    pub level: Option<u8>,
    /// Its symmetric neighbours on the short radio.
    pub neighbours: u32,
}

/// Every node at one instant.
pub struct Snapshot<'a> {
    /// When.
    pub time: SimTime,
    /// Positions, m.
    pub pos: &'a [DVec2],
    /// Velocities, m/s.
    pub vel: &'a [DVec2],
    /// Each node's place in the hierarchy.
    pub nodes: &'a [NodeState],
    /// The symmetric links as the protocols hold them, short radio then
    /// long (pairs `a < b`, sorted; a pair is a link if either end lists
    /// the other), when a link snapshot is due (`output.links_interval_s`).
    pub links: Option<&'a [Vec<(u32, u32)>; 2]>,
}

/// An observer that records nothing (benchmarks).
pub struct NullObserver;

impl Observer for NullObserver {
    fn sample(&mut self, _: &Sample) -> Result<(), SimError> {
        Ok(())
    }
    fn snapshot(&mut self, _: &Snapshot<'_>) -> Result<(), SimError> {
        Ok(())
    }
}

/// An event of the queue: what the medium, the DCF, the flows and the
/// faults schedule.
#[derive(Debug, Clone, Copy)]
enum Event {
    /// A protocol timer of a node.
    Timer(u32),
    /// A transmission ends (its receptions complete).
    TxEnd(u32),
    /// Data flow f originates its next packet.
    FlowTick(u32),
    /// Fault k starts (false) or ends (true).
    Fault(u32, bool),
    /// The backoff of (node, channel) runs out (stale unless the tag is
    /// the interface's).
    MacAccess(u32, u8, u32),
    /// (node, channel) acknowledges the unicast frame it took from the
    /// third field.
    AckSend(u32, u8, u32),
    /// (node, channel) stops waiting for an ACK (stale unless the tag is
    /// the interface's).
    AckTimeout(u32, u8, u32),
}

/// A running simulation.
pub struct Simulation {
    cfg: Config,
    dt: SimDuration,
    steps_total: u64,
    step: u64,
    now: SimTime,
    /// One protocol instance per node.
    protocols: Vec<Box<dyn Protocol>>,
    /// Every event of the run.
    queue: EventQueue<Event>,
    /// Each node's pending timer event (`NEVER`: none).
    wake: Vec<SimTime>,
    world: World,
    medium: Medium,
    traffic: Traffic,
    recorder: Recorder,
    faults: Faults,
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
        let medium = Medium::new(&cfg, n);
        let reach = [medium.channels[0].reach(), medium.channels[1].reach()];
        let mut sim = Simulation {
            dt: SimDuration::from_secs_f64(cfg.sim.dt_s),
            steps_total: (cfg.sim.duration_s / cfg.sim.dt_s).round() as u64,
            step: 0,
            now: SimTime::ZERO,
            protocols,
            queue: EventQueue::new(),
            wake: vec![SimTime::NEVER; n],
            world: World::new(&cfg, init.positions, init.velocities, reach),
            medium,
            traffic: Traffic::new(&cfg),
            recorder: Recorder::new(n, cfg.faults.len()),
            faults: Faults::new(&cfg.faults, n),
            cfg,
        };
        sim.schedule_faults();
        for i in 0..n as u32 {
            sim.reschedule(i, SimTime::ZERO);
        }
        for (f, flow) in sim.traffic.flows.iter().enumerate() {
            sim.queue.push(flow.first, EventClass::Timer, Event::FlowTick(f as u32));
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
        &self.world.pos
    }

    /// Node velocities now, m/s.
    pub fn velocities(&self) -> &[DVec2] {
        &self.world.vel
    }

    /// Whether node `i` is up (no `node_loss` fault holds it down).
    pub fn node_up(&self, i: u32) -> bool {
        self.faults.node_up(i)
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
        self.recorder.last_clusters
    }

    /// Traffic counters so far.
    pub fn net_stats(&self) -> &NetStats {
        &self.recorder.net
    }

    /// Data traffic counters so far.
    pub fn data_stats(&self) -> &DataStats {
        &self.traffic.data
    }

    /// Data packets queued at an interface or on air now, counted on the
    /// interfaces themselves (at the end of a run, `data.in_flight` of the
    /// summary must equal it).
    pub fn data_in_flight(&self) -> u64 {
        self.medium.data_frames()
    }

    /// Sees every transmitted frame from now on (for `--pcap`).
    pub fn set_packet_tap(&mut self, tap: Box<dyn PacketTap>) {
        self.medium.tap = Some(tap);
    }

    /// Takes the packet tap back (to finish writing it).
    pub fn take_packet_tap(&mut self) -> Option<Box<dyn PacketTap>> {
        self.medium.tap.take()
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
    pub fn run(&mut self, obs: &mut dyn Observer, mut progress: impl FnMut(&Simulation)) -> Result<(), SimError> {
        if self.step == 0 {
            self.measure(obs)?;
        }
        while !self.finished() {
            self.step_once(obs)?;
            progress(self);
        }
        Ok(())
    }

    /// Runs one control step: every phase of the module documentation, in
    /// its order.
    pub fn step_once(&mut self, obs: &mut dyn Observer) -> Result<(), SimError> {
        let end = self.now + self.dt;
        // 1. deliver
        self.deliver(end);
        if let Some(e) = self.medium.tap_error.take() {
            return Err(e);
        }
        // 2. observe clusters
        self.observe_clusters(end, obs)?;
        // 3. control
        let forces = self.control(end);
        // 4. integrate
        self.world.integrate(&forces, &self.cfg);
        self.now = end;
        self.step += 1;
        // 5. index
        self.index();
        // 6. measure
        self.measure(obs)
    }
}
