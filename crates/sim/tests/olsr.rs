//! OLSR on the simulator: routes over random static topologies are
//! shortest paths, and recover after a link break within the hold times.

use std::collections::VecDeque;
use std::path::Path;

use binc_proto::Route;
use binc_sim::config::{HysteresisMode, LinkModel, Mobility, OlsrInterfaces, ProtocolKind};
mod common;

use binc_sim::{Config, InitialState, NullObserver, Simulation};
use common::{csv_file, run_until};
use glam::DVec2;
use proptest::prelude::*;

fn olsr_config(positions: &Path, n: usize, mobility: Mobility) -> Config {
    common::ideal_config(positions, n, mobility, ProtocolKind::Olsr)
}

/// Hop distances from `src` in the disk graph of radius `r`.
fn bfs(pos: &[DVec2], src: usize, r: f64) -> Vec<Option<u32>> {
    let mut dist = vec![None; pos.len()];
    dist[src] = Some(0);
    let mut q = VecDeque::from([src]);
    while let Some(a) = q.pop_front() {
        for b in 0..pos.len() {
            if dist[b].is_none() && pos[a].distance(pos[b]) <= r {
                dist[b] = Some(dist[a].unwrap() + 1);
                q.push_back(b);
            }
        }
    }
    dist
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// After convergence every pair in one connected component has a route,
    /// its hop count is the shortest path, and nodes in different
    /// components have none.
    #[test]
    fn routes_are_shortest_paths_on_random_static_topologies(
        pts in proptest::collection::vec((0.0f64..900.0, 0.0f64..900.0), 8..40),
        case in 0u32..1_000_000,
    ) {
        let rows: Vec<[f64; 4]> = pts.iter().map(|&(x, y)| [x, y, 0.0, 0.0]).collect();
        let file = csv_file(&format!("static-{case}"), &rows);
        let cfg = olsr_config(&file, rows.len(), Mobility::Static);
        let init = InitialState::from_config(&cfg).unwrap();
        let pos = init.positions.clone();
        let mut sim = Simulation::new(cfg, init);
        run_until(&mut sim, 40.0);
        let snaps = sim.routing_snapshots();
        for a in 0..pos.len() {
            let dist = bfs(&pos, a, 200.0);
            let routes: Vec<Route> = snaps[a].routes.clone();
            let want: Vec<(u32, u32)> = (0..pos.len())
                .filter(|&b| b != a)
                .filter_map(|b| dist[b].map(|d| (b as u32, d)))
                .collect();
            let got: Vec<(u32, u32)> = routes.iter().map(|r| (r.destination, r.hops)).collect();
            prop_assert_eq!(&got, &want, "routes of node {}", a);
            for r in &routes {
                // The next hop is a neighbour one hop closer to the destination.
                let nh = r.next_hop as usize;
                prop_assert!(pos[a].distance(pos[nh]) <= 200.0);
                prop_assert_eq!(bfs(&pos, nh, 200.0)[r.destination as usize], Some(r.hops - 1));
            }
        }
        std::fs::remove_file(file).unwrap();
    }
}

#[test]
fn routes_recover_after_a_link_break_within_the_hold_times() {
    // A and C are joined through B (2 hops) and through D-E (3 hops). B
    // drifts away at 5 m/s and leaves the range of A and C at 26.4 s.
    let rows = [
        [0.0, 0.0, 0.0, 0.0],      // 0: A
        [150.0, 0.0, 0.0, 5.0],    // 1: B, moving away
        [300.0, 0.0, 0.0, 0.0],    // 2: C
        [100.0, -120.0, 0.0, 0.0], // 3: D
        [200.0, -120.0, 0.0, 0.0], // 4: E
    ];
    let file = csv_file("break", &rows);
    let cfg = olsr_config(&file, rows.len(), Mobility::Ballistic);
    let init = InitialState::from_config(&cfg).unwrap();
    let mut sim = Simulation::new(cfg, init);
    run_until(&mut sim, 20.0);
    let route = |sim: &mut Simulation| sim.routing_snapshots()[0].routes.iter().find(|r| r.destination == 2).copied();
    assert_eq!(route(&mut sim), Some(Route { destination: 2, next_hop: 1, hops: 2 }));
    // Break at 26.4 s; NEIGHB_HOLD_TIME (6 s) + TOP_HOLD_TIME (15 s) later
    // the route must have moved to the other path.
    run_until(&mut sim, 26.4 + 6.0 + 15.0);
    assert_eq!(route(&mut sim), Some(Route { destination: 2, next_hop: 3, hops: 3 }));
    std::fs::remove_file(file).unwrap();
}

