//! The IEEE 802.11 DCF of `radio.mac = "csma"` on scripted topologies:
//! carrier sense keeps senders apart, hidden terminals still collide,
//! unicast is acknowledged or retried to the limit, and the backoff freezes
//! while the medium is busy.

use std::sync::{Arc, Mutex};

use binc_proto::SimTime;
use binc_proto::{Channel, Kinematics, NeighbourTable, NextHop, NodeId, Outgoing, Protocol, ProtocolStats, Received};
use binc_sim::config::{LinkModel, MacKind, Mobility, ScenarioKind};
use binc_sim::engine::{FrameKind, PacketTap, TxRecord};
use binc_sim::rng::{Stream, node_stream};
use binc_sim::{Config, InitialState, NullObserver, SimError, Simulation};
use binc_wire::{BeaconRepr, MessageBody, MessageRepr, PacketRepr, node_to_addr};
use glam::DVec2;
use rand::RngExt;

mod common;
use common::beacons;

/// Sends one packet of `pad` extra bytes at each scripted time (several at
/// one time queue up); routes data straight to `next_hop`, or to the
/// destination.
struct Scripted {
    id: u32,
    sends: Vec<SimTime>,
    pad: usize,
    next_hop: Option<NodeId>,
    table: NeighbourTable,
}

fn scripted(id: u32, sends: &[u64], pad: usize, next_hop: Option<NodeId>) -> Box<dyn Protocol> {
    let sends = sends.iter().rev().map(|&us| SimTime(us)).collect();
    Box::new(Scripted { id, sends, pad, next_hop, table: NeighbourTable::new() })
}

fn packet(id: u32, pad: usize) -> Vec<u8> {
    let beacon = MessageRepr {
        vtime: 0x86,
        originator: node_to_addr(id),
        ttl: 1,
        hop_count: 0,
        sequence: 1,
        body: MessageBody::Beacon(BeaconRepr { position: [0.0; 2], velocity: [0.0; 2] }),
    };
    let padding = MessageRepr { body: MessageBody::Unknown { msg_type: 200, bytes: vec![0; pad] }, ..beacon.clone() };
    let messages = if pad > 0 { vec![beacon, padding] } else { vec![beacon] };
    PacketRepr { sequence: 1, messages }.to_bytes().unwrap()
}

