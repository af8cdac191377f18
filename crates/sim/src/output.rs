//! Writing a run's outputs. Everything goes to a temporary directory beside
//! the destination, which is renamed into place only when the run is
//! complete; a failed or interrupted run leaves nothing half-written.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use binc_proto::SimTime;

use binc_proto::ClusterRole;

use crate::clusters::ClusterEvent;
use crate::config::{Config, ConfigError};
use crate::engine::{FaultEvent, Observer, SimError, Snapshot};
use crate::metrics::Sample;
use crate::summary::Summary;

/// Names of the files of a run directory.
pub mod files {
    /// The resolved configuration.
    pub const CONFIG: &str = "config.toml";
    /// Headline figures.
    pub const SUMMARY: &str = "summary.json";
    /// One row per sample interval.
    pub const TIMESERIES: &str = "timeseries.csv";
    /// Positions, velocities and place in the hierarchy per snapshot.
    pub const TRAJECTORIES: &str = "trajectories.csv";
    /// The protocols' symmetric links per link snapshot (only with
    /// `output.links_interval_s`).
    pub const LINKS: &str = "links.csv";
    /// The playback of a run (`binc view`, `binc run --view`).
    pub const VIEW: &str = "view.html";
    /// Role and head changes (clustered protocols).
    pub const CLUSTER_EVENTS: &str = "cluster_events.csv";
    /// When each fault started and ended, and the nodes it took (only for
    /// runs with `[[faults]]`).
    pub const FAULTS: &str = "faults.csv";
    /// Marks a directory as a binc run's: only such a directory is ever
    /// replaced (with `--force`).
    pub const MARKER: &str = ".binc-run";
}

/// What is at an output destination that may be written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Destination {
    /// Nothing: it will be created (its parents are directories or absent).
    Absent,
    /// An empty directory.
    Empty,
    /// A directory holding the `marker` file: binc's own.
    Marked,
}

/// Checks an output directory before anything is written: it must end in a
/// directory name, and be absent (below directories), empty, or hold the
/// `marker` file. `flag` (such as `--out`) names it in errors. Nothing is
/// created or removed.
pub fn check_destination(dir: &Path, marker: &str, flag: &str) -> Result<Destination, ConfigError> {
    let fail = |at: &Path, message: String| ConfigError::File { file: format!("{flag} {}", at.display()), message };
    if dir.file_name().is_none() {
        return Err(fail(dir, "must end in a directory name, not `.`, `..` or `/`".into()));
    }
    match fs::metadata(dir) {
        Ok(m) if !m.is_dir() => return Err(fail(dir, "is a file, not a directory".into())),
        Ok(_) => {
            let mut entries = fs::read_dir(dir).map_err(|e| fail(dir, e.to_string()))?.peekable();
            if entries.peek().is_none() {
                return Ok(Destination::Empty);
            }
            if dir.join(marker).is_file() {
                return Ok(Destination::Marked);
            }
            return Err(fail(
                dir,
                format!(
                    "is a directory that binc did not write (it is not empty and has no {marker} file); binc never deletes such files: choose a new or empty directory"
                ),
            ));
        }
        Err(_) => {}
    }
    for a in dir.ancestors().skip(1).filter(|a| !a.as_os_str().is_empty()) {
        if let Ok(m) = fs::metadata(a) {
            if !m.is_dir() {
                return Err(fail(a, "is a file, not a directory".into()));
            }
            break;
        }
    }
    Ok(Destination::Absent)
}

/// Checks the destination of a run: an earlier run there (a directory with
/// [`files::MARKER`]) is replaced only if `replace`.
pub fn check_run_dir(dir: &Path, replace: bool, flag: &str) -> Result<Destination, ConfigError> {
    let d = check_destination(dir, files::MARKER, flag)?;
    if d == Destination::Marked && !replace {
        return Err(ConfigError::File {
            file: format!("{flag} {}", dir.display()),
            message: "holds an earlier binc run; pass --force to replace it, or choose another directory".into(),
        });
    }
    Ok(d)
}

