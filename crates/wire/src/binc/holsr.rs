//! The HOLSR baseline's cluster messages, all routing data: CLUSTER_STATE
//! (type 134, short channel, every node beside each plain HELLO, TTL 1), the
//! clustering fields of a BINC HELLO; and CIA, cluster ID announcement
//! (type 135, short channel, heads every T_CMN, TTL 2), the CMN without
//! control data.

use std::net::Ipv4Addr;

use super::layout::{body_view, collect_all, count16, get_addr, get_u8, get_u16, put_addr, put_u8, put_u16};
use super::{StateBits, node, node_addr, opt_node, opt_node_addr, opt_u8, wire_u8};
use crate::{NodeId, Result, msg_type};

/// Byte ranges of the CLUSTER_STATE body and of one of its entries.
/// Each field constant is described by its `doc` string, the text of
/// docs/messages.md.
pub(crate) mod state_field {
    use crate::binc::layout::{Field, Layout};
    use crate::msg_type;

    pub const DEGREE: Field = Field::r(0..2, "connectivity degree (as in BINC HELLO)");
    pub const STATE: Field = Field::r(2..3, "state: bit 0 clustered, bit 1 head");
    pub const ROUND: Field = Field::r(3..4, "clustering round");
    pub const HOPS_TO_HEAD: Field = Field::r(4..5, "hops to the head (0 head, 255 unknown)");
    pub const RESERVED: Field = Field::r(5..8, "reserved");
    pub const HEAD: Field = Field::r(8..12, "head id (0.0.0.0 unclustered)");
    pub const COUNT: Field = Field::r(12..14, "number of entries k");
    pub const RESERVED2: Field = Field::r(14..16, "reserved");

    /// One symmetric neighbour.
    pub mod entry {
        use crate::binc::layout::Field;
        pub const NEIGHBOUR: Field = Field::r(0..4, "symmetric neighbour address");
        pub const FLAGS: Field = Field::r(4..5, "flags (as in BINC HELLO entries)");
        pub const RESERVED: Field = Field::r(5..6, "reserved");
        pub const DEGREE: Field = Field::r(6..8, "the neighbour's degree");
    }

    /// The body: the fixed part, then the entries.
    pub const LAYOUT: Layout = Layout {
        msg_type: msg_type::CLUSTER_STATE,
        fixed: &[DEGREE, STATE, ROUND, HOPS_TO_HEAD, RESERVED, HEAD, COUNT, RESERVED2],
        entry: &[entry::NEIGHBOUR, entry::FLAGS, entry::RESERVED, entry::DEGREE],
        list: ("k", "symmetric neighbours"),
    };
    const _: () = assert!(LAYOUT.is_contiguous());
}

/// Byte ranges of the CIA body and of one of its entries.
/// Each field constant is described by its `doc` string, the text of
/// docs/messages.md.
pub(crate) mod cia_field {
    use crate::binc::layout::{Field, Layout};
    use crate::msg_type;

    pub const DEGREE: Field = Field::r(0..2, "the head's degree");
    pub const ROUND: Field = Field::r(2..3, "round of the head's election");
    pub const RESERVED: Field = Field::r(3..4, "reserved");
    pub const COUNT: Field = Field::r(4..6, "number of members m");
    pub const RESERVED2: Field = Field::r(6..8, "reserved");

    /// One member.
    pub mod entry {
        use crate::binc::layout::Field;
        pub const MEMBER: Field = Field::r(0..4, "member id");
        pub const HOPS: Field = Field::r(4..5, "hops from the head");
        pub const RESERVED: Field = Field::r(5..8, "reserved");
    }

    /// The body: the fixed part, then the entries.
    pub const LAYOUT: Layout = Layout {
        msg_type: msg_type::CIA,
        fixed: &[DEGREE, ROUND, RESERVED, COUNT, RESERVED2],
        entry: &[entry::MEMBER, entry::HOPS, entry::RESERVED],
        list: ("m", "members"),
    };
    const _: () = assert!(LAYOUT.is_contiguous());
}

body_view!(
    /// A zero-copy view of a CLUSTER_STATE body.
    ClusterState,
    state_field::LAYOUT,
    |b| usize::from(get_u16(b, state_field::COUNT))
);

