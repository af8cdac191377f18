//! binc's fused messages (Section IV-B-1 of the paper), in the RFC 3626
//! private range. Each field is marked as routing (R) or control (C) data;
//! docs/messages.md lists the layouts and [`purpose_split`] the byte split
//! used for overhead accounting.

use std::net::Ipv4Addr;

use crate::cursor::{Reader, Writer, count16};
use crate::{LinkCode, MESSAGE_HEADER_LEN, Result, msg_type};

/// Cluster state bits of the HELLO header and entry flags.
pub mod state_bits {
    /// The node belongs to a cluster.
    pub const CLUSTERED: u8 = 0x01;
    /// The node is a cluster head.
    pub const HEAD: u8 = 0x02;
    /// (Entries only) the neighbour is in the sender's cluster.
    pub const SAME_CLUSTER: u8 = 0x04;
}

/// The velocity-loop-suppression fields (Section IV-D-3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FollowTag {
    /// Identification sequence number of the sender's own velocity.
    pub velocity_seq: u16,
    /// Head id of the group whose velocity change is being followed
    /// (0.0.0.0: none).
    pub followed_group: Ipv4Addr,
    /// The followed group's identification sequence number.
    pub followed_seq: u16,
}

impl Default for FollowTag {
    fn default() -> Self {
        FollowTag { velocity_seq: 0, followed_group: Ipv4Addr::UNSPECIFIED, followed_seq: 0 }
    }
}

/// One neighbour entry of a BINC HELLO.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HelloEntry {
    /// (R) Neighbour interface address.
    pub neighbour: Ipv4Addr,
    /// (R) Link code, as in RFC 3626 HELLO.
    pub code: LinkCode,
    /// (R) [`state_bits`] of the neighbour as the sender knows them.
    pub flags: u8,
    /// (R) The neighbour's connectivity degree.
    pub degree: u16,
    /// (C) The neighbour's last reported position, m.
    pub position: [f32; 2],
}

/// BINC HELLO (type 129, short channel, every node).
#[derive(Debug, Clone, PartialEq)]
pub struct BincHelloRepr {
    /// (R) Connectivity degree c_i (in clustering rounds after the first,
    /// counting unclustered neighbours only).
    pub degree: u16,
    /// (R) [`state_bits`] of the sender.
    pub state: u8,
    /// (R) Clustering round.
    pub round: u8,
    /// (R) Willingness to forward (RFC 3626 section 18.8).
    pub willingness: u8,
    /// (R) Hops to the head (0 for a head, 255 unknown).
    pub hops_to_head: u8,
    /// (C) Social level (hops from the formation leader; 255 unassigned).
    pub social_level: u8,
    /// (R) Head id (0.0.0.0 if unclustered).
    pub head: Ipv4Addr,
    /// (C) Leader id of the sender's formation (0.0.0.0 unknown).
    pub leader: Ipv4Addr,
    /// (C) Velocity-loop suppression.
    pub follow: FollowTag,
    /// (C) Position, m.
    pub position: [f32; 2],
    /// (C) Velocity, m/s.
    pub velocity: [f32; 2],
    /// Neighbour entries.
    pub entries: Vec<HelloEntry>,
}

const HELLO_FIXED: usize = 44;
const HELLO_ENTRY: usize = 16;

impl BincHelloRepr {
    /// Parses the body.
    pub fn parse(body: &[u8]) -> Result<Self> {
        let mut r = Reader::new(body, msg_type::BINC_HELLO);
        let degree = r.u16()?;
        let state = r.u8()?;
        let round = r.u8()?;
        let willingness = r.u8()?;
        let hops_to_head = r.u8()?;
        let social_level = r.u8()?;
        r.skip(1)?;
        let head = r.addr()?;
        let leader = r.addr()?;
        let velocity_seq = r.u16()?;
        let followed_seq = r.u16()?;
        let followed_group = r.addr()?;
        let position = r.vec2()?;
        let velocity = r.vec2()?;
        let n = r.u16()?;
        r.skip(2)?;
        let mut entries = Vec::with_capacity(usize::from(n).min(body.len() / HELLO_ENTRY));
        for _ in 0..n {
            let neighbour = r.addr()?;
            let code = LinkCode(r.u8()?);
            let flags = r.u8()?;
            let degree = r.u16()?;
            let position = r.vec2()?;
            entries.push(HelloEntry { neighbour, code, flags, degree, position });
        }
        r.finish()?;
        Ok(BincHelloRepr {
            degree,
            state,
            round,
            willingness,
            hops_to_head,
            social_level,
            head,
            leader,
            follow: FollowTag { velocity_seq, followed_group, followed_seq },
            position,
            velocity,
            entries,
        })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        HELLO_FIXED + HELLO_ENTRY * self.entries.len()
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let n = count16(self.entries.len(), "BINC HELLO entries")?;
        let mut w = Writer(out);
        w.u16(self.degree).u8(self.state).u8(self.round).u8(self.willingness).u8(self.hops_to_head);
        w.u8(self.social_level).zeros(1).addr(self.head).addr(self.leader);
        w.u16(self.follow.velocity_seq).u16(self.follow.followed_seq).addr(self.follow.followed_group);
        w.vec2(self.position).vec2(self.velocity).u16(n).zeros(2);
        for e in &self.entries {
            w.addr(e.neighbour).u8(e.code.0).u8(e.flags).u16(e.degree).vec2(e.position);
        }
        Ok(())
    }
}

