//! binc's fused messages (Section IV-B-1 of the paper) and the HOLSR
//! baseline's cluster messages, in the RFC 3626 private range.
//!
//! Each body has, as the rest of the crate, a zero-copy view with
//! `new_checked` and getters over a private `field` module, and a `*Repr`
//! with `parse`, `emit` and `buffer_len`. Each `field` module is one table
//! of byte ranges tagged routing (R) or control (C); the codecs, the
//! routing/control byte split ([`purpose_split`]) and docs/messages.md are
//! all read from it.
//!
//! The `Repr`s carry typed values where the wire has sentinels: an address
//! that may be 0.0.0.0 is an `Option<NodeId>`, a byte that may be 255 is an
//! `Option<u8>`, and the state bits are [`StateBits`]. Every address a
//! `Repr` carries is a node's: parsing a body with an address that is not
//! a node's main address (or, in an optional field, 0.0.0.0) fails with
//! [`WireError::NotANode`](crate::WireError::NotANode), and so does the
//! whole message, as binc nodes only ever send their own addresses.
//! Emitting `Some(255)` in an optional byte fails with
//! [`WireError::Overflow`](crate::WireError::Overflow), as does a node id
//! beyond 10.0.0.0/8.

mod chello;
mod cmn;
mod hello;
mod holsr;
mod htc;
mod layout;
mod split;
mod tier;
mod tier_htc;

use std::net::Ipv4Addr;

pub use chello::{CHello, CHelloRepr, GroupEntry};
pub use cmn::{Cmn, CmnRepr, MemberEntry};
pub use hello::{BincHello, BincHelloRepr, HelloEntry};
pub use holsr::{Cia, CiaMember, CiaRepr, ClusterState, ClusterStateEntry, ClusterStateRepr};
pub use htc::{Htc, HtcRepr};
pub use split::purpose_split;
pub use tier::{TierEntry, TierHello, TierHelloRepr};
pub use tier_htc::{TierHtc, TierHtcRepr};

use crate::addr::checked_node_to_addr;
use crate::{NodeId, Result, WireError, addr_to_node};

/// The cluster state bits of a BINC HELLO or CLUSTER_STATE (the sender's)
/// and of their neighbour entries (the neighbour's, as the sender knows
/// them). Bits this type does not name are kept as received.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct StateBits(pub u8);

impl StateBits {
    /// No bit set: unclustered.
    pub const NONE: StateBits = StateBits(0);
    /// Bit 0: the node belongs to a cluster.
    pub const CLUSTERED: StateBits = StateBits(0x01);
    /// Bit 1: the node is a cluster head.
    pub const HEAD: StateBits = StateBits(0x02);
    /// Bit 2 (entries only): the neighbour is in the sender's cluster.
    pub const SAME_CLUSTER: StateBits = StateBits(0x04);

    /// Whether every bit of `other` is set.
    pub const fn contains(self, other: StateBits) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether the node belongs to a cluster.
    pub const fn is_clustered(self) -> bool {
        self.contains(StateBits::CLUSTERED)
    }

    /// Whether the node is a cluster head.
    pub const fn is_head(self) -> bool {
        self.contains(StateBits::HEAD)
    }

    /// (Entries) whether the neighbour is in the sender's cluster.
    pub const fn same_cluster(self) -> bool {
        self.contains(StateBits::SAME_CLUSTER)
    }

    /// The node's own role bits ([`Self::CLUSTERED`] and [`Self::HEAD`]),
    /// the others cleared: what a node repeats of a neighbour's state.
    pub const fn role(self) -> StateBits {
        StateBits(self.0 & (StateBits::CLUSTERED.0 | StateBits::HEAD.0))
    }
}

impl core::ops::BitOr for StateBits {
    type Output = StateBits;
    fn bitor(self, rhs: StateBits) -> StateBits {
        StateBits(self.0 | rhs.0)
    }
}

impl core::ops::BitOrAssign for StateBits {
    fn bitor_assign(&mut self, rhs: StateBits) {
        self.0 |= rhs.0;
    }
}

/// The velocity-loop-suppression fields (Section IV-D-3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FollowTag {
    /// Identification sequence number of the sender's own velocity.
    pub velocity_seq: u16,
    /// Head of the group whose velocity change is being followed, if any
    /// (0.0.0.0 on the wire for none).
    pub followed_group: Option<NodeId>,
    /// The followed group's identification sequence number.
    pub followed_seq: u16,
}

/// The wire value of "none" in an optional byte.
const NONE_U8: u8 = u8::MAX;

/// An optional byte as received: 255 is none.
fn opt_u8(v: u8) -> Option<u8> {
    (v != NONE_U8).then_some(v)
}

/// An optional byte for the wire: none is 255, which `Some` may not use.
fn wire_u8(v: Option<u8>, what: &'static str) -> Result<u8> {
    match v {
        None => Ok(NONE_U8),
        Some(NONE_U8) => Err(WireError::Overflow(what)),
        Some(v) => Ok(v),
    }
}

