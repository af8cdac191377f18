//! `binc view`: a run's playback as one self-contained HTML page.
//!
//! [`run::read`] loads what a run directory recorded (trajectories.csv with
//! each node's role, head, leader, level and neighbour count; links.csv when
//! `output.links_interval_s` was set; timeseries.csv; faults.csv), [`stream`]
//! packs it into a compact binary stream (quantised, delta-coded between
//! frames, gzip, base64), and [`page`] wraps it with the player (plain
//! JavaScript on a 2D canvas, written for this project; the browser's own
//! `DecompressionStream` inflates the data) into view.html.

pub mod page;
pub mod run;
pub mod stream;

use std::path::{Path, PathBuf};

/// Why a view could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    /// A file of the run directory is missing or malformed.
    #[error("{file}: {message}")]
    File {
        /// The file.
        file: String,
        /// What is wrong, and what is allowed.
        message: String,
    },
}

impl ViewError {
    pub(crate) fn file(path: &Path, message: impl Into<String>) -> ViewError {
        ViewError::File { file: path.display().to_string(), message: message.into() }
    }
}

/// Writes `run_dir/view.html` (through a temporary file renamed into
/// place) and returns its path.
pub fn write_view(run_dir: &Path) -> Result<PathBuf, ViewError> {
    let run = run::read(run_dir)?;
    let html = page::render(&run);
    let path = run_dir.join(binc_sim::output::files::VIEW);
    let tmp = run_dir.join(format!(".{}.tmp-{}", binc_sim::output::files::VIEW, binc_sim::output::temporary_suffix()));
    binc_sim::output::register_temporary(&tmp);
    let written = std::fs::write(&tmp, html).and_then(|_| std::fs::rename(&tmp, &path));
    binc_sim::output::unregister_temporary(&tmp);
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(ViewError::file(&path, e.to_string()));
    }
    Ok(path)
}
