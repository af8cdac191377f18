//! Phase 1, deliver: events, transmissions on the two channels (airtime,
//! collisions, half duplex, interface queues), packet delivery to
//! protocols, and hop-by-hop forwarding of data packets.

use std::collections::VecDeque;
use std::io;

use binc_proto::{Channel, Outgoing, Received, SimTime};
use binc_wire::{DataPacket, DataRepr, addr_to_node, node_to_addr};

use super::Simulation;
use crate::event::EventClass;
use crate::traffic::wire_sequence;

#[derive(Debug, Clone, Copy)]
pub(super) enum Event {
    /// A protocol timer of a node.
    Timer(u32),
    /// A transmission ends (its receptions complete).
    TxEnd(u32),
    /// Data flow f originates its next packet.
    FlowTick(u32),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fate {
    Ok,
    Collided,
    HalfDuplex,
}

#[derive(Debug, Clone, Copy)]
struct Rx {
    node: u32,
    fate: Fate,
}

/// What a frame carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameKind {
    /// An RFC 3626 packet, broadcast: protocol overhead.
    Protocol,
    /// A data packet, unicast to one next hop.
    Data,
}

/// A frame waiting for, or on, an interface.
#[derive(Debug, Clone)]
pub(super) struct Frame {
    kind: FrameKind,
    bytes: Vec<u8>,
    /// The next hop of a unicast frame.
    target: Option<u32>,
    retries_left: u8,
}

#[derive(Debug)]
pub(super) struct Transmission {
    sender: u32,
    channel: Channel,
    frame: Frame,
    receivers: Vec<Rx>,
}

#[derive(Debug, Clone, Copy)]
struct ActiveRx {
    tx: u32,
    slot: u32,
    /// When that transmission ends: one ending at t does not overlap one
    /// starting at t, even before its end event has been handled.
    end: SimTime,
}

/// One radio interface of one node.
#[derive(Debug, Default)]
pub(super) struct Iface {
    /// The transmission on air from this interface, if any.
    sending: Option<u32>,
    /// Frames waiting for the interface.
    queue: VecDeque<Frame>,
    /// Receptions in progress.
    active: Vec<ActiveRx>,
}

/// A transmitted frame, as a packet capture sees it.
#[derive(Debug, Clone, Copy)]
pub struct TxRecord<'a> {
    /// Start of the transmission.
    pub time: SimTime,
    /// Transmitting node.
    pub sender: u32,
    /// Channel.
    pub channel: Channel,
    /// Protocol (broadcast) or data (unicast).
    pub kind: FrameKind,
    /// Next hop of a unicast frame.
    pub target: Option<u32>,
    /// The frame's bytes (RFC 3626 packet or data packet).
    pub bytes: &'a [u8],
}

/// Sees every transmitted frame (for example a pcap writer).
pub trait PacketTap: Send + Sync {
    /// One frame goes on air.
    fn frame(&mut self, rec: &TxRecord<'_>) -> io::Result<()>;
    /// The run is over: flush and close.
    fn finish(self: Box<Self>) -> io::Result<()>;
}

impl Simulation {
    /// Data packets queued at an interface or on air now.
    pub fn data_in_flight(&self) -> u64 {
        let queued = self.ifaces.iter().flatten().flat_map(|i| &i.queue).filter(|f| f.kind == FrameKind::Data).count();
        let on_air = self.txs.iter().flatten().filter(|t| t.frame.kind == FrameKind::Data).count();
        (queued + on_air) as u64
    }

    pub(super) fn deliver(&mut self, end: SimTime) {
        while let Some((t, ev)) = self.queue.pop_before(end) {
            match ev {
                Event::Timer(i) => self.on_timer(i, t),
                Event::TxEnd(tx) => self.on_tx_end(tx, t),
                Event::FlowTick(f) => self.on_flow_tick(f, t),
            }
        }
    }

    pub(super) fn reschedule(&mut self, i: u32, t: SimTime) {
        let at = self.protocols[i as usize].poll_at().max(t);
        if at < self.wake[i as usize] {
            self.wake[i as usize] = at;
            self.queue.push(at, EventClass::Timer, Event::Timer(i));
        }
    }

    fn on_timer(&mut self, i: u32, t: SimTime) {
        if self.wake[i as usize] != t {
            return; // superseded by an earlier wake-up
        }
        self.wake[i as usize] = SimTime::NEVER;
        if self.protocols[i as usize].poll_at() <= t {
            let k = self.kinematics(i, t);
            let mut out = std::mem::take(&mut self.out_buf);
            self.protocols[i as usize].on_timer(t, &k, &mut out);
            self.send_all(i, t, &mut out);
            self.out_buf = out;
        }
        self.reschedule(i, t);
    }

    fn send_all(&mut self, i: u32, t: SimTime, out: &mut Vec<Outgoing>) {
        for o in out.drain(..) {
            let frame = Frame { kind: FrameKind::Protocol, bytes: o.bytes, target: None, retries_left: 0 };
            self.enqueue(i, o.channel, frame, t);
        }
    }

