//! BINC clustering on hand-built topologies with known heads, and the
//! maintenance rules (merge, split, overlap) under scripted motion.

use binc_proto::{ClusterRole, ClusterView};
use binc_sim::config::{LinkModel, Mobility, ProtocolKind, ScenarioKind};
mod common;

use binc_sim::{Config, InitialState, NullObserver, Simulation};
use common::{csv_file, run_until};

fn binc_sim(name: &str, rows: &[[f64; 4]], mobility: Mobility) -> Simulation {
    hier_sim(name, rows, mobility, ProtocolKind::Binc)
}

fn hier_sim(name: &str, rows: &[[f64; 4]], mobility: Mobility, protocol: ProtocolKind) -> Simulation {
    hier_sim_with(name, rows, mobility, protocol, |_| {})
}

fn hier_sim_with(
    name: &str,
    rows: &[[f64; 4]],
    mobility: Mobility,
    protocol: ProtocolKind,
    tweak: impl FnOnce(&mut Config),
) -> Simulation {
    let file = csv_file(name, rows);
    let mut cfg = common::ideal_config(&file, rows.len(), mobility, protocol);
    tweak(&mut cfg);
    let init = InitialState::from_config(&cfg).unwrap();
    std::fs::remove_file(file).unwrap();
    Simulation::new(cfg, init)
}

fn view(sim: &Simulation, i: u32) -> ClusterView {
    sim.protocol(i).cluster().expect("BINC reports its cluster")
}

/// (heads, head of every node) now.
fn clusters(sim: &Simulation) -> (Vec<u32>, Vec<Option<u32>>) {
    let n = sim.positions().len() as u32;
    let heads = (0..n).filter(|&i| view(sim, i).role == ClusterRole::Head).collect();
    (heads, (0..n).map(|i| view(sim, i).head).collect())
}

fn still(points: &[(f64, f64)]) -> Vec<[f64; 4]> {
    points.iter().map(|&(x, y)| [x, y, 0.0, 0.0]).collect()
}

#[test]
fn line_heads_are_the_highest_degree_then_the_next_round() {
    // 0-1-2-3-4-5-6, 150 m apart. Round 1: node 1 (degree 2, lowest id
    // among the degree-2 nodes) takes 0, 2, 3. Round 2 counts unclustered
    // neighbours only: 5 (two of them) takes 4 and 6.
    let rows = still(&(0..7).map(|i| (150.0 * f64::from(i), 0.0)).collect::<Vec<_>>());
    let mut sim = binc_sim("line", &rows, Mobility::Static);
    run_until(&mut sim, 14.0);
    let (heads, _) = clusters(&sim);
    assert_eq!(heads, vec![1], "after round 1");
    run_until(&mut sim, 60.0);
    let (heads, of) = clusters(&sim);
    assert_eq!(heads, vec![1, 5]);
    assert_eq!(of, vec![Some(1), Some(1), Some(1), Some(1), Some(5), Some(5), Some(5)]);
    assert_eq!(view(&sim, 3).hops, 2);
    // Two headships, both still on: each counted from its election to now.
    let since = |i: u32| view(&sim, i).since.as_secs_f64();
    let lifetime = sim.summary(0.0).clustering.unwrap().mean_head_lifetime_s;
    let expected = (60.0 - since(1) + 60.0 - since(5)) / 2.0;
    assert!((lifetime - expected).abs() < 1e-9, "{lifetime} against {expected}");
    assert!(since(5) > since(1) + 5.0, "5 won a later round");
}

#[test]
fn the_head_names_the_forefront_leader_and_levels_by_hops_from_it() {
    // The line of the test above, flying (in intent) to the right: in
    // cluster 1 = {0, 1, 2, 3} the leader is 3, the right-most; levels are
    // hops from it: 2 at 1, the head at 2, 0 at 3. In cluster 5 = {4, 5, 6}
    // the leader is 6.
    let rows = still(&(0..7).map(|i| (150.0 * f64::from(i), 0.0)).collect::<Vec<_>>());
    let mut sim = binc_sim("leader", &rows, Mobility::Static);
    run_until(&mut sim, 60.0);
    let got: Vec<(Option<u32>, u8)> = (0..7).map(|i| (view(&sim, i).leader, view(&sim, i).level)).collect();
    let want = [(3, 3), (3, 2), (3, 1), (3, 0), (6, 2), (6, 1), (6, 0)];
    assert_eq!(got, want.iter().map(|&(l, s)| (Some(l), s)).collect::<Vec<_>>());
}