impl<T: AsRef<[u8]>> ClusterState<T> {
    /// Connectivity degree.
    pub fn degree(&self) -> u16 {
        get_u16(self.b(), state_field::DEGREE)
    }
    /// State bits of the sender.
    pub fn state(&self) -> StateBits {
        StateBits(get_u8(self.b(), state_field::STATE))
    }
    /// Clustering round.
    pub fn round(&self) -> u8 {
        get_u8(self.b(), state_field::ROUND)
    }
    /// Hops to the head, as sent (255 unknown).
    pub fn hops_to_head(&self) -> u8 {
        get_u8(self.b(), state_field::HOPS_TO_HEAD)
    }
    /// Head address, as sent (0.0.0.0 unclustered).
    pub fn head(&self) -> Ipv4Addr {
        get_addr(self.b(), state_field::HEAD)
    }
    /// Number of entries.
    pub fn entry_count(&self) -> u16 {
        get_u16(self.b(), state_field::COUNT)
    }
    /// The entries, each decoded as it is reached.
    pub fn entries(&self) -> impl ExactSizeIterator<Item = Result<ClusterStateEntry>> + '_ {
        (0..usize::from(self.entry_count()))
            .map(|i| ClusterStateEntry::parse(state_field::LAYOUT.entry_bytes(self.b(), i)))
    }
}

/// One symmetric neighbour of a CLUSTER_STATE.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClusterStateEntry {
    /// The neighbour.
    pub neighbour: NodeId,
    /// Its state bits as the sender knows them, as in BINC HELLO entries.
    pub flags: StateBits,
    /// Its connectivity degree.
    pub degree: u16,
}

impl ClusterStateEntry {
    fn parse(e: &[u8]) -> Result<ClusterStateEntry> {
        use state_field::entry as f;
        Ok(ClusterStateEntry {
            neighbour: node(get_addr(e, f::NEIGHBOUR), msg_type::CLUSTER_STATE)?,
            flags: StateBits(get_u8(e, f::FLAGS)),
            degree: get_u16(e, f::DEGREE),
        })
    }

    fn emit(&self, e: &mut [u8]) -> Result<()> {
        use state_field::entry as f;
        put_addr(e, f::NEIGHBOUR, node_addr(self.neighbour)?);
        put_u8(e, f::FLAGS, self.flags.0);
        put_u16(e, f::DEGREE, self.degree);
        Ok(())
    }
}

/// Cluster state (type 134, short channel, HOLSR baseline): the clustering
/// fields of a BINC HELLO without its control data, sent beside a plain RFC
/// 3626 HELLO. All routing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClusterStateRepr {
    /// Connectivity degree (as in BINC HELLO).
    pub degree: u16,
    /// State bits of the sender.
    pub state: StateBits,
    /// Clustering round.
    pub round: u8,
    /// Hops to the head (none: unknown, 255 on the wire).
    pub hops_to_head: Option<u8>,
    /// The sender's head (none: unclustered, 0.0.0.0 on the wire).
    pub head: Option<NodeId>,
    /// The symmetric 1-hop neighbours.
    pub entries: Vec<ClusterStateEntry>,
}

impl ClusterStateRepr {
    /// Parses the body (see the [module docs](super) for addresses that are
    /// not nodes').
    pub fn parse(body: &[u8]) -> Result<Self> {
        let v = ClusterState::new_checked(body)?;
        Ok(ClusterStateRepr {
            degree: v.degree(),
            state: v.state(),
            round: v.round(),
            hops_to_head: opt_u8(v.hops_to_head()),
            head: opt_node(v.head(), msg_type::CLUSTER_STATE)?,
            entries: collect_all(v.entries())?,
        })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        state_field::LAYOUT.body_len(self.entries.len())
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        use state_field as f;
        let n = count16(self.entries.len(), "cluster state entries")?;
        f::LAYOUT.emit(out, self.entries.len(), |b| {
            put_u16(b, f::DEGREE, self.degree);
            put_u8(b, f::STATE, self.state.0);
            put_u8(b, f::ROUND, self.round);
            put_u8(b, f::HOPS_TO_HEAD, wire_u8(self.hops_to_head, "hops to head 255")?);
            put_addr(b, f::HEAD, opt_node_addr(self.head)?);
            put_u16(b, f::COUNT, n);
            for (i, e) in self.entries.iter().enumerate() {
                e.emit(f::LAYOUT.entry_mut(b, i))?;
            }
            Ok(())
        })
    }
}

body_view!(
    /// A zero-copy view of a CIA body.
    Cia,
    cia_field::LAYOUT,
    |b| usize::from(get_u16(b, cia_field::COUNT))
);

impl<T: AsRef<[u8]>> Cia<T> {
    /// The head's connectivity degree.
    pub fn degree(&self) -> u16 {
        get_u16(self.b(), cia_field::DEGREE)
    }
    /// Clustering round of the head's election.
    pub fn round(&self) -> u8 {
        get_u8(self.b(), cia_field::ROUND)
    }
    /// Number of members.
    pub fn member_count(&self) -> u16 {
        get_u16(self.b(), cia_field::COUNT)
    }
    /// The members, each decoded as it is reached.
    pub fn members(&self) -> impl ExactSizeIterator<Item = Result<CiaMember>> + '_ {
        (0..usize::from(self.member_count())).map(|i| CiaMember::parse(cia_field::LAYOUT.entry_bytes(self.b(), i)))
    }
}