    fn enqueue(&mut self, i: u32, channel: Channel, frame: Frame, t: SimTime) {
        let iface = &mut self.ifaces[i as usize][channel.index()];
        iface.queue.push_back(frame);
        if iface.sending.is_none() {
            self.start_tx(i, channel, t);
        }
    }

    fn start_tx(&mut self, i: u32, channel: Channel, t: SimTime) {
        let c = channel.index();
        let Some(frame) = self.ifaces[i as usize][c].queue.pop_front() else { return };
        if channel == Channel::Long && !self.long_on[i as usize] {
            // The long radio was switched off (a head stepped down) with
            // frames still queued: they never go on air.
            match frame.kind {
                FrameKind::Protocol => self.net.dropped_radio_off += 1,
                FrameKind::Data => self.data.dropped_radio_off += 1,
            }
            if !self.ifaces[i as usize][c].queue.is_empty() {
                self.start_tx(i, channel, t);
            }
            return;
        }
        match frame.kind {
            FrameKind::Protocol => self.net.count_tx(channel, &frame.bytes),
            FrameKind::Data => {
                self.data.frames += 1;
                self.data.bytes += frame.bytes.len() as u64;
            }
        }
        if let Some(tap) = self.tap.as_mut() {
            let rec =
                TxRecord { time: t, sender: i, channel, kind: frame.kind, target: frame.target, bytes: &frame.bytes };
            if let Err(e) = tap.frame(&rec) {
                self.tap_error.get_or_insert(e);
            }
        }
        let end = t + self.channels[c].airtime(frame.bytes.len());
        let id = self.free_txs.pop().unwrap_or_else(|| {
            self.txs.push(None);
            (self.txs.len() - 1) as u32
        });
        let half_duplex = self.cfg.radio.half_duplex;
        let collisions = self.cfg.radio.collisions;
        if half_duplex {
            // The sender stops hearing whatever it was receiving.
            for a in self.ifaces[i as usize][c].active.iter().filter(|a| a.end > t) {
                if let Some(tx) = self.txs[a.tx as usize].as_mut() {
                    let rx = &mut tx.receivers[a.slot as usize];
                    if rx.fate == Fate::Ok {
                        rx.fate = Fate::HalfDuplex;
                    }
                }
            }
        }
        self.ifaces[i as usize][c].sending = Some(id);

        let here = self.kinematics(i, t).position;
        let mut cands = std::mem::take(&mut self.cand_buf);
        cands.clear();
        let reach = self.channels[c].reach();
        self.grids[c].for_each_within(here, reach + self.margin, |j, _, _| {
            if j != i {
                cands.push((j, 0.0));
            }
        });
        for cand in &mut cands {
            cand.1 = self.kinematics(cand.0, t).position.distance(here);
        }
        let count_losses = frame.kind == FrameKind::Protocol;
        let mut receivers = Vec::with_capacity(cands.len());
        for &(j, d) in &cands {
            if channel == Channel::Long && !self.long_on[j as usize] {
                continue;
            }
            if !self.channels[c].receives(d, &mut self.chan_rng[j as usize]) {
                if count_losses && d <= self.channels[c].range() {
                    self.net.lost.fading += 1;
                }
                continue;
            }
            let slot = receivers.len() as u32;
            let iface = &mut self.ifaces[j as usize][c];
            let mut fate = Fate::Ok;
            if collisions && iface.active.iter().any(|a| a.end > t) {
                fate = Fate::Collided;
                for a in iface.active.iter().filter(|a| a.end > t) {
                    if let Some(tx) = self.txs[a.tx as usize].as_mut() {
                        let rx = &mut tx.receivers[a.slot as usize];
                        if rx.fate == Fate::Ok {
                            rx.fate = Fate::Collided;
                        }
                    }
                }
            }
            if half_duplex && iface.sending.is_some() {
                fate = Fate::HalfDuplex;
            }
            // Every frame on air at a receiver interferes, even one it
            // cannot take.
            iface.active.push(ActiveRx { tx: id, slot, end });
            receivers.push(Rx { node: j, fate });
        }
        self.cand_buf = cands;
        self.txs[id as usize] = Some(Transmission { sender: i, channel, frame, receivers });
        self.queue.push(end, EventClass::TxEnd, Event::TxEnd(id));
    }

    fn on_tx_end(&mut self, id: u32, t: SimTime) {
        let tx = self.txs[id as usize].take().expect("live transmission");
        self.free_txs.push(id);
        let c = tx.channel.index();
        // The receptions end first, so that nothing starting now overlaps them.
        for rx in &tx.receivers {
            let active = &mut self.ifaces[rx.node as usize][c].active;
            if let Some(k) = active.iter().position(|a| a.tx == id) {
                active.swap_remove(k);
            }
        }
        self.ifaces[tx.sender as usize][c].sending = None;
        match tx.frame.kind {
            FrameKind::Protocol => self.deliver_broadcast(&tx, t),
            FrameKind::Data => self.deliver_unicast(tx.sender, tx.channel, tx.frame, &tx.receivers, t),
        }
        // The sender's next queued frame goes on air (a retry goes first).
        let sender = &self.ifaces[tx.sender as usize][c];
        if sender.sending.is_none() && !sender.queue.is_empty() {
            self.start_tx(tx.sender, tx.channel, t);
        }
    }

