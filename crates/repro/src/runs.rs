//! From experiments to runs: every (series, N, seed) becomes a resolved
//! configuration, named by a hash of its TOML, so that runs shared by
//! experiments are made once and finished runs are never made again.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use binc_sim::config::Overrides;
use binc_sim::output::RunOutput;
use binc_sim::{Config, InitialState, Simulation};

use crate::ReproError;
use crate::dotted::has_path;
use crate::spec::Experiment;

/// One run of one experiment.
#[derive(Debug, Clone)]
pub struct RunRef {
    /// Series label.
    pub series: String,
    /// Scenario name.
    pub scenario: String,
    /// Swarm size.
    pub n: u32,
    /// Seed.
    pub seed: u64,
    /// The run's id: the hash of its resolved configuration.
    pub id: String,
}

/// What to run.
#[derive(Debug, Clone, Default)]
pub struct Plan {
    /// Distinct runs by id.
    pub runs: BTreeMap<String, Config>,
    /// Each experiment's runs, in declaration order.
    pub experiments: Vec<(Experiment, Vec<RunRef>)>,
}

/// FNV-1a, 64 bits, of the binc version and the resolved configuration:
/// a stable name for a run.
pub fn config_id(cfg: &Config) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let text = format!("binc {}\n{}", env!("CARGO_PKG_VERSION"), cfg.to_toml());
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

impl Plan {
    /// Expands the experiments (with `--quick` reductions) into runs.
    pub fn new(experiments: Vec<Experiment>, quick: bool) -> Result<Plan, ReproError> {
        let mut plan = Plan::default();
        for e in experiments {
            let (sizes, seeds) = e.sizes(quick);
            let mut refs = Vec::new();
            for s in &e.series {
                let scenario = s.scenario.clone().unwrap_or_else(|| e.scenario.clone());
                let seeds = s.seeds.map_or(seeds, |k| k.min(seeds));
                for &n in &sizes {
                    for seed in 1..=seeds {
                        let mut set = vec![format!("swarm.n={n}"), format!("seed={seed}")];
                        set.extend(e.set.iter().cloned());
                        set.extend(s.set.iter().cloned());
                        if quick {
                            set.extend(e.quick.iter().flat_map(|q| q.set.iter().cloned()));
                        }
                        let o = Overrides { scenario: Some(scenario.clone()), set, ..Overrides::default() };
                        let err = |err| ReproError::Config {
                            experiment: e.name.clone(),
                            series: s.label.clone(),
                            source: err,
                        };
                        let mut cfg = Config::resolve(&o).map_err(err)?;
                        if let Some(base) = e.density_of {
                            cfg.swarm.area_side_m *= (f64::from(n) / f64::from(base)).sqrt();
                            cfg.validate().map_err(err)?;
                        }
                        if !s.faults.is_empty() {
                            cfg.faults.extend(s.faults.iter().cloned());
                            cfg.validate().map_err(err)?;
                        }
                        let id = config_id(&cfg);
                        plan.runs.entry(id.clone()).or_insert(cfg);
                        refs.push(RunRef { series: s.label.clone(), scenario: scenario.clone(), n, seed, id });
                    }
                }
            }
            plan.experiments.push((e, refs));
        }
        Ok(plan)
    }
}

/// Shard `index` of `count` (`--shard I/K`, I from 0): a contiguous part
/// of the plan's distinct runs in id order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which part, from 0.
    pub index: usize,
    /// How many parts.
    pub count: usize,
}

impl Shard {
    /// Parses `I/K` with `0 <= I < K`; the error names `--shard` and what is
    /// allowed.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {text}: must be I/K with whole numbers 0 <= I < K (such as 0/4 .. 3/4)");
        let (i, k) = text.split_once('/').ok_or_else(bad)?;
        let (index, count) =
            (i.trim().parse::<usize>().map_err(|_| bad())?, k.trim().parse::<usize>().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The range of positions, among `total` runs in id order, this shard
    /// holds: `[index * total / count, (index + 1) * total / count)`.
    pub fn range(self, total: usize) -> std::ops::Range<usize> {
        self.index * total / self.count..(self.index + 1) * total / self.count
    }
}

impl Plan {
    /// The part of the plan that `shard` runs: its runs, and each
    /// experiment's references to them.
    pub fn shard(&self, shard: Shard) -> Plan {
        let range = shard.range(self.runs.len());
        let runs: BTreeMap<String, Config> =
            self.runs.iter().skip(range.start).take(range.len()).map(|(id, c)| (id.clone(), c.clone())).collect();
        let experiments = self
            .experiments
            .iter()
            .map(|(e, refs)| (e.clone(), refs.iter().filter(|r| runs.contains_key(&r.id)).cloned().collect()))
            .collect();
        Plan { runs, experiments }
    }

