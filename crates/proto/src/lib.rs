//! Sans-IO protocol state machines for binc.
//!
//! A protocol instance lives inside one UAV. It is driven by two inputs, a
//! received packet (`on_receive`) and a timer expiry (`on_timer`), each with
//! the current simulated time and the node's own kinematic state (its own
//! GPS/INS reading). It answers with packets to transmit and says, through
//! [`Protocol::poll_at`], when it next wants to be woken. It owns no clock,
//! no socket and no global random generator: the simulator drives it, and
//! tests drive it directly.
//!
//! What a protocol learns about other nodes it learns from received bytes
//! only; the [`NeighbourTable`] it builds is what the node's controller sees.

mod beacon;
mod neighbours;
mod seq;
mod time;

pub use beacon::{BeaconParams, BeaconProtocol};
pub use neighbours::{NeighbourReport, NeighbourTable};
pub use seq::seq_newer;
pub use time::{SimDuration, SimTime};

pub use binc_wire::NodeId;
use glam::DVec2;

/// The two radios of a UAV.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Channel {
    /// Short-range channel (d_tr, 200 m by default), every node.
    Short,
    /// Long-range channel (D_tr, 1000 m by default), cluster heads only.
    Long,
}

impl Channel {
    /// Both channels, in index order.
    pub const ALL: [Channel; 2] = [Channel::Short, Channel::Long];

    /// 0 for short, 1 for long.
    pub const fn index(self) -> usize {
        match self {
            Channel::Short => 0,
            Channel::Long => 1,
        }
    }

    /// Lower-case name used in outputs.
    pub const fn name(self) -> &'static str {
        match self {
            Channel::Short => "short",
            Channel::Long => "long",
        }
    }
}

/// A node's own position and velocity, from its own sensors.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kinematics {
    /// Position, m.
    pub position: DVec2,
    /// Velocity, m/s.
    pub velocity: DVec2,
}

/// A packet a protocol asks its node to transmit.
#[derive(Debug, Clone, PartialEq)]
pub struct Outgoing {
    /// Radio to send on.
    pub channel: Channel,
    /// The encoded RFC 3626 packet.
    pub bytes: Vec<u8>,
}

/// Counters a protocol keeps about its own inputs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ProtocolStats {
    /// Received packets that did not parse.
    pub rx_malformed: u64,
    /// Received messages ignored as duplicates or stale.
    pub rx_stale: u64,
}

/// A sans-IO routing/beaconing protocol instance of one node.
pub trait Protocol: Send + Sync {
    /// A timer set through [`Protocol::poll_at`] expired. `now >= poll_at()`.
    fn on_timer(&mut self, now: SimTime, own: &Kinematics, out: &mut Vec<Outgoing>);

    /// A packet arrived on `channel`.
    fn on_receive(&mut self, now: SimTime, channel: Channel, bytes: &[u8], own: &Kinematics, out: &mut Vec<Outgoing>);

    /// The next time this instance wants `on_timer`.
    fn poll_at(&self) -> SimTime;

    /// What this node knows of its neighbours' motion, from received packets.
    fn neighbours(&self) -> &NeighbourTable;

    /// Whether the long-range radio is switched on (cluster heads).
    fn long_channel_enabled(&self) -> bool {
        false
    }

    /// Input counters.
    fn stats(&self) -> ProtocolStats;
}
