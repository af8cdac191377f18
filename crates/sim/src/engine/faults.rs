//! Faults (`[[faults]]`, docs/model.md "Faults"): each entry starts and
//! ends as an event of the queue, at its exact time, and changes what the
//! medium, the world and the protocols see. A node held down has both
//! radios off, does not move or steer, and its timers do not run; when its
//! fault ends it reboots with a fresh protocol instance. Targets chosen by
//! fraction or role are drawn at the fault's start, from the seed and the
//! state of that moment.

use binc_proto::{ClusterRole, SimTime};
use glam::DVec2;
use rand::seq::SliceRandom;

use super::frame::FrameKind;
use super::{Event, Simulation};
#[cfg(test)]
use crate::config::FaultChannel;
use crate::config::{FaultConfig, FaultKind, FaultRole};
use crate::event::EventClass;
use crate::network::build_protocol;
use crate::rng::{Stream, node_stream, splitmix64};

/// One change a fault made, for faults.csv.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultEvent {
    /// When, s.
    pub time_s: f64,
    /// The fault's index in `[[faults]]`.
    pub fault: u32,
    /// Its kind.
    pub kind: FaultKind,
    /// `start` or `end`.
    pub phase: &'static str,
    /// The node it took or gave back (`None`: the fault is not per node).
    pub node: Option<u32>,
}

/// The faults' state during a run.
pub(super) struct Faults {
    specs: Vec<FaultConfig>,
    /// Per node: how many node-loss faults hold it down.
    down: Vec<u16>,
    /// Per channel, per node: how many radio-loss faults silence it.
    silenced: [Vec<u16>; 2],
    /// Per fault: whether it is active, and the nodes it took.
    active: Vec<bool>,
    /// The nodes each fault took at its start.
    pub targets: Vec<Vec<u32>>,
    /// Per channel: the extra loss probability of the active faults.
    loss: [f64; 2],
    /// Whether a jam is active (read for every reception).
    jam_active: bool,
    /// Per node: the GPS error's standard deviation per axis, m.
    gps_sigma: Vec<f64>,
    /// Changes not yet written.
    pub pending: Vec<FaultEvent>,
}

impl Faults {
    /// No fault active yet, for `n` nodes.
    pub fn new(specs: &[FaultConfig], n: usize) -> Faults {
        Faults {
            specs: specs.to_vec(),
            down: vec![0; n],
            silenced: [vec![0; n], vec![0; n]],
            active: vec![false; specs.len()],
            targets: vec![Vec::new(); specs.len()],
            loss: [0.0; 2],
            jam_active: false,
            gps_sigma: vec![0.0; n],
            pending: Vec::new(),
        }
    }

    /// Whether node `i` is up (no node-loss fault holds it).
    pub fn node_up(&self, i: u32) -> bool {
        self.down[i as usize] == 0
    }

    /// Whether node `i`'s radio on channel `c` may be on.
    pub fn radio_ok(&self, i: u32, c: usize) -> bool {
        self.down[i as usize] == 0 && self.silenced[c][i as usize] == 0
    }

    /// The extra loss probability on channel `c`.
    pub fn extra_loss(&self, c: usize) -> f64 {
        self.loss[c]
    }

    /// Whether a receiver at `at` is inside an active jam of channel `c`.
    pub fn jammed(&self, c: usize, at: DVec2) -> bool {
        self.specs.iter().zip(&self.active).any(|(f, on)| {
            *on && f.kind == FaultKind::Jam
                && f.channel.unwrap_or_default().hits(c)
                && at.distance(DVec2::from(f.center_m.unwrap_or_default())) <= f.radius_m.unwrap_or_default()
        })
    }

    /// Whether any jam is active (a cheap test before [`Faults::jammed`]).
    pub fn any_jam(&self) -> bool {
        self.jam_active
    }

