//! Helpers shared by the integration tests.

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

/// Steps `sim` until simulated time `t` seconds.
pub fn run_until(sim: &mut Simulation, t: f64) {
    while sim.now() < SimTime((t * 1e6).round() as u64) {
        sim.step_once(&mut NullObserver).unwrap();
    }
}

/// An ideal-radio configuration for scripted topologies: `disk` links on
/// both channels, no collisions, no half duplex, no trajectories, nodes
/// from `positions` (one per row) moving as `mobility`, running `protocol`.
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
    cfg.network.protocol = protocol;
    cfg.radio.short.model = LinkModel::Disk;
    cfg.radio.long.model = LinkModel::Disk;
    cfg.radio.collisions = false;
    cfg.radio.half_duplex = false;
    cfg.sim.duration_s = 1000.0;
    cfg.output.trajectory_interval_s = 0.0;
    cfg
}
