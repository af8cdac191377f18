//! `[[faults]]`: failures a scenario injects at exact times (docs/config.md,
//! Faults; docs/model.md, Faults).

use serde::{Deserialize, Serialize};

/// What fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// Nodes stop sending, receiving and moving (or fall, with `fall`);
    /// with `end_s` they reboot then, with empty protocol state.
    NodeLoss,
    /// One channel's radio of the nodes goes silent (neither sends nor
    /// receives); with `end_s` it comes back, protocol state kept.
    RadioLoss,
    /// Every reception on the channel is lost with an extra, independent
    /// probability.
    PacketLoss,
    /// Nothing is received on the channel inside a disk.
    Jam,
    /// Gaussian noise on the positions the nodes report and use.
    GpsError,
}

impl FaultKind {
    /// The name used in the configuration and in faults.csv.
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::NodeLoss => "node_loss",
            FaultKind::RadioLoss => "radio_loss",
            FaultKind::PacketLoss => "packet_loss",
            FaultKind::Jam => "jam",
            FaultKind::GpsError => "gps_error",
        }
    }
}

/// Nodes chosen by their role at the fault's start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultRole {
    /// Every cluster head.
    Heads,
    /// Every formation leader (as the heads named them).
    Leaders,
    /// The `count` nodes of highest degree in the short channel's disk
    /// graph (ties: lower id).
    TopDegree,
}

/// Which channel a fault hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FaultChannel {
    /// The 200 m intra-cluster channel.
    Short,
    /// The 1000 m inter-head channel.
    Long,
    /// Both.
    #[default]
    Both,
}

impl FaultChannel {
    /// Whether the fault hits channel index `c` (0 short, 1 long).
    pub fn hits(self, c: usize) -> bool {
        match self {
            FaultChannel::Short => c == 0,
            FaultChannel::Long => c == 1,
            FaultChannel::Both => true,
        }
    }
}

fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

/// One `[[faults]]` entry. Which keys a kind takes is checked by
/// [`FaultConfig::check`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultConfig {
    /// What fails.
    pub kind: FaultKind,
    /// When the fault starts, s.
    pub start_s: f64,
    /// When it ends, s; omitted: it lasts to the end of the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_s: Option<f64>,
    /// Target: these node ids.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub nodes: Vec<u32>,
    /// Target: this fraction of the nodes up at the start, drawn from the
    /// seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fraction: Option<f64>,
    /// Target: the nodes in this role at the start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub role: Option<FaultRole>,
    /// With `role = "top_degree"`: how many nodes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<u32>,
    /// `node_loss`: the nodes fall (leave the world) instead of hovering
    /// where they failed.
    #[serde(default, skip_serializing_if = "is_default")]
    pub fall: bool,
    /// `radio_loss`, `packet_loss`, `jam`: the channel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channel: Option<FaultChannel>,
    /// `packet_loss`: the extra loss probability of each reception.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probability: Option<f64>,
    /// `jam`: centre of the jammed disk, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_m: Option<[f64; 2]>,
    /// `jam`: radius of the jammed disk, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
    /// `gps_error`: standard deviation of the noise on each axis, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_m: Option<f64>,
}

/// A fault key's value as the user wrote it, or `missing`.
fn written<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or_else(|| "missing".to_string(), |v| v.to_string())
}

impl FaultConfig {
    /// Whether the fault takes a target (`nodes`, `fraction` or `role`).
    pub fn targets_nodes(&self) -> bool {
        matches!(self.kind, FaultKind::NodeLoss | FaultKind::RadioLoss | FaultKind::GpsError)
    }

