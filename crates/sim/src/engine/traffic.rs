//! Traffic: the constant-bit-rate data flows, their counters, and the
//! sampled pairs on which route reachability is measured. Data packets are
//! originated on flow ticks (phase **deliver**), forwarded hop by hop over
//! the medium, and delivered or dropped under a named cause.

use binc_proto::{Channel, SimTime};
use binc_wire::{DataPacket, DataRepr, addr_to_node, node_to_addr};

use super::frame::{Frame, FrameKind};
use super::medium::{Fate, Rx};
use super::{Event, Simulation};
use crate::config::Config;
use crate::event::EventClass;
use crate::traffic::{DataStats, Flow, flows, reach_pairs, wire_sequence};

/// The data flows and what became of their packets.
pub(super) struct Traffic {
    /// The flows, by flow id.
    pub flows: Vec<Flow>,
    /// Counters of the data packets.
    pub data: DataStats,
    /// The ordered pairs route reachability is measured on.
    pub reach_pairs: Vec<(u32, u32)>,
    /// Bit k: the packet with wire sequence number k was sent while its
    /// endpoints were connected (as of the last sample).
    connected: Vec<u64>,
    /// Per second of origin: packets originated, and of those delivered.
    pub by_second: Vec<(u64, u64)>,
}

impl Traffic {
    /// The flows and reachability pairs of `cfg`, nothing sent yet.
    pub fn new(cfg: &Config) -> Traffic {
        Traffic {
            flows: flows(cfg),
            data: DataStats::default(),
            reach_pairs: reach_pairs(cfg),
            connected: Vec::new(),
            by_second: vec![(0, 0); cfg.sim.duration_s.ceil() as usize + 1],
        }
    }
}

impl Simulation {
    /// Flow `f` originates its next packet at its source.
    pub(super) fn on_flow_tick(&mut self, f: u32, t: SimTime) {
        let flow = self.traffic.flows[f as usize];
        if !self.faults.node_up(flow.source) {
            // A source held down originates nothing.
            self.queue.push(t + flow.interval, EventClass::Timer, Event::FlowTick(f));
            return;
        }
        if let Some(b) = self.traffic.by_second.get_mut(t.as_secs_f64() as usize) {
            b.0 += 1;
        }
        let repr = DataRepr {
            source: node_to_addr(flow.source),
            destination: node_to_addr(flow.destination),
            flow: u16::try_from(f).expect("config validation caps traffic.flows at 65535"),
            ttl: self.cfg.traffic.ttl,
            hop_count: 0,
            sequence: wire_sequence(self.traffic.data.sent),
            origin_time_us: t.0,
            payload_len: self.cfg.traffic.packet_bytes as usize,
            via: None,
        };
        let component = &self.recorder.component;
        if component[flow.source as usize] == component[flow.destination as usize] {
            let k = repr.sequence as usize;
            let bits = &mut self.traffic.connected;
            if bits.len() <= k / 64 {
                bits.resize(k / 64 + 1, 0);
            }
            bits[k / 64] |= 1 << (k % 64);
            self.traffic.data.sent_connected += 1;
        }
        self.traffic.data.sent += 1;
        self.route_data(flow.source, repr.to_bytes(), t);
        self.queue.push(t + flow.interval, EventClass::Timer, Event::FlowTick(f));
    }

    /// Only the next hop takes a unicast frame; if it did not get it, the
    /// sender retries (idealised link-layer acknowledgement).
    pub(super) fn deliver_unicast(
        &mut self,
        sender: u32,
        channel: Channel,
        mut frame: Frame,
        receivers: &[Rx],
        t: SimTime,
    ) {
        let target = frame.target.expect("data frames have a next hop");
        let got = receivers.iter().any(|r| r.node == target && r.fate == Fate::Ok);
        if got {
            self.forward_data(target, frame.bytes, t);
        } else if frame.retries_left > 0 {
            frame.retries_left -= 1;
            self.medium.ifaces[sender as usize][channel.index()].queue.push_front(frame);
        } else {
            self.traffic.data.dropped_link += 1;
        }
    }

    /// A data packet arrived at `node` over one hop.
    pub(super) fn forward_data(&mut self, node: u32, mut bytes: Vec<u8>, t: SimTime) {
        let Ok(mut p) = DataPacket::new_checked(&mut bytes[..]) else {
            self.traffic.data.dropped_malformed += 1;
            return;
        };
        p.set_hop_count(p.hop_count().saturating_add(1));
        p.set_ttl(p.ttl().saturating_sub(1));
        self.route_data(node, bytes, t);
    }