#[test]
fn heads_compute_the_group_force_from_c_hellos_and_members_receive_it() {
    // Two groups flying right at 5 m/s, no short link between them. Group
    // A: head 0 at the origin, members at (0, 100), (-100, 0), (0, -100):
    // centre (-25, 0), radius sqrt(25^2 + 100^2). Group B: the mirror image
    // around x = 350 (head 4 at (350, 0), a member at (450, 0)): centre
    // (375, 0). The edge gap 400 - 2R = 193.8 m is inside R_rep (200 m):
    // the group behind is repelled by |ln(gap / 200)| toward -x; the group
    // ahead sees the other one in its blind rear sectors: no force.
    // Velocities are equal, so the collective pattern adds nothing.
    let a = [(0.0, 0.0), (0.0, 100.0), (-100.0, 0.0), (0.0, -100.0)];
    let b = [(350.0, 0.0), (350.0, 100.0), (450.0, 0.0), (350.0, -100.0)];
    let rows: Vec<[f64; 4]> = a.iter().chain(b.iter()).map(|&(x, y)| [x, y, 5.0, 0.0]).collect();
    let mut sim = binc_sim("force", &rows, Mobility::Ballistic);
    run_until(&mut sim, 30.0);
    assert_eq!(clusters(&sim).0, vec![0, 4]);
    let r = (25f64 * 25.0 + 100.0 * 100.0).sqrt();
    let want = -((400.0 - 2.0 * r) / 200.0).ln();
    for i in 0..4 {
        let f = view(&sim, i).group_force;
        assert!((f.x + want).abs() < 1e-3 && f.y.abs() < 1e-3, "node {i}: {f}, want {}", -want);
    }
    for i in 4..8 {
        assert!(view(&sim, i).group_force.length() < 1e-9, "node {i}: {}", view(&sim, i).group_force);
    }
}

#[test]
fn two_dense_groups_joined_by_a_bridge() {
    // Group A: 0 at the origin and 1..=5 on a 40 m circle; group B the
    // same around (600, 0) with ids 6..=11; bridge 12, 13, 14 at x = 190,
    // 300, 410. The centres have the highest degree (ties to the lower id).
    let mut pts = Vec::new();
    for c in [0.0, 600.0] {
        pts.push((c, 0.0));
        for k in 0..5 {
            let a = std::f64::consts::TAU * f64::from(k) / 5.0;
            pts.push((c + 40.0 * a.cos(), 40.0 * a.sin()));
        }
    }
    pts.extend([(190.0, 0.0), (300.0, 0.0), (410.0, 0.0)]);
    let mut sim = binc_sim("bridge", &still(&pts), Mobility::Static);
    run_until(&mut sim, 40.0);
    let (heads, of) = clusters(&sim);
    assert_eq!(heads, vec![0, 6]);
    for i in 0..6 {
        assert_eq!(of[i], Some(0), "A node {i}");
        assert_eq!(of[i + 6], Some(6), "B node {}", i + 6);
    }
    assert_eq!(of[12], Some(0));
    assert_eq!(of[14], Some(6));
    assert!(of[13] == Some(0) || of[13] == Some(6), "the middle of the bridge is 2 hops from both");
    assert_eq!(view(&sim, 13).hops, 2);
}

