//! BINC HELLO (type 129): short channel, every node, every T_HELLO, TTL 1.
//! The RFC 3626 HELLO's link sensing fused with the sender's clustering
//! state, formation fields and motion and, per neighbour, its clustering
//! state, degree and last reported position.

use std::net::Ipv4Addr;

use super::layout::{
    Layout, body_view, collect_all, count16, get_addr, get_u8, get_u16, get_vec2, put_addr, put_u8, put_u16, put_vec2,
};
use super::{FollowTag, StateBits, node, node_addr, opt_node, opt_node_addr, opt_u8, wire_u8};
use crate::{LinkCode, NodeId, Result, msg_type};

/// Byte ranges of the body (fixed part) and of one entry.
/// Each field constant is described by its `doc` string, the text of
/// docs/messages.md.
pub(crate) mod field {
    use crate::binc::layout::{Field, Layout};
    use crate::msg_type;

    pub const DEGREE: Field =
        Field::r(0..2, "connectivity degree c_i (rounds >= 2: unclustered symmetric neighbours only)");
    pub const STATE: Field = Field::r(2..3, "state: bit 0 clustered, bit 1 head");
    pub const ROUND: Field = Field::r(3..4, "clustering round");
    pub const WILLINGNESS: Field = Field::r(4..5, "willingness");
    pub const HOPS_TO_HEAD: Field = Field::r(5..6, "hops to the head (0 head, 255 unknown)");
    pub const SOCIAL_LEVEL: Field = Field::c(6..7, "social level (hops from the leader; 255 unassigned)");
    pub const RESERVED: Field = Field::r(7..8, "reserved");
    pub const HEAD: Field = Field::r(8..12, "head id (0.0.0.0 unclustered)");
    pub const LEADER: Field = Field::c(12..16, "leader id (0.0.0.0 unknown)");
    pub const VELOCITY_SEQ: Field =
        Field::c(16..18, "velocity identification sequence number (heads; 0 from other nodes)");
    pub const FOLLOWED_SEQ: Field = Field::c(18..20, "followed group's sequence number (0 if none)");
    pub const FOLLOWED_GROUP: Field = Field::c(20..24, "followed group's head id (0.0.0.0 none)");
    pub const POSITION: Field = Field::c(24..32, "position x, y");
    pub const VELOCITY: Field = Field::c(32..40, "velocity x, y");
    pub const COUNT: Field = Field::r(40..42, "number of neighbour entries k");
    pub const RESERVED2: Field = Field::r(42..44, "reserved");

    /// One neighbour entry.
    pub mod entry {
        use crate::binc::layout::Field;
        pub const NEIGHBOUR: Field = Field::r(0..4, "neighbour address");
        pub const CODE: Field = Field::r(4..5, "RFC 3626 link code");
        pub const FLAGS: Field = Field::r(5..6, "flags: bit 0 clustered, bit 1 head, bit 2 in the sender's cluster");
        pub const DEGREE: Field = Field::r(6..8, "the neighbour's degree");
        pub const POSITION: Field = Field::c(8..16, "the neighbour's last reported position x, y");
    }

    /// The body: the fixed part, then the entries.
    pub const LAYOUT: Layout = Layout {
        msg_type: msg_type::BINC_HELLO,
        fixed: &[
            DEGREE,
            STATE,
            ROUND,
            WILLINGNESS,
            HOPS_TO_HEAD,
            SOCIAL_LEVEL,
            RESERVED,
            HEAD,
            LEADER,
            VELOCITY_SEQ,
            FOLLOWED_SEQ,
            FOLLOWED_GROUP,
            POSITION,
            VELOCITY,
            COUNT,
            RESERVED2,
        ],
        entry: &[entry::NEIGHBOUR, entry::CODE, entry::FLAGS, entry::DEGREE, entry::POSITION],
        list: ("k", "neighbour entries"),
    };
    const _: () = assert!(LAYOUT.is_contiguous());
}

const LAYOUT: Layout = field::LAYOUT;

body_view!(
    /// A zero-copy view of a BINC HELLO body.
    BincHello,
    LAYOUT,
    |b| usize::from(get_u16(b, field::COUNT))
);

