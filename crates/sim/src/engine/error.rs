//! What can stop a run.

use std::io;
use std::path::PathBuf;

/// An error that stops a simulation run. The engine itself cannot fail:
/// every error comes from writing what the run records.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// Writing an output of the run failed.
    #[error("{what}{}: {source}", at(.path))]
    Io {
        /// What was being written.
        what: &'static str,
        /// The file, when known.
        path: Option<PathBuf>,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
    /// The packet tap (the pcap writer) failed.
    #[error("packet capture{}: {source}", at(.path))]
    Tap {
        /// The capture file, when known.
        path: Option<PathBuf>,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
}

fn at(path: &Option<PathBuf>) -> String {
    path.as_ref().map(|p| format!(" {}", p.display())).unwrap_or_default()
}

impl SimError {
    /// The underlying I/O error.
    pub fn io_error(&self) -> &io::Error {
        match self {
            SimError::Io { source, .. } | SimError::Tap { source, .. } => source,
        }
    }
}

/// An observer's bare I/O error: an output of the run could not be written.
impl From<io::Error> for SimError {
    fn from(source: io::Error) -> Self {
        SimError::Io { what: "writing the run outputs", path: None, source }
    }
}

/// For callers that work in `io::Result`: the kind is kept, the message
/// says what failed.
impl From<SimError> for io::Error {
    fn from(e: SimError) -> Self {
        io::Error::new(e.io_error().kind(), e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_what_failed_and_where() {
        let e = SimError::Tap { path: Some("/tmp/x.pcap".into()), source: io::Error::other("disk full") };
        assert_eq!(e.to_string(), "packet capture /tmp/x.pcap: disk full");
        let e = SimError::from(io::Error::new(io::ErrorKind::PermissionDenied, "denied"));
        assert_eq!(e.to_string(), "writing the run outputs: denied");
        assert_eq!(io::Error::from(e).kind(), io::ErrorKind::PermissionDenied);
    }
}
