//! `binc`: the command-line front end. A thin layer over the library crates.

mod args;
mod bench;
mod cli;
mod reproduce;
mod usage;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Bad input (configuration, scenario or positions file) exits 2.
            let bad_input = e.chain().any(|c| {
                c.downcast_ref::<binc_sim::ConfigError>().is_some()
                    || c.downcast_ref::<args::BadArgument>().is_some()
                    || c.downcast_ref::<binc_repro::ReproError>().is_some_and(|r| r.is_bad_input())
                    || c.downcast_ref::<binc_view::ViewError>().is_some()
            });
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}

fn one_line(e: &anyhow::Error) -> String {
    e.chain().map(|c| c.to_string()).collect::<Vec<_>>().join(": ")
}
