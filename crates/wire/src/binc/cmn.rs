//! CMN, cluster member notification (type 132): short channel, from a head
//! every T_CMN with TTL 2, so that the head's MPRs relay it once to the
//! nodes within 2 hops. The members with their hops and social ranks, and
//! the group force F_m.

use super::layout::{
    Layout, body_view, collect_all, count16, get_addr, get_u8, get_u16, get_vec2, put_addr, put_u8, put_u16, put_vec2,
};
use super::{node, node_addr, opt_u8, wire_u8};
use crate::{NodeId, Result, msg_type};

/// Byte ranges of the body (fixed part) and of one entry.
/// Each field constant is described by its `doc` string, the text of
/// docs/messages.md.
pub(crate) mod field {
    use crate::binc::layout::{Field, Layout};
    use crate::msg_type;

    pub const FORCE: Field = Field::c(0..8, "group force F_m, m/s^2");
    pub const DEGREE: Field = Field::r(8..10, "the head's degree (for merging)");
    pub const ROUND: Field = Field::r(10..11, "round in which the head was elected");
    pub const RESERVED: Field = Field::r(11..12, "reserved");
    pub const COUNT: Field = Field::r(12..14, "number of members m");
    pub const RESERVED2: Field = Field::r(14..16, "reserved");

    /// One member.
    pub mod entry {
        use crate::binc::layout::Field;
        pub const MEMBER: Field = Field::r(0..4, "member id");
        pub const HOPS: Field = Field::r(4..5, "hops from the head");
        pub const RANK: Field = Field::c(5..6, "social rank (hops from the leader; 255 unassigned)");
        pub const RESERVED: Field = Field::r(6..8, "reserved");
    }

    /// The body: the fixed part, then the entries.
    pub const LAYOUT: Layout = Layout {
        msg_type: msg_type::CMN,
        fixed: &[FORCE, DEGREE, ROUND, RESERVED, COUNT, RESERVED2],
        entry: &[entry::MEMBER, entry::HOPS, entry::RANK, entry::RESERVED],
        list: ("m", "members"),
    };
    const _: () = assert!(LAYOUT.is_contiguous());
}

const LAYOUT: Layout = field::LAYOUT;

body_view!(
    /// A zero-copy view of a CMN body.
    Cmn,
    LAYOUT,
    |b| usize::from(get_u16(b, field::COUNT))
);

impl<T: AsRef<[u8]>> Cmn<T> {
    /// Group force F_m, m/s^2.
    pub fn force(&self) -> [f32; 2] {
        get_vec2(self.b(), field::FORCE)
    }
    /// The head's connectivity degree.
    pub fn degree(&self) -> u16 {
        get_u16(self.b(), field::DEGREE)
    }
    /// Clustering round of the head's election.
    pub fn round(&self) -> u8 {
        get_u8(self.b(), field::ROUND)
    }
    /// Number of members.
    pub fn member_count(&self) -> u16 {
        get_u16(self.b(), field::COUNT)
    }
    /// The members, each decoded as it is reached.
    pub fn members(&self) -> impl ExactSizeIterator<Item = Result<MemberEntry>> + '_ {
        (0..usize::from(self.member_count())).map(|i| MemberEntry::parse(LAYOUT.entry_bytes(self.b(), i)))
    }
}

/// One member of a CMN.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemberEntry {
    /// (R) The member.
    pub member: NodeId,
    /// (R) Hops from the head.
    pub hops: u8,
    /// (C) Social rank, hops from the leader (none: unassigned, 255 on the
    /// wire).
    pub rank: Option<u8>,
}

impl MemberEntry {
    fn parse(e: &[u8]) -> Result<MemberEntry> {
        use field::entry as f;
        Ok(MemberEntry {
            member: node(get_addr(e, f::MEMBER), msg_type::CMN)?,
            hops: get_u8(e, f::HOPS),
            rank: opt_u8(get_u8(e, f::RANK)),
        })
    }

    fn emit(&self, e: &mut [u8]) -> Result<()> {
        use field::entry as f;
        put_addr(e, f::MEMBER, node_addr(self.member)?);
        put_u8(e, f::HOPS, self.hops);
        put_u8(e, f::RANK, wire_u8(self.rank, "social rank 255")?);
        Ok(())
    }
}

/// CMN, cluster member notification (type 132, short channel, from a head
/// to the nodes within 2 hops).
#[derive(Debug, Clone, PartialEq)]
pub struct CmnRepr {
    /// (C) Group force F_m, m/s^2.
    pub force: [f32; 2],
    /// (R) The head's connectivity degree (for merging).
    pub degree: u16,
    /// (R) Clustering round in which the head was elected.
    pub round: u8,
    /// The members.
    pub members: Vec<MemberEntry>,
}

impl CmnRepr {
    /// Parses the body (see the [module docs](super) for addresses that are
    /// not nodes').
    pub fn parse(body: &[u8]) -> Result<Self> {
        let v = Cmn::new_checked(body)?;
        crate::error::all_finite(msg_type::CMN, v.force())?;
        Ok(CmnRepr { force: v.force(), degree: v.degree(), round: v.round(), members: collect_all(v.members())? })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        LAYOUT.body_len(self.members.len())
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let n = count16(self.members.len(), "CMN members")?;
        LAYOUT.emit(out, self.members.len(), |b| {
            put_vec2(b, field::FORCE, self.force);
            put_u16(b, field::DEGREE, self.degree);
            put_u8(b, field::ROUND, self.round);
            put_u16(b, field::COUNT, n);
            for (i, m) in self.members.iter().enumerate() {
                m.emit(LAYOUT.entry_mut(b, i))?;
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
    fn cmn_fixture() {
        let m = CmnRepr {
            force: [0.5, -0.5],
            degree: 7,
            round: 2,
            members: vec![
                MemberEntry { member: a(2), hops: 1, rank: Some(3) },
                MemberEntry { member: a(4), hops: 2, rank: None },
            ],
        };
        #[rustfmt::skip]
        let want: [u8; 32] = [
            0x3f, 0x00, 0, 0, 0xbf, 0x00, 0, 0, // force 0.5, -0.5
            0, 7, 2, 0, 0, 2, 0, 0,             // degree 7, round 2, reserved, 2 members, reserved
            10, 0, 0, 2, 1, 3, 0, 0,            // 10.0.0.2, 1 hop, rank 3
            10, 0, 0, 4, 2, 255, 0, 0,          // 10.0.0.4, 2 hops, unassigned
        ];
        let mut out = Vec::new();
        m.emit(&mut out).unwrap();
        assert_eq!(out, want);
        assert_eq!(m.buffer_len(), want.len());
        assert_eq!(CmnRepr::parse(&want).unwrap(), m);
        assert!(CmnRepr::parse(&want[..31]).is_err());
        assert_eq!(purpose_split(msg_type::CMN, 12 + 32), (12 + 32 - 10, 10));
        let v = Cmn::new_checked(&want[..]).unwrap();
        assert_eq!((v.force(), v.degree(), v.round(), v.member_count()), ([0.5, -0.5], 7, 2, 2));
        assert!(MemberEntry { rank: Some(255), ..m.members[0] }.emit(&mut [0; 8]).is_err());
    }
}