    fn deliver_broadcast(&mut self, tx: &Transmission, t: SimTime) {
        let mut out = std::mem::take(&mut self.out_buf);
        for rx in &tx.receivers {
            match rx.fate {
                Fate::Collided => self.net.lost.collision += 1,
                Fate::HalfDuplex => self.net.lost.half_duplex += 1,
                Fate::Ok => {
                    let j = rx.node;
                    self.net.receptions += 1;
                    let k = self.kinematics(j, t);
                    let r = Received { channel: tx.channel, source: tx.sender, bytes: &tx.frame.bytes };
                    self.protocols[j as usize].on_receive(t, r, &k, &mut out);
                    self.send_all(j, t, &mut out);
                    self.reschedule(j, t);
                }
            }
        }
        self.out_buf = out;
    }

    /// Only the next hop takes a unicast frame; if it did not get it, the
    /// sender retries (idealised link-layer acknowledgement).
    fn deliver_unicast(&mut self, sender: u32, channel: Channel, mut frame: Frame, receivers: &[Rx], t: SimTime) {
        let target = frame.target.expect("data frames have a next hop");
        let got = receivers.iter().any(|r| r.node == target && r.fate == Fate::Ok);
        if got {
            self.forward_data(target, frame.bytes, t);
        } else if frame.retries_left > 0 {
            frame.retries_left -= 1;
            self.ifaces[sender as usize][channel.index()].queue.push_front(frame);
        } else {
            self.data.dropped_link += 1;
        }
    }

    fn on_flow_tick(&mut self, f: u32, t: SimTime) {
        let flow = self.flows[f as usize];
        let repr = DataRepr {
            source: node_to_addr(flow.source),
            destination: node_to_addr(flow.destination),
            flow: u16::try_from(f).expect("config validation caps traffic.flows at 65535"),
            ttl: self.cfg.traffic.ttl,
            hop_count: 0,
            sequence: wire_sequence(self.data.sent),
            origin_time_us: t.0,
            payload_len: self.cfg.traffic.packet_bytes as usize,
        };
        self.data.sent += 1;
        self.route_data(flow.source, repr.to_bytes(), t);
        self.queue.push(t + flow.interval, EventClass::Timer, Event::FlowTick(f));
    }

    /// A data packet arrived at `node` over one hop.
    fn forward_data(&mut self, node: u32, mut bytes: Vec<u8>, t: SimTime) {
        let Ok(mut p) = DataPacket::new_checked(&mut bytes[..]) else {
            self.data.dropped_malformed += 1;
            return;
        };
        p.set_hop_count(p.hop_count().saturating_add(1));
        p.set_ttl(p.ttl().saturating_sub(1));
        self.route_data(node, bytes, t);
    }

    /// `node` holds a data packet: deliver it, or hand it to the next hop
    /// its protocol names.
    fn route_data(&mut self, node: u32, bytes: Vec<u8>, t: SimTime) {
        let Ok(p) = DataPacket::new_checked(&bytes[..]) else {
            self.data.dropped_malformed += 1;
            return;
        };
        let r = DataRepr::parse(&p);
        let Some(dest) = addr_to_node(r.destination).filter(|d| (*d as usize) < self.pos.len()) else {
            self.data.dropped_malformed += 1;
            return;
        };
        if dest == node {
            self.data.delivered += 1;
            self.data.sum_hops += u64::from(r.hop_count);
            self.data.sum_delay_us += t.saturating_since(SimTime(r.origin_time_us)).0;
            return;
        }
        if r.ttl == 0 {
            self.data.dropped_ttl += 1;
            return;
        }
        match self.protocols[node as usize].next_hop(t, dest) {
            Some(h) if h.node as usize >= self.pos.len() || h.node == node => self.data.dropped_no_route += 1,
            None => self.data.dropped_no_route += 1,
            Some(h) => {
                let frame = Frame {
                    kind: FrameKind::Data,
                    bytes,
                    target: Some(h.node),
                    retries_left: self.cfg.traffic.link_retries,
                };
                self.enqueue(node, h.channel, frame, t);
            }
        }
    }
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
        sim.data.sent += 2;
        sim.forward_data(1, vec![0; 3], SimTime(1));
        let mut bad_dest = binc_wire::DataRepr {
            source: binc_wire::node_to_addr(0),
            destination: std::net::Ipv4Addr::new(192, 168, 0, 1),
            flow: 0,
            ttl: 8,
            hop_count: 0,
            sequence: 0,
            origin_time_us: 0,
            payload_len: 4,
        }
        .to_bytes();
        bad_dest.truncate(binc_wire::DATA_HEADER_LEN + 4);
        sim.forward_data(1, bad_dest, SimTime(1));
        assert_eq!(sim.data.dropped_malformed, 2);
        assert_eq!(sim.data.summary(1).in_flight, 0);
        assert_eq!(sim.data_in_flight(), 0);
    }
}
