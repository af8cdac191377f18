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
