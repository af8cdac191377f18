//! From finished runs to tables and figures: per experiment a tidy CSV of
//! every run's figures, and per plot an aggregate CSV (mean and spread over
//! seeds, `stats.rs`) with its SVG and PNG.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use binc_sim::Config;

use crate::domain::{domain, is_share, spread_note};
use crate::dotted::has_path;
pub use crate::dotted::lookup;
use crate::plot::{self, Line, Panel, Point, Reference};
use crate::runs::{RunRef, run_dir};
use crate::spec::{Experiment, Plot, PlotKind};
use crate::stats::{ROLLING_S, Spread, bare, estimate, rolling};
use crate::{ReproError, file_err, io_err};

/// Summary values every experiment's tidy CSV lists, beside those its
/// plots draw. Not the wall time: every aggregate file is byte-identical
/// for the same runs, made locally, in shards or on a cluster.
const STANDARD: [&str; 9] = [
    "overhead_kbps_per_node.total",
    "final_route_reachability",
    "data.delivery_ratio",
    "clustering.cluster_switches",
    "clustering.final_clusters",
    "min_obstacle_distance_m",
    "obstacle_intrusions",
    "collisions",
    "final_velocity_variance",
];

/// What a figure became.
#[derive(Debug, Clone)]
pub struct FigureResult {
    /// The plot.
    pub plot: Plot,
    /// The SVG and PNG written.
    pub files: [PathBuf; 2],
    /// The aggregate CSV written.
    pub csv: PathBuf,
    /// Its title as drawn.
    pub title: String,
    /// Lines drawn; for a `relative` plot, the differences in percent
    /// (without spread).
    pub lines: Vec<Line>,
    /// The footnote under it: what the spread is, over how many seeds.
    pub note: String,
    /// The paper's values drawn beside them.
    pub references: Vec<Reference>,
}

/// What an experiment became.
#[derive(Debug, Clone)]
pub struct ExperimentResult {
    /// The experiment.
    pub experiment: Experiment,
    /// Its tidy CSV.
    pub tidy: PathBuf,
    /// Its figures.
    pub figures: Vec<FigureResult>,
    /// Each distinct run's wall time, s, by run id (a run several
    /// experiments share appears in each).
    pub run_wall_s: BTreeMap<String, f64>,
    /// How many (series, N, seed) the experiment uses (its runs.csv rows).
    pub uses: usize,
    /// The playback of each of its runs that recorded trajectories:
    /// (series, N, seed, path of view.html relative to the output
    /// directory).
    pub views: Vec<(String, u32, u64, String)>,
}

fn summary(out: &Path, id: &str) -> Result<serde_json::Value, ReproError> {
    let p = run_dir(out, id).join("summary.json");
    let text = fs::read_to_string(&p).map_err(io_err(&p))?;
    serde_json::from_str(&text).map_err(|e| file_err(&p, e))
}

/// timeseries.csv as (header, rows); empty cells are NaN.
fn timeseries(out: &Path, id: &str) -> Result<(Vec<String>, Vec<Vec<f64>>), ReproError> {
    let p = run_dir(out, id).join("timeseries.csv");
    let mut r = csv::Reader::from_path(&p).map_err(|e| file_err(&p, e))?;
    let header: Vec<String> = r.headers().map_err(|e| file_err(&p, e))?.iter().map(String::from).collect();
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| file_err(&p, e))?;
        rows.push(rec.iter().map(|c| c.parse().unwrap_or(f64::NAN)).collect());
    }
    Ok((header, rows))
}

fn fmt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

fn write_csv(path: &Path, header: &[String], rows: &[Vec<String>]) -> Result<(), ReproError> {
    let mut w = csv::Writer::from_path(path).map_err(|e| file_err(path, e))?;
    let err = |e: csv::Error| file_err(path, e);
    w.write_record(header).map_err(err)?;
    for r in rows {
        w.write_record(r).map_err(err)?;
    }
    w.flush().map_err(io_err(path))
}

