//! The scenario configuration: every parameter of a run, with the paper's
//! values (Table I) as defaults.
//!
//! A configuration is resolved in layers: the built-in scenario named by the
//! top-level `scenario` key (or `--scenario`), then a TOML file, then
//! `--set key=value` overrides. Key names are stable: scripts and later
//! protocols rely on them. docs/config.md documents every key.

mod faults;
mod load;
mod validate;

pub use faults::{FaultChannel, FaultConfig, FaultKind, FaultRole};
pub(crate) use load::printable;
pub use load::{ConfigError, Overrides};

use binc_control::pigeon::PigeonParams;
use binc_control::starling::StarlingParams;
use binc_control::{BoidsParams, FormationParams};
use binc_proto::{BincParams, OlsrTiming};
use serde::{Deserialize, Serialize};

/// A complete, resolved configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Built-in scenario these defaults came from: `straight` or `obstacle`.
    pub scenario: ScenarioKind,
    /// Master seed; every random stream derives from (seed, node id, purpose).
    pub seed: u64,
    /// Time settings.
    pub sim: SimConfig,
    /// The UAVs and their motion limits.
    pub swarm: SwarmConfig,
    /// Where the swarm flies.
    pub mission: MissionConfig,
    /// The circular obstacle of the obstacle-avoidance scenario.
    pub obstacle: ObstacleConfig,
    /// On-board sensors.
    pub sensing: SensingConfig,
    /// The two radio channels.
    pub radio: RadioConfig,
    /// Routing / beaconing protocol.
    pub network: NetworkConfig,
    /// Data traffic.
    pub traffic: TrafficConfig,
    /// Formation control.
    pub control: ControlConfig,
    /// What is recorded.
    pub output: OutputConfig,
    /// Failures injected during the run (`[[faults]]`), in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultConfig>,
}

/// The built-in scenarios.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioKind {
    /// Fly to a far destination on the right.
    Straight,
    /// Fly to the same destination past a circular obstacle.
    Obstacle,
}

impl ScenarioKind {
    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::Straight => "straight",
            ScenarioKind::Obstacle => "obstacle",
        }
    }

    /// Parses a scenario name.
    pub fn from_name(s: &str) -> Option<ScenarioKind> {
        match s {
            "straight" => Some(ScenarioKind::Straight),
            "obstacle" => Some(ScenarioKind::Obstacle),
            _ => None,
        }
    }
}

/// `[sim]`: time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// Simulated duration, s. Default 300 (straight) or 1200 (obstacle).
    pub duration_s: f64,
    /// Control step dt, s. Default 0.1.
    pub dt_s: f64,
}

/// How nodes move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mobility {
    /// The controller flies every node.
    Controlled,
    /// Nodes stay where they start (controller off), for protocol tests.
    Static,
    /// Nodes keep their initial velocity (controller off): scripted motion
    /// from `positions_file` rows `x,y,vx,vy`, for protocol tests.
    Ballistic,
}

/// Initial velocities of placed nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialVelocity {
    /// Every node starts at rest (the paper's setup).
    Zero,
    /// Uniformly random direction, speed uniform in [0, initial_speed_mps].
    Random,
}

/// `[swarm]`: the UAVs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwarmConfig {
    /// Number of UAVs N. Default 520.
    pub n: u32,
    /// Side of the square the UAVs start in, m. Default 6000 (the paper's 60000 leaves no network; docs/model.md,
    /// "Deployment").
    pub area_side_m: f64,
    /// Centre of that square, m. Default [0, 0].
    pub area_center_m: [f64; 2],
    /// CSV of initial `x,y[,vx,vy]` rows (m, m/s), one per UAV; "" to place
    /// at random. Default "".
    pub positions_file: String,
    /// `controlled` or `static`. Default controlled.
    pub mobility: Mobility,
    /// `zero` or `random`. Default zero.
    pub initial_velocity: InitialVelocity,
    /// Largest initial speed when `initial_velocity = "random"`, m/s. Default 20.
    pub initial_speed_mps: f64,
    /// Speed limit v_max, m/s. Default 20 (Table I).
    pub v_max_mps: f64,
    /// Acceleration limit, m/s^2. Default 5.
    pub a_max_mps2: f64,
    /// Two UAVs closer than this count as a collision, m. Default 5.
    pub safety_distance_m: f64,
}

/// `[mission]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionConfig {
    /// Destination of the swarm, m. Default [100000, 0]: far to the right.
    pub destination_m: [f64; 2],
}