impl Protocol for Scripted {
    fn on_timer(&mut self, now: SimTime, _: &Kinematics, out: &mut Vec<Outgoing>) {
        while self.sends.last().is_some_and(|t| *t <= now) {
            self.sends.pop();
            out.push(Outgoing { channel: Channel::Short, bytes: packet(self.id, self.pad) });
        }
    }
    fn on_receive(&mut self, _: SimTime, _: Received<'_>, _: &Kinematics, _: &mut Vec<Outgoing>) {}
    fn poll_at(&self) -> SimTime {
        self.sends.last().copied().unwrap_or(SimTime::NEVER)
    }
    fn neighbours(&self) -> &NeighbourTable {
        &self.table
    }
    fn next_hop(&mut self, _: SimTime, dest: NodeId) -> Option<NextHop> {
        Some(NextHop { node: self.next_hop.unwrap_or(dest), channel: Channel::Short })
    }
    fn stats(&self) -> ProtocolStats {
        ProtocolStats::default()
    }
}

/// (start, sender, kind, bytes) of every frame put on air.
type Log = Arc<Mutex<Vec<(SimTime, u32, FrameKind, usize)>>>;

struct Recorder(Log);

impl PacketTap for Recorder {
    fn frame(&mut self, rec: &TxRecord<'_>) -> Result<(), SimError> {
        self.0.lock().unwrap().push((rec.time, rec.sender, rec.kind, rec.bytes.len()));
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<(), SimError> {
        Ok(())
    }
}

/// Static nodes on the disk channel (200 m) with the DCF.
fn config(positions: &[(f64, f64)], duration_s: f64) -> (Config, InitialState) {
    let mut cfg = beacons(ScenarioKind::Straight);
    cfg.swarm.n = positions.len() as u32;
    cfg.swarm.mobility = Mobility::Static;
    cfg.radio.short.model = LinkModel::Disk;
    cfg.radio.long.model = LinkModel::Disk;
    cfg.radio.mac = MacKind::Csma;
    cfg.sim.duration_s = duration_s;
    cfg.output.trajectory_interval_s = 0.0;
    let positions: Vec<DVec2> = positions.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let velocities = vec![DVec2::ZERO; positions.len()];
    (cfg, InitialState { positions, velocities })
}

fn run(cfg: Config, init: InitialState, protos: Vec<Box<dyn Protocol>>) -> (Simulation, Log) {
    let log: Log = Arc::default();
    let mut sim = Simulation::with_protocols(cfg, init, protos);
    sim.set_packet_tap(Box::new(Recorder(log.clone())));
    sim.run(&mut NullObserver, |_| {}).unwrap();
    (sim, log)
}

/// Airtime of a protocol frame of `bytes` with the default DCF and channel.
fn airtime(bytes: usize) -> u64 {
    192 + ((bytes as u64 + 56) * 8).div_ceil(2)
}

#[test]
fn senders_in_carrier_sense_range_never_overlap() {
    // 0 and 1 are 150 m apart (in range), 2 listens at 75 m from both. Each
    // sender queues ten frames at the same instants.
    let layout = [(0.0, 0.0), (150.0, 0.0), (75.0, 50.0)];
    let (cfg, init) = config(&layout, 3.0);
    let times: Vec<u64> = (0..10).map(|k| 1_000_000 + 1_000 * (k / 3)).collect();
    let protos = vec![scripted(0, &times, 100, None), scripted(1, &times, 100, None), scripted(2, &[], 0, None)];
    let (sim, log) = run(cfg, init, protos);
    let log = log.lock().unwrap();
    assert_eq!(log.len(), 20, "every frame goes on air once");
    let mut spans: Vec<(u64, u64, u32)> = log.iter().map(|&(t, s, _, b)| (t.0, t.0 + airtime(b), s)).collect();
    spans.sort_unstable();
    // A sender never starts while the other's frame is on air. Two frames
    // overlap only when they start at the same instant: backoffs that end
    // in the same slot (or both senders finding the medium idle at once),
    // which carrier sense cannot prevent.
    let mut same_slot = 0;
    for (k, a) in spans.iter().enumerate() {
        for b in spans[k + 1..].iter().take_while(|b| b.0 < a.1) {
            assert_eq!(a.0, b.0, "a frame started during another: {a:?} and {b:?}");
            same_slot += 1;
        }
    }
    assert!(same_slot < 10, "most frames are kept apart ({same_slot} same-slot pairs)");
    let s = sim.net_stats();
    // A same-slot pair is lost at the listener (collision) and at each
    // sender (half duplex); every other frame reaches both other nodes.
    assert_eq!(s.lost[0].collision, 2 * same_slot);
    assert_eq!(s.lost[0].half_duplex, 2 * same_slot);
    assert_eq!(s.receptions, 20 * 2 - 4 * same_slot);
    assert_eq!(s.mac.acks_sent, 0, "broadcast frames are not acknowledged");
}

#[test]
fn hidden_terminals_still_collide_at_the_receiver_between_them() {
    // 0 and 2 are 300 m apart; with carrier sense at 1 x range (200 m) they
    // cannot sense each other, but 1 hears both.
    let layout = [(0.0, 0.0), (150.0, 0.0), (300.0, 0.0)];
    let (mut cfg, init) = config(&layout, 3.0);
    cfg.radio.short.carrier_sense_factor = 1.0;
    // 2 has a frame 100 us after 0 started: it senses nothing and sends.
    let protos =
        || vec![scripted(0, &[1_000_000], 200, None), scripted(1, &[], 0, None), scripted(2, &[1_000_100], 200, None)];
    let (sim, log) = run(cfg.clone(), init.clone(), protos());
    let starts: Vec<u64> = log.lock().unwrap().iter().map(|e| e.0.0).collect();
    assert_eq!(starts, vec![1_000_000, 1_000_100], "2 does not defer");
    assert_eq!(sim.net_stats().lost[0].collision, 2, "both receptions at 1 are lost");
    assert_eq!(sim.net_stats().receptions, 0);

    // With carrier sense at 2 x range, 2 senses 0 and waits for it.
    cfg.radio.short.carrier_sense_factor = 2.0;
    let (sim, log) = run(cfg, init, protos());
    let starts: Vec<u64> = log.lock().unwrap().iter().map(|e| e.0.0).collect();
    assert!(starts[1] >= starts[0] + airtime(packet(0, 200).len()) + 50, "{starts:?}");
    assert_eq!(sim.net_stats().lost[0].collision, 0);
    assert_eq!(sim.net_stats().receptions, 2);
}

/// Two nodes, one flow of 10 packets a second from 1 s to 5 s, data routed
/// to `next_hop` (or straight to the destination).
fn unicast(distance: f64, next_hop: Option<NodeId>) -> (Simulation, Log) {
    let (mut cfg, init) = config(&[(0.0, 0.0), (distance, 0.0)], 5.0);
    cfg.traffic.flows = 1;
    cfg.traffic.rate_pps = 10.0;
    cfg.traffic.start_s = 1.0;
    let protos = (0..2).map(|i| scripted(i, &[], 0, next_hop)).collect();
    run(cfg, init, protos)
}

#[test]
fn a_unicast_frame_in_range_is_delivered_and_acknowledged() {
    let (sim, log) = unicast(100.0, None);
    let d = sim.data_stats();
    let mac = sim.net_stats().mac;
    assert!(d.sent >= 39, "{d:?}");
    assert_eq!(d.delivered + sim.data_in_flight(), d.sent, "{d:?}");
    assert_eq!(d.frames, d.delivered + sim.data_in_flight(), "one try each");
    assert_eq!((mac.acks_sent, mac.acked, mac.ack_timeouts), (d.delivered, d.delivered, 0));
    // ACKs are not captured: the tap sees only the data frames.
    assert!(log.lock().unwrap().iter().all(|e| e.2 == FrameKind::Data));
}

#[test]
fn a_frame_to_a_node_out_of_range_is_retried_to_the_limit_then_dropped() {
    // The next hop, 1000 m away, never hears the frame.
    let (sim, log) = unicast(1000.0, None);
    let d = sim.data_stats();
    let mac = sim.net_stats().mac;
    let limit = 7;
    assert_eq!(d.delivered, 0);
    assert!(d.dropped_link >= 30, "{d:?}");
    assert_eq!(mac.retry_limit_drops, d.dropped_link);
    assert_eq!(mac.retry_limit_drops_delivered, 0);
    assert_eq!(mac.acks_sent, 0);
    // Each dropped packet went on air exactly 1 + retry_limit times.
    let in_service = d.frames - d.dropped_link * (1 + limit);
    assert!(in_service <= 1 + limit, "{d:?}");
    // Every try but one still waiting at the end timed out.
    assert!(mac.ack_timeouts == d.frames || mac.ack_timeouts + 1 == d.frames, "{mac:?} {d:?}");
    let log = log.lock().unwrap();
    // Retries of one packet are spaced by at least DIFS plus the ACK wait.
    let starts: Vec<u64> = log.iter().map(|e| e.0.0).collect();
    assert!(starts.windows(2).all(|w| w[1] > w[0] + airtime(0)));
}

#[test]
fn the_backoff_freezes_while_the_medium_is_busy() {
    // Node 1 sends two frames at once: the first goes on air at t0 (the
    // medium has long been idle), the second after the post-transmission
    // backoff of k slots. Node 0 (in carrier-sense range) starts a long
    // frame 5 us into the first of those slots: 1's countdown stops there
    // and resumes DIFS after 0's frame ends, with all k slots still left.
    let seed = 1;
    let mut rng = node_stream(seed, 1, Stream::Mac);
    let k: u64 = rng.random_range(0..=31u32).into();
    assert!(k >= 1, "the test needs a non-zero backoff for this seed");
    let (t0, slot, difs) = (1_000_000u64, 20u64, 50u64);
    let first = airtime(packet(1, 0).len());
    let count_from = t0 + first + difs;
    let t_a = count_from + 5;
    let long = packet(0, 1000).len();
    let layout = [(0.0, 0.0), (100.0, 0.0)];
    let (mut cfg, init) = config(&layout, 2.0);
    cfg.seed = seed;
    let protos = vec![scripted(0, &[t_a], 1000, None), scripted(1, &[t0, t0], 0, None)];
    let (_, log) = run(cfg, init, protos);
    let log = log.lock().unwrap();
    let starts: Vec<(u64, u32)> = log.iter().map(|e| (e.0.0, e.1)).collect();
    let resumed = t_a + airtime(long) + difs + k * slot;
    assert_eq!(starts, vec![(t0, 1), (t_a, 0), (resumed, 1)]);
    // Without the freeze, 1 would have gone at count_from + k slots, inside
    // 0's frame.
    assert!(count_from + k * slot < t_a + airtime(long));
}

#[test]
fn lost_acks_neither_duplicate_nor_lose_data() {
    // On the fading channel at 1.1 x range, data frames and ACKs are often
    // lost: retries bring duplicates, which the receiver must not pass up,
    // and frames given up after their ACKs were lost are not data losses.
    let (mut cfg, init) = config(&[(0.0, 0.0), (220.0, 0.0)], 30.0);
    cfg.radio.short.model = LinkModel::Fading;
    cfg.traffic.flows = 1;
    cfg.traffic.rate_pps = 20.0;
    cfg.traffic.start_s = 1.0;
    let protos = (0..2).map(|i| scripted(i, &[], 0, None)).collect();
    let (sim, _) = run(cfg, init, protos);
    let d = sim.data_stats();
    let mac = sim.net_stats().mac;
    assert!(mac.duplicates_dropped > 0 && mac.retry_limit_drops_delivered > 0, "{mac:?}");
    assert!(d.delivered > 0 && d.dropped_link > 0, "{d:?}");
    assert_eq!(d.delivered + d.dropped() + sim.data_in_flight(), d.sent, "{d:?} {mac:?}");
    assert_eq!(mac.retry_limit_drops, d.dropped_link + mac.retry_limit_drops_delivered);
}