/// Tables and figures of one experiment, into `dir`.
pub fn analyse(
    e: &Experiment,
    refs: &[RunRef],
    configs: &BTreeMap<String, Config>,
    out: &Path,
    dir: &Path,
) -> Result<ExperimentResult, ReproError> {
    fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mut values: Vec<String> = STANDARD.iter().map(|s| s.to_string()).collect();
    for p in e.plot.iter().filter(|p| p.kind == PlotKind::Sweep) {
        for y in &p.y {
            if !values.contains(y) {
                values.push(y.clone());
            }
        }
    }
    let mut header: Vec<String> = ["series", "scenario", "n", "seed", "run"].map(String::from).to_vec();
    header.extend(values.iter().cloned());
    let mut rows = Vec::new();
    let mut summaries = BTreeMap::new();
    let mut run_wall_s = BTreeMap::new();
    for r in refs {
        let s = summary(out, &r.id)?;
        run_wall_s.insert(r.id.clone(), lookup(&s, "wall_time_s").unwrap_or(0.0));
        let mut row = vec![r.series.clone(), r.scenario.clone(), r.n.to_string(), r.seed.to_string(), r.id.clone()];
        row.extend(values.iter().map(|v| fmt(lookup(&s, v))));
        rows.push(row);
        summaries.insert(r.id.clone(), s);
    }
    let tidy = dir.join("runs.csv");
    write_csv(&tidy, &header, &rows)?;
    let file = &e.source;
    for p in e.plot.iter().filter(|p| p.kind == PlotKind::Sweep) {
        for y in &p.y {
            if !summaries.values().any(|s| has_path(s, y)) {
                let m = format!("plot `{}`: `{y}` is not a summary.json value (docs/outputs.md)", p.file);
                return Err(ReproError::spec(file, m));
            }
        }
    }
    let mut sizes: Vec<u32> = refs.iter().map(|r| r.n).collect();
    sizes.sort_unstable();
    sizes.dedup();
    let title = retitle(&e.title, &sizes);
    let mut figures = Vec::new();
    for (k, p) in e.plot.iter().enumerate() {
        let lines = match p.kind {
            PlotKind::Sweep => sweep_lines(e, p, refs, &summaries),
            PlotKind::Time => time_lines(e, p, refs, out)?,
            PlotKind::Trajectories => Vec::new(),
        };
        let lines = if p.relative { relative_lines(p, &lines) } else { lines };
        let references = references(p);
        let mut drawn_title = title.clone();
        let mut note = String::new();
        let files = [dir.join(format!("{}.svg", p.file)), dir.join(format!("{}.png", p.file))];
        let csv = dir.join(format!("{}.csv", p.file));
        match p.kind {
            PlotKind::Trajectories => {
                let panels = trajectory_panels(e, p, refs, configs, out)?;
                write_trajectory_csv(&csv, &panels)?;
                plot::trajectories(&files, &title, &panels)
                    .map_err(|source| ReproError::Plot { path: files[0].display().to_string(), source })?;
            }
            kind => {
                write_aggregate(&csv, kind, &lines)?;
                let x_label = match (&p.x_label, kind) {
                    (l, _) if !l.is_empty() => l.clone(),
                    (_, PlotKind::Sweep) => "Number of UAVs".into(),
                    _ => "Time (s)".into(),
                };
                drawn_title = panel_title(p, k, &title, &sizes);
                note = spread_note(p, &lines);
                let f = plot::Figure {
                    title: &drawn_title,
                    x_label: &x_label,
                    y_label: &p.y_label,
                    lines: &lines,
                    refs: &references,
                    error_bars: kind == PlotKind::Sweep,
                    domain: domain(p),
                    note: &note,
                };
                plot::lines(&files, &f)
                    .map_err(|source| ReproError::Plot { path: files[0].display().to_string(), source })?;
            }
        }
        figures.push(FigureResult { plot: p.clone(), files, csv, title: drawn_title, lines, note, references });
    }
    let mut experiment = e.clone();
    experiment.title = title;
    let views = views(refs, out)?;
    Ok(ExperimentResult { experiment, tidy, figures, run_wall_s, uses: refs.len(), views })
}

/// The paper's values of a plot, as drawn: lines first, then points.
pub fn references(p: &Plot) -> Vec<Reference> {
    let lines = p.paper_lines.iter().map(|l| Reference::Line { label: l.label.clone(), y: l.y, x: l.x });
    let points = p.paper_points.iter().map(|q| Reference::Point { label: q.label.clone(), x: q.x, y: q.y });
    lines.chain(points).collect()
}

/// For a `relative` plot: each line that is not a `relative_to` line,
/// against each `relative_to` line of the same value, scenario and N, as
/// `100 (mean / mean_ref - 1)` at every x both have (and the reference is
/// not 0). The ratio of means has no spread here, and its count is the
/// smaller of the two.
pub fn relative_lines(p: &Plot, lines: &[Line]) -> Vec<Line> {
    let mut out = Vec::new();
    for reference in &p.relative_to {
        for l in lines.iter().filter(|l| !p.relative_to.contains(&l.series)) {
            let Some(base) =
                lines.iter().find(|b| &b.series == reference && b.y == l.y && b.scenario == l.scenario && b.n == l.n)
            else {
                continue;
            };
            let points = l
                .points
                .iter()
                .filter_map(|q| {
                    let b = base.points.iter().find(|b| b.x == q.x && b.est.mean != 0.0)?;
                    let count = q.est.count.min(b.est.count);
                    Some(Point { x: q.x, est: bare(100.0 * (q.est.mean / b.est.mean - 1.0), count) })
                })
                .collect();
            let label = format!("{} vs {}", l.label, base.label);
            out.push(Line { label, points, ..l.clone() });
        }
    }
    out
}

