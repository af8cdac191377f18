//! How the swarm recovers from each fault (docs/outputs.md, `faults` in
//! summary.json): from the timeseries samples, the time until the
//! survivors outside a cluster are back to their number before the fault
//! (and until none is), until route reachability among the survivors is
//! back near its level before the fault, and until the formations without
//! a leader are back to their number before; and the data packets the
//! fault cost. Clustering churns even without faults (members wait out a
//! head that stepped down), so "before" is the mean of the 30 s before.
//! Reachability "before" a node loss counts only the pairs whose both
//! endpoints survive it: pairs with a lost node, heads most of all, are
//! not what the survivors have to regain.

use std::collections::VecDeque;

use serde::Serialize;

use crate::config::FaultConfig;

/// Reachability counts as recovered once the mean of this many consecutive
/// samples is at least [`RECOVERED_SHARE`] of its level before the fault.
pub const RECOVERY_SAMPLES: usize = 5;
/// The share of the level before the fault that counts as recovered.
pub const RECOVERED_SHARE: f64 = 0.95;
/// The level before a fault is the mean over this window of samples, s.
pub const BEFORE_WINDOW_S: f64 = 30.0;
/// The delivery ratio a fault is judged against is that of the packets
/// originated over this window before it, s.
pub const DELIVERY_WINDOW_S: f64 = 60.0;

/// What one sample says about recovery.
#[derive(Debug, Clone, PartialEq)]
pub struct RecoveryPoint {
    /// When, s.
    pub time_s: f64,
    /// Route reachability among the pairs whose endpoints are both up.
    pub reachability: f64,
    /// Nodes up that are not clustered (in no cluster, or a member whose
    /// head is down or no longer a head); `None` without clusters.
    pub unclustered_survivors: Option<usize>,
    /// Clusters with a head up whose leader is unnamed or down; `None`
    /// without clusters.
    pub leaderless: Option<usize>,
    /// Whether some head names a leader now (protocols that never do have
    /// no leader recovery).
    pub leaders_named: bool,
    /// Bit k: reachability pair k has both endpoints up.
    pub counted: Vec<u64>,
    /// Bit k: reachability pair k has both endpoints up and a route.
    pub reached: Vec<u64>,
}

impl RecoveryPoint {
    /// Reachability among the pairs counted here whose bit in `keep` is set
    /// (`None` if there are none).
    fn reachability_among(&self, keep: &[u64]) -> Option<f64> {
        let ones = |w: &[u64]| w.iter().zip(keep).map(|(a, k)| (a & k).count_ones() as usize).sum::<usize>();
        let counted = ones(&self.counted);
        (counted > 0).then(|| ones(&self.reached) as f64 / counted as f64)
    }
}

/// A bit set of `len` bits from `bit(k)`.
pub fn bits(len: usize, bit: impl Fn(usize) -> bool) -> Vec<u64> {
    let mut w = vec![0u64; len.div_ceil(64)];
    for k in (0..len).filter(|&k| bit(k)) {
        w[k / 64] |= 1 << (k % 64);
    }
    w
}

#[derive(Debug, Clone, Default)]
struct Track {
    start_s: Option<f64>,
    end_s: Option<f64>,
    nodes: usize,
    before: Option<f64>,
    unclustered_before: Option<f64>,
    leaderless_before: Option<f64>,
    all_clustered: Option<f64>,
    /// Reachability samples since it first fell below [`RECOVERED_SHARE`]
    /// of `before` (the last [`RECOVERY_SAMPLES`] of them).
    recent: VecDeque<f64>,
    /// Whether reachability has fallen below [`RECOVERED_SHARE`] of
    /// `before` since the start.
    dipped: bool,
    lowest: Option<f64>,
    /// Samples in the window that judges "after".
    after: VecDeque<(f64, f64)>,
    reclustered: Option<f64>,
    recovered: Option<f64>,
    leaders: Option<f64>,
    saw_leaders: bool,
}

