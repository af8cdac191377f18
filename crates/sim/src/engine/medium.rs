//! The medium: the two channels, every node's two radio interfaces
//! (queues, the frame on air, receptions in progress), the transmissions on
//! air, and the packet tap. Phase **deliver** of the step: events,
//! airtime, collisions, half duplex, and packet delivery to protocols.
//! Data frames are handed on to [`super::traffic`].

use std::collections::VecDeque;

use binc_proto::{Channel, Outgoing, Received, SimTime};
use rand::RngExt;
use rand_pcg::Pcg64Mcg;

use super::frame::{Frame, FrameKind};
use super::mac::Dcf;
use super::{Event, SimError, Simulation};
use crate::config::{Config, MacKind};
use crate::event::EventClass;
use crate::radio::ChannelModel;
use crate::rng::{Stream, node_stream};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Fate {
    Ok,
    Collided,
    HalfDuplex,
}

#[derive(Debug, Clone, Copy)]
pub(super) struct Rx {
    pub node: u32,
    pub fate: Fate,
}

#[derive(Debug)]
pub(super) struct Transmission {
    sender: u32,
    channel: Channel,
    frame: Frame,
    /// Well-formed messages in a protocol frame (0 for data frames).
    messages: u32,
    receivers: Vec<Rx>,
    /// Interfaces within carrier-sense range that it keeps busy (`csma`).
    sensed: Vec<u32>,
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
    pub sending: Option<u32>,
    /// Frames waiting for the interface.
    pub queue: VecDeque<Frame>,
    /// Receptions in progress.
    active: Vec<ActiveRx>,
    /// The DCF's state (`radio.mac = "csma"`).
    pub dcf: Dcf,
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
    fn frame(&mut self, rec: &TxRecord<'_>) -> Result<(), SimError>;
    /// The run is over: flush and close.
    fn finish(self: Box<Self>) -> Result<(), SimError>;
}

/// The channels and the radios of every node.
pub(super) struct Medium {
    /// Short (0) and long (1) channel.
    pub channels: [ChannelModel; 2],
    /// Every node's short and long interface.
    pub ifaces: Vec<[Iface; 2]>,
    /// Every node's fading draws, as a receiver.
    chan_rng: Vec<Pcg64Mcg>,
    /// Every node's backoff draws.
    pub mac_rng: Vec<Pcg64Mcg>,
    /// `radio.mac = "csma"`.
    pub csma: bool,
    /// Carrier-sense range of each channel, m.
    cs_range: [f64; 2],
    /// The longest link of each channel that route reachability and the
    /// connected share count: reception probability at least
    /// `output.reach_min_link_probability`, m.
    pub link_range: [f64; 2],
    /// Whether each node's radio is on, by channel: the short one unless a
    /// fault took the node or the radio, the long one also only while the
    /// protocol enables it (read in phase index, and when a fault starts or
    /// ends).
    pub on: [Vec<bool>; 2],
    /// Transmissions on air, by id; `None`: a free slot.
    txs: Vec<Option<Transmission>>,
    free_txs: Vec<u32>,
    /// Scratch: a protocol's outgoing packets.
    out_buf: Vec<Outgoing>,
    /// Scratch: the candidate receivers of a transmission and distances.
    cand_buf: Vec<(u32, f64)>,
    /// Receiver lists of ended transmissions, for reuse.
    rx_pool: Vec<Vec<Rx>>,
    /// Carrier-sense lists of ended transmissions, for reuse (`csma`).
    sensed_pool: Vec<Vec<u32>>,
    /// Sees every frame put on air.
    pub tap: Option<Box<dyn PacketTap>>,
    /// The first error of the tap, reported at the end of the step.
    pub tap_error: Option<SimError>,
}

impl Medium {
    /// Idle radios for `n` nodes, long radios off.
    pub fn new(cfg: &Config, n: usize) -> Medium {
        let channels = [ChannelModel::new(&cfg.radio.short), ChannelModel::new(&cfg.radio.long)];
        let p = cfg.output.reach_min_link_probability;
        Medium {
            link_range: [channels[0].range_for_probability(p), channels[1].range_for_probability(p)],
            channels,
            ifaces: (0..n).map(|_| Default::default()).collect(),
            chan_rng: (0..n as u32).map(|i| node_stream(cfg.seed, i, Stream::Channel)).collect(),
            mac_rng: (0..n as u32).map(|i| node_stream(cfg.seed, i, Stream::Mac)).collect(),
            csma: cfg.radio.mac == MacKind::Csma,
            cs_range: [
                cfg.radio.short.range_m * cfg.radio.short.carrier_sense_factor,
                cfg.radio.long.range_m * cfg.radio.long.carrier_sense_factor,
            ],
            on: [vec![true; n], vec![false; n]],
            txs: Vec::new(),
            free_txs: Vec::new(),
            out_buf: Vec::new(),
            cand_buf: Vec::new(),
            rx_pool: Vec::new(),
            sensed_pool: Vec::new(),
            tap: None,
            tap_error: None,
        }
    }