/// A panel's title: its own `title`, else the experiment's for the first
/// panel and, for the others, their own metric (the y label without its
/// unit in parentheses).
fn panel_title(p: &Plot, k: usize, experiment: &str, sizes: &[u32]) -> String {
    if !p.title.is_empty() {
        return retitle(&p.title, sizes);
    }
    if k == 0 || p.y_label.is_empty() {
        return experiment.to_string();
    }
    let label = p.y_label.trim();
    match label.rfind(" (") {
        Some(i) if label.ends_with(')') => label[..i].to_string(),
        _ => label.to_string(),
    }
}

/// The title with its `N = <number>` set to the swarm size actually run
/// (the `--quick` sizes differ from the paper's).
fn retitle(title: &str, sizes: &[u32]) -> String {
    let (Some(i), [n]) = (title.find("N = "), sizes) else { return title.to_string() };
    let digits = title[i + 4..].bytes().take_while(u8::is_ascii_digit).count();
    if digits == 0 {
        return title.to_string();
    }
    format!("{}N = {n}{}", &title[..i], &title[i + 4 + digits..])
}

fn series_of<'a>(e: &'a Experiment, p: &Plot) -> Vec<&'a str> {
    e.series.iter().map(|s| s.label.as_str()).filter(|l| p.only.is_empty() || p.only.iter().any(|o| o == l)).collect()
}

fn scenario_of(e: &Experiment, series: &str) -> String {
    e.series.iter().find(|s| s.label == series).and_then(|s| s.scenario.clone()).unwrap_or_else(|| e.scenario.clone())
}

fn label(series: &str, many_series: bool, y_name: Option<&str>, n: Option<u32>) -> String {
    let mut parts = Vec::new();
    if many_series || y_name.is_none() {
        parts.push(series.to_string());
    }
    if let Some(y) = y_name {
        parts.push(y.to_string());
    }
    if let Some(n) = n {
        parts.push(format!("N={n}"));
    }
    parts.join(" ")
}

fn y_name(p: &Plot, k: usize) -> Option<&str> {
    (p.y.len() > 1).then(|| p.y_names.get(k).unwrap_or(&p.y[k]).as_str())
}

fn sweep_lines(
    e: &Experiment,
    p: &Plot,
    refs: &[RunRef],
    summaries: &BTreeMap<String, serde_json::Value>,
) -> Vec<Line> {
    let series = series_of(e, p);
    let mut lines = Vec::new();
    for s in &series {
        for (k, y) in p.y.iter().enumerate() {
            let mut by_n: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
            for r in refs.iter().filter(|r| r.series == *s) {
                by_n.entry(r.n).or_default().push(lookup(&summaries[&r.id], y).unwrap_or(f64::NAN));
            }
            let points =
                by_n.into_iter().filter_map(|(n, v)| estimate(&v).map(|est| Point { x: f64::from(n), est })).collect();
            let label = label(s, series.len() > 1, y_name(p, k), None);
            let (series, scenario) = (s.to_string(), scenario_of(e, s));
            lines.push(Line { label, series, scenario, y: k, n: None, points, raw: Vec::new() });
        }
    }
    lines
}