/// Recovery of every fault of a run.
#[derive(Debug, Clone, Default)]
pub struct RecoveryTracker {
    tracks: Vec<Track>,
    /// Samples of the last [`BEFORE_WINDOW_S`].
    history: VecDeque<RecoveryPoint>,
    /// Whether a sample has named a leader yet.
    leaders_seen: bool,
}

impl RecoveryTracker {
    /// A tracker for `faults` faults.
    pub fn new(faults: usize) -> RecoveryTracker {
        RecoveryTracker { tracks: vec![Track::default(); faults], ..Default::default() }
    }

    /// Fault `k` started at `t_s`, acting on `nodes` nodes (none for faults
    /// not per node). `lost`: the fault takes those nodes down, so the
    /// reachability before it counts only the `pairs` (the reachability
    /// pairs, in order) between nodes it leaves up.
    pub fn start(&mut self, k: usize, t_s: f64, nodes: &[u32], lost: bool, pairs: &[(u32, u32)]) {
        let mean = |f: &dyn Fn(&RecoveryPoint) -> Option<f64>| {
            let v: Vec<f64> = self.history.iter().filter_map(f).collect();
            (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
        };
        let before = if lost && !nodes.is_empty() {
            let mut taken = nodes.to_vec();
            taken.sort_unstable();
            let gone = |i: u32| taken.binary_search(&i).is_ok();
            let keep = bits(pairs.len(), |q| !gone(pairs[q].0) && !gone(pairs[q].1));
            mean(&|p| p.reachability_among(&keep))
        } else {
            mean(&|p| Some(p.reachability))
        };
        self.tracks[k] = Track {
            start_s: Some(t_s),
            nodes: nodes.len(),
            before,
            unclustered_before: mean(&|p| p.unclustered_survivors.map(|u| u as f64)),
            leaderless_before: mean(&|p| p.leaderless.map(|u| u as f64)),
            saw_leaders: self.leaders_seen,
            ..Track::default()
        };
    }

    /// Fault `k` ended at `t_s`.
    pub fn end(&mut self, k: usize, t_s: f64) {
        self.tracks[k].end_s = Some(t_s);
    }

    /// Folds in one sample.
    pub fn sample(&mut self, p: &RecoveryPoint) {
        self.history.push_back(p.clone());
        while self.history.front().is_some_and(|q| q.time_s <= p.time_s - BEFORE_WINDOW_S) {
            self.history.pop_front();
        }
        self.leaders_seen |= p.leaders_named;
        for tr in &mut self.tracks {
            let Some(start) = tr.start_s else { continue };
            if p.time_s < start {
                continue;
            }
            if tr.end_s.is_none_or(|e| p.time_s <= e) {
                tr.after.push_back((p.time_s, p.reachability));
                while tr.after.front().is_some_and(|(t, _)| *t <= p.time_s - BEFORE_WINDOW_S) {
                    tr.after.pop_front();
                }
            }
            tr.lowest = Some(tr.lowest.map_or(p.reachability, |l| l.min(p.reachability)));
            let back =
                |now: Option<usize>, before: Option<f64>| now.zip(before).is_some_and(|(n, b)| n as f64 <= b.max(0.0));
            let reclustered = back(p.unclustered_survivors, tr.unclustered_before);
            if tr.reclustered.is_none() && reclustered {
                tr.reclustered = Some(p.time_s - start);
            }
            if tr.all_clustered.is_none() && p.unclustered_survivors == Some(0) {
                tr.all_clustered = Some(p.time_s - start);
            }
            // Leaders count as restored only once the survivors are
            // clustered again (with no cluster, none lacks a leader).
            if tr.leaders.is_none() && tr.saw_leaders && reclustered && back(p.leaderless, tr.leaderless_before) {
                tr.leaders = Some(p.time_s - start);
            }
            // A fault may act late (a loss wears link quality down over
            // several HELLOs): reachability counts as regained only once it
            // has been lost, so the window starts at the first sample below
            // the level.
            if let Some(before) = tr.before
                && !tr.dipped
                && p.reachability < RECOVERED_SHARE * before
            {
                tr.dipped = true;
            }
            if tr.dipped {
                tr.recent.push_back(p.reachability);
            }
            if tr.recent.len() > RECOVERY_SAMPLES {
                tr.recent.pop_front();
            }
            if let Some(before) = tr.before
                && tr.recovered.is_none()
                && tr.recent.len() == RECOVERY_SAMPLES
                && tr.recent.iter().sum::<f64>() / RECOVERY_SAMPLES as f64 >= RECOVERED_SHARE * before
            {
                // The first sample of the window that qualified.
                tr.recovered = Some(p.time_s - start - (RECOVERY_SAMPLES - 1) as f64 * sample_gap(&tr.after));
            }
        }
    }

    /// The `faults` section of summary.json; `by_second[s]` holds the data
    /// packets originated in second s and how many of them were delivered.
    pub fn summary(&self, specs: &[FaultConfig], by_second: &[(u64, u64)], run_end_s: f64) -> Vec<FaultSummary> {
        let window = |a: f64, b: f64| {
            let (lo, hi) = (a.max(0.0).floor() as usize, (b.max(0.0).ceil() as usize).min(by_second.len()));
            by_second.get(lo..hi.max(lo)).unwrap_or(&[]).iter().fold((0, 0), |(s, d), (a, b)| (s + a, d + b))
        };
        specs
            .iter()
            .zip(&self.tracks)
            .enumerate()
            .map(|(k, (f, tr))| {
                let start = tr.start_s.unwrap_or(f.start_s);
                let end = tr.end_s.unwrap_or(run_end_s);
                let (sent, delivered) = window(start, end);
                let (sent_before, delivered_before) = window(start - DELIVERY_WINDOW_S, start);
                let ratio_before = (sent_before > 0).then(|| delivered_before as f64 / sent_before as f64);
                let after = (!tr.after.is_empty())
                    .then(|| tr.after.iter().map(|(_, r)| r).sum::<f64>() / tr.after.len() as f64);
                FaultSummary {
                    index: k as u32,
                    kind: f.kind.name(),
                    start_s: start,
                    end_s: tr.end_s,
                    nodes: tr.nodes,
                    reachability_before: tr.before,
                    reachability_lowest: tr.lowest,
                    reachability_after: after,
                    unclustered_before: tr.unclustered_before,
                    reclustered_after_s: tr.reclustered,
                    all_clustered_after_s: tr.all_clustered,
                    // Never below the level: nothing to regain.
                    reachability_recovered_after_s: if tr.before.is_some() && !tr.dipped {
                        Some(0.0)
                    } else {
                        tr.recovered
                    },
                    leaders_restored_after_s: tr.leaders,
                    data_sent_during: sent,
                    data_delivered_during: delivered,
                    delivery_ratio_before: ratio_before,
                    data_lost: ratio_before.map(|r| ((sent as f64 * r).round() as u64).saturating_sub(delivered)),
                }
            })
            .collect()
    }
}

/// The interval between the last two samples of `w`, s (1 when unknown).
fn sample_gap(w: &VecDeque<(f64, f64)>) -> f64 {
    let n = w.len();
    if n >= 2 { w[n - 1].0 - w[n - 2].0 } else { 1.0 }
}

/// One fault's entry in summary.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultSummary {
    /// Index in `[[faults]]`.
    pub index: u32,
    /// Its kind.
    pub kind: &'static str,
    /// When it started, s.
    pub start_s: f64,
    /// When it ended, s (null: it lasted to the end).
    pub end_s: Option<f64>,
    /// Nodes it took (node and radio loss; the nodes given GPS error).
    pub nodes: usize,
    /// Mean route reachability among survivors over the 30 s before it.
    pub reachability_before: Option<f64>,
    /// The lowest sampled reachability from its start.
    pub reachability_lowest: Option<f64>,
    /// Mean reachability over the last 30 s of the fault (to its end, or
    /// to the end of the run).
    pub reachability_after: Option<f64>,
    /// Mean number of nodes outside a cluster (unclustered, or a member
    /// whose head is down or no longer a head) over the 30 s before it.
    pub unclustered_before: Option<f64>,
    /// From its start until the survivors outside a cluster were no more
    /// than `unclustered_before`, s (null: never, or no clusters).
    pub reclustered_after_s: Option<f64>,
    /// From its start until no survivor was outside a cluster, s (null:
    /// never, or no clusters).
    pub all_clustered_after_s: Option<f64>,
    /// From its start until the mean of 5 consecutive samples of
    /// reachability, taken after it first fell below 95 % of its level
    /// before, was at least 95 % of that level, s (0: it never fell below;
    /// null: never regained).
    pub reachability_recovered_after_s: Option<f64>,
    /// From its start until the survivors were clustered again and the
    /// clusters whose head names no leader up were no more than over the
    /// 30 s before, s (null: never, or a protocol without leaders).
    pub leaders_restored_after_s: Option<f64>,
    /// Data packets originated from its start to its end (or the run's).
    pub data_sent_during: u64,
    /// Of those, delivered.
    pub data_delivered_during: u64,
    /// Delivery ratio of the packets originated in the 60 s before it.
    pub delivery_ratio_before: Option<f64>,
    /// Packets originated during it that the ratio before it would have
    /// delivered, less those delivered (null: no traffic before it).
    pub data_lost: Option<u64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(t: f64, r: f64, unclustered: usize, leaderless: usize) -> RecoveryPoint {
        RecoveryPoint {
            time_s: t,
            reachability: r,
            unclustered_survivors: Some(unclustered),
            leaderless: Some(leaderless),
            leaders_named: true,
            counted: Vec::new(),
            reached: Vec::new(),
        }
    }

