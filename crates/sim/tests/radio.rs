//! The channel as nodes see it, without a MAC (`radio.mac = "none"`, so
//! that frames go on air when sent): collisions, half duplex, airtime, and
//! neighbour tables built from beacons. The DCF is tested in mac.rs.

use binc_proto::{Channel, Kinematics, NeighbourTable, Outgoing, Protocol, ProtocolStats, Received, SimTime};
use binc_sim::config::{LinkModel, MacKind, Mobility, ScenarioKind};
use binc_sim::{Config, InitialState, NullObserver, Simulation};
use binc_wire::{BeaconRepr, MessageBody, MessageRepr, PacketRepr, node_to_addr};
use glam::DVec2;

mod common;
use common::beacons;

/// Sends one beacon packet at each scripted time; ignores what it hears.
struct Scripted {
    id: u32,
    sends: Vec<SimTime>,
    table: NeighbourTable,
}

impl Scripted {
    fn new(id: u32, sends: &[u64]) -> Box<Scripted> {
        Box::new(Scripted {
            id,
            sends: sends.iter().rev().map(|&us| SimTime(us)).collect(),
            table: NeighbourTable::new(),
        })
    }
}

fn packet(id: u32) -> Vec<u8> {
    PacketRepr {
        sequence: 1,
        messages: vec![MessageRepr {
            vtime: 0x86,
            originator: node_to_addr(id),
            ttl: 1,
            hop_count: 0,
            sequence: 1,
            body: MessageBody::Beacon(BeaconRepr { position: [0.0; 2], velocity: [0.0; 2] }),
        }],
    }
    .to_bytes()
    .unwrap()
}

