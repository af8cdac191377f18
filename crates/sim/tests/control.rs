//! BINC formation control in the simulator: a formation that flies
//! together to its destination, and one that goes around an obstacle its
//! members sense, with every input carried by received messages.

use binc_control::starling::Pattern;
use binc_proto::ClusterRole;
use binc_sim::config::{ControlAlgorithm, Mobility, ProtocolKind};
use binc_sim::{InitialState, Simulation};

mod common;
use common::{csv_file, run_until};

/// A 4 x 4 block of UAVs 60 m apart, at rest, under BINC networking and
/// the given control algorithm.
fn block(name: &str, control: ControlAlgorithm, obstacle: bool) -> Simulation {
    let rows: Vec<[f64; 4]> = (0..16).map(|i| [60.0 * f64::from(i % 4), 60.0 * f64::from(i / 4), 0.0, 0.0]).collect();
    let file = csv_file(name, &rows);
    let mut cfg = common::ideal_config(&file, rows.len(), Mobility::Controlled, ProtocolKind::Binc);
    cfg.control.algorithm = control;
    cfg.mission.destination_m = [100_000.0, 90.0];
    if obstacle {
        cfg.obstacle.enabled = true;
        cfg.obstacle.center_m = [2500.0, 90.0];
        cfg.obstacle.radius_m = 400.0;
        cfg.obstacle.avoid_radius_m = 800.0;
        // Members' own avoidance turns the block early, so the head passes
        // 390-405 m from the edge; a 500 m sensor leaves it in no doubt.
        cfg.sensing.obstacle_range_m = 500.0;
    }
    let init = InitialState::from_config(&cfg).unwrap();
    std::fs::remove_file(file).unwrap();
    Simulation::new(cfg, init)
}

fn spread(sim: &Simulation) -> f64 {
    let p = sim.positions();
    p.iter().flat_map(|a| p.iter().map(move |b| a.distance(*b))).fold(0.0, f64::max)
}

#[test]
fn a_binc_formation_flies_together_to_the_destination() {
    let mut sim = block("together", ControlAlgorithm::Binc, false);
    run_until(&mut sim, 150.0);
    let n = sim.positions().len() as u32;
    let views: Vec<_> = (0..n).map(|i| sim.protocol(i).cluster().unwrap()).collect();
    assert!(views.iter().all(|v| v.role != ClusterRole::Unclustered), "everyone in a formation");
    let heads = views.iter().filter(|v| v.role == ClusterRole::Head).count();
    assert!(heads <= 2, "{heads} formations");
    // Moving right at close to v_max, still one tight group.
    let min_x = sim.positions().iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    assert!(min_x > 2000.0, "every UAV went toward the destination: min x {min_x}");
    let s = spread(&sim);
    assert!(s < 600.0, "the formation stayed together: spread {s} m");
    let summary = sim.summary(0.0);
    assert_eq!(summary.collisions, 0);
    // Followers match the leader's velocity.
    assert!(summary.final_velocity_variance < 1.0, "{}", summary.final_velocity_variance);
}

#[test]
fn a_binc_formation_goes_around_an_obstacle_it_senses() {
    let mut sim = block("around", ControlAlgorithm::Binc, true);
    let n = sim.positions().len() as u32;
    let mut evaded = false;
    while sim.now().as_secs_f64() < 300.0 {
        sim.step_once(&mut binc_sim::NullObserver).unwrap();
        evaded |= (0..n).any(|i| sim.protocol(i).cluster().is_some_and(|v| v.pattern == Some(Pattern::Evasion)));
    }
    assert!(evaded, "a head's own sensor put its formation in the evasion pattern");
    let s = sim.summary(0.0);
    let min = s.min_obstacle_distance_m.unwrap();
    assert!(min > 400.0 && s.obstacle_intrusions == 0.0, "min distance {min} m, intrusions {}", s.obstacle_intrusions);
    let min_x = sim.positions().iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    assert!(min_x > 3000.0, "every UAV got past the obstacle: min x {min_x}");
    assert!(spread(&sim) < 1500.0, "and the formation kept together: spread {}", spread(&sim));
}

/// The built-in obstacle scenario with 200 UAVs, brought closer: the swarm
/// meets the obstacle within 600 s.
fn obstacle_run(guard: bool) -> binc_sim::Summary {
    use binc_sim::config::{Config, ScenarioKind};
    let mut cfg = Config::builtin(ScenarioKind::Obstacle);
    cfg.swarm.n = 200;
    cfg.sim.duration_s = 600.0;
    cfg.obstacle.center_m = [9000.0, 0.0];
    cfg.set_protocol(ProtocolKind::Binc);
    cfg.control.algorithm = ControlAlgorithm::Binc;
    cfg.control.binc.guard = guard;
    cfg.output.trajectory_interval_s = 0.0;
    // The paper's network (membership rule, RFC 3626's HYST_SCALING) and
    // seed 5: there the law alone brings 3 pairs closer than the safety
    // distance (seeds 1 to 6: 0, 2, 0, 1, 3, 1). Under binc's defaults the
    // law alone has none in seed 1, so the comparison would show nothing.
    cfg.seed = 5;
    cfg.network.binc_membership = binc_sim::config::MembershipMode::Paper;
    cfg.network.hyst_scaling = 0.5;
    let init = InitialState::from_config(&cfg).unwrap();
    let mut sim = Simulation::new(cfg, init);
    run_until(&mut sim, 600.0);
    sim.summary(0.0)
}

#[test]
fn binc_control_flies_a_seeded_obstacle_run_without_a_close_pair() {
    let s = obstacle_run(true);
    assert_eq!((s.collisions, s.collision_pair_s), (0, 0.0), "UAV pairs closer than swarm.safety_distance_m");
    assert_eq!(s.obstacle_intrusions, 0.0);
    // The same run under the paper's law alone has close pairs: the guard,
    // not the geometry, keeps them apart. Each spends at least a step close.
    let law = obstacle_run(false);
    assert!(law.collisions > 0);
    assert!(law.collision_pair_s >= law.collisions as f64 * 0.1, "{} pair-s", law.collision_pair_s);
}