    #[test]
    fn recovery_times_from_the_samples() {
        let mut tr = RecoveryTracker::new(1);
        // 0.5 before; the fault at 100 s drops it to 0.1, then it climbs
        // back: 0.48 from 110 s (>= 0.475), reclustered at 104 s, leaders
        // at 106 s.
        for t in 60..100 {
            tr.sample(&point(f64::from(t), 0.5, 0, 0));
        }
        tr.start(0, 100.0, &[1, 2, 3, 4, 5, 6, 7], false, &[]);
        for t in 100..140 {
            let r = if t < 110 { 0.1 } else { 0.48 };
            tr.sample(&point(f64::from(t), r, usize::from(t < 104), usize::from(t < 106)));
        }
        let spec: FaultConfig = toml::from_str("kind = \"node_loss\"\nstart_s = 100\nfraction = 0.3").unwrap();
        // 10 packets a second, 9 delivered before, 5 during.
        let by_second: Vec<(u64, u64)> = (0..140).map(|s| (10, if s < 100 { 9 } else { 5 })).collect();
        let s = &tr.summary(&[spec], &by_second, 140.0)[0];
        assert_eq!(s.nodes, 7);
        assert_eq!(s.reachability_before, Some(0.5));
        assert_eq!(s.reachability_lowest, Some(0.1));
        assert_eq!(s.reclustered_after_s, Some(4.0));
        assert_eq!(s.all_clustered_after_s, Some(4.0));
        assert_eq!(s.leaders_restored_after_s, Some(6.0));
        assert_eq!(s.reachability_recovered_after_s, Some(10.0));
        assert!((s.reachability_after.unwrap() - 0.48).abs() < 1e-12);
        assert_eq!((s.data_sent_during, s.data_delivered_during), (400, 200));
        assert_eq!(s.delivery_ratio_before, Some(0.9));
        assert_eq!(s.data_lost, Some(160));
    }