/// One neighbouring group in a C-HELLO.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupEntry {
    /// (R) Head id of the group.
    pub head: Ipv4Addr,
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

/// C-HELLO (type 131, long channel, heads only).
#[derive(Debug, Clone, PartialEq)]
pub struct CHelloRepr {
    /// (C) Group centre P_m, m.
    pub center: [f32; 2],
    /// (C) Equivalent radius R_m, m.
    pub radius: f32,
    /// (C) Group velocity V_m (the leader's), m/s.
    pub velocity: [f32; 2],
    /// (C) Leader id.
    pub leader: Ipv4Addr,
    /// (C) Velocity-loop suppression.
    pub follow: FollowTag,
    /// (R) The head's short-channel connectivity degree.
    pub degree: u16,
    /// (R) Members in the group, head included.
    pub members: u16,
    /// Neighbouring groups (heads heard on the long channel).
    pub groups: Vec<GroupEntry>,
}

const CHELLO_FIXED: usize = 40;
const CHELLO_ENTRY: usize = 28;

impl CHelloRepr {
    /// Parses the body.
    pub fn parse(body: &[u8]) -> Result<Self> {
        let mut r = Reader::new(body, msg_type::C_HELLO);
        let center = r.vec2()?;
        let radius = r.f32()?;
        let velocity = r.vec2()?;
        let leader = r.addr()?;
        let velocity_seq = r.u16()?;
        let followed_seq = r.u16()?;
        let followed_group = r.addr()?;
        let degree = r.u16()?;
        let members = r.u16()?;
        let n = r.u16()?;
        r.skip(2)?;
        let mut groups = Vec::with_capacity(usize::from(n).min(body.len() / CHELLO_ENTRY));
        for _ in 0..n {
            let head = r.addr()?;
            let code = LinkCode(r.u8()?);
            r.skip(1)?;
            let members = r.u16()?;
            let center = r.vec2()?;
            let radius = r.f32()?;
            let velocity = r.vec2()?;
            groups.push(GroupEntry { head, code, members, center, radius, velocity });
        }
        r.finish()?;
        Ok(CHelloRepr {
            center,
            radius,
            velocity,
            leader,
            follow: FollowTag { velocity_seq, followed_group, followed_seq },
            degree,
            members,
            groups,
        })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        CHELLO_FIXED + CHELLO_ENTRY * self.groups.len()
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let n = count16(self.groups.len(), "C-HELLO groups")?;
        let mut w = Writer(out);
        w.vec2(self.center).f32(self.radius).vec2(self.velocity).addr(self.leader);
        w.u16(self.follow.velocity_seq).u16(self.follow.followed_seq).addr(self.follow.followed_group);
        w.u16(self.degree).u16(self.members).u16(n).zeros(2);
        for g in &self.groups {
            w.addr(g.head).u8(g.code.0).zeros(1).u16(g.members).vec2(g.center).f32(g.radius).vec2(g.velocity);
        }
        Ok(())
    }
}

/// One member of a CMN.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemberEntry {
    /// (R) Member id.
    pub member: Ipv4Addr,
    /// (R) Hops from the head.
    pub hops: u8,
    /// (C) Social rank (hops from the leader; 255 unassigned).
    pub rank: u8,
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

const CMN_FIXED: usize = 16;
const CMN_ENTRY: usize = 8;

