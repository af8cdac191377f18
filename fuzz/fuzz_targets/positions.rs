//! Reads arbitrary bytes as a `swarm.positions_file` CSV. Reading must
//! never panic: it gives finite positions and velocities, one per row, or
//! a one-line error naming the file and line.
#![no_main]

use binc_sim::scenario::parse_positions;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // A file that is not UTF-8 fails in read_to_string, before parsing.
    let Ok(text) = std::str::from_utf8(data) else { return };
    match parse_positions("fuzz.csv", text) {
        Ok(s) => {
            assert_eq!(s.positions.len(), s.velocities.len());
            assert!(s.positions.iter().chain(&s.velocities).all(|v| v.is_finite()));
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "{e}"),
    }
});
