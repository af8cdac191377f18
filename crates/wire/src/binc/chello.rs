//! C-HELLO (type 131): long channel, heads only, every T_C-HELLO, TTL 1.
//! The heads' HELLO: link sensing and MPR signalling between heads, and
//! each group's shape, velocity, leader and velocity-loop suppression tag.

use std::net::Ipv4Addr;

use super::layout::{
    Layout, body_view, collect_all, count16, get_addr, get_f32, get_u8, get_u16, get_vec2, put_addr, put_f32, put_u8,
    put_u16, put_vec2,
};
use super::{FollowTag, node, node_addr, opt_node, opt_node_addr};
use crate::{LinkCode, NodeId, Result, msg_type};

/// Byte ranges of the body (fixed part) and of one entry.
/// Each field constant is described by its `doc` string, the text of
/// docs/messages.md.
pub(crate) mod field {
    use crate::binc::layout::{Field, Layout};
    use crate::msg_type;

    pub const CENTER: Field = Field::c(0..8, "group centre P_m");
    pub const RADIUS: Field = Field::c(8..12, "equivalent radius R_m");
    pub const VELOCITY: Field = Field::c(12..20, "group velocity V_m (the leader's)");
    pub const LEADER: Field = Field::c(20..24, "leader id (0.0.0.0 unknown)");
    pub const VELOCITY_SEQ: Field = Field::c(24..26, "velocity identification sequence number");
    pub const FOLLOWED_SEQ: Field = Field::c(26..28, "followed group's sequence number (0 if none)");
    pub const FOLLOWED_GROUP: Field = Field::c(28..32, "followed group's head id (0.0.0.0 none)");
    pub const DEGREE: Field = Field::r(32..34, "the head's short-channel degree");
    pub const MEMBERS: Field = Field::r(34..36, "UAVs in the group, head included");
    pub const COUNT: Field = Field::r(36..38, "number of group entries g");
    pub const RESERVED: Field = Field::r(38..40, "reserved");

    /// One neighbouring group.
    pub mod entry {
        use crate::binc::layout::Field;
        pub const HEAD: Field = Field::r(0..4, "head id");
        pub const CODE: Field = Field::r(4..5, "long-channel link code");
        pub const RESERVED: Field = Field::r(5..6, "reserved");
        pub const MEMBERS: Field = Field::r(6..8, "group size (as its last C-HELLO said; 0 if not heard)");
        pub const CENTER: Field = Field::c(8..16, "group centre");
        pub const RADIUS: Field = Field::c(16..20, "equivalent radius");
        pub const VELOCITY: Field = Field::c(20..28, "group velocity");
    }

    /// The body: the fixed part, then the entries.
    pub const LAYOUT: Layout = Layout {
        msg_type: msg_type::C_HELLO,
        fixed: &[
            CENTER,
            RADIUS,
            VELOCITY,
            LEADER,
            VELOCITY_SEQ,
            FOLLOWED_SEQ,
            FOLLOWED_GROUP,
            DEGREE,
            MEMBERS,
            COUNT,
            RESERVED,
        ],
        entry: &[
            entry::HEAD,
            entry::CODE,
            entry::RESERVED,
            entry::MEMBERS,
            entry::CENTER,
            entry::RADIUS,
            entry::VELOCITY,
        ],
        list: ("g", "neighbouring groups"),
    };
    const _: () = assert!(LAYOUT.is_contiguous());
}

const LAYOUT: Layout = field::LAYOUT;

body_view!(
    /// A zero-copy view of a C-HELLO body.
    CHello,
    LAYOUT,
    |b| usize::from(get_u16(b, field::COUNT))
);