impl<T: AsRef<[u8]>> BincHello<T> {
    /// Connectivity degree c_i.
    pub fn degree(&self) -> u16 {
        get_u16(self.b(), field::DEGREE)
    }
    /// State bits of the sender.
    pub fn state(&self) -> StateBits {
        StateBits(get_u8(self.b(), field::STATE))
    }
    /// Clustering round.
    pub fn round(&self) -> u8 {
        get_u8(self.b(), field::ROUND)
    }
    /// Willingness to forward.
    pub fn willingness(&self) -> u8 {
        get_u8(self.b(), field::WILLINGNESS)
    }
    /// Hops to the head, as sent (255 unknown).
    pub fn hops_to_head(&self) -> u8 {
        get_u8(self.b(), field::HOPS_TO_HEAD)
    }
    /// Social level, as sent (255 unassigned).
    pub fn social_level(&self) -> u8 {
        get_u8(self.b(), field::SOCIAL_LEVEL)
    }
    /// Head address, as sent (0.0.0.0 unclustered).
    pub fn head(&self) -> Ipv4Addr {
        get_addr(self.b(), field::HEAD)
    }
    /// Leader address, as sent (0.0.0.0 unknown).
    pub fn leader(&self) -> Ipv4Addr {
        get_addr(self.b(), field::LEADER)
    }
    /// The sender's velocity identification sequence number.
    pub fn velocity_seq(&self) -> u16 {
        get_u16(self.b(), field::VELOCITY_SEQ)
    }
    /// The followed group's sequence number.
    pub fn followed_seq(&self) -> u16 {
        get_u16(self.b(), field::FOLLOWED_SEQ)
    }
    /// The followed group's head address, as sent (0.0.0.0 none).
    pub fn followed_group(&self) -> Ipv4Addr {
        get_addr(self.b(), field::FOLLOWED_GROUP)
    }
    /// Position, m.
    pub fn position(&self) -> [f32; 2] {
        get_vec2(self.b(), field::POSITION)
    }
    /// Velocity, m/s.
    pub fn velocity(&self) -> [f32; 2] {
        get_vec2(self.b(), field::VELOCITY)
    }
    /// Number of neighbour entries.
    pub fn entry_count(&self) -> u16 {
        get_u16(self.b(), field::COUNT)
    }
    /// The neighbour entries, each decoded as it is reached.
    pub fn entries(&self) -> impl ExactSizeIterator<Item = Result<HelloEntry>> + '_ {
        (0..usize::from(self.entry_count())).map(|i| HelloEntry::parse(LAYOUT.entry_bytes(self.b(), i)))
    }
}

/// One neighbour entry of a BINC HELLO.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HelloEntry {
    /// (R) The neighbour.
    pub neighbour: NodeId,
    /// (R) Link code, as in RFC 3626 HELLO.
    pub code: LinkCode,
    /// (R) State bits of the neighbour as the sender knows them, with
    /// [`StateBits::SAME_CLUSTER`].
    pub flags: StateBits,
    /// (R) The neighbour's connectivity degree.
    pub degree: u16,
    /// (C) The neighbour's last reported position, m.
    pub position: [f32; 2],
}

impl HelloEntry {
    fn parse(e: &[u8]) -> Result<HelloEntry> {
        use field::entry as f;
        Ok(HelloEntry {
            neighbour: node(get_addr(e, f::NEIGHBOUR), msg_type::BINC_HELLO)?,
            code: LinkCode(get_u8(e, f::CODE)),
            flags: StateBits(get_u8(e, f::FLAGS)),
            degree: get_u16(e, f::DEGREE),
            position: get_vec2(e, f::POSITION),
        })
    }

    fn emit(&self, e: &mut [u8]) -> Result<()> {
        use field::entry as f;
        put_addr(e, f::NEIGHBOUR, node_addr(self.neighbour)?);
        put_u8(e, f::CODE, self.code.0);
        put_u8(e, f::FLAGS, self.flags.0);
        put_u16(e, f::DEGREE, self.degree);
        put_vec2(e, f::POSITION, self.position);
        Ok(())
    }
}