fn time_lines(e: &Experiment, p: &Plot, refs: &[RunRef], out: &Path) -> Result<Vec<Line>, ReproError> {
    let series = series_of(e, p);
    let sizes: Vec<u32> = {
        let mut v: Vec<u32> = refs.iter().map(|r| r.n).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let mut lines = Vec::new();
    for s in &series {
        for &n in &sizes {
            // Per value, each seed's (time in ms, value) samples: times in ms
            // so that seeds line up.
            let mut acc: Vec<Vec<Vec<(u64, f64)>>> = vec![Vec::new(); p.y.len()];
            for r in refs.iter().filter(|r| r.series == *s && r.n == n) {
                let (header, rows) = timeseries(out, &r.id)?;
                let col = |name: &str| header.iter().position(|h| h == name);
                let t = col("time_s").expect("timeseries.csv has time_s");
                for (k, y) in p.y.iter().enumerate() {
                    let Some(c) = col(y) else {
                        let m = format!("plot `{}`: `{y}` is not a timeseries.csv column (docs/outputs.md)", p.file);
                        return Err(ReproError::spec(&e.source, m));
                    };
                    acc[k].push(rows.iter().map(|row| ((row[t] * 1000.0).round() as u64, row[c])).collect());
                }
            }
            for (k, seeds) in acc.into_iter().enumerate() {
                let smooth = is_share(&p.y[k]);
                let by_t = |seeds: &[Vec<(u64, f64)>]| {
                    let mut m: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
                    for (t, v) in seeds.iter().flatten() {
                        m.entry(*t).or_default().push(*v);
                    }
                    m
                };
                let raw = if smooth {
                    let mean = |v: &[f64]| estimate(v).map(|e| e.mean);
                    by_t(&seeds).into_iter().filter_map(|(t, v)| mean(&v).map(|m| (t as f64 / 1000.0, m))).collect()
                } else {
                    Vec::new()
                };
                let seeds: Vec<Vec<(u64, f64)>> =
                    if smooth { seeds.iter().map(|v| rolling(v)).collect() } else { seeds };
                let points = by_t(&seeds)
                    .into_iter()
                    .filter_map(|(t, v)| estimate(&v).map(|est| Point { x: t as f64 / 1000.0, est }))
                    .collect();
                let n_tag = (sizes.len() > 1).then_some(n);
                let mut label = label(s, series.len() > 1, y_name(p, k), n_tag);
                if smooth {
                    label.push_str(&format!(" ({ROLLING_S:.0} s rolling mean)"));
                }
                let scenario = scenario_of(e, s);
                lines.push(Line { label, series: s.to_string(), scenario, y: k, n: Some(n), points, raw });
            }
        }
    }
    Ok(lines)
}

fn write_aggregate(path: &Path, kind: PlotKind, lines: &[Line]) -> Result<(), ReproError> {
    // A sweep's x is N; a time line has its N and the time.
    let sweep = kind == PlotKind::Sweep;
    let x: &[&str] = if sweep { &["n"] } else { &["n", "time_s"] };
    let header: Vec<String> = std::iter::once("line")
        .chain(x.iter().copied())
        .chain(["mean", "lo", "hi", "spread", "count"])
        .map(String::from)
        .collect();
    let mut rows = Vec::new();
    for l in lines {
        for q in &l.points {
            let mut row = vec![l.label.clone()];
            if !sweep {
                row.push(l.n.map_or(String::new(), |n| n.to_string()));
            }
            let e = &q.est;
            let bound = |v: f64| if e.spread == Spread::None { String::new() } else { format!("{v}") };
            row.extend([format!("{}", q.x), format!("{}", e.mean), bound(e.lo), bound(e.hi)]);
            row.extend([e.spread.name().to_string(), e.count.to_string()]);
            rows.push(row);
        }
    }
    write_csv(path, &header, &rows)
}

/// At most this many snapshots are drawn per panel.
const MAX_SNAPSHOTS: usize = 24;

fn trajectory_panels(
    e: &Experiment,
    p: &Plot,
    refs: &[RunRef],
    configs: &BTreeMap<String, Config>,
    out: &Path,
) -> Result<Vec<Panel>, ReproError> {
    let mut panels = Vec::new();
    for s in series_of(e, p) {
        let Some(r) = refs.iter().find(|r| r.series == s) else { continue };
        let path = run_dir(out, &r.id).join("trajectories.csv");
        let mut rd = csv::Reader::from_path(&path).map_err(|e| file_err(&path, e))?;
        let mut by_t: BTreeMap<u64, Vec<crate::plot::Dot>> = BTreeMap::new();
        for rec in rd.records() {
            let rec = rec.map_err(|e| file_err(&path, e))?;
            let f = |i: usize| rec.get(i).and_then(|c| c.parse::<f64>().ok()).unwrap_or(f64::NAN);
            let head = rec.get(6).and_then(|c| c.parse::<u32>().ok());
            by_t.entry((f(0) * 1000.0).round() as u64).or_default().push((f(2), f(3), head));
        }
        let step = by_t.len().div_ceil(MAX_SNAPSHOTS).max(1);
        let snapshots = by_t.into_iter().step_by(step).map(|(t, pts)| (t as f64 / 1000.0, pts)).collect();
        let cfg = &configs[&r.id];
        let obstacle = cfg.obstacle.enabled.then_some((cfg.obstacle.center_m, cfg.obstacle.radius_m));
        panels.push(Panel { label: format!("{s} (N={}, seed {})", r.n, r.seed), snapshots, obstacle });
    }
    Ok(panels)
}

/// Writes each run's view.html that is missing (runs with trajectories
/// only) and lists them.
fn views(refs: &[RunRef], out: &Path) -> Result<Vec<(String, u32, u64, String)>, ReproError> {
    let mut list = Vec::new();
    for r in refs {
        let dir = run_dir(out, &r.id);
        if !dir.join(binc_sim::output::files::TRAJECTORIES).is_file() {
            continue;
        }
        let view = dir.join(binc_sim::output::files::VIEW);
        if !view.is_file() {
            binc_view::write_view(&dir)?;
        }
        let rel = view.strip_prefix(out).unwrap_or(&view).to_string_lossy().into_owned();
        list.push((r.series.clone(), r.n, r.seed, rel));
    }
    Ok(list)
}

fn write_trajectory_csv(path: &Path, panels: &[Panel]) -> Result<(), ReproError> {
    let header: Vec<String> = ["panel", "time_s", "x_m", "y_m", "head"].map(String::from).to_vec();
    let mut rows = Vec::new();
    for p in panels {
        for (t, pts) in &p.snapshots {
            for (x, y, h) in pts {
                rows.push(vec![p.label.clone(), format!("{t}"), format!("{x}"), format!("{y}"), fmt(h.map(f64::from))]);
            }
        }
    }
    write_csv(path, &header, &rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_lines_are_percent_differences_to_each_reference() {
        let text = "name = \"x\"\ntitle = \"X\"\nn = [60]\nseeds = 1\n[[series]]\nlabel = \"A\"\n[[series]]\nlabel = \"B\"\n[[series]]\nlabel = \"C\"\n[[plot]]\nfile = \"a\"\nkind = \"sweep\"\ny = [\"collisions\"]\nrelative_to = [\"B\", \"C\"]\nrelative = true\n";
        let e = crate::spec::Experiment::parse("x.toml", text).unwrap();
        let line = |s: &str, pts: Vec<(f64, f64)>| Line {
            label: s.into(),
            series: s.into(),
            scenario: "straight".into(),
            y: 0,
            n: None,
            points: pts.into_iter().map(|(x, m)| Point { x, est: estimate(&[m - 0.1, m, m + 0.1]).unwrap() }).collect(),
            raw: Vec::new(),
        };
        let lines = [
            line("A", vec![(520.0, 1.0), (1000.0, 3.0)]),
            line("B", vec![(520.0, 4.0), (1000.0, 2.0)]),
            line("C", vec![(520.0, 0.0), (1000.0, 6.0)]),
        ];
        let r = relative_lines(&e.plot[0], &lines);
        let labels: Vec<&str> = r.iter().map(|l| l.label.as_str()).collect();
        assert_eq!(labels, ["A vs B", "A vs C"]);
        let means = |k: usize| r[k].points.iter().map(|p| (p.x, p.est.mean)).collect::<Vec<_>>();
        assert_eq!(means(0).len(), 2);
        for ((x, m), want) in means(0).into_iter().zip([(520.0, -75.0), (1000.0, 50.0)]) {
            assert!(x == want.0 && (m - want.1).abs() < 1e-9, "{x} {m}");
        }
        // No point where the reference is 0; no spread, the seeds counted.
        assert_eq!(r[1].points.len(), 1);
        let p = &r[1].points[0];
        assert!((p.est.mean + 50.0).abs() < 1e-9 && p.est.spread == Spread::None && p.est.count == 3);
    }

    #[test]
    fn each_panel_is_titled_by_its_own_metric() {
        let text = "name = \"x\"\nfigure = \"f\"\ntitle = \"Overhead (N = 520)\"\npaper = \"p\"\nscenario = \"straight\"\nn = [60]\nseeds = 1\n[[series]]\nlabel = \"A\"\n[[plot]]\nfile = \"a\"\nkind = \"sweep\"\ny = [\"collisions\"]\ny_label = \"Overhead per node (kbit/s)\"\n[[plot]]\nfile = \"b\"\nkind = \"sweep\"\ny = [\"collisions\"]\ny_label = \"Route reachability (fraction of sampled pairs)\"\n[[plot]]\nfile = \"c\"\nkind = \"time\"\ny = [\"clusters\"]\ny_label = \"Clusters\"\ntitle = \"Clusters when heads fail (N = 520)\"\n";
        let e = crate::spec::Experiment::parse("x.toml", text).unwrap();
        let t = |k: usize| panel_title(&e.plot[k], k, "Overhead (N = 60)", &[60]);
        assert_eq!(t(0), "Overhead (N = 60)");
        assert_eq!(t(1), "Route reachability");
        assert_eq!(t(2), "Clusters when heads fail (N = 60)");
    }
}