    /// Data frames queued at an interface or on air now.
    pub fn data_frames(&self) -> u64 {
        // A unicast frame its next hop has taken is that node's (queued there
        // or delivered), even while its sender still waits for the ACK or
        // queues it to send again.
        let untaken = |f: &Frame| f.kind == FrameKind::Data && !f.taken;
        let queued = self.ifaces.iter().flatten().flat_map(|i| &i.queue).filter(|f| untaken(f)).count();
        let on_air = self.txs.iter().flatten().filter(|t| untaken(&t.frame)).count();
        let unacked = self.ifaces.iter().flatten().filter(|i| i.dcf.awaited().is_some_and(untaken)).count();
        (queued + on_air + unacked) as u64
    }
}

impl Simulation {
    /// Phase **deliver**: handles every event before `end`.
    pub(super) fn deliver(&mut self, end: SimTime) {
        while let Some((t, ev)) = self.queue.pop_before(end) {
            match ev {
                Event::Timer(i) => self.on_timer(i, t),
                Event::TxEnd(tx) => self.on_tx_end(tx, t),
                Event::FlowTick(f) => self.on_flow_tick(f, t),
                Event::Fault(k, end) => self.on_fault(k, end, t),
                Event::MacAccess(i, c, tag) => self.on_mac_access(i, c.into(), tag, t),
                Event::AckSend(j, c, to) => self.on_ack_send(j, c.into(), to, t),
                Event::AckTimeout(i, c, tag) => self.on_ack_timeout(i, c.into(), tag, t),
            }
        }
    }

    /// Makes sure node `i` wakes up when its protocol asks, not before `t`.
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
        if !self.faults.node_up(i) {
            return; // a node held down runs no timer until it reboots
        }
        if self.protocols[i as usize].poll_at() <= t {
            let k = self.kinematics(i, t);
            let mut out = std::mem::take(&mut self.medium.out_buf);
            self.protocols[i as usize].on_timer(t, &k, &mut out);
            self.send_all(i, t, &mut out);
            self.medium.out_buf = out;
        }
        self.reschedule(i, t);
    }

    fn send_all(&mut self, i: u32, t: SimTime, out: &mut Vec<Outgoing>) {
        for o in out.drain(..) {
            self.enqueue(i, o.channel, Frame::new(FrameKind::Protocol, o.bytes, None, 0), t);
        }
    }