/// An output directory being written.
pub struct RunOutput {
    final_dir: PathBuf,
    tmp_dir: PathBuf,
    timeseries: csv::Writer<BufWriter<File>>,
    trajectories: Option<BufWriter<File>>,
    links: Option<BufWriter<File>>,
    cluster_events: BufWriter<File>,
    faults: Option<BufWriter<File>>,
    replace: bool,
    done: bool,
}

/// Temporary files and directories being written, removed by
/// [`remove_temporaries`] when the process is interrupted.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn temporaries() -> MutexGuard<'static, Vec<PathBuf>> {
    TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner())
}

/// Records a temporary file or directory that is about to be written, so
/// that an interrupt removes it. Register before creating it.
pub fn register_temporary(p: &Path) {
    temporaries().push(p.to_path_buf());
}

/// Forgets a temporary that was renamed into place or removed.
pub fn unregister_temporary(p: &Path) {
    temporaries().retain(|t| t != p);
}

fn remove_path(p: &Path) {
    // Another thread may still be adding files to a directory: try again.
    for _ in 0..20 {
        let _ = if p.is_dir() { fs::remove_dir_all(p) } else { fs::remove_file(p) };
        if fs::symlink_metadata(p).is_err() {
            return;
        }
    }
}

/// Removes every registered temporary, for a signal handler about to end
/// the process: the registry stays locked afterwards, so that no run
/// starts a new temporary or renames one into place meanwhile.
pub fn remove_temporaries() {
    let guard = temporaries();
    for p in guard.iter() {
        remove_path(p);
    }
    std::mem::forget(guard);
}

/// This machine's name as temporaries carry it: the host name with every
/// character but ASCII letters and digits replaced by `_` (`local` where it
/// cannot be read).
pub fn host_tag() -> String {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        let name = fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .or_else(|| std::env::var("HOSTNAME").ok())
            .map(|h| h.trim().to_string())
            .filter(|h| !h.is_empty())
            .unwrap_or_else(|| "local".into());
        name.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect()
    })
    .clone()
}

/// The suffix of this process's temporaries: `<host>-<pid>`. A shared
/// filesystem may hold other machines' temporaries, whose processes this
/// one cannot see: only its own host's are ever judged stale.
pub fn temporary_suffix() -> String {
    format!("{}-{}", host_tag(), std::process::id())
}

/// Whether the process `pid` on `host` may still be running (true where
/// this cannot be told: another host, or no /proc; nothing of a live
/// process is removed).
fn may_be_alive(host: Option<&str>, pid: u32) -> bool {
    if host.is_some_and(|h| h != host_tag()) {
        return true;
    }
    if pid == std::process::id() || !Path::new("/proc/self").exists() {
        return true;
    }
    Path::new("/proc").join(pid.to_string()).exists()
}

/// The host and process id of a binc temporary named
/// `.<name>.<tag>-<host>-<pid>` (or `.<name>.<tag>-<pid>`, as binc named
/// them before it added the host: this host's).
fn temporary_owner(file_name: &str) -> Option<(Option<&str>, u32)> {
    let rest = file_name.strip_prefix('.')?;
    let (stem, pid) = rest.rsplit_once('-')?;
    let pid = pid.parse().ok()?;
    let tagged = |s: &str| s.ends_with(".tmp") || s.ends_with(".old");
    if tagged(stem) {
        return Some((None, pid));
    }
    let (stem, host) = stem.rsplit_once('-')?;
    (tagged(stem) && !host.is_empty() && host.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        .then_some((Some(host), pid))
}

/// Removes, in `parent`, the temporaries left by binc processes that are no
/// longer running (killed before they could clean up): run directories
/// (those holding [`files::MARKER`]) and, when `file` is given, the
/// temporary files of that name (such as a pcap file's).
pub fn remove_stale_temporaries(parent: &Path, file: Option<&str>) {
    let Ok(entries) = fs::read_dir(if parent.as_os_str().is_empty() { Path::new(".") } else { parent }) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some((host, pid)) = temporary_owner(&name) else { continue };
        if may_be_alive(host, pid) {
            continue;
        }
        let path = e.path();
        let ours = if path.is_dir() {
            path.join(files::MARKER).is_file()
        } else {
            file.is_some_and(|f| name.starts_with(&format!(".{f}.tmp-")))
        };
        if ours {
            remove_path(&path);
        }
    }
}