/// `[obstacle]`: one circular obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleConfig {
    /// Whether the obstacle exists. Default false (straight), true (obstacle).
    pub enabled: bool,
    /// Centre P_obs, m. Default [14000, 0].
    pub center_m: [f64; 2],
    /// Radius of the obstacle body, m; intrusions are measured against it.
    /// Default 5400.
    pub radius_m: f64,
    /// Avoidance radius R_obs around the centre used by BINC's evasion
    /// pattern and its leaders' route around the obstacle, m. Default 6400:
    /// the body plus the sensing range (with R_obs equal to the body, evasion
    /// begins only once a formation touches it; docs/model.md, "BINC
    /// control").
    pub avoid_radius_m: f64,
}

/// `[sensing]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensingConfig {
    /// A UAV senses an obstacle whose edge is within this distance, m.
    /// Default 1000.
    pub obstacle_range_m: f64,
    /// A UAV's own proximity sensor (radar, vision) sees the position and
    /// velocity of every other UAV within this distance, m; only BINC
    /// control's collision guard reads it. 0 disables it. Default 100: a UAV at v_max = 20 m/s braking at a_max = 5 m/s^2 needs 40 m, plus the 20 m keep-out distance, to stop short of one that hovers.
    pub proximity_range_m: f64,
}

/// Link model of a channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkModel {
    /// Link iff distance <= range.
    Disk,
    /// Friis path loss with Gamma small-scale fading against a sensitivity
    /// that makes the fading-free range equal `range_m`.
    Fading,
}

/// `[radio.short]` and `[radio.long]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelConfig {
    /// `disk` or `fading`. Default fading.
    pub model: LinkModel,
    /// Fading-free range, m. Default 200 (short, d_tr) and 1000 (long, D_tr).
    pub range_m: f64,
    /// Bit rate for airtime, bit/s. Default 2e6.
    pub bitrate_bps: f64,
    /// Bytes added to every packet for airtime (IPv4 20 + UDP 8 + 802.11
    /// MAC header and FCS 28). Not counted as protocol overhead. Default 56.
    pub frame_overhead_bytes: u32,
    /// Shape m of the Gamma fading |h|^2 ~ Gamma(m, 1/m). Default 2.
    pub fading_m: f64,
    /// Receivers are only tried where the reception probability is at least
    /// this (bounds the neighbour search). Default 1e-6.
    pub fading_min_probability: f64,
    /// With `radio.mac = "csma"`: a node senses the medium busy while a
    /// transmission is on air within this many times `range_m` of it.
    /// Default 2 (ns-2's 250 m reception and 550 m carrier-sense ranges
    /// are the usual convention).
    pub carrier_sense_factor: f64,
}

/// `radio.mac`: the medium access of both channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MacKind {
    /// No medium access control: a queued frame goes on air at once (the
    /// behaviour of binc before the MAC), data frames retried
    /// `traffic.link_retries` times on an idealised acknowledgement.
    None,
    /// IEEE 802.11 DCF: carrier sense, DIFS, slotted binary exponential
    /// backoff, acknowledged and retried unicast ([`DcfConfig`]).
    Csma,
}

impl MacKind {
    /// The name used in files.
    pub fn name(self) -> &'static str {
        match self {
            MacKind::None => "none",
            MacKind::Csma => "csma",
        }
    }
}

/// `[radio.dcf]`: the IEEE 802.11 DCF of `radio.mac = "csma"`, with the
/// HR/DSSS PHY's values (802.11-2020 Table 16-4) as defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DcfConfig {
    /// aSlotTime, us. Default 20.
    pub slot_us: u32,
    /// aSIFSTime, us. Default 10. DIFS = SIFS + 2 slots (50 us).
    pub sifs_us: u32,
    /// aCWmin, slots. Default 31.
    pub cw_min: u32,
    /// aCWmax, slots. Default 1023.
    pub cw_max: u32,
    /// Transmissions of a unicast frame after the first before it is
    /// dropped (dot11ShortRetryLimit). Default 7.
    pub retry_limit: u8,
    /// PLCP preamble and header of every frame, us (long preamble:
    /// 144 + 48). Default 192.
    pub preamble_us: u32,
    /// An ACK frame's MAC bytes (frame control, duration, receiver
    /// address, FCS). Default 14.
    pub ack_bytes: u32,
    /// Frames an interface queue holds; a frame arriving at a full queue
    /// is dropped. Default 50 (ns-2's interface queue).
    pub queue_frames: u32,
}

impl Default for DcfConfig {
    fn default() -> Self {
        DcfConfig {
            slot_us: 20,
            sifs_us: 10,
            cw_min: 31,
            cw_max: 1023,
            retry_limit: 7,
            preamble_us: 192,
            ack_bytes: 14,
            queue_frames: 50,
        }
    }
}

