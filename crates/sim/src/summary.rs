//! summary.json: the headline figures of a run.

use serde::Serialize;

use std::collections::BTreeMap;

use crate::clusters::ClusterSummary;
use crate::metrics::{Losses, MacCounters, Overhead, Sample};
use crate::traffic::DataSummary;

/// Running totals over the samples and steps of a run.
#[derive(Debug, Clone)]
pub struct RunTotals {
    /// Samples taken.
    pub samples: u64,
    /// Sum of sampled mean degrees.
    pub sum_degree: f64,
    /// Sum of sampled largest-component fractions.
    pub sum_lcf: f64,
    /// Mean degree at t = 0.
    pub initial_degree: f64,
    /// Largest-component fraction at t = 0.
    pub initial_lcf: f64,
    /// Centroid at t = 0, m.
    pub initial_centroid: [f64; 2],
    /// Smallest distance of any UAV to the obstacle centre, m, checked every
    /// step.
    pub min_obstacle_distance_m: f64,
    /// UAV-seconds spent inside the obstacle body.
    pub intrusion_uav_s: f64,
    /// Pair-seconds spent closer than swarm.safety_distance_m.
    pub close_pair_s: f64,
}

impl Default for RunTotals {
    fn default() -> Self {
        RunTotals {
            samples: 0,
            sum_degree: 0.0,
            sum_lcf: 0.0,
            initial_degree: 0.0,
            initial_lcf: 0.0,
            initial_centroid: [0.0; 2],
            min_obstacle_distance_m: f64::INFINITY,
            intrusion_uav_s: 0.0,
            close_pair_s: 0.0,
        }
    }
}

impl RunTotals {
    /// Folds in one sample.
    pub fn add_sample(&mut self, s: &Sample) {
        if self.samples == 0 {
            self.initial_degree = s.mean_degree;
            self.initial_lcf = s.largest_component_fraction;
            self.initial_centroid = [s.centroid_x_m, s.centroid_y_m];
        }
        self.samples += 1;
        self.sum_degree += s.mean_degree;
        self.sum_lcf += s.largest_component_fraction;
    }
}

/// Packet counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PacketCounts {
    /// Packets sent on the short channel.
    pub sent_short: u64,
    /// Packets sent on the long channel.
    pub sent_long: u64,
    /// Packets received intact (one per receiver).
    pub receptions: u64,
    /// Transmitted packets that did not parse (always 0 unless a protocol
    /// is broken).
    pub malformed_tx: u64,
    /// Received packets a protocol could not parse.
    pub malformed_rx: u64,
}

/// How the route reachability walks ended, summed over every sample (each
/// sample walks every sampled pair once), so that a shortfall has causes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct RouteWalks {
    /// The walk reached the destination.
    pub reached: u64,
    /// It did not, and the pair was not connected at all in the graph of
    /// the radios that were on (no routing could have reached it).
    pub unconnected: u64,
    /// Connected, but the source had no route.
    pub no_route_at_source: u64,
    /// Connected, but a node on the way had no route.
    pub no_route_on_the_way: u64,
    /// Connected, but the next hop was out of reach: the reception
    /// probability of the hop below `output.reach_min_link_probability`
    /// (a link that has faded or moved away since the routes were made).
    pub weak_link: u64,
    /// Connected, but the long radio of the node or its next hop was off.
    pub radio_off: u64,
    /// Connected, but the walk came back to a node it had passed (a loop).
    pub looped: u64,
    /// Connected, but 64 hops did not reach the destination.
    pub too_long: u64,
    /// The two no-route cases by the role of the node that had no route.
    pub no_route_by_role: RoleCounts,
    /// The two no-route cases by the cause a clustered protocol gives.
    pub no_route_cause: NoRouteCounts,
    /// The `no_list_from_destinations_head` failures by how long the head
    /// without the list, and the destination's head, had been heads.
    pub no_list_by_head_age: NoListAges,
    /// The head-to-head failures (`no_list_from_destinations_head` and
    /// `destination_head_unreachable` at a head) by what the long channel
    /// offered between the two heads.
    pub head_failures_by_backbone: BackboneGaps,
}

/// Where the backbone between a head without a route and the destination's
/// head was missing (docs/outputs.md, `route_walks`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct BackboneGaps {
    /// No path of long links (radios on, reception probability at least
    /// `output.reach_min_link_probability`) joined the two heads: only
    /// short-channel paths through members of other clusters did.
    pub heads_apart: u64,
    /// A path of such long links joined them, but not one of long links
    /// both ends held symmetric (link sensing had not caught up).
    pub links_not_sensed: u64,
    /// A path of long links both ends held symmetric joined them: the
    /// HTCs did not carry what routing needs over it.
    pub links_sensed: u64,
}

/// Head ages of the failures for want of a member list: seconds since the
/// head was elected, in the bins [0, 5), [5, 10), [10, 20), [20, 40) and
/// 40 or more (docs/outputs.md, `route_walks`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct NoListAges {
    /// The head that had no list.
    pub at_head_s: [u64; 5],
    /// The destination's head (as the destination believes).
    pub destination_head_s: [u64; 5],
    /// The destination's head was no longer a head (the destination waits
    /// out MAX_WAITING_TIME).
    pub destination_head_gone: u64,
}

impl NoListAges {
    /// The bin of an age of `s` seconds.
    pub fn bin(s: f64) -> usize {
        match s {
            a if a < 5.0 => 0,
            a if a < 10.0 => 1,
            a if a < 20.0 => 2,
            a if a < 40.0 => 3,
            _ => 4,
        }
    }
}

