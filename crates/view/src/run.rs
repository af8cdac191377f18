//! Reading what a run directory recorded for its playback.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

use binc_sim::Config;
use binc_sim::output::files;

use crate::ViewError;

/// No node (a head or leader that is not known).
pub const NONE: u32 = u32::MAX;
/// No social level.
pub const NO_LEVEL: u8 = u8::MAX;

/// A node's role in a frame, as [`Frames::role`] holds it.
pub mod role {
    /// A protocol without clusters (or a run recorded before roles were).
    pub const FLAT: u8 = 0;
    /// Clustered protocol, in no cluster.
    pub const UNCLUSTERED: u8 = 1;
    /// A cluster member.
    pub const MEMBER: u8 = 2;
    /// A cluster head.
    pub const HEAD: u8 = 3;
}

/// Every node at every trajectory snapshot, frame-major: entry `f * n + i`
/// is node `i` at `times[f]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frames {
    /// Nodes per frame.
    pub n: usize,
    /// Snapshot times, s.
    pub times: Vec<f64>,
    /// Positions, m.
    pub pos: Vec<[f64; 2]>,
    /// Velocities, m/s.
    pub vel: Vec<[f64; 2]>,
    /// Roles ([`role`]).
    pub role: Vec<u8>,
    /// Cluster heads ([`NONE`]: in no cluster).
    pub head: Vec<u32>,
    /// Formation leaders ([`NONE`]: none named).
    pub leader: Vec<u32>,
    /// Social levels ([`NO_LEVEL`]: unassigned).
    pub level: Vec<u8>,
    /// Symmetric short-radio neighbours.
    pub neighbours: Vec<u16>,
    /// Whether the file had the role columns (runs from before they were
    /// recorded have positions, velocities and heads only).
    pub has_roles: bool,
}

/// The links of one link snapshot.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinkFrame {
    /// When, s.
    pub time: f64,
    /// Short-radio links (a < b), sorted.
    pub short: Vec<(u32, u32)>,
    /// Long-radio links between heads (a < b), sorted.
    pub long: Vec<(u32, u32)>,
}

/// A node going down (`up` false) or coming back, from faults.csv.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeFault {
    /// When, s.
    pub time: f64,
    /// The node.
    pub node: u32,
    /// Back up (the fault ended) rather than down.
    pub up: bool,
}

/// Everything a view shows.
#[derive(Debug, Clone)]
pub struct Run {
    /// The run's resolved configuration (config.toml).
    pub config: Config,
    /// Trajectory snapshots.
    pub frames: Frames,
    /// Link snapshots (empty without `output.links_interval_s`).
    pub links: Vec<LinkFrame>,
    /// timeseries.csv, by column; `None` for an empty cell.
    pub timeseries: BTreeMap<String, Vec<Option<f64>>>,
    /// Nodes taken down and brought back by faults.
    pub node_faults: Vec<NodeFault>,
}

fn csv_err(path: &Path, e: csv::Error) -> ViewError {
    ViewError::file(path, e.to_string())
}

/// Reads the run in `dir`.
pub fn read(dir: &Path) -> Result<Run, ViewError> {
    if !dir.join(files::MARKER).is_file() {
        return Err(ViewError::file(
            dir,
            format!("is not a binc run directory (no {} file); give the output directory of `binc run`", files::MARKER),
        ));
    }
    let cfg_path = dir.join(files::CONFIG);
    let text = fs::read_to_string(&cfg_path).map_err(|e| ViewError::file(&cfg_path, e.to_string()))?;
    let config: Config = toml::from_str(&text).map_err(|e| ViewError::file(&cfg_path, e.message().to_string()))?;
    let traj = dir.join(files::TRAJECTORIES);
    if !traj.is_file() {
        return Err(ViewError::file(
            &traj,
            "is missing: the run recorded no trajectories (output.trajectory_interval_s = 0); run it again with a snapshot interval, e.g. --set output.trajectory_interval_s=1",
        ));
    }
    let frames = read_frames(&traj)?;
    let links_path = dir.join(files::LINKS);
    let links = if links_path.is_file() { read_links(&links_path, frames.n)? } else { Vec::new() };
    let ts_path = dir.join(files::TIMESERIES);
    let timeseries = if ts_path.is_file() { read_columns(&ts_path)? } else { BTreeMap::new() };
    let faults_path = dir.join(files::FAULTS);
    let node_faults = if faults_path.is_file() { read_faults(&faults_path)? } else { Vec::new() };
    Ok(Run { config, frames, links, timeseries, node_faults })
}

