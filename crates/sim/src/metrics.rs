//! What a run measures: traffic accounting from the transmitted bytes, and
//! swarm state sampled from the world (measurement only: controllers never
//! see any of this).

use std::collections::BTreeMap;

use binc_wire::{PACKET_HEADER_LEN, Packet, msg_type, purpose_split};
use glam::DVec2;
use serde::Serialize;

use binc_proto::Channel;

/// Bytes and counts of one message type.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TypeCount {
    /// Messages transmitted (originated and forwarded).
    pub messages: u64,
    /// Bytes of those messages, message header included.
    pub bytes: u64,
}

/// Why a packet did not reach a receiver.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Losses {
    /// Fading draw below the sensitivity, for receivers within the nominal
    /// range (beyond it, a failed draw is not a loss: no link was expected).
    pub fading: u64,
    /// Overlapping receptions on the same channel (both are lost).
    pub collision: u64,
    /// The receiver was transmitting on that channel.
    pub half_duplex: u64,
    /// The receiver was inside a jammed disk (a `jam` fault).
    pub jammed: u64,
    /// The extra loss of a `packet_loss` fault.
    pub injected: u64,
}

impl Losses {
    /// All causes together.
    pub fn total(&self) -> u64 {
        self.fading + self.collision + self.half_duplex + self.jammed + self.injected
    }

    /// Both channels' counts added, cause by cause.
    pub fn sum(l: &[Losses; 2]) -> Losses {
        let [a, b] = l;
        Losses {
            fading: a.fading + b.fading,
            collision: a.collision + b.collision,
            half_duplex: a.half_duplex + b.half_duplex,
            jammed: a.jammed + b.jammed,
            injected: a.injected + b.injected,
        }
    }
}

/// Traffic counters of a run, all derived from transmitted bytes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NetStats {
    /// Per message type.
    pub by_type: BTreeMap<u8, TypeCount>,
    /// RFC 3626 packet header bytes.
    pub packet_header_bytes: u64,
    /// Packets transmitted, per channel.
    pub packets_sent: [u64; 2],
    /// Packet bytes transmitted, per channel.
    pub bytes_sent: [u64; 2],
    /// Packets received intact.
    pub receptions: u64,
    /// Messages inside the packets received intact (each well-formed
    /// message of a packet counts once per receiver).
    pub message_receptions: u64,
    /// Receptions lost, by cause, per channel (0 short, 1 long).
    pub lost: [Losses; 2],
    /// Transmitted packets that did not parse (a protocol bug if non-zero).
    pub malformed_tx: u64,
    /// Routing bytes (packet and message headers, routing fields), per
    /// channel.
    pub routing_bytes: [u64; 2],
    /// Control bytes (fields that carry control data), per channel.
    pub control_bytes: [u64; 2],
    /// Queued long-channel protocol frames dropped because the radio was
    /// switched off before they went on air (data frames are counted in
    /// `DataStats::dropped_radio_off`).
    pub dropped_radio_off: u64,
    /// What the MAC did (all 0 with `radio.mac = "none"`).
    pub mac: MacCounters,
}

/// Counters of the IEEE 802.11 DCF (`radio.mac = "csma"`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct MacCounters {
    /// ACK frames sent.
    pub acks_sent: u64,
    /// Unicast frames whose ACK came back.
    pub acked: u64,
    /// ACKs awaited in vain (each leads to a retry or a drop).
    pub ack_timeouts: u64,
    /// Unicast frames given up after `radio.dcf.retry_limit` retries.
    pub retry_limit_drops: u64,
    /// Of those, frames the next hop had in fact received (only its ACKs
    /// were lost): not a data loss.
    pub retry_limit_drops_delivered: u64,
    /// Retransmissions a receiver recognised as duplicates (its ACK had
    /// been lost): acknowledged again, not passed up.
    pub duplicates_dropped: u64,
    /// Protocol frames dropped at a full interface queue (data frames are
    /// in `data.dropped_queue`).
    pub protocol_queue_drops: u64,
}