/// `[radio]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadioConfig {
    /// A receiver hearing two overlapping packets on a channel loses both.
    /// Default true.
    pub collisions: bool,
    /// A node cannot receive on a channel while it transmits on it.
    /// Default true.
    pub half_duplex: bool,
    /// Medium access on both channels. Default csma.
    pub mac: MacKind,
    /// The DCF's timing and limits (with `mac = "csma"`).
    pub dcf: DcfConfig,
    /// The short channel.
    pub short: ChannelConfig,
    /// The long channel.
    pub long: ChannelConfig,
}

/// Routing / beaconing protocols.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProtocolKind {
    /// Position/velocity state beacon every T_HELLO.
    Beacon,
    /// Flat RFC 3626 OLSR on the short channel, with a BEACON for control
    /// data in every HELLO packet.
    Olsr,
    /// BINC: two-hop clusters, fused messages, hierarchical routing.
    Binc,
    /// HOLSR-style baseline: BINC's hierarchy with plain HELLOs, separate
    /// cluster messages and BEACONs for control data.
    Holsr,
    /// CLSR-style baseline: one channel; heads and gateways form the
    /// backbone between clusters.
    Clsr,
}

/// `[network]`: protocol choice and the Table I message periods.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkConfig {
    /// Protocol. Default binc.
    pub protocol: ProtocolKind,
    /// T_HELLO, s (also the beacon period). Default 2.
    pub hello_interval_s: f64,
    /// T_C-HELLO, s. Default 2.
    pub c_hello_interval_s: f64,
    /// T_TC, s. Default 5.
    pub tc_interval_s: f64,
    /// T_HTC, s. Default 5.
    pub htc_interval_s: f64,
    /// Triggered HTCs, s: 0 sends them only every T_HTC (the paper); above
    /// 0, a head whose backbone links or members changed also sends one at
    /// its next HELLO round, at most once per this interval. Default 0.
    /// Written to config.toml only when set, so that runs without it keep
    /// their reproduction ids.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub htc_trigger_s: f64,
    /// How a member keeps the two-hop bound (BINC, HOLSR, CLSR): `paper`
    /// (a CMN from any transmitter counts; a member leaves after
    /// MAX_WAITING_TIME without one), `symmetric` (a CMN counts only over
    /// a symmetric link) or `links` (that, and a member whose head left
    /// its 2-hop set leaves at once). Default links (measured better than
    /// the paper's rule: docs/model.md, BINC networking).
    pub binc_membership: MembershipMode,
    /// Where a head takes HTCs from (BINC, HOLSR): `paper` (only from a
    /// symmetric long-channel neighbour, RFC 3626's rule for TCs) or
    /// `heard` (from any neighbour it hears). Default paper. Written to
    /// config.toml only when not `paper`.
    #[serde(default, skip_serializing_if = "DirectoryMode::is_paper")]
    pub binc_directory: DirectoryMode,
    /// Levels of the hierarchy (BINC, HOLSR): 2, the paper's, or 3, where
    /// the heads cluster again among themselves, HTCs stay inside those
    /// tier clusters and tier heads keep the swarm's directory
    /// (docs/model.md, Recursive hierarchy). Default 2. Written to
    /// config.toml only when not 2.
    #[serde(default = "two_levels", skip_serializing_if = "is_two_levels")]
    pub binc_levels: u8,
    /// T_CMN, s. Default 2.
    pub cmn_interval_s: f64,
    /// T_MWT, MAX_WAITING_TIME, s. Default 10.
    pub max_waiting_time_s: f64,
    /// Validity of a neighbour's report, s (RFC 3626 NEIGHB_HOLD_TIME).
    /// Default 6.
    pub neighbour_hold_s: f64,
    /// Largest jitter subtracted from each periodic emission, as a fraction
    /// of the period (RFC 3626 section 3.5 MAXJITTER). Default 0.25.
    pub max_jitter_fraction: f64,
    /// Validity of TC information, s (RFC 3626 TOP_HOLD_TIME = 3 x TC
    /// interval). Default 15.
    pub topology_hold_s: f64,
    /// Validity of duplicate-set entries, s (RFC 3626 DUP_HOLD_TIME).
    /// Default 30.
    pub duplicate_hold_s: f64,
    /// Willingness advertised in HELLOs, 0 (never) to 7 (always). Default 3.
    pub willingness: u8,
    /// The radios flat OLSR runs on (`network.protocol = "olsr"`): `short`,
    /// `long`, or `both` (an interface on each). Default short.
    pub olsr_interfaces: OlsrInterfaces,
    /// RFC 3626 section 14 link hysteresis in every protocol's link
    /// sensing: `off`, `on`, or `auto` (on for each channel whose model is
    /// `fading`). Default auto.
    pub link_hysteresis: HysteresisMode,
    /// HYST_THRESHOLD_HIGH. Default 0.8.
    pub hyst_threshold_high: f64,
    /// HYST_THRESHOLD_LOW. Default 0.3.
    pub hyst_threshold_low: f64,
    /// HYST_SCALING. Default 0.25 (RFC 3626 suggests 0.5; under fading
    /// 0.25 is measured better for every protocol: docs/model.md, Link
    /// hysteresis).
    pub hyst_scaling: f64,
}

