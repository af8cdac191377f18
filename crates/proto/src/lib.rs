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
pub mod binc;
pub mod law;
mod motion;
mod neighbours;
pub mod olsr;
mod received;
mod seq;
#[cfg(test)]
mod testnet;
mod time;

pub use beacon::BeaconProtocol;
pub use binc::{Binc, BincParams};
pub use motion::{BeaconOutcome, beacon_body};
pub use neighbours::{NeighbourReport, NeighbourTable};
pub use olsr::{Olsr, OlsrParams, OlsrTiming};
pub use received::{Incoming, IncomingBody, IncomingMessages, ReceivedMessages, incoming_messages, received_messages};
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
    /// The obstacle the node's own sensor sees, if any, with the avoidance
    /// radius R_obs around its centre.
    pub hazard: Option<law::Hazard>,
}

/// A packet as the receiving node's stack hands it to the protocol.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received<'a> {
    /// Radio it arrived on.
    pub channel: Channel,
    /// The transmitting node (the IP source address a real OLSR daemon
    /// reads off the datagram).
    pub source: NodeId,
    /// The RFC 3626 packet.
    pub bytes: &'a [u8],
}

/// A packet a protocol asks its node to transmit.
#[derive(Debug, Clone, PartialEq)]
pub struct Outgoing {
    /// Radio to send on.
    pub channel: Channel,
    /// The encoded RFC 3626 packet.
    pub bytes: Vec<u8>,
}

/// Where a data packet goes next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NextHop {
    /// The neighbour that receives it.
    pub node: NodeId,
    /// The radio to send it on.
    pub channel: Channel,
}

/// Why a clustered protocol's node has no route to a destination.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoRouteCause {
    /// A head (or a node that keeps the backbone view) knows no cluster
    /// for the destination: it is in no member list it has received,
    /// though a valid list from the destination's own head is held (the
    /// list predates the destination's joining).
    DestinationNotInItsHeadsList,
    /// The same, and no valid list from the destination's own head is
    /// held (that head's HTCs have not arrived, or the destination is in
    /// no cluster).
    NoListFromDestinationsHead,
    /// The destination's head is known but not reachable over the
    /// backbone topology the node knows.
    DestinationHeadUnreachable,
    /// A member has no route to its own head.
    OwnHeadUnreachable,
    /// A member's head stepped down and the head it names is not reachable.
    HeadSteppedDown,
    /// The node is in no cluster and the destination is not within its
    /// 2-hop neighbourhood.
    Unclustered,
}

/// A node's role in a cluster hierarchy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ClusterRole {
    /// Not in a cluster.
    Unclustered,
    /// A cluster member.
    Member,
    /// A cluster head.
    Head,
}

/// What a clustered protocol reports about its node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterView {
    /// The role.
    pub role: ClusterRole,
    /// The cluster head (the node itself for a head).
    pub head: Option<NodeId>,
    /// Hops to the head as the node believes (0 for a head).
    pub hops: u8,
    /// Unclustered: when its current clustering round began; member: when
    /// it last heard its head's CMN; head: when it was elected.
    pub since: SimTime,
    /// The formation leader, as the head named it.
    pub leader: Option<NodeId>,
    /// Social level: hops from the leader (255 unassigned).
    pub level: u8,
    /// The group force F_m the node's head computed, m/s^2 (zero when
    /// none is known).
    pub group_force: glam::DVec2,
    /// A head's starling-like pattern at its last CMN (`None` for members,
    /// and for heads that have not decided yet).
    pub pattern: Option<law::Pattern>,
}

impl ClusterView {
    /// The view of a node in no cluster, in a round that began at `since`.
    pub fn unclustered(since: SimTime) -> ClusterView {
        ClusterView {
            role: ClusterRole::Unclustered,
            head: None,
            hops: u8::MAX,
            since,
            leader: None,
            level: u8::MAX,
            group_force: glam::DVec2::ZERO,
            pattern: None,
        }
    }
}

