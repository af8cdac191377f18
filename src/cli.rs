//! Command-line parsing and the subcommands.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use binc_sim::output::RunOutput;
use binc_sim::pcap::PcapTap;
use binc_sim::{Config, ConfigError, InitialState, Overrides, Simulation, Summary};
use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::args::{check_file_path, count, handle_interrupts, memory_limit, show};

#[derive(Parser)]
#[command(name = "binc", version, about = "Simulate large UAV swarms with integrated networking and formation control")]
struct Cli {
    /// Worker threads for the parallel phases (default: all cores). Results
    /// do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scenario and write its outputs.
    Run(RunArgs),
    /// Work with built-in scenarios.
    Scenario {
        #[command(subcommand)]
        action: ScenarioAction,
    },
    /// Time straight sailing at several swarm sizes, or run the benchmark
    /// suite (--suite).
    Bench(crate::bench::BenchArgs),
    /// Regenerate the paper's evaluation figures (Section V).
    Reproduce(crate::reproduce::ReproduceArgs),
    /// Write RUN_DIR/view.html: the run's playback in a browser (one
    /// self-contained file).
    View {
        /// The output directory of a `binc run`.
        run_dir: PathBuf,
    },
}

#[derive(Args)]
struct RunArgs {
    /// A TOML scenario file; without it the built-in scenario runs.
    file: Option<PathBuf>,
    /// Built-in scenario to start from: straight or obstacle.
    #[arg(long)]
    scenario: Option<String>,
    /// Override a configuration key, e.g. --set swarm.n=1000 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output directory (default: runs/<scenario>-n<N>-seed<S>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace an earlier binc run in the output directory (a directory
    /// holding a .binc-run file). Directories binc did not write are never
    /// replaced.
    #[arg(long)]
    force: bool,
    /// No progress bar and no summary table.
    #[arg(long, short)]
    quiet: bool,
    /// Write every transmitted packet to this pcap file (IPv4/UDP, OLSR on
    /// port 698), for Wireshark.
    #[arg(long, value_name = "FILE")]
    pcap: Option<PathBuf>,
    /// Write each node's MPR set (mpr.csv) and routing table (routes.csv)
    /// at the end of the run into the output directory.
    #[arg(long)]
    dump_routing: bool,
    /// Refuse a run predicted to need more memory than this, MB (default:
    /// the memory available now, MemAvailable in /proc/meminfo).
    #[arg(long, value_name = "MB")]
    max_memory_mb: Option<f64>,
    /// Also write view.html, the run's playback in a browser (`binc view`).
    /// Records link snapshots every 10 s unless output.links_interval_s is
    /// set.
    #[arg(long)]
    view: bool,
}

#[derive(Subcommand)]
enum ScenarioAction {
    /// Print a complete scenario file with every key at its default.
    Print {
        /// straight or obstacle.
        #[arg(default_value = "straight")]
        name: String,
    },
}

pub fn main() -> Result<()> {
    let cli = Cli::parse();
    if let Some(t) = count("--threads", cli.threads)? {
        rayon::ThreadPoolBuilder::new().num_threads(t).build_global().context("thread pool")?;
    }
    match cli.command {
        Command::Run(a) => run(a),
        Command::Scenario { action: ScenarioAction::Print { name } } => {
            let cfg = Config::resolve(&Overrides { scenario: Some(name), ..Default::default() })?;
            print!("{}", cfg.to_toml());
            Ok(())
        }
        Command::Bench(b) => crate::bench::bench(b, cli.threads),
        Command::Reproduce(r) => crate::reproduce::reproduce(r),
        Command::View { run_dir } => {
            let path = binc_view::write_view(&run_dir)?;
            println!("view: {}", path.display());
            Ok(())
        }
    }
}

