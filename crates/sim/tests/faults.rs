//! Faults on scripted topologies: a head that dies is replaced, a jammed
//! disk partitions routes where the geometry says, a lost node's routes
//! vanish within the hold times; and the fault entries are checked.

use binc_proto::ClusterRole;
use binc_sim::config::{FaultConfig, Mobility, ProtocolKind};
use binc_sim::{Config, InitialState, Simulation};

mod common;
use common::{csv_file, run_until};

fn sim(name: &str, points: &[(f64, f64)], protocol: ProtocolKind, faults: &str) -> Simulation {
    let rows: Vec<[f64; 4]> = points.iter().map(|&(x, y)| [x, y, 0.0, 0.0]).collect();
    let file = csv_file(name, &rows);
    let mut cfg = common::ideal_config(&file, rows.len(), Mobility::Static, protocol);
    cfg.faults = parse_faults(faults);
    cfg.validate().unwrap();
    let init = InitialState::from_config(&cfg).unwrap();
    std::fs::remove_file(file).unwrap();
    Simulation::new(cfg, init)
}

fn parse_faults(toml_text: &str) -> Vec<FaultConfig> {
    #[derive(serde::Deserialize)]
    struct F {
        faults: Vec<FaultConfig>,
    }
    toml::from_str::<F>(toml_text).unwrap().faults
}

/// A line of `n` nodes 150 m apart (disk range 200 m: neighbours only).
fn line(n: u32) -> Vec<(f64, f64)> {
    (0..n).map(|i| (150.0 * f64::from(i), 0.0)).collect()
}

fn has_route(sim: &mut Simulation, a: u32, b: u32) -> bool {
    let now = sim.now();
    sim.protocol_mut(a).next_hop(now, b).is_some()
}

#[test]
fn a_head_that_dies_is_replaced_within_two_waiting_times() {
    // A star: head 0 (degree 4) with four leaves 120 m off, and the leaves
    // 170 m from their neighbours on the circle, so that without 0 they
    // still form a ring (degree 2 each).
    let pts = [(0.0, 0.0), (120.0, 0.0), (0.0, 120.0), (-120.0, 0.0), (0.0, -120.0)];
    let mut s =
        sim("head-dies", &pts, ProtocolKind::Binc, "[[faults]]\nkind = \"node_loss\"\nstart_s = 40\nrole = \"heads\"");
    run_until(&mut s, 39.0);
    assert_eq!(s.protocol(0).cluster().unwrap().role, ClusterRole::Head);
    run_until(&mut s, 41.0);
    assert!(!s.node_up(0) && (1..5).all(|i| s.node_up(i)), "the fault took the head, and only it");
    // 2 MAX_WAITING_TIME = 20 s after the loss every survivor is in a
    // cluster again, under a head that is up.
    run_until(&mut s, 60.0);
    for i in 1..5u32 {
        let v = s.protocol(i).cluster().unwrap();
        let head = v.head.expect("clustered again");
        assert!(v.role != ClusterRole::Unclustered && head != 0, "node {i}: {v:?}");
        assert_eq!(s.protocol(head).cluster().unwrap().role, ClusterRole::Head);
    }
    let f = &s.summary(0.0).faults[0];
    assert_eq!(f.nodes, 1);
    assert!(f.all_clustered_after_s.is_some_and(|t| t <= 20.0), "{f:?}");
}

