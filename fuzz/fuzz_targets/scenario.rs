//! Loads arbitrary bytes as a scenario file, as `binc run FILE` does (the
//! contents handed over in memory, so that no file is written per input).
//! Loading must never panic: it gives a configuration that validates, or
//! a one-line error naming the key or the file.
#![no_main]

use binc_sim::config::{Config, Overrides};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let o = Overrides { file: Some("fuzz.toml".into()), file_text: Some(text.to_string()), ..Overrides::default() };
    match Config::resolve(&o) {
        Ok(cfg) => cfg.validate().unwrap(),
        Err(e) => assert!(!e.to_string().contains('\n'), "{e}"),
    }
});