impl Protocol for Scripted {
    fn on_timer(&mut self, now: SimTime, _: &Kinematics, out: &mut Vec<Outgoing>) {
        while self.sends.last().is_some_and(|t| *t <= now) {
            self.sends.pop();
            out.push(Outgoing { channel: Channel::Short, bytes: packet(self.id) });
        }
    }
    fn on_receive(&mut self, _: SimTime, _: Received<'_>, _: &Kinematics, _: &mut Vec<Outgoing>) {}
    fn poll_at(&self) -> SimTime {
        self.sends.last().copied().unwrap_or(SimTime::NEVER)
    }
    fn neighbours(&self) -> &NeighbourTable {
        &self.table
    }
    fn stats(&self) -> ProtocolStats {
        ProtocolStats::default()
    }
}

fn static_disk(positions: &[(f64, f64)]) -> (Config, InitialState) {
    let mut cfg = beacons(ScenarioKind::Straight);
    cfg.swarm.n = positions.len() as u32;
    cfg.swarm.mobility = Mobility::Static;
    cfg.radio.mac = MacKind::None;
    cfg.radio.short.model = LinkModel::Disk;
    cfg.radio.long.model = LinkModel::Disk;
    cfg.sim.duration_s = 3.0;
    cfg.output.trajectory_interval_s = 0.0;
    let positions: Vec<DVec2> = positions.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let velocities = vec![DVec2::ZERO; positions.len()];
    (cfg, InitialState { positions, velocities })
}

/// Runs three scripted nodes to the end.
fn three_nodes(layout: &[(f64, f64)], sends: [&[u64]; 3], collisions: bool, half_duplex: bool) -> Simulation {
    let (mut cfg, init) = static_disk(layout);
    cfg.radio.collisions = collisions;
    cfg.radio.half_duplex = half_duplex;
    let protos: Vec<Box<dyn Protocol>> =
        (0..3).map(|i| Scripted::new(i, sends[i as usize]) as Box<dyn Protocol>).collect();
    let mut sim = Simulation::with_protocols(cfg, init, protos);
    sim.run(&mut NullObserver, |_| {}).unwrap();
    sim
}

const AIR_32B: u64 = 352; // (32 + 56) bytes at 2 Mbit/s

#[test]
fn overlapping_packets_are_both_lost_at_a_common_receiver() {
    // 0 and 2 are 400 m apart (cannot hear each other); 1 sits between them.
    let layout = [(0.0, 0.0), (200.0, 0.0), (400.0, 0.0)];
    // Both send at 1 s; the second starts within the first's airtime.
    let sim = three_nodes(&layout, [&[1_000_000], &[], &[1_000_000 + AIR_32B - 1]], true, true);
    let s = sim.net_stats();
    assert_eq!(s.lost[0].collision, 2, "both receptions at node 1 are lost");
    assert_eq!(s.lost[1].total(), 0, "on the short channel, not the long one");
    assert_eq!(s.receptions, 0);
    assert_eq!(s.packets_sent[0], 2);

    // Without overlap (the second starts as the first ends) both arrive.
    let sim = three_nodes(&layout, [&[1_000_000], &[], &[1_000_000 + AIR_32B]], true, true);
    assert_eq!(sim.net_stats().lost[0].collision, 0);
    assert_eq!(sim.net_stats().receptions, 2);

    // With collisions switched off, overlap does no harm.
    let sim = three_nodes(&layout, [&[1_000_000], &[], &[1_000_000 + 10]], false, true);
    assert_eq!(sim.net_stats().lost[0].collision, 0);
    assert_eq!(sim.net_stats().receptions, 2);
}

#[test]
fn a_transmitting_node_cannot_receive() {
    // 0 and 1 hear each other and send at overlapping times.
    let layout = [(0.0, 0.0), (100.0, 0.0), (5000.0, 0.0)];
    let sim = three_nodes(&layout, [&[1_000_000], &[1_000_000 + 100], &[]], true, true);
    assert_eq!(sim.net_stats().lost[0].half_duplex, 2);
    assert_eq!(sim.net_stats().receptions, 0);
    let sim = three_nodes(&layout, [&[1_000_000], &[1_000_000 + 100], &[]], true, false);
    // Without half duplex each node hears the other's packet.
    assert_eq!(sim.net_stats().lost[0].half_duplex, 0);
    assert_eq!(sim.net_stats().receptions, 2);
}

#[test]
fn back_to_back_packets_queue_on_the_interface() {
    // Node 0 emits two packets at once: the second waits for the first, so
    // node 1 receives both, one airtime apart, with no collision.
    let layout = [(0.0, 0.0), (100.0, 0.0), (5000.0, 0.0)];
    let sim = three_nodes(&layout, [&[1_000_000, 1_000_000], &[], &[]], true, true);
    assert_eq!(sim.net_stats().receptions, 2);
    assert_eq!(binc_sim::metrics::Losses::sum(&sim.net_stats().lost).total(), 0);
}

#[test]
fn beacon_tables_match_the_true_neighbourhood_in_disk_mode() {
    let mut cfg = beacons(ScenarioKind::Straight);
    cfg.swarm.n = 300;
    cfg.swarm.area_side_m = 2000.0;
    cfg.swarm.mobility = Mobility::Static;
    cfg.radio.short.model = LinkModel::Disk;
    cfg.radio.collisions = false;
    cfg.radio.half_duplex = false;
    cfg.sim.duration_s = 5.0;
    cfg.output.trajectory_interval_s = 0.0;
    let init = InitialState::from_config(&cfg).unwrap();
    let pos = init.positions.clone();
    let mut sim = Simulation::new(cfg, init);
    sim.run(&mut NullObserver, |_| {}).unwrap();
    let now = sim.now();
    let mut links = 0;
    for i in 0..pos.len() {
        let got: Vec<u32> = sim.protocol(i as u32).neighbours().valid_at(now).map(|(id, _)| id).collect();
        let want: Vec<u32> =
            (0..pos.len() as u32).filter(|&j| j as usize != i && pos[i].distance(pos[j as usize]) <= 200.0).collect();
        assert_eq!(got, want, "node {i}");
        for (id, r) in sim.protocol(i as u32).neighbours().valid_at(now) {
            assert!(r.position.distance(pos[id as usize]) < 1e-3, "reported position of {id}");
        }
        links += want.len();
    }
    assert!(links > 1000, "the test topology has links ({links})");
}

#[test]
fn with_collisions_tables_never_invent_neighbours() {
    let mut cfg = beacons(ScenarioKind::Straight);
    cfg.swarm.n = 300;
    cfg.swarm.area_side_m = 1000.0;
    cfg.swarm.mobility = Mobility::Static;
    cfg.radio.mac = MacKind::None;
    cfg.radio.short.model = LinkModel::Disk;
    cfg.sim.duration_s = 7.0;
    cfg.output.trajectory_interval_s = 0.0;
    let init = InitialState::from_config(&cfg).unwrap();
    let pos = init.positions.clone();
    let mut sim = Simulation::new(cfg, init);
    sim.run(&mut NullObserver, |_| {}).unwrap();
    let (mut got_total, mut want_total) = (0, 0);
    for i in 0..pos.len() {
        for (id, _) in sim.protocol(i as u32).neighbours().valid_at(sim.now()) {
            assert!(pos[i].distance(pos[id as usize]) <= 200.0);
            got_total += 1;
        }
        want_total += (0..pos.len()).filter(|&j| j != i && pos[i].distance(pos[j]) <= 200.0).count();
    }
    assert!(sim.net_stats().lost[0].collision > 0, "dense enough to collide");
    assert!(got_total as f64 >= 0.95 * want_total as f64, "{got_total} of {want_total}");
}

#[test]
fn a_frame_lost_to_half_duplex_still_interferes() {
    // 1 sends at T; 0 sends at T+100 (1 cannot take it: half duplex) and is
    // on air at 1 until T+452; 2 sends at T+400, after 1 has finished. At 1,
    // 2's frame overlaps 0's: both are lost, although 0's was never taken.
    let layout = [(0.0, 0.0), (150.0, 0.0), (300.0, 0.0)];
    let sim = three_nodes(&layout, [&[1_000_100], &[1_000_000], &[1_000_400]], true, true);
    let s = sim.net_stats();
    assert_eq!(s.receptions, 1, "only 1 -> 2 arrives");
    assert_eq!(s.lost[0].half_duplex, 2, "1 -> 0 and 0 -> 1");
    assert_eq!(s.lost[0].collision, 1, "2 -> 1 overlaps 0's frame");
}

#[test]
fn a_frame_ending_at_t_does_not_overlap_one_starting_at_t() {
    // 0 queues two frames at T; 2 (hidden from 0) sends one at T. At 1 the
    // first pair collides; 0's second frame starts at T+352, the instant
    // 2's frame ends, and must arrive intact.
    let layout = [(0.0, 0.0), (150.0, 0.0), (300.0, 0.0)];
    let sim = three_nodes(&layout, [&[1_000_000, 1_000_000], &[], &[1_000_000]], true, true);
    let s = sim.net_stats();
    assert_eq!(s.lost[0].collision, 2);
    assert_eq!(s.receptions, 1);
}
