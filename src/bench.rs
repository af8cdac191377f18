//! `binc bench`: the single-case timing of straight sailing and the
//! benchmark suite (its cases run in child processes of their own).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use binc_sim::config::ScenarioKind;
use binc_sim::{Config, InitialState, NullObserver, Overrides, Simulation};
use clap::Args;

use crate::args::{BadArgument, check_file_path};

#[derive(Args)]
pub(crate) struct BenchArgs {
    /// Swarm sizes to time.
    #[arg(long = "n", value_delimiter = ',', default_values_t = [1000u32, 10000])]
    pub(crate) sizes: Vec<u32>,
    /// Simulated seconds per run.
    #[arg(long, default_value_t = 60.0)]
    pub(crate) duration: f64,
    /// Grow the deployment square with N so that the density stays that of
    /// the paper's densest point (1000 UAVs in 6000 m x 6000 m).
    #[arg(long)]
    pub(crate) scale_area: bool,
    /// Extra configuration overrides (the runs are state beacons with Boids
    /// and no data flows unless these say otherwise).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(crate) set: Vec<String>,
    /// Run the benchmark suite instead: its named cases, each in a child
    /// process of its own (so each peak memory is that case's), with a
    /// table on stdout. --n, --duration, --scale-area and --set do not
    /// apply to it.
    #[arg(long, conflicts_with_all = ["sizes", "duration", "scale_area", "set"])]
    pub(crate) suite: bool,
    /// Suite cases to run, comma separated (default: all): olsr-static-1000,
    /// binc-1000, binc-10000, binc-100000, binc-1000-csma, binc-10000-csma,
    /// beacon-10000, beacon-10000-csma.
    #[arg(long, value_name = "NAME,...", value_delimiter = ',', requires = "suite")]
    pub(crate) cases: Vec<String>,
    /// Multiply every suite case's simulated time by F (e.g. 0.02 for a
    /// smoke test).
    #[arg(long, value_name = "F", conflicts_with = "quick")]
    pub(crate) duration_scale: Option<String>,
    /// Short suite runs: --duration-scale 0.02.
    #[arg(long)]
    pub(crate) quick: bool,
    /// Also write the suite's results to FILE as JSON (docs/outputs.md).
    #[arg(long, value_name = "FILE", requires = "suite")]
    pub(crate) json: Option<PathBuf>,
    /// Run one suite case in this process and print its result as one JSON
    /// line (what --suite runs in each child process).
    #[arg(long, value_name = "NAME", hide = true, conflicts_with_all = ["suite", "sizes", "duration", "scale_area", "set"])]
    pub(crate) case: Option<String>,
}

pub(crate) fn bench(b: BenchArgs, threads: Option<usize>) -> Result<()> {
    if b.suite || b.case.is_some() {
        return bench_suite(b, threads);
    }
    if b.quick || b.duration_scale.is_some() {
        return Err(BadArgument("--duration-scale and --quick go with --suite".into()).into());
    }
    println!(
        "{:>8} {:>10} {:>10} {:>12} {:>14} {:>12}",
        "n", "sim_s", "wall_s", "events", "events_per_s", "steps_per_s"
    );
    for n in b.sizes {
        // State beacons with Boids and no data flows, as this benchmark was
        // first measured; --set chooses anything else.
        let mut set = vec![
            format!("swarm.n={n}"),
            format!("sim.duration_s={}", b.duration),
            "output.trajectory_interval_s=0".to_string(),
            "network.protocol=beacon".to_string(),
            "control.algorithm=boids".to_string(),
            "traffic.flows=0".to_string(),
        ];
        if b.scale_area {
            set.push(format!("swarm.area_side_m={}", 6000.0 * (f64::from(n) / 1000.0).sqrt()));
        }
        set.extend(b.set.iter().cloned());
        let cfg = Config::resolve(&Overrides {
            scenario: Some(ScenarioKind::Straight.name().into()),
            set,
            ..Default::default()
        })?;
        let init = InitialState::from_config(&cfg)?;
        let mut sim = Simulation::new(cfg, init);
        let start = Instant::now();
        sim.run(&mut NullObserver, |_| {}).context("bench run")?;
        let wall = start.elapsed().as_secs_f64();
        let ev = sim.events_processed();
        println!(
            "{:>8} {:>10.0} {:>10.2} {:>12} {:>14.0} {:>12.1}",
            n,
            sim.now().as_secs_f64(),
            wall,
            ev,
            ev as f64 / wall,
            sim.steps_done() as f64 / wall
        );
    }
    Ok(())
}

/// `bench --suite` (each case in a child process) and its child, `bench
/// --case NAME`.
fn bench_suite(b: BenchArgs, threads: Option<usize>) -> Result<()> {
    use binc_sim::bench;
    let unknown =
        |flag: &str, name: &str| BadArgument(format!("{flag} {name}: unknown case; allowed: {}", bench::case_names()));
    let cases: Vec<&bench::Case> = match (&b.case, b.cases.is_empty()) {
        (Some(name), _) => vec![bench::case(name).ok_or_else(|| unknown("--case", name))?],
        (None, true) => bench::CASES.iter().collect(),
        (None, false) => b
            .cases
            .iter()
            .map(|name| bench::case(name.trim()).ok_or_else(|| unknown("--cases", name)))
            .collect::<Result<_, _>>()?,
    };
    let (scale, shown) = match &b.duration_scale {
        Some(text) => (text.trim().parse::<f64>().unwrap_or(f64::NAN), text.clone()),
        None if b.quick => (bench::QUICK_SCALE, format!("{} (--quick)", bench::QUICK_SCALE)),
        None => (1.0, "1".into()),
    };
    bench::check_scale(scale, &cases).map_err(|e| BadArgument(format!("--duration-scale {shown}: {e}")))?;
    if b.case.is_some() {
        let r = bench::run_case(cases[0], scale).with_context(|| format!("bench case {}", cases[0].name))?;
        println!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    if let Some(p) = &b.json {
        check_file_path("--json", "bench.json", p)?;
    }
    let exe = std::env::current_exe().context("finding the binc executable")?;
    println!("{}", bench::table_header());
    let mut results = Vec::new();
    for c in cases {
        let mut cmd = std::process::Command::new(&exe);
        if let Some(t) = threads {
            cmd.arg("--threads").arg(t.to_string());
        }
        cmd.args(["bench", "--case", c.name, "--duration-scale", &scale.to_string()]);
        let out = cmd
            .stderr(std::process::Stdio::inherit())
            .output()
            .with_context(|| format!("starting bench case {}", c.name))?;
        if !out.status.success() {
            anyhow::bail!("bench case {} failed ({})", c.name, out.status);
        }
        let r: bench::CaseResult = serde_json::from_slice(&out.stdout)
            .with_context(|| format!("reading the result of bench case {}", c.name))?;
        println!("{}", bench::table_row(&r));
        results.push(r);
    }
    if let Some(p) = &b.json {
        let report = bench::SuiteReport {
            version: env!("CARGO_PKG_VERSION").to_string(),
            duration_scale: scale,
            threads: rayon::current_num_threads(),
            cases: results,
        };
        let text = serde_json::to_string_pretty(&report)? + "\n";
        std::fs::write(p, text).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
