//! How much memory a run will need, predicted before it starts, so that a
//! run the machine cannot hold is refused up front instead of dying in the
//! middle (docs/config.md, Memory).
//!
//! Most of a run's memory is protocol state. Every protocol keeps per-node
//! state that grows with the neighbours heard; the link-state protocols
//! also keep a view of the network beyond the neighbourhood: flat OLSR a
//! topology set and a route to every node it can reach, CLSR the
//! backbone's links and member lists, BINC and HOLSR the heads' links and
//! member lists. So the prediction is
//!
//! `base + N (node + neighbour * k) + pair * P`
//!
//! with `k` the mean number of neighbours at t = 0 on the radios the
//! protocol uses and `P` the number of ordered node pairs connected at
//! t = 0 in the graph its wider view spans (the sum of squared component
//! sizes). The coefficients per protocol were fitted to the peak resident
//! memory of measured runs (docs/config.md gives the fit and its error).
//! Trajectories and time series are written as the run goes, not held:
//! they cost disk (`output.max_output_mb`), not memory. Flows hold a few
//! bytes each.

use crate::config::{
    ChannelConfig, Config, ConfigError, HysteresisMode, LinkModel, Mobility, OlsrInterfaces, ProtocolKind,
};
use crate::grid::Grid;
use crate::metrics::UnionFind;
use crate::radio::ChannelModel;
use crate::scenario::InitialState;

/// What the prediction is made from, measured on the initial placement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Features {
    /// N.
    pub n: f64,
    /// Mean number of neighbours on the short radio (within its range).
    pub short_degree: f64,
    /// Mean number of neighbours on the long radio.
    pub long_degree: f64,
    /// Ordered pairs connected on the short radio (sum of squared
    /// component sizes).
    pub short_pairs: f64,
    /// Ordered pairs connected on the long radio.
    pub long_pairs: f64,
    /// Ordered pairs connected on either radio (the union graph).
    pub both_pairs: f64,
}

impl Features {
    /// The features of `init` under `cfg`'s radios: O(N k) with a spatial
    /// grid. A link counts within the distance it is kept at
    /// ([`link_range`]); a controlled swarm gathers, so its links count
    /// out to the nominal range R (the formation laws pull neighbours in
    /// closer than R: measured, flat OLSR held 74 MB in a static swarm of
    /// 500, 44 % of the 170 MB it held once Boids had flown the same swarm
    /// for 60 s).
    pub fn measure(cfg: &Config, init: &InitialState) -> Features {
        let pos = &init.positions;
        let n = pos.len();
        let gathers = cfg.swarm.mobility == Mobility::Controlled;
        let ranges = [&cfg.radio.short, &cfg.radio.long].map(|c| if gathers { c.range_m } else { link_range(cfg, c) });
        let mut per_radio = [UnionFind::new(n), UnionFind::new(n)];
        let mut both = UnionFind::new(n);
        let mut links = [0u64; 2];
        for (r, range) in ranges.iter().enumerate() {
            let mut grid = Grid::new(*range);
            grid.rebuild_positions(pos, |_| true);
            grid.for_each_pair_within(*range, |a, b, d| {
                if d <= *range {
                    links[r] += 1;
                    per_radio[r].union(a, b);
                    both.union(a, b);
                }
            });
        }
        let nf = n.max(1) as f64;
        Features {
            n: n as f64,
            short_degree: 2.0 * links[0] as f64 / nf,
            long_degree: 2.0 * links[1] as f64 / nf,
            short_pairs: connected_pairs(&mut per_radio[0]),
            long_pairs: connected_pairs(&mut per_radio[1]),
            both_pairs: connected_pairs(&mut both),
        }
    }
}

/// The distance out to which a link stays up, m: R on the disk; on the
/// fading channel, where a HELLO gets through with probability
/// `hyst_threshold_high` with link hysteresis (below it the link quality
/// does not stay above the threshold), else 0.2 (then a link heard once in
/// three HELLOs, the default hold time, is up more often than not).
pub fn link_range(cfg: &Config, c: &ChannelConfig) -> f64 {
    let n = &cfg.network;
    let hysteresis = match n.link_hysteresis {
        HysteresisMode::Off => false,
        HysteresisMode::On => true,
        HysteresisMode::Auto => c.model == LinkModel::Fading,
    };
    ChannelModel::new(c).range_for_probability(if hysteresis { n.hyst_threshold_high } else { 0.2 })
}

/// The sum over components of their size squared.
fn connected_pairs(uf: &mut UnionFind) -> f64 {
    uf.component_sizes().iter().map(|&s| (s as f64).powi(2)).sum()
}