    #[test]
    fn the_level_before_a_node_loss_counts_only_the_survivors_pairs() {
        // Four pairs; node 9 (in pairs 0 and 1) is lost at 10 s. Before,
        // pairs 0, 1 and 2 had routes and pair 3 did not: 3/4 over every
        // pair, 1/2 over the survivors' pairs 2 and 3.
        let pairs = [(9, 1), (2, 9), (3, 4), (5, 6)];
        let mut p = point(0.0, 0.75, 0, 0);
        p.counted = bits(4, |_| true);
        p.reached = bits(4, |q| q < 3);
        let mut tr = RecoveryTracker::new(2);
        for t in 0..10 {
            p.time_s = f64::from(t);
            tr.sample(&p);
        }
        tr.start(0, 10.0, &[9], true, &pairs);
        // A radio loss leaves node 9 up: every pair still counts.
        tr.start(1, 10.0, &[9], false, &pairs);
        let loss: FaultConfig = toml::from_str("kind = \"node_loss\"\nstart_s = 10\nnodes = [9]").unwrap();
        let radio: FaultConfig =
            toml::from_str("kind = \"radio_loss\"\nstart_s = 10\nnodes = [9]\nchannel = \"long\"").unwrap();
        let s = tr.summary(&[loss, radio], &[], 10.0);
        assert_eq!(s[0].reachability_before, Some(0.5));
        assert_eq!(s[1].reachability_before, Some(0.75));
        assert_eq!((s[0].nodes, s[1].nodes), (1, 1));
    }