/// A received address that must be a node's.
fn node(addr: Ipv4Addr, msg_type: u8) -> Result<NodeId> {
    addr_to_node(addr).ok_or(WireError::NotANode { msg_type, addr })
}

/// A received optional address: 0.0.0.0 is none, anything else must be a
/// node's.
fn opt_node(addr: Ipv4Addr, msg_type: u8) -> Result<Option<NodeId>> {
    if addr.is_unspecified() { Ok(None) } else { node(addr, msg_type).map(Some) }
}

/// A node's address for the wire.
fn node_addr(id: NodeId) -> Result<Ipv4Addr> {
    checked_node_to_addr(id).ok_or(WireError::Overflow("node id beyond 10.0.0.0/8"))
}

/// An optional node's address for the wire: none is 0.0.0.0.
fn opt_node_addr(id: Option<NodeId>) -> Result<Ipv4Addr> {
    id.map_or(Ok(Ipv4Addr::UNSPECIFIED), node_addr)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The node whose address is 10.0.0.x (the fixtures' notation).
    pub(super) fn a(x: u8) -> NodeId {
        addr_to_node(Ipv4Addr::new(10, 0, 0, x)).unwrap()
    }

    #[test]
    fn state_bits_and_sentinels() {
        let s = StateBits::CLUSTERED | StateBits::HEAD;
        assert!(s.is_clustered() && s.is_head() && !s.same_cluster());
        assert_eq!((s | StateBits::SAME_CLUSTER).role(), s);
        assert_eq!(StateBits(0xf0).role(), StateBits::NONE);
        assert_eq!((opt_u8(255), opt_u8(0)), (None, Some(0)));
        assert_eq!(wire_u8(None, "x"), Ok(255));
        assert!(wire_u8(Some(255), "x").is_err());
        assert_eq!(opt_node(Ipv4Addr::UNSPECIFIED, 129), Ok(None));
        assert_eq!(opt_node(Ipv4Addr::new(10, 0, 0, 9), 129), Ok(Some(8)));
        let bad = Ipv4Addr::new(192, 168, 0, 1);
        assert_eq!(opt_node(bad, 129), Err(WireError::NotANode { msg_type: 129, addr: bad }));
        assert!(node(Ipv4Addr::UNSPECIFIED, 129).is_err());
        assert!(node_addr(u32::MAX).is_err());
    }

    /// Parses `body` as `R`; if that succeeds, the Repr re-emits a body of
    /// the same length that parses and re-emits to the same bytes (compared
    /// as bytes, so NaN positions count as equal).
    fn parses_cleanly<R>(body: &[u8], parse: fn(&[u8]) -> Result<R>, emit: fn(&R, &mut Vec<u8>) -> Result<()>) {
        let Ok(r) = parse(body) else { return };
        let mut once = Vec::new();
        emit(&r, &mut once).expect("a parsed body re-emits");
        assert_eq!(once.len(), body.len());
        let mut twice = Vec::new();
        emit(&parse(&once).expect("re-parses"), &mut twice).unwrap();
        assert_eq!(once, twice);
    }

    fn parse_every_type(body: &[u8]) {
        parses_cleanly(body, BincHelloRepr::parse, BincHelloRepr::emit);
        parses_cleanly(body, CHelloRepr::parse, CHelloRepr::emit);
        parses_cleanly(body, CmnRepr::parse, CmnRepr::emit);
        parses_cleanly(body, HtcRepr::parse, HtcRepr::emit);
        parses_cleanly(body, ClusterStateRepr::parse, ClusterStateRepr::emit);
        parses_cleanly(body, CiaRepr::parse, CiaRepr::emit);
    }

    /// One valid body of each type, with two entries each: seeds that
    /// mutations turn into bodies that pass `check_len` but not always
    /// the address checks.
    fn seeds() -> Vec<Vec<u8>> {
        let follow = FollowTag { velocity_seq: 3, followed_group: Some(a(5)), followed_seq: 4 };
        let e = HelloEntry {
            neighbour: a(2),
            code: crate::LinkCode(0x0a),
            flags: StateBits::CLUSTERED,
            degree: 4,
            position: [1.0, 2.0],
        };
        let g = GroupEntry {
            head: a(3),
            code: crate::LinkCode(0x06),
            members: 5,
            center: [1.0; 2],
            radius: 9.0,
            velocity: [2.0; 2],
        };
        let m = MemberEntry { member: a(4), hops: 1, rank: Some(2) };
        let ce = ClusterStateEntry { neighbour: a(2), flags: StateBits::SAME_CLUSTER, degree: 3 };
        let cm = CiaMember { member: a(6), hops: 2 };
        let mut out = vec![Vec::new(); 6];
        BincHelloRepr {
            degree: 2,
            state: StateBits::CLUSTERED,
            round: 1,
            willingness: 3,
            hops_to_head: Some(1),
            social_level: None,
            head: Some(a(9)),
            leader: None,
            follow,
            position: [0.5; 2],
            velocity: [1.5; 2],
            entries: vec![e, e],
        }
        .emit(&mut out[0])
        .unwrap();
        let c = CHelloRepr {
            center: [0.0; 2],
            radius: 1.0,
            velocity: [3.0; 2],
            leader: Some(a(7)),
            follow,
            degree: 1,
            members: 2,
            groups: vec![g, g],
        };
        c.emit(&mut out[1]).unwrap();
        CmnRepr { force: [0.1; 2], degree: 3, round: 1, members: vec![m, m] }.emit(&mut out[2]).unwrap();
        HtcRepr { ansn: 1, heads: vec![a(3)], members: vec![a(4)] }.emit(&mut out[3]).unwrap();
        let cs = ClusterStateRepr {
            degree: 1,
            state: StateBits::HEAD,
            round: 2,
            hops_to_head: Some(0),
            head: Some(a(1)),
            entries: vec![ce, ce],
        };
        cs.emit(&mut out[4]).unwrap();
        CiaRepr { degree: 1, round: 1, members: vec![cm, cm] }.emit(&mut out[5]).unwrap();
        out
    }

    proptest::proptest! {
        #[test]
        fn bodies_never_panic(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..120)) {
            parse_every_type(&bytes);
        }

        #[test]
        fn mutated_bodies_never_panic(
            which in 0usize..6,
            edits in proptest::collection::vec((0usize..128, proptest::num::u8::ANY), 1..4),
            cut in 0usize..160,
        ) {
            let mut b = seeds().swap_remove(which);
            for (at, v) in edits {
                let i = at % b.len();
                b[i] = v;
            }
            parse_every_type(&b);
            parse_every_type(&b[..cut.min(b.len())]);
        }
    }

    #[test]
    fn seeds_parse() {
        for b in seeds() {
            let ok = [
                BincHelloRepr::parse(&b).is_ok(),
                CHelloRepr::parse(&b).is_ok(),
                CmnRepr::parse(&b).is_ok(),
                HtcRepr::parse(&b).is_ok(),
                ClusterStateRepr::parse(&b).is_ok(),
                CiaRepr::parse(&b).is_ok(),
            ];
            assert!(ok.contains(&true));
            parse_every_type(&b);
        }
    }

    #[test]
    fn non_finite_floats_are_refused() {
        let s = seeds();
        let reparse = |emit: &dyn Fn(&mut Vec<u8>)| {
            let mut b = Vec::new();
            emit(&mut b);
            b
        };
        // BINC HELLO: its own velocity, then an entry's position.
        let mut h = BincHelloRepr::parse(&s[0]).unwrap();
        h.velocity[1] = f32::NAN;
        assert_eq!(
            BincHelloRepr::parse(&reparse(&|b| h.emit(b).unwrap())).unwrap_err(),
            WireError::NotFinite { msg_type: crate::msg_type::BINC_HELLO }
        );
        let mut h = BincHelloRepr::parse(&s[0]).unwrap();
        h.entries[1].position[0] = f32::INFINITY;
        assert_eq!(
            BincHelloRepr::parse(&reparse(&|b| h.emit(b).unwrap())).unwrap_err(),
            WireError::NotFinite { msg_type: crate::msg_type::BINC_HELLO }
        );
        // C-HELLO: the radius, then a neighbour group's centre.
        let mut c = CHelloRepr::parse(&s[1]).unwrap();
        c.radius = f32::NAN;
        assert_eq!(
            CHelloRepr::parse(&reparse(&|b| c.emit(b).unwrap())).unwrap_err(),
            WireError::NotFinite { msg_type: crate::msg_type::C_HELLO }
        );
        let mut c = CHelloRepr::parse(&s[1]).unwrap();
        c.groups[0].center[1] = f32::NEG_INFINITY;
        assert_eq!(
            CHelloRepr::parse(&reparse(&|b| c.emit(b).unwrap())).unwrap_err(),
            WireError::NotFinite { msg_type: crate::msg_type::C_HELLO }
        );
        // CMN: the group force.
        let mut m = CmnRepr::parse(&s[2]).unwrap();
        m.force[0] = f32::NAN;
        assert_eq!(
            CmnRepr::parse(&reparse(&|b| m.emit(b).unwrap())).unwrap_err(),
            WireError::NotFinite { msg_type: crate::msg_type::CMN }
        );
        // The body the fuzzer found (fuzz/artifacts): a C-HELLO whose radius
        // field is a NaN, once accepted.
        let found = [
            0xc5, 0x2b, 0x1b, 0x50, 0xc3, 0x70, 0xa8, 0xda, 0xff, 0xff, 0xff, 0xff, 0xbe, 0x7d, 0xcf, 0x77, 0x00, 0x2b,
            0x0a, 0x07, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00,
            0x00, 0x00, 0x00, 0x00,
        ];
        assert_eq!(CHelloRepr::parse(&found).unwrap_err(), WireError::NotFinite { msg_type: crate::msg_type::C_HELLO });
    }
}