/// Bytes of a run's fixed part (program, buffers, thread stacks).
const BASE_BYTES: f64 = 6.0e6;

/// One protocol's coefficients, bytes.
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    /// Per node.
    node: f64,
    /// Per node and neighbour on the short radio.
    short_neighbour: f64,
    /// Per node and neighbour on the long radio.
    long_neighbour: f64,
    /// Per connected ordered pair of the wider view.
    pair: f64,
    /// The graph of the wider view.
    view: View,
}

/// The graph a protocol's view beyond the neighbourhood spans.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum View {
    None,
    Short,
    Long,
    Both,
}

/// The fitted coefficients of `cfg`'s protocol (docs/config.md, Memory:
/// least squares on the peak resident memory of 52 runs, N = 250 to
/// 10,000). A term the fit gave no weight is 0.
fn coefficients(cfg: &Config) -> Coefficients {
    let k = |node, short_neighbour, long_neighbour, pair, view| Coefficients {
        node,
        short_neighbour,
        long_neighbour,
        pair,
        view,
    };
    match (cfg.network.protocol, cfg.network.olsr_interfaces) {
        (ProtocolKind::Beacon, _) => k(2_950.0, 0.0, 0.0, 0.0, View::None),
        (ProtocolKind::Olsr, OlsrInterfaces::Short) => k(0.0, 11_480.0, 0.0, 424.0, View::Short),
        // Not measured on the long radio alone: its short-radio fit, on
        // the long radio's neighbours and graph.
        (ProtocolKind::Olsr, OlsrInterfaces::Long) => k(0.0, 0.0, 11_480.0, 424.0, View::Long),
        (ProtocolKind::Olsr, OlsrInterfaces::Both) => k(0.0, 0.0, 2_330.0, 743.0, View::Both),
        (ProtocolKind::Clsr, _) => k(0.0, 8_960.0, 0.0, 558.0, View::Short),
        // With three levels only tier heads keep the swarm's directory:
        // one run measured (N = 10,000 at the paper's density, BINC
        // control, 60 s: 458 MB peak), the node term kept from the
        // two-level fit.
        (ProtocolKind::Binc | ProtocolKind::Holsr, _) if cfg.network.binc_levels >= 3 => {
            k(26_200.0, 0.0, 0.0, 1.9, View::Long)
        }
        // HOLSR runs BINC's hierarchy code: one fit for both.
        (ProtocolKind::Binc | ProtocolKind::Holsr, _) => k(26_200.0, 0.0, 0.0, 8.5, View::Long),
    }
}

/// The predicted peak memory of a run, MB (10^6 bytes): the state a run
/// settles at (within about a minute of simulated time in the measured
/// runs; a shorter run needs less).
pub fn predicted_mb(cfg: &Config, f: &Features) -> f64 {
    let k = coefficients(cfg);
    let pairs = match k.view {
        View::None => 0.0,
        View::Short => f.short_pairs,
        View::Long => f.long_pairs,
        View::Both => f.both_pairs,
    };
    let per_node = k.node + k.short_neighbour * f.short_degree + k.long_neighbour * f.long_degree;
    let flows = f64::from(cfg.traffic.flows) * FLOW_BYTES;
    (BASE_BYTES + f.n * per_node + k.pair * pairs + flows) / 1e6
}

/// Bytes per flow (its source, destination, schedule and counters).
const FLOW_BYTES: f64 = 200.0;

/// The memory this machine has available now, MB: `MemAvailable` of
/// /proc/meminfo (`None` where there is none).
pub fn available_mb() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0 / 1e6)
}

/// Refuses `cfg` if its predicted memory exceeds `limit_mb` (the memory
/// available when `None`; no check where that is unknown). The error names
/// `swarm.n` and gives the prediction, the limit and the way out.
pub fn check(cfg: &Config, init: &InitialState, limit_mb: Option<f64>) -> Result<f64, ConfigError> {
    let predicted = predicted_mb(cfg, &Features::measure(cfg, init));
    let (limit, whose) = match limit_mb {
        Some(l) => (l, "--max-memory-mb"),
        None => match available_mb() {
            Some(a) => (a, "the memory this machine has available"),
            None => return Ok(predicted),
        },
    };
    if predicted > limit {
        return Err(ConfigError::Range {
            key: "swarm.n".into(),
            value: cfg.swarm.n.to_string(),
            allowed: format!(
                "{} would need about {predicted:.0} MB, more than {whose} ({limit:.0} MB); use fewer UAVs or a sparser swarm, another protocol, or raise --max-memory-mb to run anyway",
                protocol_name(cfg)
            ),
        });
    }
    Ok(predicted)
}