    /// Queues a frame at node `i`'s interface, and starts sending if idle.
    pub(super) fn enqueue(&mut self, i: u32, channel: Channel, frame: Frame, t: SimTime) {
        let c = channel.index();
        let iface = &mut self.medium.ifaces[i as usize][c];
        if self.medium.csma {
            if iface.queue.len() >= self.cfg.radio.dcf.queue_frames as usize {
                match frame.kind {
                    FrameKind::Data => self.traffic.data.dropped_queue += 1,
                    _ => self.recorder.net.mac.protocol_queue_drops += 1,
                }
                return;
            }
            iface.queue.push_back(frame);
            self.mac_kick(i, c, t);
            return;
        }
        iface.queue.push_back(frame);
        if iface.sending.is_none() {
            self.start_tx(i, channel, t);
        }
    }

    /// Puts the frame at the head of interface (i, channel)'s queue on air.
    pub(super) fn start_tx(&mut self, i: u32, channel: Channel, t: SimTime) {
        let c = channel.index();
        let Some(mut frame) = self.medium.ifaces[i as usize][c].queue.pop_front() else { return };
        if !self.medium.on[c][i as usize] {
            // The radio was switched off (a head stepped down, a fault) with
            // frames still queued: they never go on air. A retry of a data
            // frame its next hop already took is not lost.
            match frame.kind {
                FrameKind::Data if frame.taken => {}
                FrameKind::Data => self.traffic.data.dropped_radio_off += 1,
                _ => self.recorder.net.dropped_radio_off += 1,
            }
            if self.medium.csma {
                self.mac_kick(i, c, t);
            } else if !self.medium.ifaces[i as usize][c].queue.is_empty() {
                self.start_tx(i, channel, t);
            }
            return;
        }
        if self.medium.csma && frame.kind == FrameKind::Data && frame.mac_seq == 0 {
            frame.mac_seq = self.mac_sequence(i, c);
        }
        let messages = match frame.kind {
            FrameKind::Protocol => self.recorder.net.count_tx(channel, &frame.bytes),
            FrameKind::Data => {
                self.traffic.data.frames += 1;
                self.traffic.data.bytes += frame.bytes.len() as u64;
                0
            }
            FrameKind::Ack => 0,
        };
        if let Some(tap) = self.medium.tap.as_mut() {
            let rec =
                TxRecord { time: t, sender: i, channel, kind: frame.kind, target: frame.target, bytes: &frame.bytes };
            if let Err(e) = tap.frame(&rec) {
                self.medium.tap_error.get_or_insert(e);
            }
        }
        self.transmit(i, channel, frame, messages, t);
    }

