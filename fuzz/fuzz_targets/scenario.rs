//! Loads arbitrary bytes as a scenario file, as `binc run FILE` does.
//! Loading must never panic: it gives a configuration that validates, or
//! a one-line error naming the key or the file.
#![no_main]

use binc_sim::config::{Config, Overrides};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("binc-fuzz-scenario-{}.toml", std::process::id()));
    std::fs::write(&path, data).unwrap();
    match Config::resolve(&Overrides { file: Some(path), ..Overrides::default() }) {
        Ok(cfg) => cfg.validate().unwrap(),
        Err(e) => assert!(!e.to_string().contains('\n'), "{e}"),
    }
});