/// One routing table entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Route {
    /// Destination node.
    pub destination: NodeId,
    /// Neighbour to send to.
    pub next_hop: NodeId,
    /// Hops to the destination.
    pub hops: u32,
}

/// A node's routing state.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RoutingSnapshot {
    /// Its MPR set, by increasing id.
    pub mprs: Vec<NodeId>,
    /// Its routing table, by increasing destination.
    pub routes: Vec<Route>,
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

    /// A packet arrived.
    fn on_receive(&mut self, now: SimTime, rx: Received<'_>, own: &Kinematics, out: &mut Vec<Outgoing>);

    /// The next time this instance wants `on_timer`.
    fn poll_at(&self) -> SimTime;

    /// What this node knows of its neighbours' motion, from received packets.
    fn neighbours(&self) -> &NeighbourTable;

    /// Whether the long-range radio is switched on (cluster heads).
    fn long_channel_enabled(&self) -> bool {
        false
    }

    /// The neighbour to hand a data packet for `dest` to, and on which
    /// radio; `None` if there is no route. Protocols without routing have
    /// none.
    fn next_hop(&mut self, _now: SimTime, _dest: NodeId) -> Option<NextHop> {
        None
    }

    /// The head of the node's tier cluster, for a head in a hierarchy of
    /// more than two levels that is in one.
    fn tier_head(&self) -> Option<NodeId> {
        None
    }

    /// Whether the node is a head in a hierarchy of more than two levels.
    fn tiered(&self) -> bool {
        false
    }

    /// [`Protocol::next_hop`] for a packet that carries a waypoint: a node
    /// it must reach first, set and cleared by the protocol (BINC with more
    /// than two levels; docs/messages.md, Data packets). Without one the
    /// protocol routes as `next_hop` does.
    fn next_hop_via(&mut self, now: SimTime, dest: NodeId, _via: &mut Option<NodeId>) -> Option<NextHop> {
        self.next_hop(now, dest)
    }

    /// The routing state for inspection (`--dump-routing`): MPR set and
    /// routing table.
    fn routing_snapshot(&mut self, _now: SimTime) -> RoutingSnapshot {
        RoutingSnapshot::default()
    }

    /// The node's place in a cluster hierarchy, for protocols that have one.
    fn cluster(&self) -> Option<ClusterView> {
        None
    }

    /// Why `next_hop_via(now, dest, via)` has no route, for protocols with
    /// a hierarchy (inspection: the reachability metric explains its
    /// shortfall with it); `via` is the packet's waypoint, left as it is.
    /// `dest_head` is the head the destination itself believes it has,
    /// which the inspection may compare with what this node knows; routing
    /// never sees it. `None`: not known, or there is a route.
    fn no_route_cause(
        &mut self,
        _now: SimTime,
        _dest: NodeId,
        _via: Option<NodeId>,
        _dest_head: Option<NodeId>,
    ) -> Option<NoRouteCause> {
        None
    }

    /// The social level (255: unassigned) of neighbour `n` when its last
    /// HELLO put it in the node's own formation; `None` for a neighbour of
    /// another formation or of none, and for protocols without formations.
    fn formation_level(&self, _n: NodeId, _now: SimTime) -> Option<u8> {
        None
    }

    /// Appends to `out`, by id, the node's symmetric 1-hop neighbours on
    /// radio `channel` at `now` (RFC 3626 section 4.3, N_status = SYM): its
    /// links as the protocol sees them, for inspection (the viewer's link
    /// snapshots and neighbour counts); routing never calls it. Protocols
    /// without a link set list the neighbours whose reports are valid.
    fn symmetric_neighbours(&self, now: SimTime, channel: Channel, out: &mut Vec<NodeId>) {
        if channel == Channel::Short {
            out.extend(self.neighbours().valid_at(now).map(|(n, _)| n));
        }
    }

    /// Input counters.
    fn stats(&self) -> ProtocolStats;
}
