//! TIER_HELLO (type 136): long channel, heads, with each C-HELLO, TTL 1,
//! only when the hierarchy has more than the paper's two levels. The
//! clustering of heads among themselves: the sender's tier state and, per
//! tier neighbour, its degree and state, as the BINC HELLO carries them
//! for the first level. All routing data.

use super::layout::{Layout, body_view, collect_all, count16, get_addr, get_u8, get_u16, put_addr, put_u8, put_u16};
use super::{StateBits, node, node_addr, opt_node, opt_node_addr, opt_u8, wire_u8};
use crate::{NodeId, Result, msg_type};

/// Byte ranges of the body (fixed part) and of one entry.
/// Each field constant is described by its `doc` string, the text of
/// docs/messages.md.
pub(crate) mod field {
    use crate::binc::layout::{Field, Layout};
    use crate::msg_type;

    pub const LEVEL: Field = Field::r(0..1, "level of the tier (3: heads clustering among themselves)");
    pub const STATE: Field = Field::r(1..2, "state: bit 0 clustered, bit 1 tier head");
    pub const ROUND: Field = Field::r(2..3, "clustering round (0 for a member)");
    pub const HOPS: Field = Field::r(3..4, "hops to the tier head (0 head, 255 unknown)");
    pub const DEGREE: Field = Field::r(4..6, "degree in the tier's graph (as the election counts it)");
    pub const COUNT: Field = Field::r(6..8, "number of entries k");
    pub const HEAD: Field = Field::r(8..12, "tier head id (0.0.0.0 unclustered)");

    /// One tier neighbour.
    pub mod entry {
        use crate::binc::layout::Field;
        pub const NEIGHBOUR: Field = Field::r(0..4, "tier neighbour id");
        pub const DEGREE: Field = Field::r(4..6, "its degree, as its last TIER_HELLO said");
        pub const STATE: Field = Field::r(6..7, "its state bits, and bit 2: in the sender's tier cluster");
        pub const RESERVED: Field = Field::r(7..8, "reserved");
    }

    /// The body: the fixed part, then the entries.
    pub const LAYOUT: Layout = Layout {
        msg_type: msg_type::TIER_HELLO,
        fixed: &[LEVEL, STATE, ROUND, HOPS, DEGREE, COUNT, HEAD],
        entry: &[entry::NEIGHBOUR, entry::DEGREE, entry::STATE, entry::RESERVED],
        list: ("k", "tier neighbours"),
    };
    const _: () = assert!(LAYOUT.is_contiguous());
}

const LAYOUT: Layout = field::LAYOUT;

body_view!(
    /// A zero-copy view of a TIER_HELLO body.
    TierHello,
    LAYOUT,
    |b| usize::from(get_u16(b, field::COUNT))
);

impl<T: AsRef<[u8]>> TierHello<T> {
    /// Level of the tier.
    pub fn level(&self) -> u8 {
        get_u8(self.b(), field::LEVEL)
    }
    /// The sender's state bits.
    pub fn state(&self) -> StateBits {
        StateBits(get_u8(self.b(), field::STATE))
    }
    /// Its clustering round.
    pub fn round(&self) -> u8 {
        get_u8(self.b(), field::ROUND)
    }
    /// Its hops to its tier head (255 unknown).
    pub fn hops(&self) -> u8 {
        get_u8(self.b(), field::HOPS)
    }
    /// Its degree in the tier's graph.
    pub fn degree(&self) -> u16 {
        get_u16(self.b(), field::DEGREE)
    }
    /// Number of entries.
    pub fn entry_count(&self) -> u16 {
        get_u16(self.b(), field::COUNT)
    }
    /// The entries, each decoded as it is reached.
    pub fn entries(&self) -> impl ExactSizeIterator<Item = Result<TierEntry>> + '_ {
        (0..usize::from(self.entry_count())).map(|i| TierEntry::parse(LAYOUT.entry_bytes(self.b(), i)))
    }
}

/// One tier neighbour in a TIER_HELLO.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TierEntry {
    /// The neighbour.
    pub neighbour: NodeId,
    /// Its degree, as its last TIER_HELLO said.
    pub degree: u16,
    /// Its state bits, with [`StateBits::SAME_CLUSTER`] when it is in the
    /// sender's tier cluster.
    pub state: StateBits,
}

impl TierEntry {
    fn parse(e: &[u8]) -> Result<TierEntry> {
        use field::entry as f;
        Ok(TierEntry {
            neighbour: node(get_addr(e, f::NEIGHBOUR), msg_type::TIER_HELLO)?,
            degree: get_u16(e, f::DEGREE),
            state: StateBits(get_u8(e, f::STATE)),
        })
    }

