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

/// What a chart's spread is, over how many seeds, in words.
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
    let has = |s: Spread| points().any(|q| q.est.spread == s);
    let few = points().filter(|q| q.est.spread == Spread::Range).map(|q| q.est.count);
    let many = points().filter(|q| q.est.spread == Spread::Bootstrap).map(|q| q.est.count);
    let span = |it: &mut dyn Iterator<Item = usize>| {
        let v: Vec<usize> = it.collect();
        seeds(v.iter().copied().min().unwrap_or(0), v.iter().copied().max().unwrap_or(0))
    };
    let mut parts = vec![format!("Mean over {}", seeds(lo, hi))];
    if has(Spread::Bootstrap) {
        parts.push(format!(
            "{mark}: 95 % percentile bootstrap interval of the mean ({RESAMPLES} resamples) over {}",
            span(&mut many.into_iter())
        ));
    }
    if has(Spread::Range) {
        let each = if p.kind == PlotKind::Sweep { "points" } else { "thin lines" };
        parts.push(format!(
            "{mark}: range of {} (fewer than {BOOTSTRAP_MIN_SEEDS}), each seed as {each}",
            span(&mut few.into_iter())
        ));
    }
    if lines.iter().any(|l| !l.raw.is_empty()) {
        parts.push(format!("{ROLLING_S:.0} s rolling mean over the raw samples (faint)"));
    }
    parts.join("; ") + "."
}

#[cfg(test)]
mod tests {
    use super::*;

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