fn sibling(dir: &Path, tag: &str) -> PathBuf {
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "run".into());
    dir.with_file_name(format!(".{name}.{tag}-{}", temporary_suffix()))
}

impl RunOutput {
    /// Starts writing the outputs of a run that will end up in `dir`. An
    /// existing `dir` must be empty, or an earlier run's (and `replace` set);
    /// anything else is refused (see [`check_run_dir`]).
    pub fn create(dir: &Path, cfg: &Config, replace: bool) -> io::Result<RunOutput> {
        check_run_dir(dir, replace, "output directory")
            .map_err(|e| io::Error::new(io::ErrorKind::AlreadyExists, e.to_string()))?;
        if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
            fs::create_dir_all(parent)?;
        }
        let tmp_dir = sibling(dir, "tmp");
        remove_stale_temporaries(dir.parent().unwrap_or(Path::new("")), None);
        register_temporary(&tmp_dir);
        if tmp_dir.exists() {
            fs::remove_dir_all(&tmp_dir)?;
        }
        fs::create_dir(&tmp_dir)?;
        fs::write(
            tmp_dir.join(files::MARKER),
            "The outputs of one binc run; `binc run --force` may replace this directory.\n",
        )?;
        let mut out = RunOutput {
            final_dir: dir.to_path_buf(),
            timeseries: csv::Writer::from_writer(BufWriter::new(File::create(tmp_dir.join(files::TIMESERIES))?)),
            trajectories: None,
            links: None,
            cluster_events: BufWriter::new(File::create(tmp_dir.join(files::CLUSTER_EVENTS))?),
            faults: None,
            tmp_dir,
            replace,
            done: false,
        };
        fs::write(out.tmp_dir.join(files::CONFIG), cfg.to_toml())?;
        writeln!(out.cluster_events, "time_s,node,old_role,new_role,old_head,new_head")?;
        if !cfg.faults.is_empty() {
            let mut w = BufWriter::new(File::create(out.tmp_dir.join(files::FAULTS))?);
            writeln!(w, "time_s,fault,kind,phase,node")?;
            out.faults = Some(w);
        }
        if cfg.output.trajectory_interval_s > 0.0 {
            let mut w = BufWriter::new(File::create(out.tmp_dir.join(files::TRAJECTORIES))?);
            writeln!(w, "time_s,node,x_m,y_m,vx_mps,vy_mps,head,role,leader,level,neighbours")?;
            out.trajectories = Some(w);
            if cfg.output.links_interval_s > 0.0 {
                let mut w = BufWriter::new(File::create(out.tmp_dir.join(files::LINKS))?);
                writeln!(w, "time_s,channel,a,b")?;
                out.links = Some(w);
            }
        }
        Ok(out)
    }

    /// The temporary directory, for extra files of later protocols.
    pub fn dir(&self) -> &Path {
        &self.tmp_dir
    }

    /// Flushes the files written so far (so that they can be read back
    /// from [`RunOutput::dir`] before [`RunOutput::finish`]).
    pub fn flush(&mut self) -> io::Result<()> {
        self.timeseries.flush()?;
        for w in [self.trajectories.as_mut(), self.links.as_mut(), Some(&mut self.cluster_events), self.faults.as_mut()]
            .into_iter()
            .flatten()
        {
            w.flush()?;
        }
        Ok(())
    }

    /// Writes summary.json, flushes everything and moves the directory into
    /// place (replacing an older run there). Returns the final path.
    pub fn finish(mut self, summary: &Summary) -> io::Result<PathBuf> {
        self.flush()?;
        let json = serde_json::to_string_pretty(summary).map_err(io::Error::other)?;
        fs::write(self.tmp_dir.join(files::SUMMARY), json + "\n")?;
        // No interrupt removes the directory while it is renamed into place.
        let mut registry = temporaries();
        // Checked again: the destination may have changed during the run.
        let existing = check_run_dir(&self.final_dir, self.replace, "output directory")
            .map_err(|e| io::Error::new(io::ErrorKind::AlreadyExists, e.to_string()))?;
        if existing != Destination::Absent {
            let old = sibling(&self.final_dir, "old");
            fs::rename(&self.final_dir, &old)?;
            fs::rename(&self.tmp_dir, &self.final_dir)?;
            fs::remove_dir_all(&old)?;
        } else {
            fs::rename(&self.tmp_dir, &self.final_dir)?;
        }
        registry.retain(|t| t != &self.tmp_dir);
        self.done = true;
        Ok(self.final_dir.clone())
    }
}