impl NetStats {
    /// Accounts one transmitted packet by its header and message types, and
    /// returns how many well-formed messages it carries.
    pub fn count_tx(&mut self, channel: Channel, bytes: &[u8]) -> u32 {
        self.packets_sent[channel.index()] += 1;
        self.bytes_sent[channel.index()] += bytes.len() as u64;
        let Ok(p) = Packet::new_checked(bytes) else {
            self.malformed_tx += 1;
            return 0;
        };
        let mut messages = 0;
        self.packet_header_bytes += PACKET_HEADER_LEN as u64;
        let ch = channel.index();
        self.routing_bytes[ch] += PACKET_HEADER_LEN as u64;
        for m in p.messages() {
            match m {
                Ok(m) => {
                    let c = self.by_type.entry(m.message_type()).or_default();
                    c.messages += 1;
                    c.bytes += u64::from(m.message_size());
                    let (routing, control) = purpose_split(m.message_type(), usize::from(m.message_size()));
                    self.routing_bytes[ch] += routing as u64;
                    self.control_bytes[ch] += control as u64;
                    messages += 1;
                }
                Err(_) => self.malformed_tx += 1,
            }
        }
        messages
    }

    /// Messages transmitted per type name (originated and forwarded).
    pub fn messages_by_type(&self) -> BTreeMap<String, u64> {
        let mut m = BTreeMap::new();
        for (t, c) in &self.by_type {
            *m.entry(msg_type::name(*t).to_string()).or_insert(0) += c.messages;
        }
        m
    }

    /// All transmitted packet bytes.
    pub fn total_bytes(&self) -> u64 {
        self.bytes_sent.iter().sum()
    }

    /// Per-node overhead in kbit/s: every bit transmitted by every node
    /// (originated and forwarded) divided by N and the simulated time.
    pub fn overhead_kbps_per_node(&self, n: usize, seconds: f64) -> Overhead {
        let k = |bytes: u64| bytes as f64 * 8.0 / 1000.0 / n as f64 / seconds.max(1e-9);
        let mut by_type = BTreeMap::new();
        for (t, c) in &self.by_type {
            *by_type.entry(msg_type::name(*t).to_string()).or_insert(0.0) += k(c.bytes);
        }
        let layer = |c: usize| LayerOverhead {
            total: k(self.bytes_sent[c]),
            routing: k(self.routing_bytes[c]),
            control: k(self.control_bytes[c]),
        };
        Overhead {
            total: k(self.total_bytes()),
            packet_header: k(self.packet_header_bytes),
            routing: k(self.routing_bytes.iter().sum()),
            control: k(self.control_bytes.iter().sum()),
            layer1: layer(0),
            layer2: layer(1),
            by_type,
            by_channel: BTreeMap::from([
                (Channel::Short.name().to_string(), k(self.bytes_sent[0])),
                (Channel::Long.name().to_string(), k(self.bytes_sent[1])),
            ]),
        }
    }
}

/// Per-node overhead of one layer (channel), kbit/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LayerOverhead {
    /// Everything sent on the channel.
    pub total: f64,
    /// Routing bytes (headers and routing fields).
    pub routing: f64,
    /// Control bytes (fields carrying control data).
    pub control: f64,
}

/// Per-node overhead, kbit/s.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Overhead {
    /// Everything transmitted.
    pub total: f64,
    /// The 4-byte RFC 3626 packet headers.
    pub packet_header: f64,
    /// Routing bytes, both channels.
    pub routing: f64,
    /// Control bytes, both channels.
    pub control: f64,
    /// Layer 1: the short channel.
    pub layer1: LayerOverhead,
    /// Layer 2: the long channel.
    pub layer2: LayerOverhead,
    /// Per message type (message headers included).
    pub by_type: BTreeMap<String, f64>,
    /// Per channel.
    pub by_channel: BTreeMap<String, f64>,
}

