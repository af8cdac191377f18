//! Helpers shared by the integration tests.

// Each test binary compiles this module and uses only part of it.
#![allow(dead_code)]

use std::path::PathBuf;

use binc_proto::SimTime;
use binc_sim::{NullObserver, Simulation};

/// Writes `x,y,vx,vy` rows to a temporary CSV file named after `name`.
pub fn csv_file(name: &str, rows: &[[f64; 4]]) -> PathBuf {
    let p = std::env::temp_dir().join(format!("binc-test-{name}-{}.csv", std::process::id()));
    let text: String = rows.iter().map(|r| format!("{},{},{},{}\n", r[0], r[1], r[2], r[3])).collect();
    std::fs::write(&p, text).unwrap();
    p
}

/// The built-in scenario `kind` with state beacons, Boids and no data
/// flows: the workload the radio, MAC and swarm tests were written for
/// (the defaults fly BINC).
pub fn beacons(kind: binc_sim::config::ScenarioKind) -> binc_sim::Config {
    let mut cfg = binc_sim::Config::builtin(kind);
    cfg.set_protocol(binc_sim::config::ProtocolKind::Beacon);
    cfg.traffic.flows = 0;
    cfg
}

/// Steps `sim` until simulated time `t` seconds.
pub fn run_until(sim: &mut Simulation, t: f64) {
    while sim.now() < SimTime((t * 1e6).round() as u64) {
        sim.step_once(&mut NullObserver).unwrap();
    }
}

/// An ideal-radio configuration for scripted topologies: `disk` links on
/// both channels, no collisions, no half duplex, no trajectories, nodes
/// from `positions` (one per row) moving as `mobility`, running `protocol`
/// with Boids control (BINC control where a test sets it) and no data
/// flows (where a test sets none).
pub fn ideal_config(
    positions: &std::path::Path,
    n: usize,
    mobility: binc_sim::config::Mobility,
    protocol: binc_sim::config::ProtocolKind,
) -> binc_sim::Config {
    use binc_sim::config::{LinkModel, ScenarioKind};
    let mut cfg = binc_sim::Config::builtin(ScenarioKind::Straight);
    cfg.swarm.n = n as u32;
    cfg.swarm.positions_file = positions.display().to_string();
    cfg.swarm.mobility = mobility;
    cfg.set_protocol(protocol);
    cfg.control.algorithm = binc_sim::config::ControlAlgorithm::Boids;
    cfg.traffic.flows = 0;
    cfg.radio.short.model = LinkModel::Disk;
    cfg.radio.long.model = LinkModel::Disk;
    cfg.radio.collisions = false;
    cfg.radio.half_duplex = false;
    cfg.sim.duration_s = 1000.0;
    cfg.output.trajectory_interval_s = 0.0;
    cfg
}