#[test]
fn a_lost_nodes_routes_vanish_within_the_hold_times() {
    // Flat OLSR on a 6-node line; node 5 (an end) fails at 60 s. Its
    // neighbour drops the link after NEIGHB_HOLD_TIME (6 s); the others
    // learnt it from TCs and drop it after TOP_HOLD_TIME (15 s).
    let mut s =
        sim("lost-node", &line(6), ProtocolKind::Olsr, "[[faults]]\nkind = \"node_loss\"\nstart_s = 60\nnodes = [5]");
    run_until(&mut s, 59.0);
    assert!((0..5).all(|a| has_route(&mut s, a, 5)), "every node routes to 5 before");
    run_until(&mut s, 62.0);
    assert!(has_route(&mut s, 0, 5), "state is held for a while");
    // 60 + 6 + 15 + a TC interval of slack.
    run_until(&mut s, 86.0);
    for a in 0..5 {
        assert!(!has_route(&mut s, a, 5), "node {a} still routes to the lost node");
    }
    assert!(has_route(&mut s, 0, 4), "the survivors still route among themselves");
}

#[test]
fn a_jammed_disk_partitions_routes_where_the_geometry_says() {
    // An 8-node line; the short channel is jammed in a 100 m disk around
    // node 4 (x = 600 m) from 40 s: only node 4 is inside, it hears
    // nothing, so links 3-4 and 4-5 lose symmetry and the line splits into
    // 0..=3 and 5..=7 (and 4 alone).
    let jam = "[[faults]]\nkind = \"jam\"\nstart_s = 40\nchannel = \"short\"\ncenter_m = [600, 0]\nradius_m = 100";
    let mut s = sim("jam", &line(8), ProtocolKind::Olsr, jam);
    run_until(&mut s, 39.0);
    assert!(has_route(&mut s, 0, 7) && has_route(&mut s, 7, 0));
    run_until(&mut s, 70.0);
    for (a, b) in [(0, 3), (3, 0), (5, 7), (7, 5)] {
        assert!(has_route(&mut s, a, b), "{a} -> {b} on one side");
    }
    for (a, b) in [(0, 7), (3, 5), (7, 0), (0, 4), (4, 3)] {
        assert!(!has_route(&mut s, a, b), "{a} -> {b} across the jam");
    }
    assert!(s.summary(0.0).packets_lost.jammed > 0);
}

#[test]
fn radio_loss_silences_one_channel_and_gives_it_back() {
    // Two BINC clusters 800 m apart, joined only by the long channel
    // between their heads 0 and 2. The long radios of the first cluster
    // (nodes 0 and 1) fail from 40 to 90 s: the heads lose their routes to
    // each other's clusters within the hold times, and find them again
    // after the fault. (Members hand every packet to their head, so their
    // next hop does not change.)
    let pts = [(0.0, 0.0), (120.0, 0.0), (800.0, 0.0), (920.0, 0.0)];
    let faults = "[[faults]]\nkind = \"radio_loss\"\nstart_s = 40\nend_s = 90\nchannel = \"long\"\nnodes = [0, 1]";
    let mut s = sim("radio-loss", &pts, ProtocolKind::Binc, faults);
    run_until(&mut s, 39.0);
    let heads_route = |s: &mut Simulation| [(2, 0), (2, 1), (0, 2), (0, 3)].map(|(a, b)| has_route(s, a, b));
    assert_eq!(heads_route(&mut s), [true; 4], "across the long channel before");
    run_until(&mut s, 85.0);
    assert_eq!(heads_route(&mut s), [false; 4], "not while cluster 0-1 is silent on it");
    assert!(has_route(&mut s, 0, 1) && has_route(&mut s, 2, 3), "the short channel still works");
    run_until(&mut s, 140.0);
    assert_eq!(heads_route(&mut s), [true; 4], "across again after the fault");
}