    /// Checks the keys this kind takes, with `key` the entry's path
    /// (`faults[2]`): `Err((key, value, what is allowed))`.
    pub fn check(&self, key: &str, n: u32, duration_s: f64) -> Result<(), (String, String, String)> {
        let fail = |k: &str, v: String, allowed: &str| Err((format!("{key}.{k}"), v, allowed.to_string()));
        let kind = self.kind.name();
        if !self.start_s.is_finite() || self.start_s < 0.0 || self.start_s > duration_s {
            return fail("start_s", self.start_s.to_string(), "must be within 0 .. sim.duration_s");
        }
        if let Some(e) = self.end_s
            && (!e.is_finite() || e <= self.start_s)
        {
            return fail("end_s", e.to_string(), "must be a finite time after start_s");
        }
        if self.fall && self.end_s.is_some() {
            return fail("end_s", "set".into(), "a node that falls does not come back: drop end_s or fall");
        }
        // Keys of other kinds.
        let stray: [(&str, bool, bool); 9] = [
            ("nodes", !self.nodes.is_empty(), self.targets_nodes()),
            ("fraction", self.fraction.is_some(), self.targets_nodes()),
            ("role", self.role.is_some(), self.targets_nodes()),
            ("count", self.count.is_some(), self.role == Some(FaultRole::TopDegree)),
            ("fall", self.fall, self.kind == FaultKind::NodeLoss),
            (
                "channel",
                self.channel.is_some(),
                matches!(self.kind, FaultKind::RadioLoss | FaultKind::PacketLoss | FaultKind::Jam),
            ),
            ("probability", self.probability.is_some(), self.kind == FaultKind::PacketLoss),
            ("center_m", self.center_m.is_some(), self.kind == FaultKind::Jam),
            ("radius_m", self.radius_m.is_some(), self.kind == FaultKind::Jam),
        ];
        for (k, given, allowed) in stray {
            if given && !allowed {
                return fail(k, "set".into(), &format!("is not a key of a {kind} fault"));
            }
        }
        if self.sigma_m.is_some() && self.kind != FaultKind::GpsError {
            return fail("sigma_m", "set".into(), &format!("is not a key of a {kind} fault"));
        }
        let targets = usize::from(!self.nodes.is_empty())
            + usize::from(self.fraction.is_some())
            + usize::from(self.role.is_some());
        match self.kind {
            FaultKind::NodeLoss | FaultKind::RadioLoss if targets != 1 => {
                return fail("nodes", format!("{targets} targets"), "give exactly one of nodes, fraction or role");
            }
            FaultKind::GpsError if targets > 1 => {
                return fail(
                    "nodes",
                    format!("{targets} targets"),
                    "give at most one of nodes, fraction or role (none: every node)",
                );
            }
            _ => {}
        }
        if let Some(&bad) = self.nodes.iter().find(|&&i| i >= n) {
            return fail("nodes", bad.to_string(), &format!("node ids must be below swarm.n = {n}"));
        }
        if let Some(f) = self.fraction
            && !(f > 0.0 && f <= 1.0)
        {
            return fail("fraction", f.to_string(), "must be in (0, 1]");
        }
        if self.role == Some(FaultRole::TopDegree) && self.count.is_none_or(|c| c < 1) {
            return fail("count", written(self.count), "role = \"top_degree\" needs count >= 1");
        }
        match self.kind {
            FaultKind::PacketLoss if !self.probability.is_some_and(|p| p > 0.0 && p <= 1.0) => {
                fail("probability", written(self.probability), "a packet_loss fault needs probability in (0, 1]")
            }
            FaultKind::Jam if !self.radius_m.is_some_and(|r| r.is_finite() && r > 0.0) => {
                fail("radius_m", written(self.radius_m), "a jam fault needs a finite radius_m > 0")
            }
            FaultKind::Jam if !self.center_m.is_some_and(|c| c.iter().all(|v| v.is_finite())) => fail(
                "center_m",
                written(self.center_m.map(|[x, y]| format!("[{x}, {y}]"))),
                "a jam fault needs center_m = [x, y]",
            ),
            FaultKind::GpsError if !self.sigma_m.is_some_and(|s| s.is_finite() && s > 0.0) => {
                fail("sigma_m", written(self.sigma_m), "a gps_error fault needs a finite sigma_m > 0")
            }
            _ => Ok(()),
        }
    }
}