#[test]
fn grid_clusters_by_rounds_and_isolated_nodes_head_their_own() {
    // 4 x 4 grid, 150 m spacing (diagonals 212 m: no link), ids row-major.
    // Round 1: 5 (degree 4, lowest id) takes everything within 2 hops.
    // Later rounds: 15 (two unclustered neighbours) takes 11 and 14; then 3
    // and 12, with no unclustered neighbour left, win too. Their CMNs reach
    // 2, 7 (1 hop from 3) and 8, 13 (1 hop from 12), which were 2 hops from
    // 5: the overlap rule moves them to the nearer head.
    let pts: Vec<(f64, f64)> = (0..16).map(|i| (150.0 * f64::from(i % 4), 150.0 * f64::from(i / 4))).collect();
    let mut sim = binc_sim("grid", &still(&pts), Mobility::Static);
    run_until(&mut sim, 80.0);
    let (heads, of) = clusters(&sim);
    assert_eq!(heads, vec![3, 5, 12, 15]);
    let want = [5, 5, 3, 3, 5, 5, 5, 3, 12, 5, 5, 15, 12, 12, 15, 15];
    assert_eq!(of, want.iter().map(|h| Some(*h)).collect::<Vec<_>>());
    // 10 is 2 hops from both 5 and 15: a tie keeps its first head.
    assert_eq!(view(&sim, 10).hops, 2);
}

#[test]
fn holsr_builds_the_same_hierarchy_from_its_own_messages() {
    // The HOLSR-style baseline runs the same clustering rules from plain
    // HELLOs plus CLUSTER_STATE and CIA messages: same heads on the grid.
    let pts: Vec<(f64, f64)> = (0..16).map(|i| (150.0 * f64::from(i % 4), 150.0 * f64::from(i / 4))).collect();
    let mut sim = hier_sim("grid-holsr", &still(&pts), Mobility::Static, ProtocolKind::Holsr);
    run_until(&mut sim, 80.0);
    assert_eq!(clusters(&sim).0, vec![3, 5, 12, 15]);
    // Head 5 knows 15's members from its HTC and reaches them over the
    // long channel; member 0 sends off-cluster traffic toward its head.
    let s = sim.routing_snapshots();
    assert!(s[5].routes.iter().any(|r| r.destination == 14), "{:?}", s[5].routes);
    let now = sim.now();
    let h = sim.protocol_mut(5).next_hop(now, 14).unwrap();
    assert_eq!((h.node, h.channel), (15, binc_proto::Channel::Long));
    let h = sim.protocol_mut(0).next_hop(now, 14).unwrap();
    assert!(h.node == 1 || h.node == 4, "toward head 5: {h:?}");
    let by_type = sim.net_stats().messages_by_type();
    assert!(by_type.contains_key("CIA") && by_type.contains_key("CLUSTER_STATE") && by_type.contains_key("BEACON"));
    assert!(!by_type.contains_key("BINC_HELLO") && !by_type.contains_key("CMN"));
}

#[test]
fn clsr_routes_between_clusters_over_heads_and_gateways_on_one_channel() {
    let pts: Vec<(f64, f64)> = (0..16).map(|i| (150.0 * f64::from(i % 4), 150.0 * f64::from(i / 4))).collect();
    let mut sim = hier_sim("grid-clsr", &still(&pts), Mobility::Static, ProtocolKind::Clsr);
    run_until(&mut sim, 80.0);
    assert_eq!(clusters(&sim).0, vec![3, 5, 12, 15], "same hierarchy");
    assert_eq!(sim.net_stats().packets_sent[1], 0, "no long channel");
    let pairs: Vec<(u32, u32)> = [(0u32, 15u32), (0, 14), (3, 12), (8, 7), (15, 0)].into();
    walk_all(&mut sim, &pairs);
    // On the line, gateway 3 is 2 hops from its head 1: the HTCs still
    // cross, and every pair is routed.
    let rows = still(&(0..7).map(|i| (150.0 * f64::from(i), 0.0)).collect::<Vec<_>>());
    let mut sim = hier_sim("line-clsr", &rows, Mobility::Static, ProtocolKind::Clsr);
    run_until(&mut sim, 80.0);
    assert_eq!(clusters(&sim).0, vec![1, 5]);
    let pairs: Vec<(u32, u32)> = (0..7).flat_map(|a| (0..7).filter(move |b| *b != a).map(move |b| (a, b))).collect();
    walk_all(&mut sim, &pairs);
}