impl<T: AsRef<[u8]>> CHello<T> {
    /// Group centre P_m, m.
    pub fn center(&self) -> [f32; 2] {
        get_vec2(self.b(), field::CENTER)
    }
    /// Equivalent radius R_m, m.
    pub fn radius(&self) -> f32 {
        get_f32(self.b(), field::RADIUS)
    }
    /// Group velocity V_m, m/s.
    pub fn velocity(&self) -> [f32; 2] {
        get_vec2(self.b(), field::VELOCITY)
    }
    /// Leader address, as sent (0.0.0.0 unknown).
    pub fn leader(&self) -> Ipv4Addr {
        get_addr(self.b(), field::LEADER)
    }
    /// The head's velocity identification sequence number.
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
    /// The head's short-channel degree.
    pub fn degree(&self) -> u16 {
        get_u16(self.b(), field::DEGREE)
    }
    /// UAVs in the group.
    pub fn members(&self) -> u16 {
        get_u16(self.b(), field::MEMBERS)
    }
    /// Number of group entries.
    pub fn entry_count(&self) -> u16 {
        get_u16(self.b(), field::COUNT)
    }
    /// The group entries, each decoded as it is reached.
    pub fn groups(&self) -> impl ExactSizeIterator<Item = Result<GroupEntry>> + '_ {
        (0..usize::from(self.entry_count())).map(|i| GroupEntry::parse(LAYOUT.entry_bytes(self.b(), i)))
    }
}

/// One neighbouring group in a C-HELLO.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupEntry {
    /// (R) Head of the group.
    pub head: NodeId,
    /// (R) Long-channel link code between the two heads.
    pub code: LinkCode,
    /// (R) Number of UAVs in the group.
    pub members: u16,
    /// (C) Group centre P_k, m.
    pub center: [f32; 2],
    /// (C) Equivalent radius R_k, m.
    pub radius: f32,
    /// (C) Group velocity V_k, m/s.
    pub velocity: [f32; 2],
}

impl GroupEntry {
    fn parse(e: &[u8]) -> Result<GroupEntry> {
        use field::entry as f;
        Ok(GroupEntry {
            head: node(get_addr(e, f::HEAD), msg_type::C_HELLO)?,
            code: LinkCode(get_u8(e, f::CODE)),
            members: get_u16(e, f::MEMBERS),
            center: get_vec2(e, f::CENTER),
            radius: get_f32(e, f::RADIUS),
            velocity: get_vec2(e, f::VELOCITY),
        })
    }

    fn emit(&self, e: &mut [u8]) -> Result<()> {
        use field::entry as f;
        put_addr(e, f::HEAD, node_addr(self.head)?);
        put_u8(e, f::CODE, self.code.0);
        put_u16(e, f::MEMBERS, self.members);
        put_vec2(e, f::CENTER, self.center);
        put_f32(e, f::RADIUS, self.radius);
        put_vec2(e, f::VELOCITY, self.velocity);
        Ok(())
    }
}

/// C-HELLO (type 131, long channel, heads only).
#[derive(Debug, Clone, PartialEq)]
pub struct CHelloRepr {
    /// (C) Group centre P_m, m.
    pub center: [f32; 2],
    /// (C) Equivalent radius R_m, m.
    pub radius: f32,
    /// (C) Group velocity V_m (the leader's), m/s.
    pub velocity: [f32; 2],
    /// (C) The formation leader (none: unknown, 0.0.0.0 on the wire).
    pub leader: Option<NodeId>,
    /// (C) Velocity-loop suppression.
    pub follow: FollowTag,
    /// (R) The head's short-channel connectivity degree.
    pub degree: u16,
    /// (R) Members in the group, head included.
    pub members: u16,
    /// Neighbouring groups (heads heard on the long channel).
    pub groups: Vec<GroupEntry>,
}