impl Drop for RunOutput {
    fn drop(&mut self) {
        if !self.done {
            let _ = fs::remove_dir_all(&self.tmp_dir);
            unregister_temporary(&self.tmp_dir);
        }
    }
}

impl Observer for RunOutput {
    fn sample(&mut self, s: &Sample) -> Result<(), SimError> {
        Ok(self.timeseries.serialize(s).map_err(io::Error::other)?)
    }

    fn fault_events(&mut self, events: &[FaultEvent]) -> Result<(), SimError> {
        let Some(w) = self.faults.as_mut() else { return Ok(()) };
        for e in events {
            let node = e.node.map_or(String::new(), |n| n.to_string());
            writeln!(w, "{},{},{},{},{node}", e.time_s, e.fault, e.kind.name(), e.phase)?;
        }
        Ok(())
    }

    fn cluster_events(&mut self, t: SimTime, events: &[ClusterEvent]) -> Result<(), SimError> {
        let ts = t.as_secs_f64();
        let role = role_name;
        let head = |h: Option<u32>| h.map_or(String::new(), |h| h.to_string());
        for e in events {
            writeln!(
                self.cluster_events,
                "{ts},{},{},{},{},{}",
                e.node,
                role(e.old_role),
                role(e.new_role),
                head(e.old_head),
                head(e.new_head)
            )?;
        }
        Ok(())
    }

    fn snapshot(&mut self, s: &Snapshot<'_>) -> Result<(), SimError> {
        let Some(w) = self.trajectories.as_mut() else { return Ok(()) };
        let ts = s.time.as_secs_f64();
        let id = |h: Option<u32>| h.map_or(String::new(), |h| h.to_string());
        for (i, ((p, v), n)) in s.pos.iter().zip(s.vel).zip(s.nodes).enumerate() {
            let (h, l) = (id(n.head), id(n.leader));
            let role = n.role.map_or("", role_name);
            let level = n.level.map_or(String::new(), |l| l.to_string());
            let k = n.neighbours;
            writeln!(w, "{ts},{i},{:.3},{:.3},{:.4},{:.4},{h},{role},{l},{level},{k}", p.x, p.y, v.x, v.y)?;
        }
        if let (Some(w), Some(links)) = (self.links.as_mut(), s.links) {
            for (c, pairs) in ["short", "long"].into_iter().zip(links) {
                for (a, b) in pairs {
                    writeln!(w, "{ts},{c},{a},{b}")?;
                }
            }
        }
        Ok(())
    }
}

/// A role as cluster_events.csv and trajectories.csv name it.
pub fn role_name(r: ClusterRole) -> &'static str {
    match r {
        ClusterRole::Unclustered => "unclustered",
        ClusterRole::Member => "member",
        ClusterRole::Head => "head",
    }
}
