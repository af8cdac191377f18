//! What a figure draws its values against: which values are shares (their
//! axis stays in [0, 1] and their time series is smoothed), and the
//! footnote that says what a chart's spread is, over how many seeds.

use crate::plot::{Domain, Line};
use crate::spec::{Plot, PlotKind};
use crate::stats::{BOOTSTRAP_MIN_SEEDS, RESAMPLES, ROLLING_S, Spread};

/// Whether a value is a share (route reachability, a connected share, a
/// delivery ratio, a fraction): its panel's axis stays in [0, 1] and its
/// time series is smoothed.
pub fn is_share(key: &str) -> bool {
    let last = key.rsplit('.').next().unwrap_or(key);
    ["reachability", "share", "ratio", "fraction"].iter().any(|w| last.ends_with(w))
}

/// A plot's domain: shares, unless it draws differences or anything else.
pub fn domain(p: &Plot) -> Domain {
    if !p.relative && p.y.iter().all(|y| is_share(y)) { Domain::Share } else { Domain::Real }
}

/// What a chart's spread is, over how many seeds, in words. Where the
/// series differ (10 seeds for most, 2 for an expensive one), each kind of
/// spread names its series.
pub fn spread_note(p: &Plot, lines: &[Line]) -> String {
    let points = || lines.iter().flat_map(|l| &l.points);
    let counts: Vec<usize> = points().map(|q| q.est.count).collect();
    let (lo, hi) = (counts.iter().copied().min().unwrap_or(0), counts.iter().copied().max().unwrap_or(0));
    let seeds = |a: usize, b: usize| match (a, b) {
        (a, b) if a == b => format!("{a} {}", if a == 1 { "seed" } else { "seeds" }),
        (a, b) => format!("{a} to {b} seeds"),
    };
    let mark = if p.kind == PlotKind::Sweep { "bars" } else { "bands" };
    if p.relative {
        return format!("Differences of the means over {}; no interval.", seeds(lo, hi));
    }
    // The series whose points have each kind of spread, with their seeds.
    let group = |s: Spread| {
        let mut names: Vec<&str> = Vec::new();
        let mut n: Vec<usize> = Vec::new();
        for l in lines {
            let here: Vec<usize> = l.points.iter().filter(|q| q.est.spread == s).map(|q| q.est.count).collect();
            if !here.is_empty() {
                if !names.contains(&l.series.as_str()) {
                    names.push(&l.series);
                }
                n.extend(here);
            }
        }
        let span = seeds(n.iter().copied().min().unwrap_or(0), n.iter().copied().max().unwrap_or(0));
        (names, span)
    };
    let (many, many_seeds) = group(Spread::Bootstrap);
    let (few, few_seeds) = group(Spread::Range);
    let each = if p.kind == PlotKind::Sweep { "points" } else { "thin lines" };
    let range = format!("range of {few_seeds} (fewer than {BOOTSTRAP_MIN_SEEDS}), each seed as {each}");
    let mut parts = vec![format!("Mean over {}", seeds(lo, hi))];
    match (many.is_empty(), few.is_empty()) {
        (false, false) => {
            let quoted: Vec<String> = few.iter().map(|n| format!("\"{n}\"")).collect();
            parts.push(format!(
                "{mark}: 95 % percentile bootstrap interval of the mean ({RESAMPLES} resamples) over \
                 {many_seeds}, except {}: {range}",
                quoted.join(", ")
            ));
        }
        (false, true) => parts.push(format!(
            "{mark}: 95 % percentile bootstrap interval of the mean ({RESAMPLES} resamples) over {many_seeds}"
        )),
        (true, false) => parts.push(format!("{mark}: {range}")),
        (true, true) => {}
    }
    if lines.iter().any(|l| !l.raw.is_empty()) {
        parts.push(format!("{ROLLING_S:.0} s rolling mean over the raw samples (faint)"));
    }
    parts.join("; ") + "."
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::Point;
    use crate::stats::estimate;

    fn line(series: &str, seeds: usize) -> Line {
        let values: Vec<f64> = (0..seeds).map(|k| 1.0 + k as f64).collect();
        let points = [520.0, 1000.0].map(|x| Point { x, est: estimate(&values).unwrap() }).to_vec();
        Line {
            label: series.into(),
            series: series.into(),
            scenario: String::new(),
            y: 0,
            n: None,
            points,
            raw: vec![],
        }
    }

    #[test]
    fn the_footnote_names_the_series_with_fewer_seeds_when_they_differ() {
        let p: Plot = toml::from_str("file = \"o\"\nkind = \"sweep\"\ny = [\"overhead\"]").unwrap();
        let mixed = spread_note(&p, &[line("OLSR (both radios)", 2), line("CLSR", 10), line("BINC", 10)]);
        assert_eq!(
            mixed,
            "Mean over 2 to 10 seeds; bars: 95 % percentile bootstrap interval of the mean (2000 resamples) over 10 \
             seeds, except \"OLSR (both radios)\": range of 2 seeds (fewer than 5), each seed as points."
        );
        let same = spread_note(&p, &[line("CLSR", 10), line("BINC", 10)]);
        assert_eq!(
            same,
            "Mean over 10 seeds; bars: 95 % percentile bootstrap interval of the mean (2000 resamples) over 10 seeds."
        );
    }

    #[test]
    fn shares_are_named_by_their_keys() {
        for k in [
            "route_reachability",
            "final_route_connected_share",
            "data.delivery_ratio",
            "data.connected_delivery_ratio",
        ] {
            assert!(is_share(k), "{k}");
        }
        for k in ["overhead_kbps_per_node.total", "clusters", "faults.0.reachability_recovered_after_s", "collisions"] {
            assert!(!is_share(k), "{k}");
        }
    }
}