#[test]
fn data_flows_are_delivered_over_shortest_routes() {
    // A static chain of 6 nodes, 150 m apart: one flow from one end to the
    // other is delivered over 5 hops.
    let rows: Vec<[f64; 4]> = (0..6).map(|i| [150.0 * f64::from(i), 0.0, 0.0, 0.0]).collect();
    let file = csv_file("chain", &rows);
    let mut cfg = olsr_config(&file, rows.len(), Mobility::Static);
    cfg.traffic.flows = 1;
    cfg.traffic.rate_pps = 2.0;
    cfg.traffic.start_s = 30.0;
    cfg.sim.duration_s = 60.0;
    let init = InitialState::from_config(&cfg).unwrap();
    let mut sim = Simulation::new(cfg, init);
    sim.run(&mut NullObserver, |_| {}).unwrap();
    let d = sim.data_stats();
    let s = sim.summary(0.0);
    let flow_hops = {
        let f = binc_sim::traffic::flows(sim.config())[0];
        f.source.abs_diff(f.destination)
    };
    assert!(d.sent >= 59, "{d:?}");
    // Everything sent more than one path delay before the end arrives.
    assert!(d.delivered + 1 >= d.sent, "{d:?}");
    assert_eq!(d.sum_hops, d.delivered * u64::from(flow_hops), "{d:?}");
    assert!(s.data.mean_delay_s.unwrap() < 0.05);
    assert_eq!(s.packets_lost.total, 0);
    std::fs::remove_file(file).unwrap();
}

/// Every frame a run puts on air after `from`, as (time, sender, bytes).
type Frames = std::sync::Arc<std::sync::Mutex<Vec<(u64, u32, Vec<u8>)>>>;

struct Capture(Frames, u64);