/// Union-find over node indices, for connected components.
#[derive(Debug, Clone)]
pub struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> Self {
        UnionFind { parent: (0..n as u32).collect(), size: vec![1; n] }
    }

    /// Representative of `x`'s set.
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = p;
        }
        x
    }

    /// Joins the sets of `a` and `b`.
    pub fn union(&mut self, a: u32, b: u32) {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return;
        }
        if self.size[a as usize] < self.size[b as usize] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b as usize] = a;
        self.size[a as usize] += self.size[b as usize];
    }

    /// The size of every set.
    pub fn component_sizes(&mut self) -> Vec<usize> {
        let roots: Vec<u32> = (0..self.parent.len() as u32).filter(|&x| self.find(x) == x).collect();
        roots.iter().map(|&x| self.size[x as usize] as usize).collect()
    }

    /// (number of sets, size of the largest).
    pub fn components(&mut self) -> (usize, usize) {
        let n = self.parent.len();
        let mut count = 0;
        let mut largest = 0;
        for x in 0..n as u32 {
            if self.find(x) == x {
                count += 1;
                largest = largest.max(self.size[x as usize] as usize);
            }
        }
        (count, largest)
    }
}

/// Velocity variance (mean squared deviation from the mean velocity, m^2/s^2)
/// and polarization (norm of the mean unit heading, 0..1) of a swarm.
pub fn velocity_stats(vel: &[DVec2]) -> (f64, f64) {
    if vel.is_empty() {
        return (0.0, 0.0);
    }
    let n = vel.len() as f64;
    let mean = vel.iter().copied().sum::<DVec2>() / n;
    let var = vel.iter().map(|v| v.distance_squared(mean)).sum::<f64>() / n;
    let heading = vel.iter().map(|v| v.try_normalize().unwrap_or(DVec2::ZERO)).sum::<DVec2>() / n;
    (var, heading.length())
}

/// One row of timeseries.csv.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Simulated time, s.
    pub time_s: f64,
    /// Velocity variance, m^2/s^2.
    pub velocity_variance: f64,
    /// Polarization order, 0..1.
    pub polarization: f64,
    /// Mean speed, m/s.
    pub mean_speed_mps: f64,
    /// Mean number of nodes within the short channel's nominal range.
    pub mean_degree: f64,
    /// Connected components of that disk graph.
    pub components: usize,
    /// Largest component / N.
    pub largest_component_fraction: f64,
    /// Centroid x, m.
    pub centroid_x_m: f64,
    /// Centroid y, m.
    pub centroid_y_m: f64,
    /// Smallest UAV distance to the obstacle centre now, m (empty without
    /// obstacle).
    pub min_obstacle_distance_m: Option<f64>,
    /// Bits transmitted by all nodes so far, kbit.
    pub cumulative_overhead_kbit: f64,
    /// The part of it sent on the short radio (inside clusters), kbit.
    pub cumulative_overhead_short_kbit: f64,
    /// The part of it sent on the long radio (between heads), kbit.
    pub cumulative_overhead_long_kbit: f64,
    /// Receptions lost so far, all causes.
    pub cumulative_packets_lost: u64,
    /// Fraction of the sampled ordered node pairs (a, b) for which following
    /// each node's next hop from a reaches b over links that exist.
    pub route_reachability: f64,
    /// Fraction of the same pairs that are connected at all, over short
    /// links within nominal range and long links within nominal range
    /// between nodes whose long radio is on: the best any routing could do.
    pub route_connected_share: f64,
    /// Data packets delivered so far.
    pub cumulative_data_delivered: u64,
    /// Cluster heads (empty for protocols without clusters).
    pub clusters: Option<usize>,
    /// Nodes in no cluster.
    pub unclustered: Option<usize>,
    /// Mean UAVs per cluster, head included.
    pub mean_cluster_size: Option<f64>,
    /// Largest cluster.
    pub max_cluster_size: Option<usize>,
    /// Members whose head is no longer a head (waiting out MAX_WAITING_TIME).
    pub detached_members: Option<usize>,
    /// Largest true hop distance of a member from its head (5: more than 4).
    pub max_head_hops: Option<u8>,
    /// Members more than two true hops from their head.
    pub members_beyond_two_hops: Option<usize>,
    /// Members more than two links from their head on the links the
    /// protocols hold (symmetric at both ends).
    pub members_beyond_two_link_hops: Option<usize>,
    /// Cluster switches so far.
    pub cumulative_cluster_switches: Option<u64>,
    /// Times a head named a different formation leader, so far.
    pub cumulative_leader_changes: Option<u64>,
    /// Formations (heads) in the collective pattern (BINC).
    pub pattern_collective: Option<usize>,
    /// Formations in the evasion pattern.
    pub pattern_evasion: Option<usize>,
    /// Formations in the local-following pattern.
    pub pattern_following: Option<usize>,
    /// Mean edge-to-edge gap between neighbouring formations, m (true
    /// positions).
    pub mean_radial_difference_m: Option<f64>,
    /// UAV-seconds spent inside the obstacle body so far (empty without
    /// obstacle).
    pub cumulative_intrusion_uav_s: Option<f64>,
    /// Distinct UAV pairs that have come closer than the safety distance so
    /// far.
    pub cumulative_close_pairs: usize,
}