#[test]
fn fault_entries_are_checked() {
    let check = |t: &str| {
        let mut c = Config::builtin(binc_sim::config::ScenarioKind::Straight);
        c.faults = parse_faults(t);
        c.validate().map_err(|e| e.to_string())
    };
    assert!(check("[[faults]]\nkind = \"node_loss\"\nstart_s = 10\nfraction = 0.3").is_ok());
    let e = check("[[faults]]\nkind = \"node_loss\"\nstart_s = 10").unwrap_err();
    assert!(e.contains("faults[0].nodes") && e.contains("exactly one"), "{e}");
    let e = check("[[faults]]\nkind = \"jam\"\nstart_s = 10\nradius_m = 5\ncenter_m = [0, 0]\nprobability = 0.5")
        .unwrap_err();
    assert!(e.contains("faults[0].probability") && e.contains("not a key of a jam fault"), "{e}");
    let e = check("[[faults]]\nkind = \"packet_loss\"\nstart_s = 10\nprobability = 1.5").unwrap_err();
    assert!(e.contains("faults[0].probability"), "{e}");
    let e = check("[[faults]]\nkind = \"node_loss\"\nstart_s = 10\nnodes = [7000]").unwrap_err();
    assert!(e.contains("below swarm.n"), "{e}");
    let e = check("[[faults]]\nkind = \"node_loss\"\nstart_s = 10\nend_s = 5\nnodes = [1]").unwrap_err();
    assert!(e.contains("faults[0].end_s"), "{e}");
    let e = check("[[faults]]\nkind = \"node_loss\"\nstart_s = 10\nend_s = 50\nnodes = [1]\nfall = true").unwrap_err();
    assert!(e.contains("does not come back"), "{e}");
    let e = check("[[faults]]\nkind = \"gps_error\"\nstart_s = 10").unwrap_err();
    assert_eq!(e, "config key `faults[0].sigma_m` = missing: a gps_error fault needs a finite sigma_m > 0");
    // The value as the user wrote it, never a Rust debug form.
    let e = check("[[faults]]\nkind = \"jam\"\nstart_s = 10\ncenter_m = [0, 0]\nradius_m = -5").unwrap_err();
    assert_eq!(e, "config key `faults[0].radius_m` = -5: a jam fault needs a finite radius_m > 0");
    let e = check("[[faults]]\nkind = \"jam\"\nstart_s = 10\ncenter_m = [1.5, inf]\nradius_m = 5").unwrap_err();
    assert!(e.contains("`faults[0].center_m` = [1.5, inf]:"), "{e}");
}

#[test]
fn a_node_that_reboots_comes_back_with_empty_state_and_rejoins() {
    // Node 2 of a 5-node OLSR line fails at 40 s and reboots at 43 s,
    // before its neighbours' reports (held 6 s) would have expired: it
    // comes back knowing no neighbour, learns them again, and the routes
    // across it return.
    let f = "[[faults]]\nkind = \"node_loss\"\nstart_s = 40\nend_s = 43\nnodes = [2]";
    let mut s = sim("reboot", &line(5), ProtocolKind::Olsr, f);
    run_until(&mut s, 39.0);
    assert!(has_route(&mut s, 0, 4));
    let known = |s: &Simulation| s.protocol(2).neighbours().valid_at(s.now()).count();
    assert_eq!(known(&s), 2);
    run_until(&mut s, 42.0);
    assert!(!s.node_up(2));
    run_until(&mut s, 43.1); // the first step after the reboot
    assert!(s.node_up(2));
    assert_eq!(known(&s), 0, "it came back with empty state");
    run_until(&mut s, 80.0);
    assert_eq!(known(&s), 2);
    assert!(has_route(&mut s, 0, 4) && has_route(&mut s, 4, 0), "routes across it again");
}

#[test]
fn a_fallen_node_leaves_the_world() {
    // Two nodes 3 m apart: a close pair from the start. When node 1 falls,
    // it counts no more, and the close pair time stops growing.
    let f = "[[faults]]\nkind = \"node_loss\"\nstart_s = 10\nnodes = [1]\nfall = true";
    let mut s = sim("fall", &[(0.0, 0.0), (3.0, 0.0)], ProtocolKind::Beacon, f);
    run_until(&mut s, 20.0);
    let sum = s.summary(0.0);
    assert_eq!(sum.collisions, 1);
    assert!((sum.collision_pair_s - 10.0).abs() < 0.15, "{} pair-s: only until it fell", sum.collision_pair_s);
}