/// The protocol as the error names it.
fn protocol_name(cfg: &Config) -> &'static str {
    match (cfg.network.protocol, cfg.network.olsr_interfaces) {
        (ProtocolKind::Beacon, _) => "the beacon protocol",
        (ProtocolKind::Olsr, OlsrInterfaces::Short) => "flat OLSR on the short radio",
        (ProtocolKind::Olsr, OlsrInterfaces::Long) => "flat OLSR on the long radio",
        (ProtocolKind::Olsr, OlsrInterfaces::Both) => "flat OLSR on both radios",
        (ProtocolKind::Binc, _) => "BINC",
        (ProtocolKind::Holsr, _) => "HOLSR",
        (ProtocolKind::Clsr, _) => "CLSR",
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec2;

    use super::*;
    use crate::config::ScenarioKind;

    fn line(xs: &[f64]) -> InitialState {
        InitialState {
            positions: xs.iter().map(|&x| DVec2::new(x, 0.0)).collect(),
            velocities: vec![DVec2::ZERO; xs.len()],
        }
    }

    #[test]
    fn features_count_neighbours_and_connected_pairs() {
        let mut c = Config::builtin(ScenarioKind::Straight);
        c.radio.short.range_m = 200.0;
        c.radio.long.range_m = 1000.0;
        // 0-150-300 chain on the short radio, 900 alone; 1800 reaches 900
        // on the long radio only.
        let init = line(&[0.0, 150.0, 300.0, 900.0, 1800.0]);
        let f = Features::measure(&c, &init);
        assert_eq!(f.n, 5.0);
        assert!((f.short_degree - 4.0 / 5.0).abs() < 1e-12, "{f:?}");
        // Long links: 0-150, 0-300, 0-900, 150-300, 150-900, 300-900,
        // 900-1800: 7.
        assert!((f.long_degree - 14.0 / 5.0).abs() < 1e-12, "{f:?}");
        assert_eq!(f.short_pairs, 9.0 + 1.0 + 1.0);
        assert_eq!(f.long_pairs, 25.0);
        assert_eq!(f.both_pairs, 25.0);
        // A static swarm's links count only where they stay up: on the
        // fading channel with hysteresis, well short of R.
        c.swarm.mobility = Mobility::Static;
        let kept = link_range(&c, &c.radio.short);
        assert!(kept > 100.0 && kept < 150.0, "{kept}");
        assert_eq!(Features::measure(&c, &init).short_pairs, 5.0);
    }

    #[test]
    fn link_state_views_grow_with_the_pairs_they_connect() {
        let mut c = Config::builtin(ScenarioKind::Straight);
        c.set_protocol(ProtocolKind::Olsr);
        let f = |n: f64, pairs: f64| Features {
            n,
            short_degree: 10.0,
            long_degree: 100.0,
            short_pairs: pairs,
            long_pairs: pairs,
            both_pairs: pairs,
        };
        let (small, big) = (predicted_mb(&c, &f(1000.0, 1e6)), predicted_mb(&c, &f(2000.0, 4e6)));
        // The N^2 term dominates: doubling N near quadruples the memory.
        assert!(big > 3.5 * small && big < 4.0 * small, "{small} {big}");
        // The beacon protocol keeps no view: linear in N.
        c.set_protocol(ProtocolKind::Beacon);
        let (small, big) = (predicted_mb(&c, &f(1000.0, 1e6)), predicted_mb(&c, &f(2000.0, 4e6)));
        assert!(big - BASE_BYTES / 1e6 < 2.01 * (small - BASE_BYTES / 1e6), "{small} {big}");
    }

    #[test]
    fn a_run_above_the_limit_is_refused_naming_swarm_n() {
        let mut c = Config::builtin(ScenarioKind::Straight);
        c.set_protocol(ProtocolKind::Olsr);
        c.network.olsr_interfaces = OlsrInterfaces::Both;
        c.swarm.n = 50;
        let init = InitialState::from_config(&c).unwrap();
        let mb = check(&c, &init, Some(1e6)).unwrap();
        assert!(mb > 6.0, "{mb}");
        let e = check(&c, &init, Some(mb * 0.99)).unwrap_err().to_string();
        assert!(e.starts_with("config key `swarm.n` = 50: flat OLSR on both radios would need about"), "{e}");
        assert!(e.contains("--max-memory-mb") && !e.contains('\n'), "{e}");
    }
}
