//! The speed benchmark suite behind `binc bench --suite`: a fixed set of
//! named cases, each one run of the engine with no outputs, timed and
//! counted. The command line runs every case in a child process of its own
//! (`binc bench --case NAME`) so that each peak memory figure is that
//! case's alone.
//!
//! Speed is only ever measured here (and in the Criterion benches of the
//! protocol and wire crates), never asserted in a test.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::config::ScenarioKind;
use crate::{Config, ConfigError, InitialState, NullObserver, Overrides, SimError, Simulation};

/// Mean degree the static OLSR case is placed for.
pub const STATIC_MEAN_DEGREE: f64 = 6.5;

/// The `--quick` duration scale.
pub const QUICK_SCALE: f64 = 0.02;

/// Density of the BINC cases: 1,000 UAVs in the 6 km square.
const DENSITY_N: f64 = 1000.0;
const DENSITY_SIDE_M: f64 = 6000.0;

/// What a benchmark case runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Workload {
    /// Flat OLSR on static nodes with the disk short radio, placed for a
    /// mean degree of [`STATIC_MEAN_DEGREE`].
    StaticOlsr,
    /// BINC networking with Boids control and no data flows, straight
    /// sailing at the density of 1,000 UAVs in the 6 km square.
    Binc,
    /// State beacons with Boids control and no data flows, straight sailing
    /// in the built-in 6 km square whatever N (at N = 10,000 a mean degree
    /// of about 35).
    Beacon,
    /// BINC networking with `levels` levels flown by BINC control, with
    /// the default link layer (the DCF, fading, link hysteresis), members
    /// leaving a head beyond two links, HYST_SCALING 0.25 and 20 data
    /// flows, straight sailing at the density of [`Workload::Binc`]: what
    /// the recursive hierarchy is measured on.
    Levels(u8),
}

/// One benchmark case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Its name on the command line and in the results.
    pub name: &'static str,
    /// What it runs, in a few words.
    pub about: &'static str,
    /// Swarm size N.
    pub n: u32,
    /// Simulated seconds at `--duration-scale 1`.
    pub duration_s: f64,
    /// The protocol, controller and placement.
    pub workload: Workload,
    /// With the IEEE 802.11 DCF (`radio.mac = "csma"`); else without a MAC
    /// (`none`). Link hysteresis is off in every case.
    pub csma: bool,
}

/// A case of the suite.
const fn case_of(
    name: &'static str,
    about: &'static str,
    n: u32,
    duration_s: f64,
    workload: Workload,
    csma: bool,
) -> Case {
    Case { name, about, n, duration_s, workload, csma }
}

/// Every case of the suite, in the order `--suite` runs them.
pub const CASES: [Case; 11] = [
    case_of(
        "olsr-static-1000",
        "flat OLSR, 1000 static nodes, disk short radio, mean degree 6.5",
        1000,
        60.0,
        Workload::StaticOlsr,
        false,
    ),
    case_of("binc-1000", "BINC, 1000 UAVs sailing straight in the 6 km square", 1000, 300.0, Workload::Binc, false),
    case_of(
        "binc-10000",
        "BINC, 10000 UAVs sailing straight, density of 1000 in 6 km x 6 km",
        10_000,
        300.0,
        Workload::Binc,
        false,
    ),
    case_of(
        "binc-100000",
        "BINC, 100000 UAVs sailing straight in a 60 km square",
        100_000,
        60.0,
        Workload::Binc,
        false,
    ),
    case_of("binc-1000-csma", "binc-1000 with the IEEE 802.11 DCF", 1000, 300.0, Workload::Binc, true),
    case_of("binc-10000-csma", "binc-10000 with the IEEE 802.11 DCF", 10_000, 300.0, Workload::Binc, true),
    case_of(
        "beacon-10000",
        "state beacons and Boids, 10000 UAVs in the 6 km square (mean degree about 35)",
        10_000,
        60.0,
        Workload::Beacon,
        false,
    ),
    case_of("beacon-10000-csma", "beacon-10000 with the IEEE 802.11 DCF", 10_000, 60.0, Workload::Beacon, true),
    case_of(
        "binc-l2-10000",
        "BINC, two levels, BINC control, 20 flows, 10000 UAVs at the density of 1000 in 6 km x 6 km",
        10_000,
        60.0,
        Workload::Levels(2),
        true,
    ),
    case_of("binc-ml-10000", "binc-l2-10000 with three levels", 10_000, 60.0, Workload::Levels(3), true),
    case_of(
        "binc-ml-100000",
        "binc-ml-10000 with 100000 UAVs (a 60 km square)",
        100_000,
        60.0,
        Workload::Levels(3),
        true,
    ),
];