/// Follows next hops for every pair: each must arrive over real short
/// links without a loop.
fn walk_all(sim: &mut Simulation, pairs: &[(u32, u32)]) {
    let now = sim.now();
    let pos = sim.positions().to_vec();
    for &(src, dst) in pairs {
        let (mut at, mut hops) = (src, 0);
        while at != dst {
            let h =
                sim.protocol_mut(at).next_hop(now, dst).unwrap_or_else(|| panic!("{src}->{dst}: {at} has no route"));
            assert_eq!(h.channel, binc_proto::Channel::Short);
            assert!(pos[at as usize].distance(pos[h.node as usize]) <= 200.0, "a real link");
            at = h.node;
            hops += 1;
            assert!(hops <= 12, "{src}->{dst}: loop");
        }
    }
}

#[test]
fn merge_the_lower_degree_head_steps_down() {
    // Star A: head 0 with four leaves 100 m out. Star B: head 5 with two
    // leaves, 500 m to the right, drifting left at 5 m/s. From t = 40 s, 5
    // is 2 hops from 0 through leaf 1: it hears 0's CMN and, with the lower
    // degree, joins 0.
    let mut rows = still(&[(0.0, 0.0), (100.0, 0.0), (0.0, 100.0), (-100.0, 0.0), (0.0, -100.0)]);
    rows.extend([[500.0, 0.0, -5.0, 0.0], [500.0, 100.0, -5.0, 0.0], [500.0, -100.0, -5.0, 0.0]]);
    let mut sim = binc_sim("merge", &rows, Mobility::Ballistic);
    run_until(&mut sim, 30.0);
    assert_eq!(clusters(&sim).0, vec![0, 5], "two clusters before they meet");
    run_until(&mut sim, 60.0);
    let v = view(&sim, 5);
    assert_eq!((v.role, v.head), (ClusterRole::Member, Some(0)), "5 stepped down");
    assert!(v.hops <= 2);
    assert_eq!(view(&sim, 0).role, ClusterRole::Head);
}

#[test]
fn split_a_member_that_leaves_heads_its_own_cluster_after_the_waiting_time() {
    // Head 0 with four leaves; leaf 4 flies away at 10 m/s and has no
    // neighbour from t = 10 s. Under the paper's membership rule it keeps
    // its head until MAX_WAITING_TIME (10 s) without CMN has passed, then
    // starts a round and, alone, wins. (Under the default `links` rule it
    // leaves as soon as the head is beyond two links: the next test.)
    let mut rows = still(&[(0.0, 0.0), (100.0, 0.0), (0.0, 100.0), (-100.0, 0.0)]);
    rows.push([0.0, -100.0, 0.0, -10.0]);
    let paper = |c: &mut Config| c.network.binc_membership = binc_sim::config::MembershipMode::Paper;
    let mut sim = hier_sim_with("split", &rows, Mobility::Ballistic, ProtocolKind::Binc, paper);
    run_until(&mut sim, 9.0);
    assert_eq!(view(&sim, 4).head, Some(0));
    run_until(&mut sim, 17.0);
    assert_eq!(view(&sim, 4).role, ClusterRole::Member, "still waiting for a CMN");
    run_until(&mut sim, 26.0);
    let v = view(&sim, 4);
    assert_eq!((v.role, v.head), (ClusterRole::Head, Some(4)));
    assert!(v.since.0 >= 20_000_000, "it left only after the waiting time: {:?}", v.since);
}

#[test]
fn split_under_the_links_rule_a_member_leaves_once_its_head_is_beyond_two_links() {
    // The same flight under the default membership rule: leaf 4 leaves
    // when its link to the head expires (NEIGHB_HOLD_TIME, 6 s after the
    // last HELLO it heard at about 10 s), without waiting for
    // MAX_WAITING_TIME, and heads its own cluster.
    let mut rows = still(&[(0.0, 0.0), (100.0, 0.0), (0.0, 100.0), (-100.0, 0.0)]);
    rows.push([0.0, -100.0, 0.0, -10.0]);
    let mut sim = binc_sim("split-links", &rows, Mobility::Ballistic);
    run_until(&mut sim, 9.0);
    assert_eq!(view(&sim, 4).head, Some(0));
    run_until(&mut sim, 17.0);
    let v = view(&sim, 4);
    assert_ne!(v.role, ClusterRole::Member, "left before MAX_WAITING_TIME: {v:?}");
    run_until(&mut sim, 26.0);
    let v = view(&sim, 4);
    assert_eq!((v.role, v.head), (ClusterRole::Head, Some(4)));
}

