//! TIER_HTC (type 137): long channel, tier heads, every T_HTC, TTL 255,
//! flooded over the whole head graph through long-channel MPRs and kept
//! only by tier heads, when the hierarchy has three levels. A tier head's
//! directory entry for its tier cluster: the tier heads whose clusters
//! border it, the heads of its tier cluster and the UAVs of their
//! clusters. All routing data.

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
    pub const TIERS: Field = Field::r(2..4, "number of bordering tier heads t");
    pub const HEADS: Field = Field::r(4..6, "number of heads h");
    pub const UAVS: Field = Field::r(6..8, "number of UAVs u");

    /// One address of the three lists.
    pub mod entry {
        use crate::binc::layout::Field;
        pub const ADDRESS: Field = Field::r(
            0..4,
            "address: the t tier heads whose tier clusters border the originator's, then the h heads of its tier cluster, then the u other UAVs of their clusters",
        );
    }

    /// The body: the fixed part, then the entries.
    pub const LAYOUT: Layout = Layout {
        msg_type: msg_type::TIER_HTC,
        fixed: &[ANSN, TIERS, HEADS, UAVS],
        entry: &[entry::ADDRESS],
        list: ("(t + h + u)", "addresses"),
    };
    const _: () = assert!(LAYOUT.is_contiguous());
}

const LAYOUT: Layout = field::LAYOUT;

body_view!(
    /// A zero-copy view of a TIER_HTC body.
    TierHtc,
    LAYOUT,
    |b| usize::from(get_u16(b, field::TIERS)) + usize::from(get_u16(b, field::HEADS)) + usize::from(get_u16(b, field::UAVS))
);

impl<T: AsRef<[u8]>> TierHtc<T> {
    /// Advertised neighbour sequence number.
    pub fn ansn(&self) -> u16 {
        get_u16(self.b(), field::ANSN)
    }
    /// Number of bordering tier heads.
    pub fn tier_count(&self) -> u16 {
        get_u16(self.b(), field::TIERS)
    }
    /// Number of heads.
    pub fn head_count(&self) -> u16 {
        get_u16(self.b(), field::HEADS)
    }
    /// Number of UAVs.
    pub fn uav_count(&self) -> u16 {
        get_u16(self.b(), field::UAVS)
    }

    fn nodes(&self, from: usize, n: u16) -> impl ExactSizeIterator<Item = Result<NodeId>> + '_ {
        (from..from + usize::from(n))
            .map(|i| node(get_addr(LAYOUT.entry_bytes(self.b(), i), field::entry::ADDRESS), msg_type::TIER_HTC))
    }
    /// The bordering tier heads, each decoded as it is reached.
    pub fn tiers(&self) -> impl ExactSizeIterator<Item = Result<NodeId>> + '_ {
        self.nodes(0, self.tier_count())
    }
    /// The heads of the tier cluster.
    pub fn heads(&self) -> impl ExactSizeIterator<Item = Result<NodeId>> + '_ {
        self.nodes(usize::from(self.tier_count()), self.head_count())
    }
    /// The other UAVs of their clusters.
    pub fn uavs(&self) -> impl ExactSizeIterator<Item = Result<NodeId>> + '_ {
        self.nodes(usize::from(self.tier_count()) + usize::from(self.head_count()), self.uav_count())
    }
}

/// TIER_HTC (type 137, long channel, tier heads, flooded over the head
/// graph). All routing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TierHtcRepr {
    /// Advertised neighbour sequence number.
    pub ansn: u16,
    /// Tier heads whose tier clusters border the originator's.
    pub tiers: Vec<NodeId>,
    /// Heads of the originator's tier cluster (itself included).
    pub heads: Vec<NodeId>,
    /// The other UAVs of those heads' clusters.
    pub uavs: Vec<NodeId>,
}

impl TierHtcRepr {
    /// Parses the body (see the [module docs](super) for addresses that are
    /// not nodes').
    pub fn parse(body: &[u8]) -> Result<Self> {
        let v = TierHtc::new_checked(body)?;
        Ok(TierHtcRepr {
            ansn: v.ansn(),
            tiers: collect_all(v.tiers())?,
            heads: collect_all(v.heads())?,
            uavs: collect_all(v.uavs())?,
        })
    }

    fn len(&self) -> usize {
        self.tiers.len() + self.heads.len() + self.uavs.len()
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        LAYOUT.body_len(self.len())
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let nt = count16(self.tiers.len(), "TIER_HTC tier heads")?;
        let nh = count16(self.heads.len(), "TIER_HTC heads")?;
        let nu = count16(self.uavs.len(), "TIER_HTC UAVs")?;
        LAYOUT.emit(out, self.len(), |b| {
            put_u16(b, field::ANSN, self.ansn);
            put_u16(b, field::TIERS, nt);
            put_u16(b, field::HEADS, nh);
            put_u16(b, field::UAVS, nu);
            for (i, n) in self.tiers.iter().chain(&self.heads).chain(&self.uavs).enumerate() {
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
    fn tier_htc_fixture() {
        let h = TierHtcRepr { ansn: 3, tiers: vec![a(50)], heads: vec![a(5), a(6)], uavs: vec![a(7)] };
        #[rustfmt::skip]
        let want = [
            0, 3, 0, 1, 0, 2, 0, 1, // ANSN 3, 1 tier head, 2 heads, 1 UAV
            10, 0, 0, 50, 10, 0, 0, 5, 10, 0, 0, 6, 10, 0, 0, 7,
        ];
        let mut out = Vec::new();
        h.emit(&mut out).unwrap();
        assert_eq!(out, want);
        assert_eq!(h.buffer_len(), want.len());
        assert_eq!(TierHtcRepr::parse(&want).unwrap(), h);
        assert!(TierHtcRepr::parse(&want[..23]).is_err());
        assert_eq!(purpose_split(msg_type::TIER_HTC, 36), (36, 0));
        let mut b = want;
        b[8] = 11;
        assert!(TierHtcRepr::parse(&b).is_err(), "11.0.0.50 is not a node");
    }
}