/// The names of every case, comma separated (for error messages).
pub fn case_names() -> String {
    CASES.iter().map(|c| c.name).collect::<Vec<_>>().join(", ")
}

/// The case called `name`.
pub fn case(name: &str) -> Option<&'static Case> {
    CASES.iter().find(|c| c.name == name)
}

/// Expected mean degree of `n` nodes placed uniformly at random in a square
/// of side `side`, linked within `range` (range <= side): (n - 1) times the
/// probability that two uniform points of the square are within `range`,
/// pi r^2/L^2 - 8 r^3/(3 L^3) + r^4/(2 L^4), which counts the border.
pub fn expected_mean_degree(n: u32, range: f64, side: f64) -> f64 {
    let x = range / side;
    f64::from(n.saturating_sub(1)) * (std::f64::consts::PI * x * x - 8.0 / 3.0 * x.powi(3) + 0.5 * x.powi(4))
}

/// Side of the square in which `n` uniformly placed nodes with links within
/// `range` have the expected mean degree `degree` (by bisection on
/// [`expected_mean_degree`], which falls as the side grows).
pub fn side_for_mean_degree(n: u32, range: f64, degree: f64) -> f64 {
    let (mut lo, mut hi) = (range, range * 1e4);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if expected_mean_degree(n, range, mid) > degree {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl Case {
    /// Side of the deployment square, m.
    pub fn area_side_m(&self) -> f64 {
        let builtin = Config::builtin(ScenarioKind::Straight);
        match self.workload {
            Workload::StaticOlsr => side_for_mean_degree(self.n, builtin.radio.short.range_m, STATIC_MEAN_DEGREE),
            Workload::Binc | Workload::Levels(_) => DENSITY_SIDE_M * (f64::from(self.n) / DENSITY_N).sqrt(),
            Workload::Beacon => builtin.swarm.area_side_m,
        }
    }

    /// Simulated seconds at `scale`, rounded to whole 0.1 s control steps.
    pub fn scaled_duration_s(&self, scale: f64) -> f64 {
        (self.duration_s * scale * 10.0).round() / 10.0
    }

    /// The `--set` overrides of this case on the built-in straight
    /// scenario.
    pub fn overrides(&self, scale: f64) -> Vec<String> {
        let mut set = vec![
            format!("swarm.n={}", self.n),
            format!("sim.duration_s={}", self.scaled_duration_s(scale)),
            format!("swarm.area_side_m={}", self.area_side_m()),
            "output.trajectory_interval_s=0".to_string(),
        ];
        let workload: &[&str] = match self.workload {
            Workload::StaticOlsr => &["network.protocol=olsr", "swarm.mobility=static", "radio.short.model=disk"],
            Workload::Binc => &["network.protocol=binc"],
            Workload::Beacon => &["network.protocol=beacon"],
            Workload::Levels(levels) => {
                set.extend(
                    [
                        "network.protocol=binc",
                        "control.algorithm=binc",
                        "traffic.flows=20",
                        "radio.mac=csma",
                        "network.link_hysteresis=auto",
                        "network.binc_membership=links",
                        "network.hyst_scaling=0.25",
                    ]
                    .map(String::from),
                );
                set.push(format!("network.binc_levels={levels}"));
                return set;
            }
        };
        set.extend(workload.iter().map(|s| s.to_string()));
        // Each case names its controller, its traffic and its link layer,
        // so that its figures stay comparable whatever the defaults: Boids,
        // no data flows, the DCF or no MAC, link hysteresis off and the
        // paper's membership rule, as the suite was first measured.
        set.extend(["control.algorithm=boids", "traffic.flows=0"].map(String::from));
        set.push(format!("radio.mac={}", if self.csma { "csma" } else { "none" }));
        set.push("network.link_hysteresis=off".to_string());
        set.push("network.binc_membership=paper".to_string());
        set
    }

    /// The resolved configuration of this case.
    pub fn config(&self, scale: f64) -> Result<Config, ConfigError> {
        Config::resolve(&Overrides {
            scenario: Some(ScenarioKind::Straight.name().into()),
            set: self.overrides(scale),
            ..Default::default()
        })
    }
}

/// Checks a `--duration-scale` value against the cases to run: each must
/// still simulate at least one 0.1 s control step.
pub fn check_scale(scale: f64, cases: &[&Case]) -> Result<(), String> {
    if !scale.is_finite() || scale <= 0.0 || scale > 100.0 {
        return Err("must be a number greater than 0 and at most 100".into());
    }
    for c in cases {
        if c.scaled_duration_s(scale) < 0.1 {
            return Err(format!(
                "{} would simulate {} s, less than one 0.1 s control step (use at least {})",
                c.name,
                c.duration_s * scale,
                (0.1 / c.duration_s * 1e4).ceil() / 1e4
            ));
        }
    }
    Ok(())
}

/// What one case measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// Case name.
    pub case: String,
    /// Swarm size N.
    pub n: u32,
    /// `olsr` or `binc`.
    pub protocol: String,
    /// Side of the deployment square, m.
    pub area_side_m: f64,
    /// Mean degree on the short radio at t = 0.
    pub initial_mean_degree: f64,
    /// Wall-clock seconds to build the simulation (placement, protocol
    /// instances, first index), not in `wall_time_s`.
    pub setup_time_s: f64,
    /// Wall-clock seconds of the run itself.
    pub wall_time_s: f64,
    /// Simulated seconds.
    pub sim_time_s: f64,
    /// Engine events processed.
    pub events: u64,
    /// Events per wall-clock second.
    pub events_per_s: f64,
    /// Packets received intact (one per receiver).
    pub packet_receptions: u64,
    /// Messages inside those packets.
    pub message_receptions: u64,
    /// Wall-clock nanoseconds of the run per message reception (null when
    /// there was none).
    pub ns_per_message_reception: Option<f64>,
    /// Peak resident memory of the process that ran the case (VmHWM),
    /// KiB; null where /proc/self/status is unavailable.
    pub peak_memory_kib: Option<u64>,
    /// Routing and control bytes transmitted per node, kbit/s (summary.json's
    /// `overhead_kbps_per_node.total`).
    pub overhead_kbps_per_node: f64,
    /// Data delivered among flows whose ends were connected (null without
    /// data flows).
    pub connected_delivery_ratio: Option<f64>,
}

/// The peak resident set size of this process so far (VmHWM), KiB.
pub fn peak_memory_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line["VmHWM:".len()..].trim().trim_end_matches("kB").trim().parse().ok()
}