/// BINC HELLO (type 129, short channel, every node).
#[derive(Debug, Clone, PartialEq)]
pub struct BincHelloRepr {
    /// (R) Connectivity degree c_i (in clustering rounds after the first,
    /// counting unclustered neighbours only).
    pub degree: u16,
    /// (R) State bits of the sender.
    pub state: StateBits,
    /// (R) Clustering round.
    pub round: u8,
    /// (R) Willingness to forward (RFC 3626 section 18.8).
    pub willingness: u8,
    /// (R) Hops to the head (0 for a head; none: unknown, 255 on the wire).
    pub hops_to_head: Option<u8>,
    /// (C) Social level, hops from the formation leader (none: unassigned,
    /// 255 on the wire).
    pub social_level: Option<u8>,
    /// (R) The sender's head (none: unclustered, 0.0.0.0 on the wire).
    pub head: Option<NodeId>,
    /// (C) The leader of the sender's formation (none: unknown).
    pub leader: Option<NodeId>,
    /// (C) Velocity-loop suppression.
    pub follow: FollowTag,
    /// (C) Position, m.
    pub position: [f32; 2],
    /// (C) Velocity, m/s.
    pub velocity: [f32; 2],
    /// Neighbour entries.
    pub entries: Vec<HelloEntry>,
}