/// The columns trajectories.csv has, in order (the first seven in every
/// run; the rest since roles are recorded).
const TRAJECTORY_COLUMNS: [&str; 11] =
    ["time_s", "node", "x_m", "y_m", "vx_mps", "vy_mps", "head", "role", "leader", "level", "neighbours"];

fn read_frames(path: &Path) -> Result<Frames, ViewError> {
    let mut rd = csv::Reader::from_path(path).map_err(|e| csv_err(path, e))?;
    let header = rd.headers().map_err(|e| csv_err(path, e))?.clone();
    let has_roles = header.len() == TRAJECTORY_COLUMNS.len();
    let expected = if has_roles { &TRAJECTORY_COLUMNS[..] } else { &TRAJECTORY_COLUMNS[..7] };
    if header.iter().ne(expected.iter().copied()) {
        return Err(ViewError::file(path, format!("header must be {}", expected.join(","))));
    }
    let mut f = Frames { has_roles, ..Frames::default() };
    let mut node_in_frame = 0usize;
    for (line, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| csv_err(path, e))?;
        let at = |msg: String| ViewError::file(path, format!("line {}: {msg}", line + 2));
        let num = |i: usize| -> Result<f64, ViewError> {
            let c = rec.get(i).unwrap_or("");
            c.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| at(format!("`{}` must be a finite number, not `{c}`", TRAJECTORY_COLUMNS[i])))
        };
        let id =
            |i: usize| -> Result<u32, ViewError> {
                match rec.get(i).unwrap_or("") {
                    "" => Ok(NONE),
                    c => c.parse::<u32>().ok().filter(|v| *v != NONE).ok_or_else(|| {
                        at(format!("`{}` must be a node id or empty, not `{c}`", TRAJECTORY_COLUMNS[i]))
                    }),
                }
            };
        let t = num(0)?;
        let node = num(1)? as usize;
        if f.times.last() != Some(&t) {
            if let Some(&last) = f.times.last() {
                if t < last {
                    return Err(at(format!("time {t} s comes after {last} s: rows must be in time order")));
                }
                if f.times.len() == 1 {
                    f.n = node_in_frame;
                }
                if node_in_frame != f.n {
                    return Err(at(format!(
                        "the snapshot at {last} s has {node_in_frame} nodes, the first has {}",
                        f.n
                    )));
                }
            }
            f.times.push(t);
            node_in_frame = 0;
        }
        if node != node_in_frame {
            return Err(at(format!(
                "node {node} where node {node_in_frame} was expected: each snapshot lists nodes 0.. in order"
            )));
        }
        node_in_frame += 1;
        f.pos.push([num(2)?, num(3)?]);
        f.vel.push([num(4)?, num(5)?]);
        let head = id(6)?;
        f.head.push(head);
        if has_roles {
            let r = match rec.get(7).unwrap_or("") {
                "" => role::FLAT,
                "unclustered" => role::UNCLUSTERED,
                "member" => role::MEMBER,
                "head" => role::HEAD,
                c => return Err(at(format!("`role` must be head, member, unclustered or empty, not `{c}`"))),
            };
            f.role.push(r);
            f.leader.push(id(8)?);
            f.level.push(match rec.get(9).unwrap_or("") {
                "" => NO_LEVEL,
                c => c
                    .parse::<u8>()
                    .ok()
                    .filter(|l| *l != NO_LEVEL)
                    .ok_or_else(|| at(format!("`level` must be 0..254 or empty, not `{c}`")))?,
            });
            let k = num(10)?;
            f.neighbours.push(k.clamp(0.0, f64::from(u16::MAX)) as u16);
        } else {
            f.role.push(match head {
                NONE => role::FLAT,
                h if h as usize == node => role::HEAD,
                _ => role::MEMBER,
            });
            f.leader.push(NONE);
            f.level.push(NO_LEVEL);
            f.neighbours.push(0);
        }
    }
    if f.times.len() == 1 {
        f.n = node_in_frame;
    }
    if f.times.is_empty() || f.n == 0 {
        return Err(ViewError::file(path, "has no snapshot: nothing to play"));
    }
    if node_in_frame != f.n {
        let last = f.times.last().copied().unwrap_or_default();
        return Err(ViewError::file(
            path,
            format!("the snapshot at {last} s has {node_in_frame} nodes, the first has {} (a truncated file?)", f.n),
        ));
    }
    Ok(f)
}