/// Why a case did not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The case's configuration does not resolve (a bug in the case list).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The run failed.
    #[error(transparent)]
    Run(#[from] SimError),
}

/// Runs `case` at `scale` in this process with no outputs, and measures it.
/// The peak memory is this process's, so run one case per process.
pub fn run_case(case: &Case, scale: f64) -> Result<CaseResult, BenchError> {
    let cfg = case.config(scale)?;
    let protocol = format!("{:?}", cfg.network.protocol).to_lowercase();
    let area_side_m = cfg.swarm.area_side_m;
    let setup = Instant::now();
    let init = InitialState::from_config(&cfg)?;
    let mut sim = Simulation::new(cfg, init);
    let setup_time_s = setup.elapsed().as_secs_f64();
    let start = Instant::now();
    sim.run(&mut NullObserver, |_| {})?;
    let wall = start.elapsed().as_secs_f64();
    let summary = sim.summary(wall);
    let net = sim.net_stats();
    let events = sim.events_processed();
    Ok(CaseResult {
        case: case.name.to_string(),
        n: case.n,
        protocol,
        area_side_m,
        initial_mean_degree: summary.initial_mean_degree,
        setup_time_s,
        wall_time_s: wall,
        sim_time_s: sim.now().as_secs_f64(),
        events,
        events_per_s: events as f64 / wall.max(1e-9),
        packet_receptions: net.receptions,
        message_receptions: net.message_receptions,
        ns_per_message_reception: (net.message_receptions > 0).then(|| wall * 1e9 / net.message_receptions as f64),
        peak_memory_kib: peak_memory_kib(),
        overhead_kbps_per_node: summary.overhead_kbps_per_node.total,
        connected_delivery_ratio: summary.data.connected_delivery_ratio,
    })
}