fn run(a: RunArgs) -> Result<()> {
    let (mut cfg, notes) =
        Config::resolve_with_notes(&Overrides { file: a.file, scenario: a.scenario, set: a.set, file_text: None })?;
    if a.view {
        if cfg.output.trajectory_interval_s == 0.0 {
            return Err(ConfigError::Range {
                key: "output.trajectory_interval_s".into(),
                value: "0".into(),
                allowed: "must be positive with --view: the playback is made of trajectory snapshots".into(),
            }
            .into());
        }
        if cfg.output.links_interval_s == 0.0 {
            cfg.output.links_interval_s = VIEW_LINKS_INTERVAL_S;
            cfg.validate()?;
        }
    }
    for w in notes.iter().chain(&cfg.warnings()) {
        eprintln!("warning: {w}");
    }
    let init = InitialState::from_config(&cfg)?;
    binc_sim::memory::check(&cfg, &init, memory_limit(a.max_memory_mb)?)?;
    let dir = a.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(default_run_name(&cfg)));
    // Every output path is checked before anything is written or run.
    binc_sim::output::check_run_dir(&dir, a.force, "--out")?;
    if let Some(p) = &a.pcap {
        check_pcap_path(p)?;
    }
    handle_interrupts()?;
    let out = RunOutput::create(&dir, &cfg, a.force).with_context(|| format!("creating {}", dir.display()))?;
    let mut sim = Simulation::new(cfg, init);
    let mut pcap_tmp = None;
    if let Some(p) = &a.pcap {
        // PcapTap writes `.<name>.tmp-<pid>` beside the file.
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let parent = p.parent().unwrap_or(Path::new(""));
        binc_sim::output::remove_stale_temporaries(parent, Some(&name));
        let tmp = p.with_file_name(format!(".{name}.tmp-{}", binc_sim::output::temporary_suffix()));
        binc_sim::output::register_temporary(&tmp);
        pcap_tmp = Some(tmp);
        let tap = PcapTap::create(p)
            .with_context(|| format!("creating {}", p.display()))?
            .with_second_interfaces(binc_sim::network::second_interfaces(sim.config()));
        sim.set_packet_tap(Box::new(tap));
    }
    let result = simulate(&mut sim, out, a.quiet, Extras { dump_routing: a.dump_routing, view: a.view }, &dir);
    if let Some(tmp) = pcap_tmp {
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        binc_sim::output::unregister_temporary(&tmp);
    }
    result
}

/// The link snapshot interval `binc run --view` records with, s, unless the
/// configuration sets one.
const VIEW_LINKS_INTERVAL_S: f64 = 10.0;

/// Optional outputs of a run, written before it is moved into place.
struct Extras {
    dump_routing: bool,
    view: bool,
}

fn simulate(sim: &mut Simulation, mut out: RunOutput, quiet: bool, extras: Extras, dir: &Path) -> Result<()> {
    let bar = progress_bar(sim.steps_total(), quiet);
    show(&bar);
    let start = Instant::now();
    sim.run(&mut out, |s| {
        if s.steps_done() % 10 == 0 {
            bar.set_position(s.steps_done());
        }
    })
    .with_context(|| format!("writing {}", dir.display()))?;
    bar.finish_and_clear();
    if extras.dump_routing {
        write_routing(sim, out.dir()).with_context(|| format!("writing routing tables to {}", dir.display()))?;
    }
    if extras.view {
        out.flush().with_context(|| format!("writing {}", dir.display()))?;
        binc_view::write_view(out.dir()).with_context(|| format!("writing the view of {}", dir.display()))?;
    }
    if let Some(tap) = sim.take_packet_tap() {
        tap.finish().context("writing the pcap file")?;
    }
    let summary = sim.summary(start.elapsed().as_secs_f64());
    let dir = out.finish(&summary).with_context(|| format!("writing {}", dir.display()))?;
    if !quiet {
        print_summary(&summary);
    }
    println!("outputs: {}", dir.display());
    Ok(())
}

/// `<scenario>-<protocol>-<control>-n<N>-seed<S>`: runs that differ in any
/// of these get their own directory.
fn default_run_name(cfg: &Config) -> String {
    let protocol = serde_json::to_value(cfg.network.protocol).ok();
    let control = serde_json::to_value(cfg.control.algorithm).ok();
    let text = |v: Option<serde_json::Value>| v.and_then(|v| v.as_str().map(String::from)).unwrap_or_default();
    format!("{}-{}-{}-n{}-seed{}", cfg.scenario.name(), text(protocol), text(control), cfg.swarm.n, cfg.seed)
}

/// The pcap file must be a file name in an existing directory.
fn check_pcap_path(p: &Path) -> Result<(), ConfigError> {
    check_file_path("--pcap", "capture.pcap", p)
}

fn write_routing(sim: &mut Simulation, dir: &Path) -> std::io::Result<()> {
    use std::io::Write;
    let snaps = sim.routing_snapshots();
    let mut mpr = std::io::BufWriter::new(std::fs::File::create(dir.join("mpr.csv"))?);
    let mut routes = std::io::BufWriter::new(std::fs::File::create(dir.join("routes.csv"))?);
    writeln!(mpr, "node,mpr")?;
    writeln!(routes, "node,destination,next_hop,hops")?;
    for (node, s) in snaps.iter().enumerate() {
        for m in &s.mprs {
            writeln!(mpr, "{node},{m}")?;
        }
        for r in &s.routes {
            writeln!(routes, "{node},{},{},{}", r.destination, r.next_hop, r.hops)?;
        }
    }
    mpr.flush()?;
    routes.flush()
}