    /// The shards of `count` that hold a run not finished in `out`.
    pub fn unfinished_shards(&self, out: &Path, count: usize) -> Vec<usize> {
        let ids: Vec<&String> = self.runs.keys().collect();
        (0..count)
            .filter(|&index| ids[Shard { index, count }.range(ids.len())].iter().any(|id| !finished(out, id)))
            .collect()
    }
}

/// Where run `id` lives under `out`.
pub fn run_dir(out: &Path, id: &str) -> PathBuf {
    out.join("runs").join(id)
}

/// Whether run `id` has finished (its directory is renamed into place
/// only when complete).
pub fn finished(out: &Path, id: &str) -> bool {
    run_dir(out, id).join("summary.json").is_file()
}

/// A rough cost of a run, to start the longest first.
fn cost(cfg: &Config) -> f64 {
    let n = f64::from(cfg.swarm.n);
    n * n * cfg.sim.duration_s
}

/// Refuses `plan` up front if its unfinished runs would not fit in memory:
/// one alone above `limit_mb` (the memory available now when `None`), or
/// the `jobs` largest together, which may run at once (then the error
/// gives the `--jobs` that fits).
pub fn check_memory(plan: &Plan, out: &Path, jobs: usize, limit_mb: Option<f64>) -> Result<(), ReproError> {
    let Some(limit) = limit_mb.or_else(binc_sim::memory::available_mb) else { return Ok(()) };
    // Each unfinished run once, however many experiments share it.
    let mut by_run: BTreeMap<&str, f64> = BTreeMap::new();
    for (e, refs) in &plan.experiments {
        for r in refs {
            if by_run.contains_key(r.id.as_str()) || finished(out, &r.id) {
                continue;
            }
            let cfg = &plan.runs[&r.id];
            let refused = |source| ReproError::Config { experiment: e.name.clone(), series: r.series.clone(), source };
            let init = InitialState::from_config(cfg).map_err(refused)?;
            let mb = binc_sim::memory::check(cfg, &init, Some(limit)).map_err(refused)?;
            by_run.insert(&r.id, mb);
        }
    }
    let mut need: Vec<f64> = by_run.into_values().collect();
    need.sort_by(|a, b| b.total_cmp(a));
    let at_once: f64 = need.iter().take(jobs).sum();
    if at_once > limit {
        let fits = (1..jobs).rev().find(|&j| need.iter().take(j).sum::<f64>() <= limit).unwrap_or(1);
        return Err(ReproError::Memory(format!(
            "--jobs {jobs}: the {jobs} largest runs at once would need about {at_once:.0} MB, more than {limit:.0} MB of memory; use --jobs {fits} (or raise --max-memory-mb)"
        )));
    }
    Ok(())
}

/// Runs every unfinished run of `plan` on `jobs` worker threads, longest
/// first, each run alone on its thread. `progress(done, total)` is called
/// after each run. Returns (runs made, runs found finished).
pub fn execute(
    plan: &Plan,
    out: &Path,
    jobs: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(usize, usize), ReproError> {
    let mut todo: Vec<(&String, &Config)> = plan.runs.iter().filter(|(id, _)| !finished(out, id)).collect();
    let skipped = plan.runs.len() - todo.len();
    todo.sort_by(|a, b| cost(b.1).total_cmp(&cost(a.1)).then(a.0.cmp(b.0)));
    let total = todo.len();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let error: Mutex<Option<ReproError>> = Mutex::new(None);
    // Plain threads, not a rayon pool: a rayon worker that waits for a
    // run's `install` steals work from its own pool meanwhile, so one
    // worker could take a second job loop and run it nested inside the
    // first run's wait. The other worker then idles, and the first run's
    // outputs wait for the whole nested loop.
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    if k >= total || error.lock().unwrap().is_some() {
                        break;
                    }
                    let (id, cfg) = todo[k];
                    if let Err(e) = run_one(out, id, cfg) {
                        *error.lock().unwrap() = Some(e);
                        break;
                    }
                    progress(done.fetch_add(1, Ordering::SeqCst) + 1, total);
                }
            });
        }
    });
    match error.into_inner().unwrap() {
        Some(e) => Err(e),
        None => Ok((total, skipped)),
    }
}