impl binc_sim::engine::PacketTap for Capture {
    fn frame(&mut self, rec: &binc_sim::engine::TxRecord<'_>) -> Result<(), binc_sim::SimError> {
        if rec.time.0 >= self.1 {
            self.0.lock().unwrap().push((rec.time.0, rec.sender, rec.bytes.to_vec()));
        }
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<(), binc_sim::SimError> {
        Ok(())
    }
}

#[test]
fn link_hysteresis_is_local_once_links_are_established_the_bytes_are_the_same() {
    // Three nodes in a line on reliable links: with hysteresis a link is
    // used only after three HELLOs, so the first seconds differ; after that
    // every packet on air is byte for byte the one without hysteresis (the
    // HELLO format, link codes and MPR choices are the plain RFC 3626 ones).
    let run = |mode: &str| -> Vec<(u64, u32, Vec<u8>)> {
        let mut cfg = Config::builtin(binc_sim::config::ScenarioKind::Straight);
        cfg.swarm.n = 3;
        cfg.swarm.mobility = Mobility::Static;
        cfg.radio.short.model = binc_sim::config::LinkModel::Disk;
        cfg.set_protocol(ProtocolKind::Olsr);
        cfg.traffic.flows = 0;
        cfg.network.link_hysteresis = match mode {
            "on" => binc_sim::config::HysteresisMode::On,
            _ => binc_sim::config::HysteresisMode::Off,
        };
        cfg.sim.duration_s = 40.0;
        cfg.output.trajectory_interval_s = 0.0;
        let positions = vec![DVec2::ZERO, DVec2::new(150.0, 0.0), DVec2::new(300.0, 0.0)];
        let init = InitialState { positions, velocities: vec![DVec2::ZERO; 3] };
        let frames = Frames::default();
        let mut sim = Simulation::new(cfg, init);
        sim.set_packet_tap(Box::new(Capture(frames.clone(), 25_000_000)));
        sim.run(&mut NullObserver, |_| {}).unwrap();
        frames.lock().unwrap().clone()
    };
    // Sequence numbers differ (with hysteresis node 1 became an MPR later
    // and sent one TC fewer); everything else must be the same.
    let strip = |frames: Vec<(u64, u32, Vec<u8>)>| -> Vec<(u64, u32, binc_wire::PacketRepr)> {
        frames
            .into_iter()
            .map(|(t, s, b)| {
                let mut p = binc_wire::PacketRepr::parse(&binc_wire::Packet::new_checked(&b[..]).unwrap()).unwrap();
                p.sequence = 0;
                p.messages.iter_mut().for_each(|m| m.sequence = 0);
                (t, s, p)
            })
            .collect()
    };
    let (on, off) = (strip(run("on")), strip(run("off")));
    assert!(on.len() > 20);
    assert_eq!(on, off);
}

/// Flat OLSR on static nodes along the x axis at `xs`, on `interfaces`,
/// with the given channel model on both radios, run for `duration_s`.
fn olsr_line(
    xs: &[f64],
    interfaces: OlsrInterfaces,
    model: LinkModel,
    duration_s: f64,
    tweak: impl FnOnce(&mut Config),
) -> Simulation {
    let mut cfg = Config::builtin(binc_sim::config::ScenarioKind::Straight);
    cfg.swarm.n = xs.len() as u32;
    cfg.swarm.mobility = Mobility::Static;
    cfg.radio.short.model = model;
    cfg.radio.long.model = model;
    cfg.set_protocol(ProtocolKind::Olsr);
    cfg.network.olsr_interfaces = interfaces;
    cfg.sim.duration_s = duration_s;
    cfg.output.trajectory_interval_s = 0.0;
    tweak(&mut cfg);
    let positions = xs.iter().map(|&x| DVec2::new(x, 0.0)).collect();
    let init = InitialState { positions, velocities: vec![DVec2::ZERO; xs.len()] };
    let mut sim = Simulation::new(cfg, init);
    sim.run(&mut NullObserver, |_| {}).unwrap();
    sim
}

#[test]
fn flat_olsr_on_the_long_radio_routes_over_it() {
    // Three nodes 600 m apart: out of the short radio's 200 m, within the
    // long radio's 1000 m.
    let run = |interfaces| {
        let mut sim = olsr_line(&[0.0, 600.0, 1200.0], interfaces, LinkModel::Disk, 30.0, |_| {});
        let now = sim.now();
        let hop = sim.protocol_mut(0).next_hop(now, 2);
        (hop, sim.net_stats().packets_sent)
    };
    let (hop, sent) = run(OlsrInterfaces::Long);
    assert_eq!(hop, Some(binc_proto::NextHop { node: 1, channel: binc_proto::Channel::Long }));
    assert!(sent[0] == 0 && sent[1] > 0, "{sent:?}");
    let (hop, sent) = run(OlsrInterfaces::Short);
    assert_eq!(hop, None);
    assert!(sent[0] > 0 && sent[1] == 0, "{sent:?}");
}

#[test]
fn flat_olsr_on_both_radios_routes_across_them_in_the_simulator() {
    // Two short-radio chains (100 m steps) 600 m apart: only the long radio
    // joins them. With both interfaces, every pair routes, data included;
    // with the short radio only, no pair across the gap does.
    let xs = [0.0, 100.0, 200.0, 800.0, 900.0, 1000.0];
    let run = |interfaces| {
        let mut sim = olsr_line(&xs, interfaces, LinkModel::Disk, 40.0, |cfg| {
            cfg.traffic.flows = 6;
            cfg.traffic.start_s = 20.0;
        });
        let now = sim.now();
        let hop = sim.protocol_mut(0).next_hop(now, 5);
        let s = sim.summary(0.0);
        (hop, s.final_route_reachability, s.data, s.messages_by_type.get("MID").copied().unwrap_or(0))
    };
    let (hop, reach, data, mids) = run(OlsrInterfaces::Both);
    assert!(hop.is_some(), "a route from 0 to 5");
    assert_eq!(reach, 1.0);
    assert!(mids > 0);
    assert!(data.sent > 50 && data.delivered == data.sent - data.in_flight, "{data:?}");
    let (hop, reach, _, mids) = run(OlsrInterfaces::Short);
    assert_eq!((hop, mids), (None, 0));
    assert!(reach < 1.0, "pairs across the gap have no route: {reach}");
}

#[test]
fn with_both_radios_a_neighbour_on_both_is_reached_over_the_better_link() {
    // Two static nodes 120 m apart, link hysteresis on. On the fading
    // channels the 200 m radio carries 84 % of packets, enough for a
    // symmetric link, and the 1000 m radio nearly all, so the long link's
    // quality is the higher and data goes over it. On disk channels both
    // links are perfect: a tie, and the short radio is used.
    let run = |model| {
        let mut sim = olsr_line(&[0.0, 120.0], OlsrInterfaces::Both, model, 60.0, |cfg| {
            cfg.network.link_hysteresis = HysteresisMode::On;
            cfg.traffic.flows = 0;
        });
        let now = sim.now();
        let p = sim.protocol_mut(0);
        (p.next_hop(now, 1).map(|h| h.channel), p.routing_snapshot(now).routes.len())
    };
    assert_eq!(run(LinkModel::Fading), (Some(binc_proto::Channel::Long), 1));
    assert_eq!(run(LinkModel::Disk), (Some(binc_proto::Channel::Short), 1));
}