fn read_links(path: &Path, n: usize) -> Result<Vec<LinkFrame>, ViewError> {
    let mut rd = csv::Reader::from_path(path).map_err(|e| csv_err(path, e))?;
    let header = rd.headers().map_err(|e| csv_err(path, e))?.clone();
    if header.iter().ne(["time_s", "channel", "a", "b"]) {
        return Err(ViewError::file(path, "header must be time_s,channel,a,b"));
    }
    let mut out: Vec<LinkFrame> = Vec::new();
    for (line, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| csv_err(path, e))?;
        let at = |msg: String| ViewError::file(path, format!("line {}: {msg}", line + 2));
        let t = rec.get(0).and_then(|c| c.parse::<f64>().ok()).filter(|t| t.is_finite());
        let t = t.ok_or_else(|| at("`time_s` must be a finite number".into()))?;
        let node = |i: usize| {
            rec.get(i)
                .and_then(|c| c.parse::<u32>().ok())
                .filter(|v| (*v as usize) < n)
                .ok_or_else(|| at(format!("`{}` must be a node id below {n}", ["", "", "a", "b"][i])))
        };
        let (a, b) = (node(2)?, node(3)?);
        if a >= b {
            return Err(at(format!("a link is listed once, with a < b (here {a}, {b})")));
        }
        if out.last().is_none_or(|l| l.time != t) {
            if out.last().is_some_and(|l| l.time > t) {
                return Err(at(format!("time {t} s is out of order")));
            }
            out.push(LinkFrame { time: t, ..LinkFrame::default() });
        }
        let frame = out.last_mut().expect("pushed");
        match rec.get(1).unwrap_or("") {
            "short" => frame.short.push((a, b)),
            "long" => frame.long.push((a, b)),
            c => return Err(at(format!("`channel` must be short or long, not `{c}`"))),
        }
    }
    for f in &mut out {
        f.short.sort_unstable();
        f.long.sort_unstable();
    }
    Ok(out)
}

fn read_columns(path: &Path) -> Result<BTreeMap<String, Vec<Option<f64>>>, ViewError> {
    let mut rd = csv::Reader::from_path(path).map_err(|e| csv_err(path, e))?;
    let header = rd.headers().map_err(|e| csv_err(path, e))?.clone();
    let mut cols: Vec<Vec<Option<f64>>> = vec![Vec::new(); header.len()];
    for rec in rd.records() {
        let rec = rec.map_err(|e| csv_err(path, e))?;
        for (c, col) in cols.iter_mut().enumerate() {
            col.push(rec.get(c).and_then(|v| v.parse::<f64>().ok()).filter(|v| v.is_finite()));
        }
    }
    Ok(header.iter().map(String::from).zip(cols).collect())
}

