//! Whole-swarm behaviour under Boids with beacons.

use binc_sim::config::{InitialVelocity, ScenarioKind};
use binc_sim::metrics::velocity_stats;
use binc_sim::{Config, InitialState, NullObserver, Simulation};

mod common;
use common::beacons;

fn run(cfg: Config) -> Simulation {
    let init = InitialState::from_config(&cfg).unwrap();
    let mut sim = Simulation::new(cfg, init);
    sim.run(&mut NullObserver, |_| {}).unwrap();
    sim
}

#[test]
fn boids_flock_converges_in_velocity_without_migration() {
    let mut cfg = beacons(ScenarioKind::Straight);
    cfg.swarm.n = 120;
    cfg.swarm.area_side_m = 1100.0;
    cfg.swarm.initial_velocity = InitialVelocity::Random;
    cfg.swarm.initial_speed_mps = 10.0;
    cfg.control.boids.migration_weight = 0.0;
    cfg.sim.duration_s = 200.0;
    cfg.output.trajectory_interval_s = 0.0;
    let init = InitialState::from_config(&cfg).unwrap();
    let (var0, pol0) = velocity_stats(&init.velocities);
    let sim = run(cfg);
    let (var, pol) = velocity_stats(sim.velocities());
    assert!(pol0 < 0.3, "random start ({pol0})");
    assert!(var < 0.05 * var0, "variance {var0} -> {var}");
    assert!(pol > 0.95, "polarization {pol0} -> {pol}");
}

#[test]
fn straight_sailing_moves_the_swarm_toward_the_destination() {
    let mut cfg = beacons(ScenarioKind::Straight);
    cfg.swarm.n = 100;
    cfg.sim.duration_s = 100.0;
    cfg.output.trajectory_interval_s = 0.0;
    let x0 = InitialState::from_config(&cfg).unwrap().positions.iter().map(|p| p.x).sum::<f64>() / 100.0;
    let sim = run(cfg);
    let x1 = sim.positions().iter().map(|p| p.x).sum::<f64>() / 100.0;
    // At most 2000 m at v_max; the Boids migration term accelerates to it.
    assert!(x1 - x0 > 1200.0, "centroid moved {} m", x1 - x0);
    assert!(sim.velocities().iter().all(|v| v.length() <= 20.0 + 1e-9));
}

#[test]
fn boids_steer_around_a_sensed_obstacle() {
    let run_with = |obstacle_weight: f64| {
        let mut cfg = beacons(ScenarioKind::Obstacle);
        cfg.swarm.n = 60;
        cfg.swarm.area_side_m = 1500.0;
        cfg.obstacle.center_m = [4000.0, 0.0];
        cfg.obstacle.radius_m = 1000.0;
        cfg.control.boids.obstacle_weight = obstacle_weight;
        cfg.sim.duration_s = 400.0;
        cfg.output.trajectory_interval_s = 0.0;
        run(cfg).summary(0.0)
    };
    let s = run_with(1.0);
    // The swarm passed the obstacle, and no UAV entered its body.
    assert!(s.final_centroid_m[0] > 4000.0, "{:?}", s.final_centroid_m);
    assert_eq!(s.obstacle_intruders, 0);
    assert!(s.min_obstacle_distance_m.unwrap() > 1000.0, "{:?}", s.min_obstacle_distance_m);
    // Without the obstacle term the same swarm flies straight into it.
    let blind = run_with(0.0);
    assert!(blind.obstacle_intruders > 30, "{} intruders without avoidance", blind.obstacle_intruders);
}