/// No-route failures by cause (docs/outputs.md, `route_walks`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct NoRouteCounts {
    /// The destination is in no member list the node has, though it holds
    /// a valid list from the destination's own head.
    pub destination_not_in_its_heads_list: u64,
    /// The destination is in no member list the node has, and it holds no
    /// valid list from the destination's own head.
    pub no_list_from_destinations_head: u64,
    /// Of the two, the destination was in no cluster at that moment (so
    /// no list could have named it).
    pub destination_unclustered: u64,
    /// The destination's head is not reachable over the known backbone.
    pub destination_head_unreachable: u64,
    /// A member has no route to its head.
    pub own_head_unreachable: u64,
    /// A member's head stepped down; the head it names is out of reach.
    pub head_stepped_down: u64,
    /// An unclustered node, the destination beyond its 2-hop neighbourhood.
    pub unclustered: u64,
    /// No cause given (flat protocols).
    pub not_given: u64,
}

/// Counts by a node's cluster role (`flat`: a protocol without clusters).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct RoleCounts {
    /// Protocols without clusters.
    pub flat: u64,
    /// Nodes in no cluster.
    pub unclustered: u64,
    /// Cluster members.
    pub member: u64,
    /// Cluster heads.
    pub head: u64,
}

/// Lost receptions by cause.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LostCounts {
    /// Fading within the nominal range.
    pub fading: u64,
    /// Overlapping receptions.
    pub collision: u64,
    /// Receiver busy transmitting.
    pub half_duplex: u64,
    /// Receiver inside a jammed disk (faults).
    pub jammed: u64,
    /// Extra loss injected by a packet_loss fault.
    pub injected: u64,
    /// All causes.
    pub total: u64,
}

impl From<Losses> for LostCounts {
    fn from(l: Losses) -> Self {
        LostCounts {
            fading: l.fading,
            collision: l.collision,
            half_duplex: l.half_duplex,
            jammed: l.jammed,
            injected: l.injected,
            total: l.total(),
        }
    }
}

/// Lost receptions by cause on each channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LostByChannel {
    /// The short channel.
    pub short: LostCounts,
    /// The long channel.
    pub long: LostCounts,
}

/// The MAC section of summary.json.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MacSummary {
    /// radio.mac.
    pub kind: &'static str,
    /// The DCF's counters.
    #[serde(flatten)]
    pub counters: MacCounters,
}

/// The content of summary.json. docs/outputs.md documents every key.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Number of UAVs.
    pub n: usize,
    /// Master seed.
    pub seed: u64,
    /// Scenario name.
    pub scenario: String,
    /// network.protocol.
    pub protocol: String,
    /// control.algorithm.
    pub control: String,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall-clock time of the run, s (the only non-deterministic value).
    pub wall_time_s: f64,
    /// Control steps run.
    pub steps: u64,
    /// Events processed (timers and transmission ends).
    pub events: u64,
    /// Mean short-range degree, averaged over samples.
    pub mean_degree: f64,
    /// Mean degree at t = 0.
    pub initial_mean_degree: f64,
    /// Mean degree at the end.
    pub final_mean_degree: f64,
    /// Largest connected component / N, averaged over samples.
    pub largest_component_fraction: f64,
    /// The same at t = 0.
    pub initial_largest_component_fraction: f64,
    /// The same at the end.
    pub final_largest_component_fraction: f64,
    /// Connected components at the end.
    pub final_components: usize,
    /// Per-node overhead, kbit/s.
    pub overhead_kbps_per_node: Overhead,
    /// Packet counts.
    pub packets: PacketCounts,
    /// Lost receptions by cause.
    pub packets_lost: LostCounts,
    /// The same per channel.
    pub packets_lost_by_channel: LostByChannel,
    /// radio.mac and what the MAC did.
    pub mac: MacSummary,
    /// Messages transmitted per type (originated and forwarded).
    pub messages_by_type: BTreeMap<String, u64>,
    /// Data traffic.
    pub data: DataSummary,
    /// Route reachability over the sampled pairs, at the end.
    pub final_route_reachability: f64,
    /// The share of the sampled pairs connected at all, at the end.
    pub final_route_connected_share: f64,
    /// How every sample's reachability walks ended.
    pub route_walks: RouteWalks,
    /// Cluster statistics (null for protocols without clusters).
    pub clustering: Option<ClusterSummary>,
    /// Smallest distance of any UAV to the obstacle centre over the run, m
    /// (null without obstacle).
    pub min_obstacle_distance_m: Option<f64>,
    /// UAV-seconds inside the obstacle body.
    pub obstacle_intrusions: f64,
    /// UAVs that entered the obstacle body at least once.
    pub obstacle_intruders: usize,
    /// Distinct UAV pairs that came closer than swarm.safety_distance_m.
    pub collisions: usize,
    /// Pair-seconds spent closer than it (each pair, each step it is).
    pub collision_pair_s: f64,
    /// Velocity variance at the end, m^2/s^2.
    pub final_velocity_variance: f64,
    /// Polarization at the end.
    pub final_polarization: f64,
    /// Mean speed at the end, m/s.
    pub final_mean_speed_mps: f64,
    /// Centroid at t = 0, m.
    pub initial_centroid_m: [f64; 2],
    /// Centroid at the end, m.
    pub final_centroid_m: [f64; 2],
    /// Recovery from each `[[faults]]` entry, in order (empty without).
    pub faults: Vec<crate::recovery::FaultSummary>,
}