    /// `node` holds a data packet: deliver it, or hand it to the next hop
    /// its protocol names.
    fn route_data(&mut self, node: u32, bytes: Vec<u8>, t: SimTime) {
        let n = self.world.len();
        let data = &mut self.traffic.data;
        let Ok(p) = DataPacket::new_checked(&bytes[..]) else {
            data.dropped_malformed += 1;
            return;
        };
        let r = DataRepr::parse(&p);
        if !self.faults.node_up(node) {
            data.dropped_radio_off += 1; // it reached a node that has just gone down
            return;
        }
        let Some(dest) = addr_to_node(r.destination).filter(|d| (*d as usize) < n) else {
            data.dropped_malformed += 1;
            return;
        };
        if dest == node {
            data.delivered += 1;
            if let Some(b) = self.traffic.by_second.get_mut(SimTime(r.origin_time_us).as_secs_f64() as usize) {
                b.1 += 1;
            }
            let k = r.sequence as usize;
            if self.traffic.connected.get(k / 64).is_some_and(|w| w >> (k % 64) & 1 == 1) {
                data.delivered_connected += 1;
            }
            data.sum_hops += u64::from(r.hop_count);
            data.sum_delay_us += t.saturating_since(SimTime(r.origin_time_us)).0;
            return;
        }
        if r.ttl == 0 {
            data.dropped_ttl += 1;
            return;
        }
        let was = r.via.and_then(addr_to_node);
        let mut via = was;
        match self.protocols[node as usize].next_hop_via(t, dest, &mut via) {
            Some(h) if h.node as usize >= n || h.node == node => self.traffic.data.dropped_no_route += 1,
            None => self.traffic.data.dropped_no_route += 1,
            Some(h) => {
                // The protocol set or cleared the waypoint: the packet says so.
                let bytes = if via == was { bytes } else { DataRepr { via: via.map(node_to_addr), ..r }.to_bytes() };
                let frame = Frame::new(FrameKind::Data, bytes, Some(h.node), self.cfg.traffic.link_retries);
                self.enqueue(node, h.channel, frame, t);
            }
        }
    }

    /// Walks every sampled pair (a, b): following each node's own next hop
    /// from a reaches b, loop-free within 64 hops, over links whose
    /// reception probability is at least
    /// `output.reach_min_link_probability`. Returns how each walk ended and
    /// at which node, in pair order.
    pub(super) fn reachability_walks(&mut self) -> Vec<(Walk, u32, Option<u32>)> {
        let pairs = &self.traffic.reach_pairs;
        let now = self.now;
        let (pos, on) = (&self.world.pos, &self.medium.on);
        let mut path = Vec::with_capacity(64);
        let mut walks = Vec::with_capacity(pairs.len());
        for &(src, dst) in pairs {
            path.clear();
            let mut at = src;
            let mut via = None;
            let mut end = Walk::TooLong;
            for _ in 0..64 {
                if at == dst {
                    end = Walk::Reached;
                    break;
                }
                // A node passed twice with the same waypoint is a loop; with
                // another (a tier head's detour), it is not.
                path.push((at, via));
                let hop = self.protocols[at as usize]
                    .next_hop_via(now, dst, &mut via)
                    .filter(|h| (h.node as usize) < pos.len());
                let Some(h) = hop else {
                    end = if at == src { Walk::NoRouteAtSource } else { Walk::NoRouteOnTheWay };
                    break;
                };
                let c = h.channel.index();
                let d = pos[at as usize].distance(pos[h.node as usize]);
                let radios = on[c][at as usize] && on[c][h.node as usize];
                end = if !radios {
                    Walk::RadioOff
                } else if d > self.medium.link_range[c] {
                    Walk::WeakLink
                } else if path.contains(&(h.node, via)) {
                    Walk::Looped
                } else {
                    at = h.node;
                    continue;
                };
                break;
            }
            walks.push((end, at, via));
        }
        walks
    }
}

/// How one reachability walk ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Walk {
    Reached,
    NoRouteAtSource,
    NoRouteOnTheWay,
    WeakLink,
    RadioOff,
    Looped,
    TooLong,
}

#[cfg(test)]
mod tests {
    use binc_proto::SimTime;
    use glam::DVec2;

    use crate::config::{Config, Mobility, ScenarioKind};
    use crate::{InitialState, Simulation};

    fn two_nodes() -> Simulation {
        let mut cfg = Config::builtin(ScenarioKind::Straight);
        cfg.swarm.n = 2;
        cfg.swarm.mobility = Mobility::Static;
        let init = InitialState { positions: vec![DVec2::ZERO, DVec2::X * 50.0], velocities: vec![DVec2::ZERO; 2] };
        Simulation::new(cfg, init)
    }

    #[test]
    fn malformed_data_packets_are_dropped_under_their_own_cause() {
        let mut sim = two_nodes();
        // Two packets counted as sent arrive broken at a hop: one truncated,
        // one for an address that is no node.
        sim.traffic.data.sent += 2;
        sim.forward_data(1, vec![0; 3], SimTime(1));
        let bad_dest = binc_wire::DataRepr {
            source: binc_wire::node_to_addr(0),
            destination: std::net::Ipv4Addr::new(192, 168, 0, 1),
            flow: 0,
            ttl: 8,
            hop_count: 0,
            sequence: 0,
            origin_time_us: 0,
            payload_len: 4,
            via: None,
        }
        .to_bytes();
        sim.forward_data(1, bad_dest, SimTime(1));
        let data = &sim.traffic.data;
        assert_eq!(data.dropped_malformed, 2);
        assert_eq!(data.summary(1).in_flight, 0);
        assert_eq!(sim.data_in_flight(), 0);
    }
}
