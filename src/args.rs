//! The helpers the subcommands share: argument checks (counts, the memory
//! limit, output file paths), the bad-argument error, the progress bar an
//! interrupt clears, and plurals.

use std::path::Path;

use anyhow::{Context, Result};
use binc_sim::ConfigError;
use indicatif::ProgressBar;

/// The progress bar on screen, cleared by an interrupt.
static BAR: std::sync::Mutex<Option<ProgressBar>> = std::sync::Mutex::new(None);

pub(crate) fn show(bar: &ProgressBar) {
    *BAR.lock().unwrap_or_else(|e| e.into_inner()) = Some(bar.clone());
}

/// On SIGINT or SIGTERM: clear the progress bar, remove every temporary
/// output being written, and exit with 128 + the signal (130, 143).
pub(crate) fn handle_interrupts() -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]).context("installing signal handlers")?;
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            if let Some(bar) = BAR.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
                bar.finish_and_clear();
            }
            binc_sim::output::remove_temporaries();
            let name = if sig == SIGINT { "SIGINT" } else { "SIGTERM" };
            eprintln!("interrupted by {name}: the unfinished outputs were removed");
            std::process::exit(128 + sig);
        }
    });
    Ok(())
}

/// `word` or `words` for `n` of them.
pub(crate) fn plural(n: usize, word: &str) -> String {
    if n == 1 { word.to_string() } else { format!("{word}s") }
}

/// A command-line value out of its range (bad input, exit status 2).
#[derive(Debug)]
pub struct BadArgument(pub String);

impl std::fmt::Display for BadArgument {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadArgument {}

/// Most worker threads or parallel runs allowed.
const MAX_THREADS: usize = 1024;

/// A thread or job count: 1..=1024.
pub(crate) fn count(flag: &str, v: Option<usize>) -> Result<Option<usize>, BadArgument> {
    match v {
        Some(n) if !(1..=MAX_THREADS).contains(&n) => Err(BadArgument(format!(
            "{flag} {n}: must be between 1 and {MAX_THREADS} (leave it out to use every core)"
        ))),
        v => Ok(v),
    }
}

/// `--max-memory-mb`, if given: a positive number of MB.
pub(crate) fn memory_limit(v: Option<f64>) -> Result<Option<f64>, BadArgument> {
    match v {
        Some(mb) if !(mb.is_finite() && mb > 0.0) => {
            Err(BadArgument(format!("--max-memory-mb {mb}: must be a positive number of MB")))
        }
        v => Ok(v),
    }
}

/// The file of `flag` must be a file name in an existing directory.
pub(crate) fn check_file_path(flag: &str, example: &str, p: &Path) -> Result<(), ConfigError> {
    let fail = |message: String| ConfigError::File { file: format!("{flag} {}", p.display()), message };
    if p.file_name().is_none() || p.is_dir() {
        return Err(fail(format!("is a directory; {flag} takes a file name, such as {example}")));
    }
    let parent = p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    match std::fs::metadata(parent) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(fail(format!("{} is a file, not a directory", parent.display()))),
        Err(_) => Err(fail(format!("directory {} does not exist", parent.display()))),
    }
}
