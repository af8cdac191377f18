//! Data traffic accounting: every packet a flow originates ends up
//! delivered, dropped under a named cause, or still in flight.

use binc_proto::SimTime;
use binc_proto::{Channel, Kinematics, NeighbourTable, NextHop, NodeId, Outgoing, Protocol, ProtocolStats, Received};
use binc_sim::config::{LinkModel, MacKind, Mobility, ScenarioKind};
use binc_sim::{Config, ConfigError, InitialState, NullObserver, Overrides, Simulation};
use glam::DVec2;

/// Routes every data packet straight to its destination on `channel`
/// (or, without `routes`, nowhere), with the long radio `long_on`; sends
/// nothing itself.
struct Direct {
    channel: Channel,
    long_on: bool,
    routes: bool,
    table: NeighbourTable,
}

/// `n` nodes that route straight to the destination on the short radio
/// (`routes`), or have no route.
fn direct(n: usize, routes: bool) -> Vec<Box<dyn Protocol>> {
    (0..n)
        .map(|_| {
            Box::new(Direct { channel: Channel::Short, long_on: false, routes, table: NeighbourTable::new() })
                as Box<dyn Protocol>
        })
        .collect()
}

impl Protocol for Direct {
    fn on_timer(&mut self, _: SimTime, _: &Kinematics, _: &mut Vec<Outgoing>) {}
    fn on_receive(&mut self, _: SimTime, _: Received<'_>, _: &Kinematics, _: &mut Vec<Outgoing>) {}
    fn poll_at(&self) -> SimTime {
        SimTime::NEVER
    }
    fn neighbours(&self) -> &NeighbourTable {
        &self.table
    }
    fn long_channel_enabled(&self) -> bool {
        self.long_on
    }
    fn next_hop(&mut self, _: SimTime, dest: NodeId) -> Option<NextHop> {
        self.routes.then_some(NextHop { node: dest, channel: self.channel })
    }
    fn stats(&self) -> ProtocolStats {
        ProtocolStats::default()
    }
}

/// Two static nodes 100 m apart on ideal radios, one flow between them.
fn pair(channel: Channel, long_on: bool) -> Simulation {
    let mut cfg = Config::builtin(ScenarioKind::Straight);
    cfg.swarm.n = 2;
    cfg.swarm.mobility = Mobility::Static;
    cfg.radio.short.model = LinkModel::Disk;
    cfg.radio.long.model = LinkModel::Disk;
    cfg.sim.duration_s = 5.0;
    cfg.output.trajectory_interval_s = 0.0;
    cfg.traffic.flows = 1;
    cfg.traffic.rate_pps = 10.0;
    cfg.traffic.start_s = 1.0;
    let init = InitialState { positions: vec![DVec2::ZERO, DVec2::new(100.0, 0.0)], velocities: vec![DVec2::ZERO; 2] };
    let protos: Vec<Box<dyn Protocol>> = (0..2)
        .map(|_| Box::new(Direct { channel, long_on, routes: true, table: NeighbourTable::new() }) as Box<dyn Protocol>)
        .collect();
    let mut sim = Simulation::with_protocols(cfg, init, protos);
    sim.run(&mut NullObserver, |_| {}).unwrap();
    sim
}

#[test]
fn data_dropped_at_a_switched_off_long_radio_is_not_in_flight() {
    let s = pair(Channel::Long, false).summary(0.0).data;
    assert!(s.sent >= 39, "{s:?}");
    assert_eq!(s.delivered, 0, "{s:?}");
    assert_eq!(s.in_flight, 0, "nothing can be on air from a switched-off radio: {s:?}");
}

#[test]
fn flows_beyond_the_16_bit_flow_id_are_refused() {
    let resolve = |flows: u32| {
        Config::resolve(&Overrides { set: vec![format!("traffic.flows={flows}")], ..Overrides::default() })
    };
    assert!(resolve(65_535).is_ok());
    match resolve(65_536) {
        Err(ConfigError::Range { key, allowed, .. }) => {
            assert_eq!(key, "traffic.flows");
            assert_eq!(allowed, "must be between 0 and 65535");
        }
        other => panic!("65536 flows accepted: {other:?}"),
    }
}

#[test]
fn data_dropped_at_a_switched_off_long_radio_is_counted() {
    let sim = pair(Channel::Long, false);
    let s = sim.summary(0.0).data;
    assert_eq!(s.dropped_radio_off, s.sent, "{s:?}");
    assert_eq!(sim.data_in_flight(), 0);
}

#[test]
fn sent_is_delivered_plus_drops_plus_in_flight() {
    for mac in [MacKind::Csma, MacKind::None] {
        conservation(mac);
    }
}

/// BINC on a fading channel, loaded enough that packets are delivered,
/// dropped for several causes, and some are still queued at the end; what
/// is in flight is counted from the interfaces themselves.
fn conservation(mac: MacKind) {
    let mut cfg = Config::builtin(ScenarioKind::Straight);
    cfg.radio.mac = mac;
    cfg.swarm.n = 120;
    cfg.set_protocol(binc_sim::config::ProtocolKind::Binc);
    cfg.sim.duration_s = 60.0;
    cfg.output.trajectory_interval_s = 0.0;
    cfg.traffic.flows = 60;
    cfg.traffic.rate_pps = 50.0;
    cfg.traffic.packet_bytes = 1000;
    cfg.traffic.start_s = 10.0;
    // The paper's membership rule and RFC 3626's HYST_SCALING: with them
    // this seed leaves packets queued at the end under both MACs (with
    // binc's defaults the no-MAC run ends with none in flight).
    cfg.network.binc_membership = binc_sim::config::MembershipMode::Paper;
    cfg.network.hyst_scaling = 0.5;
    let init = InitialState::from_config(&cfg).unwrap();
    let mut sim = Simulation::new(cfg, init);
    sim.run(&mut NullObserver, |_| {}).unwrap();
    let s = sim.summary(0.0).data;
    let drops = s.dropped_no_route
        + s.dropped_ttl
        + s.dropped_link
        + s.dropped_radio_off
        + s.dropped_malformed
        + s.dropped_queue;
    assert_eq!(s.in_flight, sim.data_in_flight(), "{s:?}");
    assert_eq!(s.sent, s.delivered + drops + s.in_flight, "{s:?}");
    assert!(s.delivered > 0 && drops > 0 && s.in_flight > 0, "{s:?}");
}

#[test]
fn the_connected_share_and_connected_delivery_count_only_connected_endpoints() {
    // Two pairs of nodes 100 m apart, the pairs 5 km apart on the short
    // radio only: a sampled pair or a flow is connected iff both ends are in
    // the same pair.
    let mut cfg = Config::builtin(ScenarioKind::Straight);
    cfg.swarm.n = 4;
    cfg.swarm.mobility = Mobility::Static;
    cfg.radio.short.model = LinkModel::Disk;
    cfg.sim.duration_s = 5.0;
    cfg.output.trajectory_interval_s = 0.0;
    cfg.traffic.flows = 12;
    cfg.traffic.rate_pps = 10.0;
    cfg.traffic.start_s = 1.0;
    let xs = [0.0, 100.0, 5000.0, 5100.0];
    let init =
        InitialState { positions: xs.iter().map(|&x| DVec2::new(x, 0.0)).collect(), velocities: vec![DVec2::ZERO; 4] };
    let group = |n: u32| n / 2;
    let pairs = binc_sim::traffic::reach_pairs(&cfg);
    let expected = pairs.iter().filter(|(a, b)| group(*a) == group(*b)).count() as f64 / pairs.len() as f64;
    let flows = binc_sim::traffic::flows(&cfg);
    let connected_flows = flows.iter().filter(|f| group(f.source) == group(f.destination)).count();
    assert!(connected_flows > 0 && connected_flows < flows.len(), "the seed gives both kinds of flow");
    let mut sim = Simulation::with_protocols(cfg, init, direct(4, true));
    sim.run(&mut NullObserver, |_| {}).unwrap();
    let summary = sim.summary(0.0);
    assert_eq!(summary.final_route_connected_share, expected);
    let d = summary.data;
    // Every flow sends the same number of packets here (40), so the
    // connected ones are the connected flows' share of them; only those
    // can arrive.
    assert_eq!(d.sent % flows.len() as u64, 0, "{d:?}");
    assert_eq!(d.sent_connected, d.sent / flows.len() as u64 * connected_flows as u64, "{d:?}");
    assert!(d.delivered > 0, "{d:?}");
    assert_eq!(d.delivered, d.delivered_connected, "{d:?}");
}

#[test]
fn reachability_and_the_connected_share_count_a_hop_only_above_the_link_probability() {
    // Two static nodes d apart on the fading 200 m channel (m = 2): at
    // 190 m a packet crosses with probability exp(-1.805)(1 + 1.805) =
    // 0.461, at 210 m (beyond R) with exp(-2.205)(1 + 2.205) = 0.353.
    let run = |p: f64, d: f64| {
        let mut cfg = Config::builtin(ScenarioKind::Straight);
        cfg.swarm.n = 2;
        cfg.swarm.mobility = Mobility::Static;
        cfg.sim.duration_s = 2.0;
        cfg.output.trajectory_interval_s = 0.0;
        cfg.traffic.flows = 0;
        cfg.output.reach_min_link_probability = p;
        let init = InitialState { positions: vec![DVec2::ZERO, DVec2::new(d, 0.0)], velocities: vec![DVec2::ZERO; 2] };
        let mut sim = Simulation::with_protocols(cfg, init, direct(2, true));
        sim.run(&mut NullObserver, |_| {}).unwrap();
        let s = sim.summary(0.0);
        (s.final_route_reachability, s.final_route_connected_share)
    };
    assert_eq!(run(0.5, 190.0), (0.0, 0.0));
    assert_eq!(run(0.45, 190.0), (1.0, 1.0));
    // A threshold below the probability at R reaches past R: the connected
    // share must follow the walk there.
    assert_eq!(run(0.35, 210.0), (1.0, 1.0));
    assert_eq!(run(0.36, 210.0), (0.0, 0.0));
}

#[test]
fn every_reachability_walk_ends_under_one_cause() {
    // 0, 1, 2 in a line 150 m apart on the disk 200 m channel: connected,
    // but a hop straight from 0 to 2 (300 m) is out of reach; 3 is 5 km off.
    let xs = [0.0, 150.0, 300.0, 5000.0];
    let run = |routes: bool| {
        let mut cfg = Config::builtin(ScenarioKind::Straight);
        cfg.swarm.n = 4;
        cfg.swarm.mobility = Mobility::Static;
        cfg.radio.short.model = LinkModel::Disk;
        cfg.sim.duration_s = 3.0;
        cfg.output.trajectory_interval_s = 0.0;
        cfg.traffic.flows = 0;
        let init = InitialState {
            positions: xs.iter().map(|&x| DVec2::new(x, 0.0)).collect(),
            velocities: vec![DVec2::ZERO; 4],
        };
        let pairs = binc_sim::traffic::reach_pairs(&cfg);
        let mut sim = Simulation::with_protocols(cfg, init, direct(4, routes));
        sim.run(&mut NullObserver, |_| {}).unwrap();
        (pairs, sim.summary(0.0).route_walks)
    };
    let (pairs, w) = run(true);
    let count = |f: &dyn Fn(u32, u32) -> bool| pairs.iter().filter(|(a, b)| f(*a, *b)).count() as u64;
    let total = w.reached
        + w.unconnected
        + w.no_route_at_source
        + w.no_route_on_the_way
        + w.weak_link
        + w.radio_off
        + w.looped
        + w.too_long;
    assert_eq!(w.reached + w.unconnected + w.weak_link, total, "no other ending here: {w:?}");
    assert_eq!(total % pairs.len() as u64, 0, "{w:?}");
    let samples = total / pairs.len() as u64;
    assert!(samples >= 3, "{w:?}");
    assert_eq!(w.unconnected, samples * count(&|a, b| a == 3 || b == 3), "{w:?}");
    assert_eq!(w.weak_link, samples * count(&|a, b| a + b == 2 && a != b), "{w:?}");
    assert_eq!(w.reached, samples * count(&|a, b| a != 3 && b != 3 && a.abs_diff(b) == 1), "{w:?}");
    let (_, w) = run(false);
    assert_eq!(w.no_route_at_source, samples * count(&|a, b| a != 3 && b != 3), "{w:?}");
    assert_eq!(w.unconnected + w.no_route_at_source, total, "{w:?}");
    assert_eq!(w.no_route_by_role.flat, w.no_route_at_source, "a protocol without clusters: {w:?}");
}