/// `network.olsr_interfaces`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OlsrInterfaces {
    /// One interface on the short radio (200 m).
    Short,
    /// One interface on the long radio (1000 m).
    Long,
    /// One interface on each radio, with two addresses and MID messages
    /// (RFC 3626 section 5).
    Both,
}

/// `network.binc_membership`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MembershipMode {
    /// The paper's: the CMN's TTL of 2 is the bound.
    Paper,
    /// CMNs only over symmetric links.
    Symmetric,
    /// That, and leaving once the head is beyond two links (the default).
    Links,
}

/// `network.binc_directory`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DirectoryMode {
    /// HTCs only from symmetric neighbours.
    #[default]
    Paper,
    /// HTCs from any neighbour heard.
    Heard,
}

impl DirectoryMode {
    fn is_paper(&self) -> bool {
        *self == DirectoryMode::Paper
    }
}

/// `network.link_hysteresis`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HysteresisMode {
    /// No hysteresis: one HELLO heard each way makes a link symmetric.
    Off,
    /// Hysteresis on both channels.
    On,
    /// Hysteresis on each channel whose link model is `fading`.
    Auto,
}

/// `[traffic]`: constant-bit-rate data flows between random node pairs,
/// routed hop by hop from the protocol's routing tables.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrafficConfig {
    /// Number of flows; 0 for no data traffic. Default 20.
    pub flows: u32,
    /// Packets per second of each flow. Default 1.
    pub rate_pps: f64,
    /// Payload bytes per packet (after the 24-byte data header). Default 64.
    pub packet_bytes: u32,
    /// When the flows start, s (after routes have formed). Default 30.
    pub start_s: f64,
    /// Initial TTL of data packets. Default 64.
    pub ttl: u8,
    /// Retransmissions of a unicast frame its next hop did not receive
    /// (idealised link-layer ARQ). Default 3.
    pub link_retries: u8,
}

/// Formation control algorithms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlAlgorithm {
    /// Reynolds' Boids with migration and obstacle avoidance.
    Boids,
    /// BINC: pigeon-like formations, starling-like between them (needs
    /// `network.protocol = "binc"`).
    Binc,
}

/// `[control]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlConfig {
    /// Algorithm. Default binc; it follows the protocol when a later layer
    /// than the one that set it (the defaults, a file, a `--set`) sets
    /// `network.protocol` to another protocol than binc: then boids.
    pub algorithm: ControlAlgorithm,
    /// Boids weights and radii.
    pub boids: BoidsParams,
    /// Gains of the BINC controller (leader migration, F_m).
    pub binc: FormationParams,
    /// Pigeon-like intra-formation parameters (Table I).
    pub pigeon: PigeonParams,
    /// Starling-like inter-formation parameters (Table I).
    pub starling: StarlingParams,
}

/// Whether an optional interval is unset (serde: such keys are left out of
/// config.toml).
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn two_levels() -> u8 {
    2
}

fn is_two_levels(v: &u8) -> bool {
    *v == 2
}

/// `[output]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Interval between timeseries.csv rows, s. Default 1.
    pub sample_interval_s: f64,
    /// Interval between trajectories.csv snapshots, s; 0 disables. Default 5.
    pub trajectory_interval_s: f64,
    /// Interval between links.csv snapshots (taken with the trajectory
    /// snapshot due then), s; 0 disables. Default 0. Written to config.toml
    /// only when set, so that runs without links keep their reproduction
    /// ids.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub links_interval_s: f64,
    /// Ordered node pairs on which route reachability is measured at each
    /// sample. Default 256.
    pub reachability_pairs: u32,
    /// A hop counts towards route reachability (and towards the connected
    /// share) only where the channel model's reception probability at that
    /// moment is at least this. Default 0.5.
    pub reach_min_link_probability: f64,
    /// A run whose trajectories.csv and timeseries.csv would exceed this
    /// size is refused before it starts, MB. Default 2000.
    pub max_output_mb: f64,
}