fn read_faults(path: &Path) -> Result<Vec<NodeFault>, ViewError> {
    let mut rd = csv::Reader::from_path(path).map_err(|e| csv_err(path, e))?;
    let mut out = Vec::new();
    for (line, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| csv_err(path, e))?;
        let (Some(t), Some(phase), Some(node)) = (rec.get(0), rec.get(3), rec.get(4)) else {
            return Err(ViewError::file(path, format!("line {}: needs time_s,fault,kind,phase,node", line + 2)));
        };
        if node.is_empty() {
            continue;
        }
        match (t.parse::<f64>(), node.parse::<u32>()) {
            (Ok(time), Ok(node)) => out.push(NodeFault { time, node, up: phase == "end" }),
            _ => return Err(ViewError::file(path, format!("line {}: time_s and node must be numbers", line + 2))),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) {
        fs::write(dir.join(name), text).unwrap();
    }

    fn scratch(tag: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("binc-view-run-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn frames_are_read_in_order_with_roles() {
        let d = scratch("frames");
        let p = d.join("t.csv");
        write(
            &d,
            "t.csv",
            "time_s,node,x_m,y_m,vx_mps,vy_mps,head,role,leader,level,neighbours\n\
             0,0,1.5,2,0,0,,unclustered,,,0\n0,1,3,4,1,0,,unclustered,,,0\n\
             5,0,1.5,2,0,0,0,head,1,1,1\n5,1,8,4,1,0,0,member,1,0,1\n",
        );
        let f = read_frames(&p).unwrap();
        assert_eq!((f.n, f.times.clone()), (2, vec![0.0, 5.0]));
        assert_eq!(f.pos[3], [8.0, 4.0]);
        assert_eq!(f.role, vec![role::UNCLUSTERED, role::UNCLUSTERED, role::HEAD, role::MEMBER]);
        assert_eq!(f.head, vec![NONE, NONE, 0, 0]);
        assert_eq!(f.leader[2..], [1, 1]);
        assert_eq!(f.level, vec![NO_LEVEL, NO_LEVEL, 1, 0]);
        assert_eq!(f.neighbours[2..], [1, 1]);
    }

    #[test]
    fn old_trajectories_without_roles_take_them_from_the_head() {
        let d = scratch("old");
        write(&d, "t.csv", "time_s,node,x_m,y_m,vx_mps,vy_mps,head\n0,0,0,0,0,0,0\n0,1,1,1,0,0,0\n0,2,2,2,0,0,\n");
        let f = read_frames(&d.join("t.csv")).unwrap();
        assert!(!f.has_roles);
        assert_eq!(f.role, vec![role::HEAD, role::MEMBER, role::FLAT]);
    }

    #[test]
    fn a_truncated_or_shuffled_file_is_refused_with_its_line() {
        let d = scratch("bad");
        let h = "time_s,node,x_m,y_m,vx_mps,vy_mps,head\n";
        write(&d, "a.csv", &format!("{h}0,0,0,0,0,0,\n0,1,0,0,0,0,\n5,0,0,0,0,0,\n"));
        let e = read_frames(&d.join("a.csv")).unwrap_err().to_string();
        assert!(e.contains("has 1 nodes, the first has 2"), "{e}");
        write(&d, "b.csv", &format!("{h}0,1,0,0,0,0,\n"));
        let e = read_frames(&d.join("b.csv")).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("node 1 where node 0"), "{e}");
        write(&d, "c.csv", &format!("{h}0,0,nan,0,0,0,\n"));
        let e = read_frames(&d.join("c.csv")).unwrap_err().to_string();
        assert!(e.contains("`x_m` must be a finite number"), "{e}");
        write(&d, "d.csv", "time,node\n");
        assert!(read_frames(&d.join("d.csv")).unwrap_err().to_string().contains("header must be"));
    }

    #[test]
    fn links_are_grouped_by_snapshot_and_checked() {
        let d = scratch("links");
        write(&d, "l.csv", "time_s,channel,a,b\n10,short,0,2\n10,long,1,2\n20,short,0,1\n");
        let l = read_links(&d.join("l.csv"), 3).unwrap();
        assert_eq!(l.len(), 2);
        assert_eq!((l[0].short.clone(), l[0].long.clone()), (vec![(0, 2)], vec![(1, 2)]));
        write(&d, "m.csv", "time_s,channel,a,b\n10,short,2,1\n");
        assert!(read_links(&d.join("m.csv"), 3).unwrap_err().to_string().contains("a < b"));
        write(&d, "n.csv", "time_s,channel,a,b\n10,short,0,7\n");
        assert!(read_links(&d.join("n.csv"), 3).unwrap_err().to_string().contains("below 3"));
    }
}