    /// The GPS error of node `i` at `t`: Gaussian, independent per axis and
    /// per microsecond of the clock, a pure function of (seed, node, t).
    pub fn gps_error(&self, seed: u64, i: u32, t: SimTime) -> DVec2 {
        let sigma = self.gps_sigma[i as usize];
        if sigma == 0.0 {
            return DVec2::ZERO;
        }
        let h = splitmix64(seed ^ splitmix64(u64::from(i) ^ splitmix64(t.0 ^ 0x6a09_e667_f3bc_c909)));
        let (a, b) = (splitmix64(h), splitmix64(h ^ 0xbb67_ae85_84ca_a73b));
        // Box-Muller on two uniforms in (0, 1].
        let u = |x: u64| ((x >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
        let r = (-2.0 * u(a).ln()).sqrt() * sigma;
        DVec2::from_angle(std::f64::consts::TAU * u(b)) * r
    }

    fn recompute(&mut self) {
        self.jam_active = self.specs.iter().zip(&self.active).any(|(f, on)| *on && f.kind == FaultKind::Jam);
        self.loss = [0.0; 2];
        for c in 0..2 {
            let keep: f64 = self
                .specs
                .iter()
                .zip(&self.active)
                .filter(|(f, on)| **on && f.kind == FaultKind::PacketLoss && f.channel.unwrap_or_default().hits(c))
                .map(|(f, _)| 1.0 - f.probability.unwrap_or_default())
                .product();
            self.loss[c] = 1.0 - keep;
        }
        self.gps_sigma.iter_mut().for_each(|s| *s = 0.0);
        for (k, f) in self.specs.iter().enumerate() {
            if !self.active[k] || f.kind != FaultKind::GpsError {
                continue;
            }
            let sigma = f.sigma_m.unwrap_or_default();
            for &i in &self.targets[k] {
                let s = &mut self.gps_sigma[i as usize];
                *s = s.hypot(sigma);
            }
        }
    }
}

impl Simulation {
    /// Puts every fault's start and end on the queue.
    pub(super) fn schedule_faults(&mut self) {
        for (k, f) in self.cfg.faults.iter().enumerate() {
            let at = |s: f64| SimTime::ZERO + binc_proto::SimDuration::from_secs_f64(s);
            self.queue.push(at(f.start_s), EventClass::Timer, Event::Fault(k as u32, false));
            if let Some(e) = f.end_s {
                self.queue.push(at(e), EventClass::Timer, Event::Fault(k as u32, true));
            }
        }
    }

    /// Fault `k` starts (`end` false) or ends at `t`.
    pub(super) fn on_fault(&mut self, k: u32, end: bool, t: SimTime) {
        let f = self.cfg.faults[k as usize].clone();
        let ku = k as usize;
        let time_s = t.as_secs_f64();
        let phase = if end { "end" } else { "start" };
        if !end {
            let targets = if f.targets_nodes() { self.fault_targets(k, &f) } else { Vec::new() };
            self.faults.targets[ku] = targets;
            self.faults.active[ku] = true;
        } else {
            self.faults.active[ku] = false;
        }
        let targets = self.faults.targets[ku].clone();
        if targets.is_empty() || !matches!(f.kind, FaultKind::NodeLoss | FaultKind::RadioLoss) {
            self.faults.pending.push(FaultEvent { time_s, fault: k, kind: f.kind, phase, node: None });
        }
        match f.kind {
            FaultKind::NodeLoss => {
                for &i in &targets {
                    let u = i as usize;
                    if end {
                        self.faults.down[u] -= 1;
                        if self.faults.down[u] == 0 {
                            self.reboot(i, t);
                        }
                    } else {
                        self.faults.down[u] += 1;
                        self.world.frozen[u] = true;
                        if f.fall {
                            self.world.present[u] = false;
                        }
                        self.wake[u] = SimTime::NEVER;
                        for c in 0..2 {
                            self.drop_queue(i, c);
                        }
                    }
                    self.refresh_radios(i);
                    self.faults.pending.push(FaultEvent { time_s, fault: k, kind: f.kind, phase, node: Some(i) });
                }
            }
            FaultKind::RadioLoss => {
                let channel = f.channel.unwrap_or_default();
                for &i in &targets {
                    for c in (0..2).filter(|c| channel.hits(*c)) {
                        if end {
                            self.faults.silenced[c][i as usize] -= 1;
                        } else {
                            self.faults.silenced[c][i as usize] += 1;
                            self.drop_queue(i, c);
                        }
                    }
                    self.refresh_radios(i);
                    self.faults.pending.push(FaultEvent { time_s, fault: k, kind: f.kind, phase, node: Some(i) });
                }
            }
            FaultKind::PacketLoss | FaultKind::Jam | FaultKind::GpsError => {}
        }
        self.faults.recompute();
        let lost = f.kind == FaultKind::NodeLoss;
        self.recorder.fault_phase(ku, end, t, &self.faults.targets[ku], lost, &self.traffic.reach_pairs);
    }

    /// Node `i` comes back at `t` with empty protocol state.
    fn reboot(&mut self, i: u32, t: SimTime) {
        let u = i as usize;
        self.protocols[u] = build_protocol(&self.cfg, i);
        self.world.frozen[u] = false;
        self.world.vel[u] = DVec2::ZERO;
        self.wake[u] = SimTime::NEVER;
        self.reschedule(i, t);
    }

    /// Drops every frame queued at (i, c): its radio went off.
    fn drop_queue(&mut self, i: u32, c: usize) {
        let queue = std::mem::take(&mut self.medium.ifaces[i as usize][c].queue);
        for frame in queue {
            match frame.kind {
                FrameKind::Data if frame.taken => {}
                FrameKind::Data => self.traffic.data.dropped_radio_off += 1,
                _ => self.recorder.net.dropped_radio_off += 1,
            }
        }
    }

    /// The nodes fault `k` takes, chosen now among the nodes up.
    fn fault_targets(&self, k: u32, f: &FaultConfig) -> Vec<u32> {
        let n = self.protocols.len() as u32;
        let up: Vec<u32> = (0..n).filter(|i| self.faults.node_up(*i)).collect();
        let mut t: Vec<u32> = if !f.nodes.is_empty() {
            f.nodes.clone()
        } else if let Some(frac) = f.fraction {
            let mut pool = up.clone();
            pool.shuffle(&mut node_stream(self.cfg.seed, k, Stream::Fault));
            let take = ((frac * pool.len() as f64).round() as usize).clamp(1, pool.len().max(1));
            pool.truncate(take);
            pool
        } else if let Some(role) = f.role {
            let views: Vec<_> = up.iter().map(|i| (*i, self.protocols[*i as usize].cluster())).collect();
            match role {
                FaultRole::Heads => views
                    .iter()
                    .filter(|(_, v)| v.is_some_and(|v| v.role == ClusterRole::Head))
                    .map(|(i, _)| *i)
                    .collect(),
                FaultRole::Leaders => {
                    let mut l: Vec<u32> = views
                        .iter()
                        .filter_map(|(_, v)| v.filter(|v| v.role == ClusterRole::Head).and_then(|v| v.leader))
                        .filter(|l| self.faults.node_up(*l))
                        .collect();
                    l.sort_unstable();
                    l.dedup();
                    l
                }
                FaultRole::TopDegree => {
                    let range = self.medium.channels[0].range();
                    let mut deg: Vec<(usize, u32)> = up
                        .iter()
                        .map(|&i| {
                            let mut d = 0usize;
                            self.world.grids[0].for_each_within(self.world.pos[i as usize], range, |j, _, _| {
                                d += usize::from(j != i);
                            });
                            (d, i)
                        })
                        .collect();
                    deg.sort_unstable_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
                    deg.into_iter().take(f.count.unwrap_or(0) as usize).map(|(_, i)| i).collect()
                }
            }
        } else {
            up
        };
        t.sort_unstable();
        t.dedup();
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hit(c: FaultChannel) -> Vec<usize> {
        (0..2).filter(|i| c.hits(*i)).collect()
    }

    #[test]
    fn channels_and_gps_noise() {
        assert_eq!(hit(FaultChannel::Short), vec![0]);
        assert_eq!(hit(FaultChannel::Long), vec![1]);
        assert_eq!(hit(FaultChannel::Both), vec![0, 1]);
        let mut f = Faults::new(&[], 3);
        assert_eq!(f.gps_error(1, 0, SimTime(5)), DVec2::ZERO);
        f.gps_sigma[1] = 10.0;
        // Deterministic, different per node and time, and of the right size:
        // the mean square of each axis over many draws is sigma^2.
        assert_eq!(f.gps_error(1, 1, SimTime(5)), f.gps_error(1, 1, SimTime(5)));
        assert_ne!(f.gps_error(1, 1, SimTime(5)), f.gps_error(1, 1, SimTime(6)));
        let k = 20_000;
        let ms: f64 = (0..k).map(|t| f.gps_error(7, 1, SimTime(t)).x.powi(2)).sum::<f64>() / k as f64;
        assert!((ms - 100.0).abs() < 5.0, "mean square {ms}");
        let mean: f64 = (0..k).map(|t| f.gps_error(7, 1, SimTime(t)).y).sum::<f64>() / k as f64;
        assert!(mean.abs() < 0.3, "mean {mean}");
    }
}
