//! HTC, hierarchical topology control (type 133): long channel, heads,
//! every T_HTC, TTL 255, flooded over the head graph through long-channel
//! MPRs. All routing data.

use super::layout::{Layout, body_view, collect_all, count16, get_addr, get_u16, put_addr, put_u16};
use super::{node, node_addr};
use crate::{NodeId, Result, msg_type};

/// Byte ranges of the body (fixed part) and of one entry.
/// Each field constant is described by its `doc` string, the text of
/// docs/messages.md.
pub(crate) mod field {
    use crate::binc::layout::{Field, Layout};
    use crate::msg_type;

    pub const ANSN: Field = Field::r(0..2, "ANSN");
    pub const HEADS: Field = Field::r(2..4, "number of heads h");
    pub const MEMBERS: Field = Field::r(4..6, "number of members m");
    pub const RESERVED: Field = Field::r(6..8, "reserved");

    /// One address of the two lists.
    pub mod entry {
        use crate::binc::layout::Field;
        pub const ADDRESS: Field = Field::r(
            0..4,
            "address: the h advertised heads (the originator's backbone links) first, then the m members of its cluster",
        );
    }

    /// The body: the fixed part, then the entries.
    pub const LAYOUT: Layout = Layout {
        msg_type: msg_type::HTC,
        fixed: &[ANSN, HEADS, MEMBERS, RESERVED],
        entry: &[entry::ADDRESS],
        list: ("(h + m)", "addresses"),
    };
    const _: () = assert!(LAYOUT.is_contiguous());
}

const LAYOUT: Layout = field::LAYOUT;

body_view!(
    /// A zero-copy view of an HTC body.
    Htc,
    LAYOUT,
    |b| usize::from(get_u16(b, field::HEADS)) + usize::from(get_u16(b, field::MEMBERS))
);

impl<T: AsRef<[u8]>> Htc<T> {
    /// Advertised neighbour sequence number.
    pub fn ansn(&self) -> u16 {
        get_u16(self.b(), field::ANSN)
    }
    /// Number of advertised heads.
    pub fn head_count(&self) -> u16 {
        get_u16(self.b(), field::HEADS)
    }
    /// Number of members.
    pub fn member_count(&self) -> u16 {
        get_u16(self.b(), field::MEMBERS)
    }

    fn nodes(&self, from: usize, n: u16) -> impl ExactSizeIterator<Item = Result<NodeId>> + '_ {
        (from..from + usize::from(n))
            .map(|i| node(get_addr(LAYOUT.entry_bytes(self.b(), i), field::entry::ADDRESS), msg_type::HTC))
    }
    /// The advertised heads, each decoded as it is reached.
    pub fn heads(&self) -> impl ExactSizeIterator<Item = Result<NodeId>> + '_ {
        self.nodes(0, self.head_count())
    }
    /// The members, each decoded as it is reached.
    pub fn members(&self) -> impl ExactSizeIterator<Item = Result<NodeId>> + '_ {
        self.nodes(usize::from(self.head_count()), self.member_count())
    }
}

/// HTC, hierarchical topology control (type 133, long channel, heads,
/// flooded over the head graph through long-channel MPRs). All routing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HtcRepr {
    /// Advertised neighbour sequence number.
    pub ansn: u16,
    /// Neighbouring heads (long-channel links of the originator).
    pub heads: Vec<NodeId>,
    /// Members of the originator's cluster.
    pub members: Vec<NodeId>,
}

impl HtcRepr {
    /// Parses the body (see the [module docs](super) for addresses that are
    /// not nodes').
    pub fn parse(body: &[u8]) -> Result<Self> {
        let v = Htc::new_checked(body)?;
        Ok(HtcRepr { ansn: v.ansn(), heads: collect_all(v.heads())?, members: collect_all(v.members())? })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        LAYOUT.body_len(self.heads.len() + self.members.len())
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let nh = count16(self.heads.len(), "HTC heads")?;
        let nm = count16(self.members.len(), "HTC members")?;
        LAYOUT.emit(out, self.heads.len() + self.members.len(), |b| {
            put_u16(b, field::ANSN, self.ansn);
            put_u16(b, field::HEADS, nh);
            put_u16(b, field::MEMBERS, nm);
            for (i, n) in self.heads.iter().chain(&self.members).enumerate() {
                put_addr(LAYOUT.entry_mut(b, i), field::entry::ADDRESS, node_addr(*n)?);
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
    fn htc_fixture() {
        let h = HtcRepr { ansn: 9, heads: vec![a(40)], members: vec![a(2), a(4)] };
        let want = [0, 9, 0, 1, 0, 2, 0, 0, 10, 0, 0, 40, 10, 0, 0, 2, 10, 0, 0, 4];
        let mut out = Vec::new();
        h.emit(&mut out).unwrap();
        assert_eq!(out, want);
        assert_eq!(h.buffer_len(), want.len());
        assert_eq!(HtcRepr::parse(&want).unwrap(), h);
        assert!(HtcRepr::parse(&want[..19]).is_err());
        assert_eq!(purpose_split(msg_type::HTC, 32), (32, 0));
        let mut b = want;
        b[12] = 11;
        assert!(HtcRepr::parse(&b).is_err(), "11.0.0.2 is not a node");
    }
}