impl BincHelloRepr {
    /// Parses the body (see the [module docs](super) for addresses that are
    /// not nodes').
    pub fn parse(body: &[u8]) -> Result<Self> {
        let v = BincHello::new_checked(body)?;
        let t = msg_type::BINC_HELLO;
        let r = BincHelloRepr {
            degree: v.degree(),
            state: v.state(),
            round: v.round(),
            willingness: v.willingness(),
            hops_to_head: opt_u8(v.hops_to_head()),
            social_level: opt_u8(v.social_level()),
            head: opt_node(v.head(), t)?,
            leader: opt_node(v.leader(), t)?,
            follow: FollowTag {
                velocity_seq: v.velocity_seq(),
                followed_group: opt_node(v.followed_group(), t)?,
                followed_seq: v.followed_seq(),
            },
            position: v.position(),
            velocity: v.velocity(),
            entries: collect_all(v.entries())?,
        };
        let entries = r.entries.iter().flat_map(|e| e.position);
        crate::error::all_finite(t, r.position.into_iter().chain(r.velocity).chain(entries))?;
        Ok(r)
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        LAYOUT.body_len(self.entries.len())
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let n = count16(self.entries.len(), "BINC HELLO entries")?;
        LAYOUT.emit(out, self.entries.len(), |b| {
            put_u16(b, field::DEGREE, self.degree);
            put_u8(b, field::STATE, self.state.0);
            put_u8(b, field::ROUND, self.round);
            put_u8(b, field::WILLINGNESS, self.willingness);
            put_u8(b, field::HOPS_TO_HEAD, wire_u8(self.hops_to_head, "hops to head 255")?);
            put_u8(b, field::SOCIAL_LEVEL, wire_u8(self.social_level, "social level 255")?);
            put_addr(b, field::HEAD, opt_node_addr(self.head)?);
            put_addr(b, field::LEADER, opt_node_addr(self.leader)?);
            put_u16(b, field::VELOCITY_SEQ, self.follow.velocity_seq);
            put_u16(b, field::FOLLOWED_SEQ, self.follow.followed_seq);
            put_addr(b, field::FOLLOWED_GROUP, opt_node_addr(self.follow.followed_group)?);
            put_vec2(b, field::POSITION, self.position);
            put_vec2(b, field::VELOCITY, self.velocity);
            put_u16(b, field::COUNT, n);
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
    use crate::{LinkType, NeighborType, WireError};

    fn repr() -> BincHelloRepr {
        BincHelloRepr {
            degree: 3,
            state: StateBits::CLUSTERED,
            round: 1,
            willingness: 3,
            hops_to_head: Some(1),
            social_level: Some(2),
            head: Some(a(9)),
            leader: Some(a(7)),
            follow: FollowTag { velocity_seq: 0x0102, followed_group: Some(a(5)), followed_seq: 0x0304 },
            position: [1.0, -2.0],
            velocity: [20.0, 0.5],
            entries: vec![HelloEntry {
                neighbour: a(9),
                code: LinkCode::new(LinkType::Sym, NeighborType::MprNeigh),
                flags: StateBits::CLUSTERED | StateBits::HEAD | StateBits::SAME_CLUSTER,
                degree: 5,
                position: [100.0, 0.0],
            }],
        }
    }

    #[rustfmt::skip]
    const WANT: [u8; 60] = [
        0x00, 0x03, 0x01, 0x01, 0x03, 0x01, 0x02, 0x00, // degree, state, round, will, hops, level, rsvd
        10, 0, 0, 9, 10, 0, 0, 7,                         // head, leader
        0x01, 0x02, 0x03, 0x04, 10, 0, 0, 5,              // velocity seq, followed seq, followed group
        0x3f, 0x80, 0, 0, 0xc0, 0x00, 0, 0,               // position 1, -2
        0x41, 0xa0, 0, 0, 0x3f, 0x00, 0, 0,               // velocity 20, 0.5
        0x00, 0x01, 0x00, 0x00,                           // 1 entry, reserved
        10, 0, 0, 9, 0x0a, 0x07, 0x00, 0x05,              // entry: addr, MPR|SYM, flags, degree 5
        0x42, 0xc8, 0, 0, 0, 0, 0, 0,                     // entry position 100, 0
    ];

    #[test]
    fn hello_fixture() {
        let h = repr();
        let mut out = Vec::new();
        h.emit(&mut out).unwrap();
        assert_eq!(out, WANT);
        assert_eq!(h.buffer_len(), WANT.len());
        assert_eq!(BincHelloRepr::parse(&WANT).unwrap(), h);
        assert!(BincHelloRepr::parse(&WANT[..WANT.len() - 1]).is_err());
        let mut extra = WANT.to_vec();
        extra.push(0);
        assert!(BincHelloRepr::parse(&extra).is_err());
        // A count larger than the body is an error, not an allocation.
        let mut lie = WANT;
        lie[40] = 0xff;
        assert!(BincHelloRepr::parse(&lie).is_err());
        // 12 header + 44 + 16: control is level (1) + leader..velocity (28) + entry position (8).
        assert_eq!(purpose_split(msg_type::BINC_HELLO, 12 + WANT.len()), (12 + 60 - 37, 37));
    }

    #[test]
    fn sentinels_and_foreign_addresses() {
        let none = BincHelloRepr {
            state: StateBits::NONE,
            hops_to_head: None,
            social_level: None,
            head: None,
            leader: None,
            follow: FollowTag::default(),
            entries: Vec::new(),
            ..repr()
        };
        let mut out = Vec::new();
        none.emit(&mut out).unwrap();
        assert_eq!(&out[2..16], &[0, 1, 3, 255, 255, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
        assert_eq!(&out[20..24], &[0; 4]);
        assert_eq!(BincHelloRepr::parse(&out).unwrap(), none);
        // Some(255) has no encoding; a failed emit leaves the output alone.
        let mut out = vec![7];
        assert!(BincHelloRepr { hops_to_head: Some(255), ..repr() }.emit(&mut out).is_err());
        assert_eq!(out, [7]);
        // An address outside the nodes' range fails the parse.
        let mut b = WANT;
        b[8] = 192;
        let addr = std::net::Ipv4Addr::new(192, 0, 0, 9);
        assert_eq!(BincHelloRepr::parse(&b), Err(WireError::NotANode { msg_type: msg_type::BINC_HELLO, addr }));
        let mut b = WANT;
        b[44..48].copy_from_slice(&[0; 4]);
        assert!(BincHelloRepr::parse(&b).is_err(), "an entry must name a node");
    }

    #[test]
    fn view_reads_the_wire_values() {
        let v = BincHello::new_checked(&WANT[..]).unwrap();
        assert_eq!((v.degree(), v.state(), v.round(), v.willingness()), (3, StateBits::CLUSTERED, 1, 3));
        assert_eq!((v.hops_to_head(), v.social_level(), v.entry_count()), (1, 2, 1));
        assert_eq!(v.head(), std::net::Ipv4Addr::new(10, 0, 0, 9));
        assert_eq!(v.entries().next().unwrap().unwrap(), repr().entries[0]);
        assert!(BincHello::new_checked(&WANT[..43]).is_err());
    }
}
