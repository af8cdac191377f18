//! `binc reproduce`: the paper's Section V as declared experiments
//! (`experiments/*.toml`), expanded into runs named by a hash of their
//! resolved configuration, run in parallel and resumably, then turned into
//! tidy and aggregate CSVs, SVG and PNG figures and a report.

pub mod domain;
mod dotted;
pub mod figures;
pub mod plot;
pub mod report;
pub mod runs;
pub mod slurm;
pub mod spec;
pub mod stats;

use std::path::{Path, PathBuf};

pub use figures::{ExperimentResult, analyse};
pub use runs::{Plan, Shard, check_memory, check_plots, execute};
pub use spec::Experiment;

/// Errors of a reproduction.
#[derive(Debug, thiserror::Error)]
pub enum ReproError {
    /// An experiment file is malformed.
    #[error(transparent)]
    Spec(binc_sim::ConfigError),
    /// A run's configuration is refused.
    #[error("experiment `{experiment}`, series `{series}`")]
    Config {
        /// Experiment name.
        experiment: String,
        /// Series label.
        series: String,
        /// Why.
        #[source]
        source: binc_sim::ConfigError,
    },
    /// The output directory cannot be used (bad input).
    #[error(transparent)]
    Output(binc_sim::ConfigError),
    /// An experiment asked for does not exist.
    #[error("no experiment `{0}`; known: {1}")]
    Unknown(String, String),
    /// A figure could not be drawn.
    #[error("{path}")]
    Plot {
        /// The figure's file.
        path: String,
        /// Why.
        #[source]
        source: plot::PlotError,
    },
    /// The runs would not fit in memory (bad input).
    #[error("{0}")]
    Memory(String),
    /// A run's playback (view.html) could not be written.
    #[error(transparent)]
    View(#[from] binc_view::ViewError),
    /// Reading or writing a file failed.
    #[error("{path}")]
    Io {
        /// The file or directory.
        path: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

impl ReproError {
    /// A malformed experiment file.
    pub fn spec(file: &str, message: String) -> ReproError {
        ReproError::Spec(binc_sim::ConfigError::File { file: file.to_string(), message })
    }

    /// Whether the error is bad input (exit status 2).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            ReproError::Spec(_)
                | ReproError::Config { .. }
                | ReproError::Output(_)
                | ReproError::Unknown(..)
                | ReproError::Memory(_)
        )
    }
}

pub(crate) fn io_err(path: &Path) -> impl Fn(std::io::Error) -> ReproError + '_ {
    move |source| ReproError::Io { path: path.display().to_string(), source }
}

/// A file that could not be read or written as a table or JSON.
pub(crate) fn file_err(path: &Path, e: impl std::fmt::Display) -> ReproError {
    io_err(path)(std::io::Error::other(e.to_string()))
}

/// The experiments shipped with binc (the files of `experiments/`).
pub const BUILTIN: [(&str, &str); 10] = [
    ("overhead", include_str!("../../../experiments/overhead.toml")),
    ("layers", include_str!("../../../experiments/layers.toml")),
    ("switches", include_str!("../../../experiments/switches.toml")),
    ("clusters", include_str!("../../../experiments/clusters.toml")),
    ("radial", include_str!("../../../experiments/radial.toml")),
    ("variance", include_str!("../../../experiments/variance.toml")),
    ("obstacle", include_str!("../../../experiments/obstacle.toml")),
    ("faults", include_str!("../../../experiments/faults.toml")),
    ("codesign", include_str!("../../../experiments/codesign.toml")),
    ("scaling", include_str!("../../../experiments/scaling.toml")),
];

/// Marks a directory as a reproduction's: `binc reproduce --out` writes
/// only into a new or empty directory or one holding this file.
pub const MARKER: &str = ".binc-reproduction";

/// Checks that `out` may receive a reproduction (absent, empty, or an
/// earlier reproduction's); writes nothing.
pub fn check_out(out: &Path) -> Result<(), ReproError> {
    binc_sim::output::check_destination(out, MARKER, "--out").map(|_| ()).map_err(ReproError::Output)
}

/// Creates `out` (after [`check_out`]) and marks it as a reproduction's.
pub fn prepare_out(out: &Path) -> Result<(), ReproError> {
    check_out(out)?;
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let marker = out.join(MARKER);
    std::fs::write(&marker, "The outputs of `binc reproduce`; later invocations resume here.\n")
        .map_err(io_err(&marker))
}

/// The experiments: the built-in ones, replaced or joined by the `*.toml`
/// files of `dir`, which must then be a directory; in built-in order, then
/// by name.
pub fn load_experiments(dir: Option<&Path>) -> Result<Vec<Experiment>, ReproError> {
    let mut all: Vec<Experiment> = BUILTIN
        .iter()
        .map(|(n, t)| Experiment::parse(&format!("experiments/{n}.toml"), t))
        .collect::<Result<_, _>>()?;
    if let Some(dir) = dir {
        if !dir.is_dir() {
            let m = "is not a directory of experiment files (--experiments)".to_string();
            return Err(ReproError::spec(&dir.display().to_string(), m));
        }
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(io_err(dir))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        for f in files {
            let text = std::fs::read_to_string(&f).map_err(io_err(&f))?;
            let e = Experiment::parse(&f.display().to_string(), &text)?;
            match all.iter_mut().find(|x| x.name == e.name) {
                Some(slot) => *slot = e,
                None => all.push(e),
            }
        }
    }
    Ok(all)
}

/// Picks the experiments named (`all` or none: every one).
pub fn select(all: Vec<Experiment>, names: &[String]) -> Result<Vec<Experiment>, ReproError> {
    if names.is_empty() || names.iter().any(|n| n == "all") {
        return Ok(all);
    }
    let known = all.iter().map(|e| e.name.clone()).collect::<Vec<_>>().join(", ");
    names
        .iter()
        .map(|n| {
            all.iter().find(|e| &e.name == n).cloned().ok_or_else(|| ReproError::Unknown(n.clone(), known.clone()))
        })
        .collect()
}