impl CmnRepr {
    /// Parses the body.
    pub fn parse(body: &[u8]) -> Result<Self> {
        let mut r = Reader::new(body, msg_type::CMN);
        let force = r.vec2()?;
        let degree = r.u16()?;
        let round = r.u8()?;
        r.skip(1)?;
        let n = r.u16()?;
        r.skip(2)?;
        let mut members = Vec::with_capacity(usize::from(n).min(body.len() / CMN_ENTRY));
        for _ in 0..n {
            let member = r.addr()?;
            let hops = r.u8()?;
            let rank = r.u8()?;
            r.skip(2)?;
            members.push(MemberEntry { member, hops, rank });
        }
        r.finish()?;
        Ok(CmnRepr { force, degree, round, members })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        CMN_FIXED + CMN_ENTRY * self.members.len()
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let n = count16(self.members.len(), "CMN members")?;
        let mut w = Writer(out);
        w.vec2(self.force).u16(self.degree).u8(self.round).zeros(1).u16(n).zeros(2);
        for m in &self.members {
            w.addr(m.member).u8(m.hops).u8(m.rank).zeros(2);
        }
        Ok(())
    }
}

/// HTC, hierarchical topology control (type 133, long channel, heads,
/// flooded over the head graph through long-channel MPRs). All routing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HtcRepr {
    /// Advertised neighbour sequence number.
    pub ansn: u16,
    /// Neighbouring heads (long-channel links of the originator).
    pub heads: Vec<Ipv4Addr>,
    /// Members of the originator's cluster.
    pub members: Vec<Ipv4Addr>,
}

impl HtcRepr {
    /// Parses the body.
    pub fn parse(body: &[u8]) -> Result<Self> {
        let mut r = Reader::new(body, msg_type::HTC);
        let ansn = r.u16()?;
        let nh = r.u16()?;
        let nm = r.u16()?;
        r.skip(2)?;
        let heads = (0..nh).map(|_| r.addr()).collect::<Result<Vec<_>>>()?;
        let members = (0..nm).map(|_| r.addr()).collect::<Result<Vec<_>>>()?;
        r.finish()?;
        Ok(HtcRepr { ansn, heads, members })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        8 + 4 * (self.heads.len() + self.members.len())
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let nh = count16(self.heads.len(), "HTC heads")?;
        let nm = count16(self.members.len(), "HTC members")?;
        let mut w = Writer(out);
        w.u16(self.ansn).u16(nh).u16(nm).zeros(2);
        for a in self.heads.iter().chain(&self.members) {
            w.addr(*a);
        }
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
    /// [`state_bits`] of the sender.
    pub state: u8,
    /// Clustering round.
    pub round: u8,
    /// Hops to the head.
    pub hops_to_head: u8,
    /// Head id.
    pub head: Ipv4Addr,
    /// (neighbour, flags, degree) of each 1-hop neighbour.
    pub entries: Vec<(Ipv4Addr, u8, u16)>,
}

impl ClusterStateRepr {
    /// Parses the body.
    pub fn parse(body: &[u8]) -> Result<Self> {
        let mut r = Reader::new(body, msg_type::CLUSTER_STATE);
        let degree = r.u16()?;
        let state = r.u8()?;
        let round = r.u8()?;
        let hops_to_head = r.u8()?;
        r.skip(3)?;
        let head = r.addr()?;
        let n = r.u16()?;
        r.skip(2)?;
        let mut entries = Vec::with_capacity(usize::from(n).min(body.len() / 8));
        for _ in 0..n {
            let a = r.addr()?;
            let flags = r.u8()?;
            r.skip(1)?;
            entries.push((a, flags, r.u16()?));
        }
        r.finish()?;
        Ok(ClusterStateRepr { degree, state, round, hops_to_head, head, entries })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        16 + 8 * self.entries.len()
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let n = count16(self.entries.len(), "cluster state entries")?;
        let mut w = Writer(out);
        w.u16(self.degree).u8(self.state).u8(self.round).u8(self.hops_to_head).zeros(3).addr(self.head);
        w.u16(n).zeros(2);
        for (a, flags, d) in &self.entries {
            w.addr(*a).u8(*flags).zeros(1).u16(*d);
        }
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
    /// (member, hops) of the members.
    pub members: Vec<(Ipv4Addr, u8)>,
}

impl CiaRepr {
    /// Parses the body.
    pub fn parse(body: &[u8]) -> Result<Self> {
        let mut r = Reader::new(body, msg_type::CIA);
        let degree = r.u16()?;
        let round = r.u8()?;
        r.skip(1)?;
        let n = r.u16()?;
        r.skip(2)?;
        let mut members = Vec::with_capacity(usize::from(n).min(body.len() / 8));
        for _ in 0..n {
            let a = r.addr()?;
            let hops = r.u8()?;
            r.skip(3)?;
            members.push((a, hops));
        }
        r.finish()?;
        Ok(CiaRepr { degree, round, members })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        8 + 8 * self.members.len()
    }

