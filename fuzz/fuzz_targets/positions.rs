//! Reads arbitrary bytes as a `swarm.positions_file` CSV. Reading must
//! never panic: it gives finite positions and velocities, one per row, or
//! a one-line error naming the file and line.
#![no_main]

use binc_sim::scenario::read_positions;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("binc-fuzz-positions-{}.csv", std::process::id()));
    std::fs::write(&path, data).unwrap();
    match read_positions(&path) {
        Ok(s) => {
            assert_eq!(s.positions.len(), s.velocities.len());
            assert!(s.positions.iter().chain(&s.velocities).all(|v| v.is_finite()));
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "{e}"),
    }
});
