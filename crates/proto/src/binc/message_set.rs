//! The message-set abstraction: what a node of the hierarchy sends each
//! HELLO interval, what a head announces to its members, and what heads say
//! to each other. BINC's fused set implements it here; the HOLSR-style set
//! of the baselines in [`super::holsr`].

use binc_wire::MessageRepr;

use super::Binc;
use crate::{Kinematics, SimTime};

/// The messages of one variant of the hierarchy.
pub(crate) trait MessageSet: Sync + std::fmt::Debug {
    /// The short-channel messages of one HELLO interval.
    fn hello_round(&self, node: &mut Binc, now: SimTime, own: &Kinematics) -> Vec<MessageRepr>;

    /// A head's membership announcement (short channel, 2 hops).
    fn membership(&self, node: &mut Binc, now: SimTime, own: &Kinematics) -> MessageRepr;

    /// A head's HELLO on the long channel.
    fn head_hello(&self, node: &mut Binc, now: SimTime, own: &Kinematics) -> MessageRepr;
}

/// BINC's fused message set (Section IV-B-1): HELLO with the neighbours'
/// clustering state and positions, CMN with ranks and F_m, C-HELLO with
/// the group's shape and velocity.
#[derive(Debug)]
pub(crate) struct BincMessages;

impl MessageSet for BincMessages {
    fn hello_round(&self, node: &mut Binc, now: SimTime, own: &Kinematics) -> Vec<MessageRepr> {
        vec![node.hello(now, own)]
    }

    fn membership(&self, node: &mut Binc, now: SimTime, own: &Kinematics) -> MessageRepr {
        node.cmn(now, own)
    }

    fn head_hello(&self, node: &mut Binc, now: SimTime, own: &Kinematics) -> MessageRepr {
        node.c_hello(now, own)
    }
}