/// One member of a CIA.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CiaMember {
    /// The member.
    pub member: NodeId,
    /// Hops from the head.
    pub hops: u8,
}

impl CiaMember {
    fn parse(e: &[u8]) -> Result<CiaMember> {
        use cia_field::entry as f;
        Ok(CiaMember { member: node(get_addr(e, f::MEMBER), msg_type::CIA)?, hops: get_u8(e, f::HOPS) })
    }

    fn emit(&self, e: &mut [u8]) -> Result<()> {
        use cia_field::entry as f;
        put_addr(e, f::MEMBER, node_addr(self.member)?);
        put_u8(e, f::HOPS, self.hops);
        Ok(())
    }
}

/// Cluster ID announcement (type 135, short channel, HOLSR baseline): a
/// head's announcement to the nodes within 2 hops, the CMN without control
/// data. All routing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CiaRepr {
    /// The head's degree (for merging).
    pub degree: u16,
    /// Round of the head's election.
    pub round: u8,
    /// The members and their hops.
    pub members: Vec<CiaMember>,
}

impl CiaRepr {
    /// Parses the body (see the [module docs](super) for addresses that are
    /// not nodes').
    pub fn parse(body: &[u8]) -> Result<Self> {
        let v = Cia::new_checked(body)?;
        Ok(CiaRepr { degree: v.degree(), round: v.round(), members: collect_all(v.members())? })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        cia_field::LAYOUT.body_len(self.members.len())
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        use cia_field as f;
        let n = count16(self.members.len(), "CIA members")?;
        f::LAYOUT.emit(out, self.members.len(), |b| {
            put_u16(b, f::DEGREE, self.degree);
            put_u8(b, f::ROUND, self.round);
            put_u16(b, f::COUNT, n);
            for (i, m) in self.members.iter().enumerate() {
                m.emit(f::LAYOUT.entry_mut(b, i))?;
            }
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::binc::purpose_split;
    use crate::binc::tests::a;

    #[test]
    fn cluster_state_and_cia_fixtures() {
        let cs = ClusterStateRepr {
            degree: 4,
            state: StateBits::CLUSTERED,
            round: 1,
            hops_to_head: Some(2),
            head: Some(a(9)),
            entries: vec![ClusterStateEntry { neighbour: a(2), flags: StateBits::SAME_CLUSTER, degree: 3 }],
        };
        let mut out = Vec::new();
        cs.emit(&mut out).unwrap();
        assert_eq!(out, vec![0, 4, 1, 1, 2, 0, 0, 0, 10, 0, 0, 9, 0, 1, 0, 0, 10, 0, 0, 2, 4, 0, 0, 3]);
        assert_eq!(cs.buffer_len(), out.len());
        assert_eq!(ClusterStateRepr::parse(&out).unwrap(), cs);
        assert_eq!(purpose_split(msg_type::CLUSTER_STATE, 12 + 24), (36, 0));
        let v = ClusterState::new_checked(&out[..]).unwrap();
        assert_eq!((v.state(), v.hops_to_head(), v.entry_count()), (StateBits::CLUSTERED, 2, 1));
        let none = ClusterStateRepr { state: StateBits::NONE, hops_to_head: None, head: None, ..cs };
        let mut out = Vec::new();
        none.emit(&mut out).unwrap();
        assert_eq!(&out[..12], &[0, 4, 0, 1, 255, 0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(ClusterStateRepr::parse(&out).unwrap(), none);

        let cia = CiaRepr {
            degree: 6,
            round: 2,
            members: vec![CiaMember { member: a(3), hops: 1 }, CiaMember { member: a(4), hops: 2 }],
        };
        let mut out = Vec::new();
        cia.emit(&mut out).unwrap();
        assert_eq!(out, vec![0, 6, 2, 0, 0, 2, 0, 0, 10, 0, 0, 3, 1, 0, 0, 0, 10, 0, 0, 4, 2, 0, 0, 0]);
        assert_eq!(cia.buffer_len(), out.len());
        assert_eq!(CiaRepr::parse(&out).unwrap(), cia);
        assert!(CiaRepr::parse(&out[..23]).is_err());
        assert_eq!(purpose_split(msg_type::CIA, 12 + 24), (36, 0));
        assert_eq!(Cia::new_checked(&out[..]).unwrap().member_count(), 2);
    }
}