#[test]
fn overlap_a_member_switches_only_to_a_nearer_head() {
    // Heads 0 (at the origin) and 7 (at x = 500), 3 hops apart through Q
    // (4, at 150) and R (6, at 350). M (5) starts 1 hop from 0 and flies
    // right at 4 m/s: it hears 7 at 2 hops (stays), then 0 at 2 hops and 7
    // at 2 hops (a tie: stays), then 7 at 1 hop (switches).
    let mut rows = still(&[(0.0, 0.0), (-100.0, 0.0), (0.0, 100.0), (0.0, -100.0), (150.0, 0.0)]);
    rows.push([100.0, 30.0, 4.0, 0.0]);
    rows.extend(still(&[(350.0, 0.0), (500.0, 0.0), (600.0, 0.0), (500.0, 100.0), (500.0, -100.0)]));
    let mut sim = binc_sim("overlap", &rows, Mobility::Ballistic);
    run_until(&mut sim, 20.0);
    assert_eq!(clusters(&sim).0, vec![0, 7]);
    let v = view(&sim, 5);
    assert_eq!((v.head, v.hops), (Some(0), 1), "nearer to 0");
    run_until(&mut sim, 45.0);
    let v = view(&sim, 5);
    assert_eq!((v.head, v.hops), (Some(0), 2), "a tie keeps the current head");
    run_until(&mut sim, 60.0);
    let v = view(&sim, 5);
    assert_eq!((v.head, v.hops), (Some(7), 1), "1 hop beats 2");
    assert_eq!(clusters(&sim).0, vec![0, 7], "no merge: the heads never came within 2 hops");
}

/// Hop distances from `src` over links of at most 200 m.
fn hops_from(pos: &[glam::DVec2], src: usize) -> Vec<Option<u32>> {
    let mut d = vec![None; pos.len()];
    d[src] = Some(0);
    let mut q = std::collections::VecDeque::from([src]);
    while let Some(a) = q.pop_front() {
        for b in 0..pos.len() {
            if d[b].is_none() && pos[a].distance(pos[b]) <= 200.0 {
                d[b] = Some(d[a].unwrap() + 1);
                q.push_back(b);
            }
        }
    }
    d
}

// On random mobile runs (generated seeds and sizes), at every step: an unclustered node
// is waiting in a clustering round that began less than MAX_WAITING_TIME
// ago (plus the HELLO interval at which it re-evaluates); a node that lost
// its cluster is in one again within three rounds, and the initial
// clustering is over within four; a member hears its head's CMN at least
// every MAX_WAITING_TIME; a member more than 2 hops from its head leaves it
// within the same bound.
proptest::proptest! {
    // Each case flies a whole swarm for 90 s: few cases, generated seeds
    // and sizes (the swarm's density stays that of 60 UAVs in 900 m).
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 6, ..Default::default() })]
    #[test]
    fn clustered_or_waiting_and_never_far_from_the_head_for_long(seed in 0u64..1_000_000, n in 30u32..=90) {
        check_mobile_run(seed, n)?;
    }
}