impl Config {
    /// The built-in defaults of a scenario.
    pub fn builtin(kind: ScenarioKind) -> Config {
        let channel = |range_m| ChannelConfig {
            model: LinkModel::Fading,
            range_m,
            bitrate_bps: 2e6,
            frame_overhead_bytes: 56,
            fading_m: 2.0,
            fading_min_probability: 1e-6,
            carrier_sense_factor: 2.0,
        };
        let obstacle = kind == ScenarioKind::Obstacle;
        Config {
            scenario: kind,
            seed: 1,
            sim: SimConfig { duration_s: if obstacle { 1200.0 } else { 300.0 }, dt_s: 0.1 },
            swarm: SwarmConfig {
                n: 520,
                area_side_m: 6000.0,
                area_center_m: [0.0, 0.0],
                positions_file: String::new(),
                mobility: Mobility::Controlled,
                initial_velocity: InitialVelocity::Zero,
                initial_speed_mps: 20.0,
                v_max_mps: 20.0,
                a_max_mps2: 5.0,
                safety_distance_m: 5.0,
            },
            mission: MissionConfig { destination_m: [100_000.0, 0.0] },
            obstacle: ObstacleConfig {
                enabled: obstacle,
                center_m: [14_000.0, 0.0],
                radius_m: 5400.0,
                avoid_radius_m: 6400.0,
            },
            sensing: SensingConfig { obstacle_range_m: 1000.0, proximity_range_m: 100.0 },
            radio: RadioConfig {
                collisions: true,
                half_duplex: true,
                mac: MacKind::Csma,
                dcf: DcfConfig::default(),
                short: channel(200.0),
                long: channel(1000.0),
            },
            network: {
                // The protocol crate's defaults, in seconds: defined once.
                let t = OlsrTiming::default();
                let b = BincParams::default();
                NetworkConfig {
                    protocol: ProtocolKind::Binc,
                    hello_interval_s: t.hello_interval.as_secs_f64(),
                    c_hello_interval_s: b.c_hello_interval.as_secs_f64(),
                    tc_interval_s: t.tc_interval.as_secs_f64(),
                    htc_interval_s: b.htc_interval.as_secs_f64(),
                    htc_trigger_s: 0.0,
                    binc_membership: MembershipMode::Links,
                    binc_directory: DirectoryMode::Paper,
                    binc_levels: 2,
                    cmn_interval_s: b.cmn_interval.as_secs_f64(),
                    max_waiting_time_s: b.max_waiting_time.as_secs_f64(),
                    neighbour_hold_s: t.neighb_hold.as_secs_f64(),
                    max_jitter_fraction: t.max_jitter.as_secs_f64() / t.hello_interval.as_secs_f64(),
                    topology_hold_s: t.top_hold.as_secs_f64(),
                    duplicate_hold_s: t.dup_hold.as_secs_f64(),
                    willingness: t.willingness,
                    olsr_interfaces: OlsrInterfaces::Short,
                    link_hysteresis: HysteresisMode::Auto,
                    hyst_threshold_high: 0.8,
                    hyst_threshold_low: 0.3,
                    hyst_scaling: 0.25,
                }
            },
            traffic: TrafficConfig {
                flows: 20,
                rate_pps: 1.0,
                packet_bytes: 64,
                start_s: 30.0,
                ttl: 64,
                link_retries: 3,
            },
            control: ControlConfig {
                algorithm: ControlAlgorithm::Binc,
                boids: BoidsParams::default(),
                binc: FormationParams::default(),
                pigeon: PigeonParams::default(),
                starling: StarlingParams::default(),
            },
            output: OutputConfig {
                sample_interval_s: 1.0,
                trajectory_interval_s: 5.0,
                links_interval_s: 0.0,
                reachability_pairs: 256,
                reach_min_link_probability: 0.5,
                max_output_mb: 2000.0,
            },
            faults: Vec::new(),
        }
    }

    /// Sets `network.protocol` as a later layer than the controller's
    /// would (docs/config.md, `control.algorithm`): with another protocol
    /// than binc, BINC control becomes Boids.
    pub fn set_protocol(&mut self, protocol: ProtocolKind) {
        self.network.protocol = protocol;
        if protocol != ProtocolKind::Binc && self.control.algorithm == ControlAlgorithm::Binc {
            self.control.algorithm = ControlAlgorithm::Boids;
        }
    }

    /// The configuration as TOML, every key present.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a configuration always serialises")
    }
}
