//! Parses arbitrary bytes as an experiment file (`binc reproduce
//! --experiments`). Parsing must never panic: it gives an experiment or a
//! one-line error naming the file.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Err(e) = binc_repro::spec::Experiment::parse("fuzz.toml", text) {
        assert!(!e.to_string().contains('\n'), "{e}");
    }
});