fn check_mobile_run(seed: u64, n: u32) -> Result<(), proptest::test_runner::TestCaseError> {
    {
        let mut cfg = Config::builtin(ScenarioKind::Straight);
        cfg.seed = seed;
        cfg.swarm.n = n;
        cfg.swarm.area_side_m = 900.0 * (f64::from(n) / 60.0).sqrt();
        cfg.swarm.initial_velocity = binc_sim::config::InitialVelocity::Random;
        cfg.set_protocol(ProtocolKind::Binc);
        cfg.radio.short.model = LinkModel::Disk;
        cfg.radio.long.model = LinkModel::Disk;
        cfg.sim.duration_s = 90.0;
        cfg.output.trajectory_interval_s = 0.0;
        let init = InitialState::from_config(&cfg).unwrap();
        let mut sim = Simulation::new(cfg, init);
        // MAX_WAITING_TIME + HELLO interval + jitter slack.
        let bound = 10.0 + 2.0 + 0.5;
        let mut far_since: Vec<Option<f64>> = vec![None; n as usize];
        let mut ever_clustered = vec![false; n as usize];
        let mut lost_at: Vec<Option<f64>> = vec![None; n as usize];
        let mut clustered_steps = 0u64;
        while !sim.finished() {
            sim.step_once(&mut NullObserver).unwrap();
            let now = sim.now().as_secs_f64();
            let pos = sim.positions().to_vec();
            let mut hop_cache: std::collections::BTreeMap<u32, Vec<Option<u32>>> = Default::default();
            for i in 0..n {
                let v = view(&sim, i);
                let since = v.since.as_secs_f64();
                match v.role {
                    ClusterRole::Unclustered => {
                        proptest::prop_assert!(
                            now - since <= bound,
                            "seed {} t {:.1}: node {} in a round since {:.1}",
                            seed,
                            now,
                            i,
                            since
                        );
                        if ever_clustered[i as usize] {
                            let lost = *lost_at[i as usize].get_or_insert(now);
                            proptest::prop_assert!(
                                now - lost <= 3.0 * 10.0,
                                "seed {} t {:.1}: node {} unclustered since {:.1}",
                                seed,
                                now,
                                i,
                                lost
                            );
                        } else {
                            proptest::prop_assert!(
                                now <= 6.0 + 4.0 * 10.0,
                                "seed {} t {:.1}: node {} never clustered",
                                seed,
                                now,
                                i
                            );
                        }
                        far_since[i as usize] = None;
                    }
                    ClusterRole::Member => {
                        clustered_steps += 1;
                        ever_clustered[i as usize] = true;
                        lost_at[i as usize] = None;
                        proptest::prop_assert!(
                            now - since <= bound,
                            "seed {} t {:.1}: node {} heard no CMN since {:.1}",
                            seed,
                            now,
                            i,
                            since
                        );
                        let h = v.head.unwrap();
                        let d = hop_cache.entry(h).or_insert_with(|| hops_from(&pos, h as usize))[i as usize];
                        if d.is_none_or(|d| d > 2) {
                            let start = *far_since[i as usize].get_or_insert(now);
                            proptest::prop_assert!(
                                now - start <= bound,
                                "seed {} t {:.1}: node {} more than 2 hops from {} since {:.1}",
                                seed,
                                now,
                                i,
                                h,
                                start
                            );
                        } else {
                            far_since[i as usize] = None;
                        }
                    }
                    ClusterRole::Head => {
                        clustered_steps += 1;
                        ever_clustered[i as usize] = true;
                        lost_at[i as usize] = None;
                        far_since[i as usize] = None;
                    }
                }
            }
        }
        proptest::prop_assert!(clustered_steps > 0);
    }
    Ok(())
}