    /// Appends the body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let n = count16(self.members.len(), "CIA members")?;
        let mut w = Writer(out);
        w.u16(self.degree).u8(self.round).zeros(1).u16(n).zeros(2);
        for (a, hops) in &self.members {
            w.addr(*a).u8(*hops).zeros(3);
        }
        Ok(())
    }
}

/// Splits a message of `msg_type` and total `size` (header included) into
/// (routing bytes, control bytes). Fused BINC messages count their header
/// as routing; a BEACON is control data as a whole; RFC 3626 messages are
/// routing. The entry count is derived from the size, so a size that is
/// not a whole layout rounds down to whole entries.
pub fn purpose_split(msg_type: u8, size: usize) -> (usize, usize) {
    let body = size.saturating_sub(MESSAGE_HEADER_LEN);
    let entries = |fixed: usize, each: usize| body.saturating_sub(fixed) / each;
    let control = match msg_type {
        msg_type::BEACON => size,
        msg_type::BINC_HELLO => 29 + 8 * entries(HELLO_FIXED, HELLO_ENTRY),
        msg_type::C_HELLO => 32 + 20 * entries(CHELLO_FIXED, CHELLO_ENTRY),
        msg_type::CMN => 8 + entries(CMN_FIXED, CMN_ENTRY),
        _ => 0,
    }
    .min(size);
    (size - control, control)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{LinkType, NeighborType};

    fn a(x: u8) -> Ipv4Addr {
        Ipv4Addr::new(10, 0, 0, x)
    }

    #[test]
    fn hello_fixture() {
        let h = BincHelloRepr {
            degree: 3,
            state: state_bits::CLUSTERED,
            round: 1,
            willingness: 3,
            hops_to_head: 1,
            social_level: 2,
            head: a(9),
            leader: a(7),
            follow: FollowTag { velocity_seq: 0x0102, followed_group: a(5), followed_seq: 0x0304 },
            position: [1.0, -2.0],
            velocity: [20.0, 0.5],
            entries: vec![HelloEntry {
                neighbour: a(9),
                code: LinkCode::new(LinkType::Sym, NeighborType::MprNeigh),
                flags: state_bits::CLUSTERED | state_bits::HEAD | state_bits::SAME_CLUSTER,
                degree: 5,
                position: [100.0, 0.0],
            }],
        };
        #[rustfmt::skip]
        let want: Vec<u8> = vec![
            0x00, 0x03, 0x01, 0x01, 0x03, 0x01, 0x02, 0x00, // degree, state, round, will, hops, level, rsvd
            10, 0, 0, 9, 10, 0, 0, 7,                         // head, leader
            0x01, 0x02, 0x03, 0x04, 10, 0, 0, 5,              // velocity seq, followed seq, followed group
            0x3f, 0x80, 0, 0, 0xc0, 0x00, 0, 0,               // position 1, -2
            0x41, 0xa0, 0, 0, 0x3f, 0x00, 0, 0,               // velocity 20, 0.5
            0x00, 0x01, 0x00, 0x00,                           // 1 entry, reserved
            10, 0, 0, 9, 0x0a, 0x07, 0x00, 0x05,              // entry: addr, MPR|SYM, flags, degree 5
            0x42, 0xc8, 0, 0, 0, 0, 0, 0,                     // entry position 100, 0
        ];
        let mut out = Vec::new();
        h.emit(&mut out).unwrap();
        assert_eq!(out, want);
        assert_eq!(h.buffer_len(), want.len());
        assert_eq!(BincHelloRepr::parse(&want).unwrap(), h);
        assert!(BincHelloRepr::parse(&want[..want.len() - 1]).is_err());
        let mut extra = want.clone();
        extra.push(0);
        assert!(BincHelloRepr::parse(&extra).is_err());
        // A count larger than the body is an error, not an allocation.
        let mut lie = want.clone();
        lie[40] = 0xff;
        assert!(BincHelloRepr::parse(&lie).is_err());
        // 12 header + 44 + 16: control is level (1) + leader..velocity (28) + entry position (8).
        assert_eq!(purpose_split(msg_type::BINC_HELLO, 12 + want.len()), (12 + 60 - 37, 37));
    }

    #[test]
    fn chello_cmn_htc_round_trip() {
        let c = CHelloRepr {
            center: [10.0, 20.0],
            radius: 150.0,
            velocity: [19.0, 1.0],
            leader: a(3),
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
        let mut out = Vec::new();
        c.emit(&mut out).unwrap();
        assert_eq!(out.len(), 68);
        assert_eq!(&out[32..40], &[0, 6, 0, 12, 0, 1, 0, 0]);
        assert_eq!(&out[40..48], &[10, 0, 0, 40, 0x06, 0, 0, 8]);
        assert_eq!(CHelloRepr::parse(&out).unwrap(), c);
        assert_eq!(purpose_split(msg_type::C_HELLO, 12 + 68), (12 + 68 - 52, 52));

        let m = CmnRepr {
            force: [0.5, -0.5],
            degree: 7,
            round: 2,
            members: vec![
                MemberEntry { member: a(2), hops: 1, rank: 3 },
                MemberEntry { member: a(4), hops: 2, rank: 255 },
            ],
        };
        let mut out = Vec::new();
        m.emit(&mut out).unwrap();
        assert_eq!(out.len(), 32);
        assert_eq!(&out[8..16], &[0, 7, 2, 0, 0, 2, 0, 0]);
        assert_eq!(&out[16..24], &[10, 0, 0, 2, 1, 3, 0, 0]);
        assert_eq!(CmnRepr::parse(&out).unwrap(), m);
        assert_eq!(purpose_split(msg_type::CMN, 12 + 32), (12 + 32 - 10, 10));

        let h = HtcRepr { ansn: 9, heads: vec![a(40)], members: vec![a(2), a(4)] };
        let mut out = Vec::new();
        h.emit(&mut out).unwrap();
        assert_eq!(out, vec![0, 9, 0, 1, 0, 2, 0, 0, 10, 0, 0, 40, 10, 0, 0, 2, 10, 0, 0, 4]);
        assert_eq!(HtcRepr::parse(&out).unwrap(), h);
        assert_eq!(purpose_split(msg_type::HTC, 32), (32, 0));
        assert_eq!(purpose_split(msg_type::BEACON, 28), (0, 28));
        assert_eq!(purpose_split(msg_type::HELLO, 40), (40, 0));
    }

    #[test]
    fn cluster_state_and_cia_fixtures() {
        let cs = ClusterStateRepr {
            degree: 4,
            state: state_bits::CLUSTERED,
            round: 1,
            hops_to_head: 2,
            head: a(9),
            entries: vec![(a(2), state_bits::SAME_CLUSTER, 3)],
        };
        let mut out = Vec::new();
        cs.emit(&mut out).unwrap();
        assert_eq!(out, vec![0, 4, 1, 1, 2, 0, 0, 0, 10, 0, 0, 9, 0, 1, 0, 0, 10, 0, 0, 2, 4, 0, 0, 3]);
        assert_eq!(ClusterStateRepr::parse(&out).unwrap(), cs);
        assert_eq!(purpose_split(msg_type::CLUSTER_STATE, 12 + 24), (36, 0));
        let cia = CiaRepr { degree: 6, round: 2, members: vec![(a(3), 1), (a(4), 2)] };
        let mut out = Vec::new();
        cia.emit(&mut out).unwrap();
        assert_eq!(out, vec![0, 6, 2, 0, 0, 2, 0, 0, 10, 0, 0, 3, 1, 0, 0, 0, 10, 0, 0, 4, 2, 0, 0, 0]);
        assert_eq!(CiaRepr::parse(&out).unwrap(), cia);
        assert!(CiaRepr::parse(&out[..23]).is_err());
    }

    proptest::proptest! {
        #[test]
        fn bodies_never_panic(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..120)) {
            let _ = BincHelloRepr::parse(&bytes);
            let _ = CHelloRepr::parse(&bytes);
            let _ = CmnRepr::parse(&bytes);
            let _ = HtcRepr::parse(&bytes);
            let _ = ClusterStateRepr::parse(&bytes);
            let _ = CiaRepr::parse(&bytes);
        }
    }
}