/// The results file of `--suite --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SuiteReport {
    /// binc's version.
    pub version: String,
    /// The `--duration-scale` the cases ran at (1: full length).
    pub duration_scale: f64,
    /// Worker threads of the parallel phases (`--threads`, else every
    /// core).
    pub threads: usize,
    /// One entry per case, in the order they ran.
    pub cases: Vec<CaseResult>,
}

/// The header of the suite's table.
pub fn table_header() -> String {
    format!(
        "{:<17} {:>7} {:>7} {:>9} {:>12} {:>11} {:>12} {:>13} {:>9} {:>9} {:>7}",
        "case",
        "n",
        "sim_s",
        "wall_s",
        "events",
        "events/s",
        "rx_packets",
        "rx_messages",
        "ns/msg",
        "peak_MiB",
        "degree"
    )
}

/// One row of the suite's table.
pub fn table_row(r: &CaseResult) -> String {
    let ns = r.ns_per_message_reception.map_or("-".to_string(), |v| format!("{v:.1}"));
    let mib = r.peak_memory_kib.map_or("-".to_string(), |k| format!("{:.1}", k as f64 / 1024.0));
    format!(
        "{:<17} {:>7} {:>7.1} {:>9.2} {:>12} {:>11.0} {:>12} {:>13} {:>9} {:>9} {:>7.2}",
        r.case,
        r.n,
        r.sim_time_s,
        r.wall_time_s,
        r.events,
        r.events_per_s,
        r.packet_receptions,
        r.message_receptions,
        ns,
        mib,
        r.initial_mean_degree
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_static_square_gives_the_target_degree() {
        let side = side_for_mean_degree(1000, 200.0, STATIC_MEAN_DEGREE);
        assert!((expected_mean_degree(1000, 200.0, side) - STATIC_MEAN_DEGREE).abs() < 1e-9);
        assert!((4300.0..4320.0).contains(&side), "{side}");
        // The measured 6.79 at 4200 m is near the formula's 6.83.
        assert!((expected_mean_degree(1000, 200.0, 4200.0) - 6.83).abs() < 0.01);
    }

    #[test]
    fn every_case_resolves_and_binc_keeps_the_density() {
        for c in &CASES {
            let cfg = c.config(1.0).unwrap();
            assert_eq!(cfg.swarm.n, c.n);
            assert_eq!(cfg.sim.duration_s, c.duration_s);
            if let Workload::Levels(levels) = c.workload {
                assert_eq!((cfg.control.algorithm, cfg.traffic.flows), (crate::config::ControlAlgorithm::Binc, 20));
                assert_eq!(cfg.network.binc_levels, levels);
            } else {
                assert_eq!((cfg.control.algorithm, cfg.traffic.flows), (crate::config::ControlAlgorithm::Boids, 0));
            }
            if matches!(c.workload, Workload::Binc | Workload::Levels(_)) {
                let density = f64::from(c.n) / c.area_side_m().powi(2);
                assert!((density - 1000.0 / 36e6).abs() < 1e-12);
            }
        }
        // The beacon cases keep the 6 km square: a mean degree of about 35.
        let beacon = case("beacon-10000").unwrap();
        assert_eq!(beacon.area_side_m(), 6000.0);
        assert!((expected_mean_degree(beacon.n, 200.0, 6000.0) - 33.9).abs() < 0.1);
        assert_eq!(case("binc-100000").unwrap().area_side_m(), 60_000.0);
        assert!(case("nope").is_none());
    }

    #[test]
    fn scales_are_checked() {
        let all: Vec<&Case> = CASES.iter().collect();
        assert!(check_scale(0.02, &all).is_ok());
        assert!(check_scale(0.0, &all).is_err());
        assert!(check_scale(f64::NAN, &all).is_err());
        let e = check_scale(0.0001, &all).unwrap_err();
        assert!(e.contains("olsr-static-1000"), "{e}");
        assert_eq!(CASES[0].scaled_duration_s(0.02), 1.2);
    }

    #[test]
    fn peak_memory_reads_vmhwm() {
        if std::path::Path::new("/proc/self/status").exists() {
            assert!(peak_memory_kib().unwrap() > 0);
        }
    }
}