#[cfg(test)]
mod tests {
    use super::*;
    use binc_wire::{BeaconRepr, MessageBody, MessageRepr, PacketRepr};
    use std::net::Ipv4Addr;

    #[test]
    fn counts_bytes_by_type() {
        let beacon = MessageRepr {
            vtime: 0,
            originator: Ipv4Addr::new(10, 0, 0, 1),
            ttl: 1,
            hop_count: 0,
            sequence: 1,
            body: MessageBody::Beacon(BeaconRepr { position: [0.0; 2], velocity: [0.0; 2] }),
        };
        let mut other = beacon.clone();
        other.body = MessageBody::Unknown { msg_type: 200, bytes: vec![1, 2, 3, 4] };
        let bytes = PacketRepr { sequence: 1, messages: vec![beacon, other] }.to_bytes().unwrap();
        let mut s = NetStats::default();
        assert_eq!(s.count_tx(Channel::Short, &bytes), 2);
        assert_eq!(s.packet_header_bytes, 4);
        assert_eq!(s.by_type[&msg_type::BEACON], TypeCount { messages: 1, bytes: 28 });
        assert_eq!(s.by_type[&200], TypeCount { messages: 1, bytes: 16 });
        assert_eq!(s.total_bytes(), 48);
        // 48 bytes from 2 nodes over 1 s: 0.192 kbit/s per node.
        let o = s.overhead_kbps_per_node(2, 1.0);
        assert!((o.total - 0.192).abs() < 1e-12);
        assert!((o.by_type["BEACON"] + o.by_type["OTHER_PRIVATE"] + o.packet_header - o.total).abs() < 1e-12);
        // The beacon (28 bytes) is control; headers and the unknown type routing.
        assert_eq!((s.control_bytes[0], s.routing_bytes[0]), (28, 20));
        assert!((o.layer1.control + o.layer1.routing - o.layer1.total).abs() < 1e-12);
        assert_eq!(o.layer2.total, 0.0);
    }

    #[test]
    fn components_and_velocity_stats() {
        let mut uf = UnionFind::new(5);
        uf.union(0, 1);
        uf.union(3, 4);
        uf.union(1, 0);
        assert_eq!(uf.components(), (3, 2));
        let (var, pol) = velocity_stats(&[DVec2::new(1.0, 0.0), DVec2::new(-1.0, 0.0)]);
        assert_eq!((var, pol), (1.0, 0.0));
        let (var, pol) = velocity_stats(&[DVec2::new(2.0, 0.0), DVec2::new(5.0, 0.0)]);
        assert_eq!((var, pol), (2.25, 1.0));
    }
}