#[test]
fn after_a_merge_members_do_not_bounce_traffic_off_their_old_head() {
    // Star A: head 0 and four leaves. Star B: head 5 with bridge member 6
    // and leaves 7, 8, drifting left at 5 m/s; node 9 alone far away. When
    // 5 steps down and joins 0, 6 (1 hop from both heads: a tie) keeps 5 as
    // its head until MAX_WAITING_TIME passes; meanwhile its traffic must
    // not loop 6 -> 5 -> 6.
    let mut rows = still(&[(0.0, 0.0), (0.0, 90.0), (-90.0, 0.0), (0.0, -90.0), (-64.0, 64.0)]);
    rows.extend([
        [500.0, 0.0, -5.0, 0.0],
        [400.0, 0.0, -5.0, 0.0],
        [500.0, 95.0, -5.0, 0.0],
        [500.0, -95.0, -5.0, 0.0],
    ]);
    rows.push([-800.0, 0.0, 0.0, 0.0]);
    let mut sim = binc_sim("bounce", &rows, Mobility::Ballistic);
    run_until(&mut sim, 30.0);
    let before: Vec<Option<u32>> = (0..10).map(|i| view(&sim, i).head).collect();
    assert_eq!(before[6], Some(5));
    for t in 31..=80 {
        run_until(&mut sim, f64::from(t));
        let now = sim.now();
        let h6 = sim.protocol_mut(6).next_hop(now, 9).map(|h| h.node);
        let h5 = sim.protocol_mut(5).next_hop(now, 9).map(|h| h.node);
        assert!(!(h6 == Some(5) && h5 == Some(6)), "t {t}: 6 and 5 hand traffic for 9 to each other");
    }
    assert_eq!(view(&sim, 5).head, Some(0), "5 stepped down");
    // Every change of head is a switch, also through a spell unclustered.
    let after: Vec<Option<u32>> = (0..10).map(|i| view(&sim, i).head).collect();
    let moved = before.iter().zip(&after).filter(|(b, a)| b.is_some() && a.is_some() && b != a).count() as u64;
    let switches = sim.last_cluster_sample().unwrap().cumulative_switches;
    assert!(moved >= 4, "5, 6, 7, 8 end up with 0: {after:?}");
    assert!(switches >= moved, "{switches} switches counted, {moved} nodes changed head");
}

#[test]
fn the_no_route_cause_is_given_exactly_when_there_is_no_route() {
    // BINC, HOLSR and CLSR on the default fading world, mid-churn: for
    // every (node, destination), the inspection names a cause if and only
    // if routing finds no next hop.
    for protocol in [ProtocolKind::Binc, ProtocolKind::Holsr, ProtocolKind::Clsr] {
        let mut cfg = Config::builtin(ScenarioKind::Straight);
        cfg.swarm.n = 150;
        cfg.swarm.area_side_m = 2500.0;
        cfg.set_protocol(protocol);
        cfg.output.trajectory_interval_s = 0.0;
        let init = InitialState::from_config(&cfg).unwrap();
        let mut sim = Simulation::new(cfg, init);
        run_until(&mut sim, 40.0);
        let now = sim.now();
        let n = sim.positions().len() as u32;
        let heads: Vec<Option<u32>> = (0..n).map(|i| sim.protocol(i).cluster().and_then(|v| v.head)).collect();
        let (mut with, mut without) = (0, 0);
        for i in 0..n {
            for d in (0..n).filter(|&d| d != i) {
                let p = sim.protocol_mut(i);
                let hop = p.next_hop(now, d);
                let cause = p.no_route_cause(now, d, None, heads[d as usize]);
                assert_eq!(hop.is_none(), cause.is_some(), "{protocol:?} {i} -> {d}: {hop:?} {cause:?}");
                if hop.is_some() { with += 1 } else { without += 1 }
            }
        }
        assert!(with > 1000 && without > 1000, "{protocol:?}: both cases occur ({with} with, {without} without)");
    }
}

/// A fading run of 120 UAVs at the paper's density for 120 s, with the
/// given membership rule.
fn fading_summary(membership: binc_sim::config::MembershipMode) -> binc_sim::summary::Summary {
    fading_summary_with(|c| c.network.binc_membership = membership)
}

fn fading_summary_with(tweak: impl FnOnce(&mut Config)) -> binc_sim::summary::Summary {
    let mut cfg = Config::builtin(ScenarioKind::Straight);
    cfg.seed = 4;
    cfg.swarm.n = 120;
    cfg.swarm.area_side_m = 6000.0 * (120.0f64 / 1000.0).sqrt();
    tweak(&mut cfg);
    cfg.sim.duration_s = 120.0;
    cfg.traffic.start_s = 20.0;
    cfg.output.trajectory_interval_s = 0.0;
    let init = InitialState::from_config(&cfg).unwrap();
    let mut sim = Simulation::new(cfg, init);
    while !sim.finished() {
        sim.step_once(&mut NullObserver).unwrap();
    }
    sim.summary(0.0)
}

