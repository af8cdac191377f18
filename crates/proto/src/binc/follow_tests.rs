//! Velocity-loop suppression through the messages: a head that copies a
//! neighbour's velocity change advertises the neighbour's change id in its
//! C-HELLO (not a new one of its own), and the group where the change began
//! does not follow it back.

use binc_wire::{CHelloRepr, FollowTag, MessageBody, MessageRepr, encode_vtime, node_to_addr};
use glam::DVec2;
use rand_pcg::Pcg64Mcg;

use super::{Binc, BincParams, Role};
use crate::law::{FollowMemory, GroupDecision, GroupLaw, GroupSituation, Pattern};
use crate::{Kinematics, SimTime};

/// A law that copies the neighbour whose velocity turned the most (per
/// metre of distance) whenever the follow memory allows it and the change
/// did not begin in its own group: the protocol's part of loop suppression
/// without the starling-like thresholds (those are tested in the control
/// crate).
#[derive(Debug)]
struct CopyAnyTurn;

impl GroupLaw for CopyAnyTurn {
    fn decide(&self, s: &GroupSituation<'_>, memory: &mut FollowMemory) -> GroupDecision {
        let turn = |k: &crate::law::Group| {
            let prev = s.previous.get(&k.id)?.try_normalize()?;
            let a = 1.0 - prev.dot(k.velocity.try_normalize()?);
            (a > 1e-9).then(|| a / (k.center - s.me.center).length())
        };
        let best = s.others.iter().filter_map(|k| turn(k).map(|a| (a, k))).max_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((_, k)) = best {
            let change = s.changes[&k.id];
            if change.origin != s.me.id && memory.allow(change.origin, change.seq) {
                let force = k.velocity - s.me.velocity;
                return GroupDecision { force, pattern: Pattern::LocalFollowing(k.id), followed: Some(change) };
            }
        }
        GroupDecision { force: DVec2::ZERO, pattern: Pattern::Collective, followed: None }
    }
}

fn t(s: f64) -> SimTime {
    SimTime((s * 1e6) as u64)
}

/// A head with no members that copies any turn of a neighbouring group.
fn head(id: u32) -> Binc {
    let params = BincParams::default();
    let mut b = Binc::new(id, params, Pcg64Mcg::new(u128::from(id) + 1), std::sync::Arc::new(CopyAnyTurn));
    b.role = Role::Head { round: 1, since: SimTime::ZERO };
    b
}

fn kin(x: f64, y: f64, vx: f64, vy: f64) -> Kinematics {
    Kinematics { position: DVec2::new(x, y), velocity: DVec2::new(vx, vy), hazard: None }
}

fn chello(from: u32, center: [f32; 2], velocity: [f32; 2], follow: FollowTag) -> (MessageRepr, CHelloRepr) {
    let c = CHelloRepr {
        center,
        radius: 50.0,
        velocity,
        leader: Some(from),
        follow,
        degree: 1,
        members: 1,
        groups: Vec::new(),
    };
    let m = MessageRepr {
        vtime: encode_vtime(60.0),
        originator: node_to_addr(from),
        ttl: 1,
        hop_count: 0,
        sequence: 1,
        body: MessageBody::CHello(c.clone()),
    };
    (m, c)
}

fn tag_of(m: &MessageRepr) -> FollowTag {
    match &m.body {
        MessageBody::CHello(c) => c.follow,
        _ => panic!("not a C-HELLO"),
    }
}

#[test]
fn a_copied_turn_keeps_its_origin_and_does_not_come_back() {
    let mut a = head(0);
    let mut b = head(1);
    // B, 400 m ahead of A, turns from east to north (its own change 1).
    let (m, c) = chello(1, [400.0, 0.0], [10.0, 0.0], FollowTag::default());
    a.on_chello(t(10.0), 1, &m, &c);
    let _ = a.c_hello(t(11.0), &kin(0.0, 0.0, 10.0, 0.0));
    let (m, c) = chello(1, [400.0, 0.0], [0.0, 10.0], FollowTag { velocity_seq: 1, ..FollowTag::default() });
    a.on_chello(t(12.0), 1, &m, &c);
    let _ = a.cmn(t(12.1), &kin(0.0, 0.0, 10.0, 0.0));
    assert_eq!(a.formation.pattern, Some(Pattern::LocalFollowing(1)));
    // The next CMN goes out before the leader's HELLO shows the turn (the
    // change is not followed a second time)...
    let _ = a.cmn(t(14.1), &kin(0.0, 0.0, 10.0, 0.0));
    assert_eq!(a.formation.pattern, Some(Pattern::Collective));
    // ...and when the turn shows, A's C-HELLO names B's change, not a new
    // one of A's own.
    let turned = kin(0.0, 0.0, 0.0, 10.0);
    let m_turn = a.c_hello(t(15.0), &turned);
    let tag = tag_of(&m_turn);
    assert_eq!((tag.velocity_seq, tag.followed_group, tag.followed_seq), (0, Some(1), 1));

    // B hears A before and after the turn: A's turn is B's own change,
    // which B does not follow back.
    let (m0, c0) = chello(0, [0.0, 0.0], [10.0, 0.0], FollowTag::default());
    b.on_chello(t(11.0), 0, &m0, &c0);
    let (m1, c1) = chello(0, [0.0, 0.0], [0.0, 10.0], tag);
    b.on_chello(t(13.0), 0, &m1, &c1);
    let _ = b.cmn(t(13.1), &kin(400.0, 0.0, 0.0, 10.0));
    assert_eq!(b.formation.pattern, Some(Pattern::Collective), "B does not follow its own change back");
    // Without the origin in the tag, A's turn would look new to B.
    let mut b2 = head(1);
    b2.on_chello(t(11.0), 0, &m0, &c0);
    let (m1, c1) = chello(0, [0.0, 0.0], [0.0, 10.0], FollowTag { velocity_seq: 1, ..FollowTag::default() });
    b2.on_chello(t(13.0), 0, &m1, &c1);
    let _ = b2.cmn(t(13.1), &kin(400.0, 0.0, 0.0, 10.0));
    assert_eq!(b2.formation.pattern, Some(Pattern::LocalFollowing(0)), "the test can tell the two apart");

    // After the hold (2 T_CMN + T_HELLO) A is no longer copying; a new
    // turn of its own gets a new sequence number.
    let _ = a.cmn(t(20.0), &turned);
    assert_eq!(a.formation.pattern, Some(Pattern::Collective), "the same change is not followed twice");
    let tag = tag_of(&a.c_hello(t(21.0), &kin(0.0, 0.0, 10.0, 10.0)));
    assert_eq!((tag.velocity_seq, tag.followed_group), (1, None));
}