    fn emit(&self, e: &mut [u8]) -> Result<()> {
        use field::entry as f;
        put_addr(e, f::NEIGHBOUR, node_addr(self.neighbour)?);
        put_u16(e, f::DEGREE, self.degree);
        put_u8(e, f::STATE, self.state.0);
        Ok(())
    }
}

/// TIER_HELLO (type 136, long channel, heads, one hop).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TierHelloRepr {
    /// Level of the tier (3 for the heads' own clustering).
    pub level: u8,
    /// The sender's state bits.
    pub state: StateBits,
    /// Its clustering round (0 for a member).
    pub round: u8,
    /// Hops to its tier head (none: unclustered, 255 on the wire).
    pub hops: Option<u8>,
    /// Its degree in the tier's graph.
    pub degree: u16,
    /// Its tier head (none: unclustered, 0.0.0.0 on the wire).
    pub head: Option<NodeId>,
    /// Its tier neighbours.
    pub entries: Vec<TierEntry>,
}

impl TierHelloRepr {
    /// Parses the body (see the [module docs](super) for addresses that are
    /// not nodes').
    pub fn parse(body: &[u8]) -> Result<Self> {
        let v = TierHello::new_checked(body)?;
        Ok(TierHelloRepr {
            level: v.level(),
            state: v.state(),
            round: v.round(),
            hops: opt_u8(v.hops()),
            degree: v.degree(),
            head: opt_node(get_addr(v.b(), field::HEAD), msg_type::TIER_HELLO)?,
            entries: collect_all(v.entries())?,
        })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        LAYOUT.body_len(self.entries.len())
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let n = count16(self.entries.len(), "TIER_HELLO entries")?;
        LAYOUT.emit(out, self.entries.len(), |b| {
            put_u8(b, field::LEVEL, self.level);
            put_u8(b, field::STATE, self.state.0);
            put_u8(b, field::ROUND, self.round);
            put_u8(b, field::HOPS, wire_u8(self.hops, "tier hops 255")?);
            put_u16(b, field::DEGREE, self.degree);
            put_u16(b, field::COUNT, n);
            put_addr(b, field::HEAD, opt_node_addr(self.head)?);
            for (i, e) in self.entries.iter().enumerate() {
                e.emit(LAYOUT.entry_mut(b, i))?;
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
    fn tier_hello_fixture() {
        let t = TierHelloRepr {
            level: 3,
            state: StateBits::CLUSTERED,
            round: 0,
            hops: Some(2),
            degree: 4,
            head: Some(a(9)),
            entries: vec![
                TierEntry { neighbour: a(7), degree: 5, state: StateBits::CLUSTERED | StateBits::SAME_CLUSTER },
                TierEntry { neighbour: a(8), degree: 1, state: StateBits::NONE },
            ],
        };
        #[rustfmt::skip]
        let want: [u8; 28] = [
            3, 1, 0, 2, 0, 4, 0, 2, // level 3, clustered, round 0, 2 hops, degree 4, 2 entries
            10, 0, 0, 9,            // tier head 10.0.0.9
            10, 0, 0, 7, 0, 5, 5, 0, // 10.0.0.7, degree 5, clustered, same tier cluster
            10, 0, 0, 8, 0, 1, 0, 0, // 10.0.0.8, degree 1, unclustered
        ];
        let mut out = Vec::new();
        t.emit(&mut out).unwrap();
        assert_eq!(out, want);
        assert_eq!(t.buffer_len(), want.len());
        assert_eq!(TierHelloRepr::parse(&want).unwrap(), t);
        assert!(TierHelloRepr::parse(&want[..27]).is_err());
        assert_eq!(purpose_split(msg_type::TIER_HELLO, 12 + 28), (40, 0));
        let v = TierHello::new_checked(&want[..]).unwrap();
        assert_eq!((v.level(), v.round(), v.hops(), v.degree(), v.entry_count()), (3, 0, 2, 4, 2));
        let mut unclustered = want;
        unclustered[3] = 255;
        unclustered[8..12].copy_from_slice(&[0; 4]);
        let u = TierHelloRepr::parse(&unclustered).unwrap();
        assert_eq!((u.hops, u.head), (None, None));
        assert!(TierHelloRepr { hops: Some(255), ..t }.emit(&mut Vec::new()).is_err());
    }
}