fn run_one(out: &Path, id: &str, cfg: &Config) -> Result<(), ReproError> {
    // `install` from a rayon worker would steal other jobs while it waits
    // (see `execute`).
    assert!(rayon::current_thread_index().is_none(), "a run starts from a plain thread");
    let dir = run_dir(out, id);
    let io = |source| ReproError::Io { path: dir.display().to_string(), source };
    let init = InitialState::from_config(cfg).map_err(|e| ReproError::Io {
        path: dir.display().to_string(),
        source: std::io::Error::other(e.to_string()),
    })?;
    let mut output = RunOutput::create(&dir, cfg, true).map_err(io)?;
    // Each run steps on the worker thread alone: the control phase's
    // parallel loop would otherwise compete with the other runs.
    let single = rayon::ThreadPoolBuilder::new().num_threads(1).build().map_err(|e| io(std::io::Error::other(e)))?;
    let start = std::time::Instant::now();
    let summary = single.install(|| -> std::io::Result<_> {
        let mut sim = Simulation::new(cfg.clone(), init);
        sim.run(&mut output, |_| {})?;
        Ok(sim.summary(start.elapsed().as_secs_f64()))
    });
    output.finish(&summary.map_err(io)?).map_err(io)?;
    Ok(())
}

/// Checks, before any run, that every plot's `y` names a summary.json value
/// (sweeps) or a timeseries.csv column (time lines) of its runs: one
/// control step of each series' first run is simulated, in a temporary
/// directory, to learn what its outputs hold.
pub fn check_plots(plan: &Plan) -> Result<(), ReproError> {
    use crate::spec::PlotKind;
    for (e, refs) in &plan.experiments {
        let mut columns: Vec<String> = Vec::new();
        let mut summaries = Vec::new();
        let mut probed: Vec<&str> = Vec::new();
        for r in refs {
            if probed.contains(&r.series.as_str()) {
                continue;
            }
            probed.push(&r.series);
            let (header, summary) = probe(&plan.runs[&r.id])?;
            columns.extend(header);
            summaries.push(summary);
        }
        for p in &e.plot {
            for y in &p.y {
                let known = match p.kind {
                    PlotKind::Sweep => summaries.iter().any(|s| has_path(s, y)),
                    PlotKind::Time => columns.iter().any(|c| c == y),
                    PlotKind::Trajectories => true,
                };
                if !known {
                    let what =
                        if p.kind == PlotKind::Sweep { "a summary.json value" } else { "a timeseries.csv column" };
                    let m = format!("plot `{}`: `{y}` is not {what} (docs/outputs.md)", p.file);
                    return Err(ReproError::spec(&e.source, m));
                }
            }
        }
    }
    Ok(())
}

/// One control step of `cfg`: its timeseries.csv header and summary.json.
fn probe(cfg: &Config) -> Result<(Vec<String>, serde_json::Value), ReproError> {
    let mut cfg = cfg.clone();
    cfg.sim.duration_s = cfg.sim.dt_s;
    cfg.output.trajectory_interval_s = 0.0;
    let dir = std::env::temp_dir().join(format!("binc-probe-{}", std::process::id()));
    let io = |source| ReproError::Io { path: dir.display().to_string(), source };
    let init = InitialState::from_config(&cfg).map_err(|e| io(std::io::Error::other(e.to_string())))?;
    let mut output = RunOutput::create(&dir, &cfg, true).map_err(io)?;
    let mut sim = Simulation::new(cfg, init);
    sim.run(&mut output, |_| {}).map_err(|e| io(std::io::Error::other(e.to_string())))?;
    let summary = sim.summary(0.0);
    output.finish(&summary).map_err(io)?;
    let header = std::fs::read_to_string(dir.join("timeseries.csv")).map_err(io);
    let _ = std::fs::remove_dir_all(&dir);
    let header = header?.lines().next().unwrap_or_default().split(',').map(String::from).collect();
    let summary = serde_json::to_value(&summary).map_err(|e| io(std::io::Error::other(e)))?;
    Ok((header, summary))
}

