//! Writing a run's outputs. Everything goes to a temporary directory beside
//! the destination, which is renamed into place only when the run is
//! complete; a failed or interrupted run leaves nothing half-written.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use binc_proto::SimTime;
use glam::DVec2;

use binc_proto::ClusterRole;

use crate::clusters::ClusterEvent;
use crate::config::Config;
use crate::engine::{Observer, SimError};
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
    /// Positions and velocities per snapshot.
    pub const TRAJECTORIES: &str = "trajectories.csv";
    /// Role and head changes (clustered protocols).
    pub const CLUSTER_EVENTS: &str = "cluster_events.csv";
}

/// An output directory being written.
pub struct RunOutput {
    final_dir: PathBuf,
    tmp_dir: PathBuf,
    timeseries: csv::Writer<BufWriter<File>>,
    trajectories: Option<BufWriter<File>>,
    cluster_events: BufWriter<File>,
    done: bool,
}

fn sibling(dir: &Path, tag: &str) -> PathBuf {
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "run".into());
    dir.with_file_name(format!(".{name}.{tag}-{}", std::process::id()))
}

impl RunOutput {
    /// Starts writing the outputs of a run that will end up in `dir`.
    pub fn create(dir: &Path, cfg: &Config) -> io::Result<RunOutput> {
        if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
            fs::create_dir_all(parent)?;
        }
        let tmp_dir = sibling(dir, "tmp");
        if tmp_dir.exists() {
            fs::remove_dir_all(&tmp_dir)?;
        }
        fs::create_dir(&tmp_dir)?;
        let mut out = RunOutput {
            final_dir: dir.to_path_buf(),
            timeseries: csv::Writer::from_writer(BufWriter::new(File::create(tmp_dir.join(files::TIMESERIES))?)),
            trajectories: None,
            cluster_events: BufWriter::new(File::create(tmp_dir.join(files::CLUSTER_EVENTS))?),
            tmp_dir,
            done: false,
        };
        fs::write(out.tmp_dir.join(files::CONFIG), cfg.to_toml())?;
        writeln!(out.cluster_events, "time_s,node,old_role,new_role,old_head,new_head")?;
        if cfg.output.trajectory_interval_s > 0.0 {
            let mut w = BufWriter::new(File::create(out.tmp_dir.join(files::TRAJECTORIES))?);
            writeln!(w, "time_s,node,x_m,y_m,vx_mps,vy_mps,head")?;
            out.trajectories = Some(w);
        }
        Ok(out)
    }

    /// The temporary directory, for extra files of later protocols.
    pub fn dir(&self) -> &Path {
        &self.tmp_dir
    }

    /// Writes summary.json, flushes everything and moves the directory into
    /// place (replacing an older run there). Returns the final path.
    pub fn finish(mut self, summary: &Summary) -> io::Result<PathBuf> {
        self.timeseries.flush()?;
        if let Some(w) = self.trajectories.as_mut() {
            w.flush()?;
        }
        self.cluster_events.flush()?;
        let json = serde_json::to_string_pretty(summary).map_err(io::Error::other)?;
        fs::write(self.tmp_dir.join(files::SUMMARY), json + "\n")?;
        if self.final_dir.exists() {
            let old = sibling(&self.final_dir, "old");
            fs::rename(&self.final_dir, &old)?;
            fs::rename(&self.tmp_dir, &self.final_dir)?;
            fs::remove_dir_all(&old)?;
        } else {
            fs::rename(&self.tmp_dir, &self.final_dir)?;
        }
        self.done = true;
        Ok(self.final_dir.clone())
    }
}

impl Drop for RunOutput {
    fn drop(&mut self) {
        if !self.done {
            let _ = fs::remove_dir_all(&self.tmp_dir);
        }
    }
}

impl Observer for RunOutput {
    fn sample(&mut self, s: &Sample) -> Result<(), SimError> {
        Ok(self.timeseries.serialize(s).map_err(io::Error::other)?)
    }

    fn cluster_events(&mut self, t: SimTime, events: &[ClusterEvent]) -> Result<(), SimError> {
        let ts = t.as_secs_f64();
        let role = |r: ClusterRole| match r {
            ClusterRole::Unclustered => "unclustered",
            ClusterRole::Member => "member",
            ClusterRole::Head => "head",
        };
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

    fn snapshot(&mut self, t: SimTime, pos: &[DVec2], vel: &[DVec2], heads: &[Option<u32>]) -> Result<(), SimError> {
        let Some(w) = self.trajectories.as_mut() else { return Ok(()) };
        let ts = t.as_secs_f64();
        for (i, ((p, v), h)) in pos.iter().zip(vel).zip(heads).enumerate() {
            let h = h.map_or(String::new(), |h| h.to_string());
            writeln!(w, "{ts},{i},{:.3},{:.3},{:.4},{:.4},{h}", p.x, p.y, v.x, v.y)?;
        }
        Ok(())
    }
}