    /// Puts `frame` on air from (i, channel) at `t`: its receivers and their
    /// fates, and with the DCF the interfaces it keeps busy.
    pub(super) fn transmit(&mut self, i: u32, channel: Channel, frame: Frame, messages: u32, t: SimTime) {
        let c = channel.index();
        let end = t + match (self.medium.csma, frame.kind) {
            (false, _) => self.medium.channels[c].airtime(frame.bytes.len()),
            (true, FrameKind::Ack) => self.ack_airtime(c),
            (true, _) => self.preamble() + self.medium.channels[c].airtime(frame.bytes.len()),
        };
        let id = self.medium.free_txs.pop().unwrap_or_else(|| {
            self.medium.txs.push(None);
            (self.medium.txs.len() - 1) as u32
        });
        let half_duplex = self.cfg.radio.half_duplex;
        let collisions = self.cfg.radio.collisions;
        if half_duplex {
            // The sender stops hearing whatever it was receiving.
            for a in self.medium.ifaces[i as usize][c].active.iter().filter(|a| a.end > t) {
                if let Some(tx) = self.medium.txs[a.tx as usize].as_mut() {
                    let rx = &mut tx.receivers[a.slot as usize];
                    if rx.fate == Fate::Ok {
                        rx.fate = Fate::HalfDuplex;
                    }
                }
            }
        }
        self.medium.ifaces[i as usize][c].sending = Some(id);

        // Positions at t, as `kinematics` computes them.
        let age = t.saturating_since(self.now).as_secs_f64();
        let here = self.world.position_at(i, age);
        let mut cands = std::mem::take(&mut self.medium.cand_buf);
        cands.clear();
        let reach = self.medium.channels[c].reach();
        let world = &self.world;
        world.grids[c].for_each_within(here, reach + world.margin, |j, _, _| {
            if j != i {
                cands.push((j, world.position_at(j, age).distance(here)));
            }
        });
        let count_losses = frame.kind == FrameKind::Protocol;
        let mut receivers = self.medium.rx_pool.pop().unwrap_or_default();
        receivers.clear();
        for &(j, d) in &cands {
            if !self.medium.on[c][j as usize] {
                continue;
            }
            if !self.medium.channels[c].receives(d, &mut self.medium.chan_rng[j as usize]) {
                if count_losses && d <= self.medium.channels[c].range() {
                    self.recorder.net.lost[c].fading += 1;
                }
                continue;
            }
            // Faults: a jammed receiver hears nothing, and an extra loss
            // takes its share (a draw from the receiver's channel stream).
            if self.faults.any_jam() && self.faults.jammed(c, self.world.position_at(j, age)) {
                if count_losses {
                    self.recorder.net.lost[c].jammed += 1;
                }
                continue;
            }
            let extra = self.faults.extra_loss(c);
            if extra > 0.0 && self.medium.chan_rng[j as usize].random::<f64>() < extra {
                if count_losses {
                    self.recorder.net.lost[c].injected += 1;
                }
                continue;
            }
            let slot = receivers.len() as u32;
            let iface = &mut self.medium.ifaces[j as usize][c];
            let mut fate = Fate::Ok;
            if collisions && iface.active.iter().any(|a| a.end > t) {
                fate = Fate::Collided;
                for a in iface.active.iter().filter(|a| a.end > t) {
                    if let Some(tx) = self.medium.txs[a.tx as usize].as_mut() {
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
        self.medium.cand_buf = cands;
        let mut sensed = Vec::new();
        if self.medium.csma {
            sensed = self.medium.sensed_pool.pop().unwrap_or_default();
            sensed.clear();
            // Every interface within carrier-sense range (its own included)
            // senses the medium busy until the end.
            let cs = self.medium.cs_range[c];
            let (world, on) = (&self.world, &self.medium.on[c]);
            world.grids[c].for_each_within(here, cs + world.margin, |j, _, _| {
                if on[j as usize] && world.position_at(j, age).distance(here) <= cs {
                    sensed.push(j);
                }
            });
            if !sensed.contains(&i) {
                sensed.push(i);
            }
            for &j in &sensed {
                self.sense_start(j, c, t);
            }
        }
        self.medium.txs[id as usize] = Some(Transmission { sender: i, channel, frame, messages, receivers, sensed });
        self.queue.push(end, EventClass::TxEnd, Event::TxEnd(id));
    }

    fn on_tx_end(&mut self, id: u32, t: SimTime) {
        let tx = self.medium.txs[id as usize].take().expect("live transmission");
        self.medium.free_txs.push(id);
        let c = tx.channel.index();
        // The receptions end first, so that nothing starting now overlaps them.
        for rx in &tx.receivers {
            let active = &mut self.medium.ifaces[rx.node as usize][c].active;
            if let Some(k) = active.iter().position(|a| a.tx == id) {
                active.swap_remove(k);
            }
        }
        self.medium.ifaces[tx.sender as usize][c].sending = None;
        let (sender, channel) = (tx.sender, tx.channel);
        if self.medium.csma {
            self.on_tx_end_dcf(tx, t);
            return;
        }
        let receivers = match tx.frame.kind {
            FrameKind::Data => {
                let Transmission { frame, receivers, .. } = tx;
                self.deliver_unicast(sender, channel, frame, &receivers, t);
                receivers
            }
            _ => {
                self.deliver_broadcast(sender, channel, &tx.frame.bytes, tx.messages, &tx.receivers, t);
                tx.receivers
            }
        };
        self.medium.rx_pool.push(receivers);
        // The sender's next queued frame goes on air (a retry goes first).
        let iface = &self.medium.ifaces[sender as usize][c];
        if iface.sending.is_none() && !iface.queue.is_empty() {
            self.start_tx(sender, channel, t);
        }
    }

    /// The end of a transmission under the DCF. The sender's MAC moves on
    /// first (post-transmission backoff, or waiting for the ACK), so that
    /// the release of the interfaces the frame kept busy finds it there;
    /// then the frame is delivered.
    fn on_tx_end_dcf(&mut self, tx: Transmission, t: SimTime) {
        /// What the frame's end delivers once the medium is released.
        enum Then {
            Broadcast(Frame),
            /// A data frame its next hop took (`fresh`: not a duplicate).
            Data {
                target: u32,
                fresh: Option<Vec<u8>>,
            },
            /// A data frame its next hop did not take.
            Missed,
            /// An ACK its receiver took.
            Acked(u32),
        }
        let Transmission { sender, channel, frame, messages, receivers, sensed } = tx;
        let c = channel.index();
        let took = |n: u32| receivers.iter().any(|r| r.node == n && r.fate == Fate::Ok);
        let then = match frame.kind {
            FrameKind::Protocol => {
                self.frame_done(sender, c);
                Then::Broadcast(frame)
            }
            FrameKind::Data => {
                let mut frame = frame;
                let target = frame.target.expect("data frames have a next hop");
                let taken = took(target);
                let fresh = taken && self.take_unicast(target, c, sender, frame.mac_seq);
                let up = fresh.then(|| frame.bytes.clone());
                frame.taken |= taken;
                self.await_ack(sender, c, frame, t);
                if taken { Then::Data { target, fresh: up } } else { Then::Missed }
            }
            FrameKind::Ack => {
                let to = frame.target.expect("an ACK names its receiver");
                if took(to) { Then::Acked(to) } else { Then::Missed }
            }
        };
        for &j in &sensed {
            self.sense_end(j, c, t);
        }
        match then {
            Then::Broadcast(frame) => self.deliver_broadcast(sender, channel, &frame.bytes, messages, &receivers, t),
            Then::Data { target, fresh } => {
                if fresh.is_none() {
                    self.recorder.net.mac.duplicates_dropped += 1;
                }
                let at = t + self.sifs();
                self.queue.push(at, EventClass::Timer, Event::AckSend(target, c as u8, sender));
                if let Some(bytes) = fresh {
                    self.forward_data(target, bytes, t);
                }
            }
            Then::Acked(to) => self.on_ack(to, c, sender, t),
            Then::Missed => {}
        }
        self.medium.rx_pool.push(receivers);
        self.medium.sensed_pool.push(sensed);
    }

    /// Hands a protocol frame to every receiver that took it.
    fn deliver_broadcast(
        &mut self,
        sender: u32,
        channel: Channel,
        bytes: &[u8],
        messages: u32,
        receivers: &[Rx],
        t: SimTime,
    ) {
        let mut out = std::mem::take(&mut self.medium.out_buf);
        for rx in receivers {
            match rx.fate {
                Fate::Collided => self.recorder.net.lost[channel.index()].collision += 1,
                Fate::HalfDuplex => self.recorder.net.lost[channel.index()].half_duplex += 1,
                Fate::Ok if !self.faults.node_up(rx.node) => {} // went down while it listened
                Fate::Ok => {
                    let j = rx.node;
                    self.recorder.net.receptions += 1;
                    self.recorder.net.message_receptions += u64::from(messages);
                    let k = self.kinematics(j, t);
                    let r = Received { channel, source: sender, bytes };
                    self.protocols[j as usize].on_receive(t, r, &k, &mut out);
                    self.send_all(j, t, &mut out);
                    self.reschedule(j, t);
                }
            }
        }
        self.medium.out_buf = out;
    }
}