#[test]
fn membership_on_the_links_keeps_members_within_two_links_where_the_papers_rule_does_not() {
    use binc_sim::config::MembershipMode;
    let paper = fading_summary(MembershipMode::Paper);
    let links = fading_summary(MembershipMode::Links);
    let share = |s: &binc_sim::summary::Summary| {
        let c = s.clustering.as_ref().expect("BINC clusters");
        (c.member_time_beyond_two_link_hops_share, c.member_time_beyond_two_hops_share)
    };
    let (paper_links, _) = share(&paper);
    let (links_links, links_disk) = share(&links);
    assert!(paper_links > 0.05, "under fading the paper's rule keeps members beyond two links: {paper_links}");
    assert!(links_links < paper_links / 3.0, "links {links_links} against the paper's {paper_links}");
    assert!(links_disk <= links_links + 0.01, "beyond two links covers beyond two disk hops: {links_disk}");
    // Only heads look destinations up, so every failure for want of a
    // member list has the age of the head it happened at.
    for s in [&paper, &links] {
        let w = &s.route_walks;
        let ages = &w.no_list_by_head_age;
        assert_eq!(ages.at_head_s.iter().sum::<u64>(), w.no_route_cause.no_list_from_destinations_head);
        let dest: u64 = ages.destination_head_s.iter().sum::<u64>() + ages.destination_head_gone;
        assert!(dest <= w.no_route_cause.no_list_from_destinations_head);
        // The head-to-head failures by backbone are a subset of those two
        // causes (only at heads, only with a destination head).
        let g = &w.head_failures_by_backbone;
        let c = &w.no_route_cause;
        let gaps = g.heads_apart + g.links_not_sensed + g.links_sensed;
        assert!(gaps <= c.no_list_from_destinations_head + c.destination_head_unreachable, "{g:?} {c:?}");
    }
    let g = &paper.route_walks.head_failures_by_backbone;
    assert!(g.heads_apart + g.links_not_sensed + g.links_sensed > 0, "the paper's rule fails between heads: {g:?}");
}

#[test]
fn with_three_levels_htcs_stay_in_tier_clusters_and_data_still_crosses_them() {
    // The same fading run with the paper's two levels and with three, on
    // 300 UAVs: with 120 the heads are all within two long links of one
    // another, a single tier cluster, and there is nothing to confine.
    let wider = |c: &mut Config| {
        c.swarm.n = 300;
        c.swarm.area_side_m = 6000.0 * (300.0f64 / 1000.0).sqrt();
    };
    let two = fading_summary_with(wider);
    let three = fading_summary_with(|c| {
        wider(c);
        c.network.binc_levels = 3;
    });
    let by_type =
        |s: &binc_sim::summary::Summary, t: &str| s.overhead_kbps_per_node.by_type.get(t).copied().unwrap_or(0.0);
    assert_eq!(by_type(&two, "TIER_HTC"), 0.0);
    assert!(two.clustering.as_ref().unwrap().mean_tier_heads.is_none(), "no tiers in the paper's hierarchy");
    let c = three.clustering.as_ref().unwrap();
    let tier_heads = c.mean_tier_heads.unwrap();
    assert!(
        tier_heads >= 1.0 && tier_heads < c.mean_clusters / 2.0,
        "{tier_heads} tier heads of {} heads",
        c.mean_clusters
    );
    assert!(by_type(&three, "TIER_HELLO") > 0.0 && by_type(&three, "TIER_HTC") > 0.0);
    assert!(
        by_type(&three, "HTC") < by_type(&two, "HTC") / 2.0,
        "HTCs confined: {} against {}",
        by_type(&three, "HTC"),
        by_type(&two, "HTC")
    );
    // Measured: 1,556 packets delivered with two levels, 1,146 with three
    // (packets leaving a tier cluster go by its tier head).
    assert!(three.data.delivered * 2 > two.data.delivered, "{:?} against {:?}", three.data, two.data);
}