    #[test]
    fn a_fault_that_acts_late_is_not_recovered_before_it_acts() {
        // 0.5 before; the fault starts at 30 s but reachability holds for
        // 8 s, is lost from 38 s and never comes back.
        let mut tr = RecoveryTracker::new(2);
        for t in 0..30 {
            tr.sample(&point(f64::from(t), 0.5, 0, 0));
        }
        tr.start(0, 30.0, &[], false, &[]);
        tr.start(1, 30.0, &[], false, &[]);
        for t in 30..100 {
            tr.sample(&point(f64::from(t), if t < 38 { 0.5 } else { 0.01 }, 0, 0));
        }
        let spec: FaultConfig =
            toml::from_str("kind = \"packet_loss\"\nstart_s = 30\nchannel = \"both\"\nprobability = 0.5").unwrap();
        let s = &tr.summary(std::slice::from_ref(&spec), &[], 100.0)[0];
        assert_eq!(s.reachability_recovered_after_s, None, "the first samples after the start are not a recovery");
        // A fault that never costs reachability has nothing to regain.
        let mut tr = RecoveryTracker::new(1);
        for t in 0..30 {
            tr.sample(&point(f64::from(t), 0.5, 0, 0));
        }
        tr.start(0, 30.0, &[], false, &[]);
        for t in 30..100 {
            tr.sample(&point(f64::from(t), 0.49, 0, 0));
        }
        assert_eq!(tr.summary(&[spec], &[], 100.0)[0].reachability_recovered_after_s, Some(0.0));
    }

    #[test]
    fn a_level_never_regained_is_not_recovered() {
        let mut tr = RecoveryTracker::new(1);
        for t in 0..30 {
            tr.sample(&point(f64::from(t), 0.5, 0, 0));
        }
        tr.start(0, 30.0, &[1], false, &[]);
        for t in 30..100 {
            // 0.47 is just under 95 % of 0.5, and one survivor stays out.
            tr.sample(&point(f64::from(t), 0.47, 1, 0));
        }
        let spec: FaultConfig = toml::from_str("kind = \"node_loss\"\nstart_s = 30\nnodes = [1]").unwrap();
        let s = &tr.summary(&[spec], &[], 100.0)[0];
        assert_eq!(s.reachability_recovered_after_s, None);
        assert_eq!(s.reclustered_after_s, None);
        assert_eq!(s.all_clustered_after_s, None);
        assert_eq!(s.leaders_restored_after_s, None, "not while a survivor is out of every cluster");
        assert_eq!(s.data_lost, None, "no traffic before the fault");
    }
}
