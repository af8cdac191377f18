//! BINC's parameters (Table I defaults) and the message sets that share its
//! hierarchy.

use glam::DVec2;

use super::holsr::HolsrMessages;
use super::message_set::{BincMessages, MessageSet};
use super::routing::Backbone;
use crate::SimDuration;
use crate::olsr::OlsrTiming;

/// Timing and options of BINC networking (Table I defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BincParams {
    /// T_HELLO, T_TC, the hold times, MAXJITTER, willingness and MTU, as
    /// for flat OLSR (defaults in [`OlsrTiming`]). NEIGHB_HOLD_TIME is also
    /// the Vtime of C-HELLO and CMN, TOP_HOLD_TIME that of HTC.
    pub timing: OlsrTiming,
    /// T_C-HELLO. Default 2 s.
    pub c_hello_interval: SimDuration,
    /// T_HTC. Default 5 s.
    pub htc_interval: SimDuration,
    /// Triggered HTCs (a departure from the paper, which sends them only
    /// every T_HTC): a head whose backbone links or member list changed
    /// sends an HTC at its next HELLO round, at most once per this
    /// interval. Default none.
    pub htc_trigger: Option<SimDuration>,
    /// T_CMN. Default 2 s.
    pub cmn_interval: SimDuration,
    /// How membership keeps the two-hop bound. Default the paper's.
    pub membership: Membership,
    /// Which HTCs a head takes its backbone view from. Default the
    /// paper's.
    pub directory: Directory,
    /// T_MWT, MAX_WAITING_TIME. Default 10 s.
    pub max_waiting_time: SimDuration,
    /// When the first clustering round starts: enough HELLO rounds for
    /// 2-hop degrees to be known. Default 6 s (3 x T_HELLO).
    pub election_delay: SimDuration,
    /// Which message set the hierarchy speaks. Default BINC's fused one.
    pub variant: Variant,
    /// Levels of the hierarchy: 2 is the paper's (UAVs in clusters, heads
    /// on the long channel); 3 also clusters the heads among themselves
    /// ([`super::tier`]), confines HTCs to those tier clusters and lets
    /// tier heads keep the swarm's directory. Default 2.
    pub levels: u8,
    /// The mission's destination, m: the formation's forward direction
    /// while it has no velocity yet (for naming the leader). Default none.
    pub destination: Option<DVec2>,
    /// A head keeps its current leader until another member is this much
    /// further forward, m (hysteresis: position reports are up to a HELLO
    /// period old). Default 20.
    pub leader_margin_m: f64,
}

impl Default for BincParams {
    fn default() -> Self {
        let s = SimDuration::from_secs_f64;
        BincParams {
            timing: OlsrTiming::default(),
            c_hello_interval: s(2.0),
            htc_interval: s(5.0),
            htc_trigger: None,
            cmn_interval: s(2.0),
            membership: Membership::Paper,
            directory: Directory::Paper,
            max_waiting_time: s(10.0),
            election_delay: s(6.0),
            variant: Variant::Binc,
            levels: 2,
            destination: None,
            leader_margin_m: 20.0,
        }
    }
}

/// How a member holds to the two-hop bound of its cluster (IV-B-2/3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Membership {
    /// The paper's: a CMN (or CIA) counts whoever transmitted the copy,
    /// its TTL of 2 being the bound, and a member leaves only when no CMN
    /// of its head arrived for MAX_WAITING_TIME.
    #[default]
    Paper,
    /// A CMN counts only when the copy came over a symmetric short link
    /// (RFC 3626's rule for TCs, section 9.5); leaving as in the paper.
    Symmetric,
    /// [`Membership::Symmetric`], and a member whose head is neither a
    /// symmetric neighbour nor in its 2-hop set leaves at once (or switches
    /// to a head whose CMN arrives), waiting one T_CMN for a CMN before it
    /// stands for election itself.
    Links,
}

/// Which HTCs a head takes its backbone topology and member lists from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Directory {
    /// The paper's (RFC 3626 section 9.5 for TCs): an HTC is processed
    /// only if the neighbour that transmitted the copy is a symmetric
    /// backbone neighbour, so a new head learns nothing until its long
    /// links pass link sensing (and hysteresis).
    #[default]
    Paper,
    /// An HTC is processed whichever neighbour transmitted the copy: what
    /// it says is its originator's, however it came. Forwarding keeps the
    /// MPR rule, which needs a symmetric link.
    Heard,
}

/// The protocols that run on the same two-level hierarchy: a message set
/// and a backbone each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Variant {
    /// BINC: fused HELLO, C-HELLO, CMN (control data inside), heads linked
    /// on the long channel.
    #[default]
    Binc,
    /// HOLSR-style baseline: plain RFC 3626 HELLO on both channels, the
    /// clustering fields in a CLUSTER_STATE message, a CIA instead of the
    /// CMN, no group data between heads, and position and velocity in a
    /// BEACON of their own.
    Holsr,
    /// CLSR-style baseline: the HOLSR-style message set on the short
    /// channel only; heads and gateways form a backbone that floods the
    /// HTCs and carries the traffic between clusters.
    Clsr,
}

impl Variant {
    /// The messages the variant speaks.
    pub(super) fn message_set(self) -> &'static dyn MessageSet {
        match self {
            Variant::Binc => &BincMessages,
            Variant::Holsr | Variant::Clsr => &HolsrMessages,
        }
    }

    /// How the variant links its clusters.
    pub(super) fn backbone(self) -> Backbone {
        match self {
            Variant::Binc | Variant::Holsr => Backbone::HeadGraph,
            Variant::Clsr => Backbone::SingleChannel,
        }
    }
}
