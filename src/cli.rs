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
    let cli: Cli = crate::usage::parse()?;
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
    println!(
        "{} UAVs, {} over {}/{}, {:.0} s simulated in {:.1} s",
        s.n, s.scenario, s.protocol, s.control, s.sim_time_s, s.wall_time_s
    );
    for (k, v) in summary_rows(s) {
        println!("  {k:<26} {v}");
    }
}

/// The summary table's rows: the hierarchy, then what the network delivers,
/// what it costs, and what the swarm did.
fn summary_rows(s: &Summary) -> Vec<(&'static str, String)> {
    let pct = |v: f64| format!("{:.1} %", 100.0 * v);
    let opt_pct = |v: Option<f64>| v.map_or("-".to_string(), pct);
    let mut rows = Vec::new();
    rows.push((
        "clusters (end)",
        match &s.clustering {
            Some(c) => format!(
                "{} of mean size {:.1} (max {}), {} unclustered; {} switches, {} head changes",
                c.final_clusters,
                c.final_mean_cluster_size,
                c.final_max_cluster_size,
                c.final_unclustered,
                c.cluster_switches,
                c.head_changes
            ),
            None => format!("none ({} is flat)", s.protocol),
        },
    ));
    let w = &s.route_walks;
    let walks = w.reached + w.unconnected + w.no_route_at_source + w.no_route_on_the_way;
    let walks = walks + w.weak_link + w.radio_off + w.looped + w.too_long;
    let share = |k: u64| if walks == 0 { 0.0 } else { k as f64 / walks as f64 };
    rows.push((
        "route reachability",
        format!(
            "{} of sampled pairs at the end, {} over the run (connected at all: {}, {})",
            pct(s.final_route_reachability),
            pct(share(w.reached)),
            pct(s.final_route_connected_share),
            pct(1.0 - share(w.unconnected)),
        ),
    ));
    let d = &s.data;
    rows.push((
        "data delivery",
        if d.flows == 0 {
            "no flows (traffic.flows = 0)".to_string()
        } else {
            format!(
                "{} of {} packets ({}); among connected flows {} of {} ({}); {} flows",
                d.delivered,
                d.sent,
                opt_pct(d.delivery_ratio),
                d.delivered_connected,
                d.sent_connected,
                opt_pct(d.connected_delivery_ratio),
                d.flows
            )
        },
    ));
    let o = &s.overhead_kbps_per_node;
    let layer = |l: &binc_sim::metrics::LayerOverhead| {
        format!("{:.3} (routing {:.3}, control {:.3})", l.total, l.routing, l.control)
    };
    rows.push((
        "overhead per node, kbit/s",
        format!("{:.3}: short radio {}, long radio {}", o.total, layer(&o.layer1), layer(&o.layer2)),
    ));
    let by_type: Vec<String> = o.by_type.iter().map(|(k, v)| format!("{k} {v:.3}")).collect();
    rows.push(("  by message type", format!("{}; packet headers {:.3}", by_type.join(", "), o.packet_header)));
    rows.push((
        "UAV collisions",
        format!("{} pairs closer than the safety distance ({:.1} pair-s)", s.collisions, s.collision_pair_s),
    ));
    if let Some(m) = s.min_obstacle_distance_m {
        rows.push((
            "obstacle",
            format!(
                "closest {m:.0} m from the centre; {:.1} UAV-s inside by {} UAVs",
                s.obstacle_intrusions, s.obstacle_intruders
            ),
        ));
    }
    let lost = |l: &binc_sim::summary::LostCounts| {
        format!("{} lost (fading {}, collision {}, half-duplex {})", l.total, l.fading, l.collision, l.half_duplex)
    };
    let by = &s.packets_lost_by_channel;
    rows.push((
        "receptions",
        format!("{} intact; short radio {}; long radio {}", s.packets.receptions, lost(&by.short), lost(&by.long)),
    ));
    rows.push((
        "200 m graph (start -> end)",
        format!(
            "mean degree {:.2} -> {:.2}, largest component {} -> {}",
            s.initial_mean_degree,
            s.final_mean_degree,
            pct(s.initial_largest_component_fraction),
            pct(s.final_largest_component_fraction)
        ),
    ));
    rows.push((
        "flight (end)",
        format!(
            "velocity variance {:.3} m^2/s^2, polarization {:.3}, centroid ({:.0}, {:.0}) m",
            s.final_velocity_variance, s.final_polarization, s.final_centroid_m[0], s.final_centroid_m[1]
        ),
    ));
    rows
}