fn progress_bar(len: u64, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {percent}% simulated, eta {eta}")
            .expect("valid template"),
    );
    bar
}

fn print_summary(s: &Summary) {
    let o = &s.overhead_kbps_per_node;
    let by_type: Vec<String> = o.by_type.iter().map(|(k, v)| format!("{k} {v:.3}")).collect();
    println!(
        "{} UAVs, {} over {}/{}, {:.0} s simulated in {:.1} s",
        s.n, s.scenario, s.protocol, s.control, s.sim_time_s, s.wall_time_s
    );
    let rows = [
        ("mean degree (start -> end)", format!("{:.2} -> {:.2}", s.initial_mean_degree, s.final_mean_degree)),
        (
            "largest component (start -> end)",
            format!(
                "{:.1}% -> {:.1}%",
                100.0 * s.initial_largest_component_fraction,
                100.0 * s.final_largest_component_fraction
            ),
        ),
        (
            "overhead per node",
            format!("{:.3} kbit/s ({}; packet headers {:.3})", o.total, by_type.join(", "), o.packet_header),
        ),
        (
            "receptions",
            format!(
                "{} received intact; besides, {} lost (fading {}, collision {}, half-duplex {})",
                s.packets.receptions,
                s.packets_lost.total,
                s.packets_lost.fading,
                s.packets_lost.collision,
                s.packets_lost.half_duplex
            ),
        ),
        (
            "velocity variance (end)",
            format!("{:.3} m^2/s^2, polarization {:.3}", s.final_velocity_variance, s.final_polarization),
        ),
        (
            "centroid (start -> end)",
            format!(
                "({:.0}, {:.0}) -> ({:.0}, {:.0}) m",
                s.initial_centroid_m[0], s.initial_centroid_m[1], s.final_centroid_m[0], s.final_centroid_m[1]
            ),
        ),
        ("collisions (pairs)", s.collisions.to_string()),
        ("route reachability (end)", format!("{:.1}% of node pairs", 100.0 * s.final_route_reachability)),
    ];
    for (k, v) in rows {
        println!("  {k:<34} {v}");
    }
    if let Some(c) = &s.clustering {
        println!(
            "  {:<34} {} at the end (peak {}, mean {:.1}), {} unclustered, mean size {:.1}, max {}",
            "clusters",
            c.final_clusters,
            c.peak_clusters,
            c.mean_clusters,
            c.final_unclustered,
            c.final_mean_cluster_size,
            c.final_max_cluster_size
        );
        println!(
            "  {:<34} {} ({:.3} per node, {:.2} per cluster), head changes {}, max head hops {}",
            "cluster switches",
            c.cluster_switches,
            c.cluster_switches_per_node,
            c.cluster_switches_per_cluster,
            c.head_changes,
            c.max_head_hops_seen
        );
        let o = &s.overhead_kbps_per_node;
        println!(
            "  {:<34} layer 1 {:.3} (routing {:.3}, control {:.3}), layer 2 {:.3} (routing {:.3}, control {:.3})",
            "overhead by layer and purpose",
            o.layer1.total,
            o.layer1.routing,
            o.layer1.control,
            o.layer2.total,
            o.layer2.routing,
            o.layer2.control
        );
    }
    if s.data.flows > 0 {
        let opt =
            |v: Option<f64>, scale: f64, unit: &str| v.map_or("-".to_string(), |v| format!("{:.2}{unit}", v * scale));
        println!(
            "  {:<34} {} of {} delivered ({}), mean {} hops, mean delay {}",
            "data",
            s.data.delivered,
            s.data.sent,
            opt(s.data.delivery_ratio, 100.0, "%"),
            opt(s.data.mean_hops, 1.0, ""),
            opt(s.data.mean_delay_s, 1000.0, " ms")
        );
    }
    if let Some(d) = s.min_obstacle_distance_m {
        println!(
            "  {:<34} {d:.0} m, intrusions {:.1} UAV-s by {} UAVs",
            "min distance to obstacle centre", s.obstacle_intrusions, s.obstacle_intruders
        );
    }
}