impl CHelloRepr {
    /// Parses the body (see the [module docs](super) for addresses that are
    /// not nodes').
    pub fn parse(body: &[u8]) -> Result<Self> {
        let v = CHello::new_checked(body)?;
        let t = msg_type::C_HELLO;
        let r = CHelloRepr {
            center: v.center(),
            radius: v.radius(),
            velocity: v.velocity(),
            leader: opt_node(v.leader(), t)?,
            follow: FollowTag {
                velocity_seq: v.velocity_seq(),
                followed_group: opt_node(v.followed_group(), t)?,
                followed_seq: v.followed_seq(),
            },
            degree: v.degree(),
            members: v.members(),
            groups: collect_all(v.groups())?,
        };
        let own = r.center.into_iter().chain([r.radius]).chain(r.velocity);
        let groups = r.groups.iter().flat_map(|g| g.center.into_iter().chain([g.radius]).chain(g.velocity));
        crate::error::all_finite(t, own.chain(groups))?;
        Ok(r)
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        LAYOUT.body_len(self.groups.len())
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let n = count16(self.groups.len(), "C-HELLO groups")?;
        LAYOUT.emit(out, self.groups.len(), |b| {
            put_vec2(b, field::CENTER, self.center);
            put_f32(b, field::RADIUS, self.radius);
            put_vec2(b, field::VELOCITY, self.velocity);
            put_addr(b, field::LEADER, opt_node_addr(self.leader)?);
            put_u16(b, field::VELOCITY_SEQ, self.follow.velocity_seq);
            put_u16(b, field::FOLLOWED_SEQ, self.follow.followed_seq);
            put_addr(b, field::FOLLOWED_GROUP, opt_node_addr(self.follow.followed_group)?);
            put_u16(b, field::DEGREE, self.degree);
            put_u16(b, field::MEMBERS, self.members);
            put_u16(b, field::COUNT, n);
            for (i, g) in self.groups.iter().enumerate() {
                g.emit(LAYOUT.entry_mut(b, i))?;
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
    use crate::{LinkType, NeighborType};

    #[test]
    fn chello_fixture() {
        let c = CHelloRepr {
            center: [10.0, 20.0],
            radius: 150.0,
            velocity: [19.0, 1.0],
            leader: Some(a(3)),
            follow: FollowTag::default(),
            degree: 6,
            members: 12,
            groups: vec![GroupEntry {
                head: a(40),
                code: LinkCode::new(LinkType::Sym, NeighborType::SymNeigh),
                members: 8,
                center: [900.0, 0.0],
                radius: 120.0,
                velocity: [20.0, 0.0],
            }],
        };
        #[rustfmt::skip]
        let want: [u8; 68] = [
            0x41, 0x20, 0, 0, 0x41, 0xa0, 0, 0,   // centre 10, 20
            0x43, 0x16, 0, 0,                     // radius 150
            0x41, 0x98, 0, 0, 0x3f, 0x80, 0, 0,   // velocity 19, 1
            10, 0, 0, 3,                          // leader
            0, 0, 0, 0, 0, 0, 0, 0,               // empty follow tag
            0, 6, 0, 12, 0, 1, 0, 0,              // degree, members, 1 group, reserved
            10, 0, 0, 40, 0x06, 0, 0, 8,          // group: head, SYM|SYM, reserved, size
            0x44, 0x61, 0, 0, 0, 0, 0, 0,         // group centre 900, 0
            0x42, 0xf0, 0, 0,                     // group radius 120
            0x41, 0xa0, 0, 0, 0, 0, 0, 0,         // group velocity 20, 0
        ];
        let mut out = Vec::new();
        c.emit(&mut out).unwrap();
        assert_eq!(out, want);
        assert_eq!(c.buffer_len(), want.len());
        assert_eq!(CHelloRepr::parse(&want).unwrap(), c);
        assert!(CHelloRepr::parse(&want[..67]).is_err());
        assert_eq!(purpose_split(msg_type::C_HELLO, 12 + 68), (12 + 68 - 52, 52));
        let v = CHello::new_checked(&want[..]).unwrap();
        assert_eq!((v.degree(), v.members(), v.entry_count()), (6, 12, 1));
        // A group entry must name a node.
        let mut b = want;
        b[40..44].copy_from_slice(&[0; 4]);
        assert!(CHelloRepr::parse(&b).is_err());
    }
}