#[cfg(test)]
mod tests {
    #[test]
    fn shards_split_the_runs_into_contiguous_disjoint_parts_covering_them_all() {
        for total in [0usize, 1, 5, 7, 228] {
            for count in [1usize, 2, 4, 9] {
                let mut next = 0;
                for index in 0..count {
                    let r = Shard { index, count }.range(total);
                    assert_eq!(r.start, next, "{index}/{count} of {total}");
                    assert!(r.len() <= total.div_ceil(count));
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
        assert_eq!(Shard::parse("3/4"), Ok(Shard { index: 3, count: 4 }));
        for bad in ["4/4", "1", "a/4", "1/0", "-1/4", "1/4/5"] {
            let e = Shard::parse(bad).unwrap_err();
            assert!(e.starts_with(&format!("--shard {bad}: must be I/K")), "{e}");
        }
    }

    use super::*;

    #[test]
    fn runs_that_do_not_fit_at_once_are_refused_with_the_jobs_that_fit() {
        let e = crate::load_experiments(None).unwrap().into_iter().find(|e| e.name == "overhead").unwrap();
        let plan = Plan::new(vec![e], true).unwrap();
        let out = std::env::temp_dir().join(format!("binc-memory-plan-{}", std::process::id()));
        let mut need: Vec<f64> = plan
            .runs
            .values()
            .map(|c| {
                binc_sim::memory::predicted_mb(
                    c,
                    &binc_sim::memory::Features::measure(c, &InitialState::from_config(c).unwrap()),
                )
            })
            .collect();
        need.sort_by(|a, b| b.total_cmp(a));
        // Room for the largest run and a bit, not for the two largest.
        let limit = need[0] + need[1] * 0.5;
        assert!(check_memory(&plan, &out, 1, Some(limit)).is_ok());
        let e = check_memory(&plan, &out, 2, Some(limit)).unwrap_err();
        assert!(e.is_bad_input());
        assert!(
            e.to_string().starts_with("--jobs 2: the 2 largest runs at once")
                && e.to_string().ends_with("use --jobs 1 (or raise --max-memory-mb)"),
            "{e}"
        );
        // A run too large alone is named with its experiment and series.
        let e = check_memory(&plan, &out, 1, Some(need[0] * 0.9)).unwrap_err();
        assert!(e.is_bad_input());
        let text = format!("{e}: {}", std::error::Error::source(&e).unwrap());
        assert!(text.starts_with("experiment `overhead`, series `") && text.contains("config key `swarm.n`"), "{text}");
    }

    #[test]
    fn density_of_grows_the_square_with_the_root_of_n() {
        let text = r#"
name = "dense"
title = "t"
n = [250, 1000, 4000]
density_of = 1000
seeds = 1
set = ["sim.duration_s=1"]
[[series]]
label = "a"
set = []
[[plot]]
file = "o"
kind = "sweep"
y = ["overhead_kbps_per_node.total"]
"#;
        let e = Experiment::parse("dense.toml", text).unwrap();
        let plan = Plan::new(vec![e], false).unwrap();
        let mut sides: Vec<(u32, f64)> = plan.runs.values().map(|c| (c.swarm.n, c.swarm.area_side_m)).collect();
        sides.sort_by_key(|s| s.0);
        assert_eq!(sides, vec![(250, 3000.0), (1000, 6000.0), (4000, 12000.0)]);
        let bad = text.replace("density_of = 1000", "density_of = 0");
        let err = Experiment::parse("dense.toml", &bad).unwrap_err().to_string();
        assert!(err.contains("density_of"), "{err}");
    }

    #[test]
    fn the_built_in_experiments_keep_the_run_ids_of_the_published_reproduction() {
        // docs/figures/<experiment>-runs.csv lists the runs the published
        // figures were made from. A change of a default that an experiment
        // relies on changes its runs' configurations, hence their ids: this
        // fails until the experiment says the value itself.
        let plan = Plan::new(crate::load_experiments(None).unwrap(), false).unwrap();
        for (e, refs) in &plan.experiments {
            let path = format!("{}/../../docs/figures/{}-runs.csv", env!("CARGO_MANIFEST_DIR"), e.name);
            let mut rd = csv::Reader::from_path(&path).unwrap();
            let head = rd.headers().unwrap().clone();
            let col = |name: &str| head.iter().position(|h| h == name).unwrap();
            let (series, n, seed, run) = (col("series"), col("n"), col("seed"), col("run"));
            let mut published: Vec<(String, u32, u64, String)> = rd
                .records()
                .map(|r| {
                    let r = r.unwrap();
                    (r[series].to_string(), r[n].parse().unwrap(), r[seed].parse().unwrap(), r[run].to_string())
                })
                .collect();
            let mut planned: Vec<(String, u32, u64, String)> =
                refs.iter().map(|r| (r.series.clone(), r.n, r.seed, r.id.clone())).collect();
            published.sort();
            planned.sort();
            assert_eq!(planned, published, "experiment `{}`", e.name);
        }
    }
}
