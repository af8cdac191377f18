//! C-HELLO (Section IV-B-1): heads' HELLO on the long channel. It runs link
//! sensing and MPR selection between heads and carries each group's shape,
//! velocity, leader and velocity-loop suppression tag, from which the other
//! heads compute their group force.

use binc_wire::{CHelloRepr, GroupEntry, LinkCode, MessageBody, MessageRepr, decode_vtime, willingness};

use super::formation::{GroupInfo, group_shape, turned};
use super::{Binc, dv, f32x2};
use crate::law::ChangeId;
use crate::olsr::ttl;
use crate::{Channel, Kinematics, NodeId, SimDuration, SimTime};

impl Binc {
    pub(super) fn c_hello(&mut self, now: SimTime, own: &Kinematics) -> MessageRepr {
        let members = self.members(now);
        let (center, radius, members) = group_shape(own, &members, &self.member_positions(now));
        let links = self.long.hello_entries(self.id, now, true);
        let groups = links
            .iter()
            .map(|&(h, code)| {
                let g = self.formation.groups.get(&h).copied();
                GroupEntry {
                    head: h,
                    code,
                    members: g.map_or(0, |g| g.members),
                    center: g.map_or([0.0; 2], |g| f32x2(g.center)),
                    radius: g.map_or(0.0, |g| g.radius as f32),
                    velocity: g.map_or([0.0; 2], |g| f32x2(g.velocity)),
                }
            })
            .collect();
        // A change of the formation velocity that began here (not copied
        // from a neighbour) gets a new identification sequence number.
        let velocity = self.formation_velocity(own);
        let f = &mut self.formation;
        if f.followed.is_none() && f.tagged_velocity.is_some_and(|v| turned(v, velocity)) {
            f.velocity_seq = f.velocity_seq.wrapping_add(1);
        }
        f.tagged_velocity = Some(velocity);
        let body = CHelloRepr {
            center: f32x2(center),
            radius: radius as f32,
            velocity: f32x2(velocity),
            leader: self.formation.leader,
            follow: self.follow_tag(),
            degree: u16::try_from(self.short.degree(now)).unwrap_or(u16::MAX),
            members,
            groups,
        };
        self.emitter.message(ttl::ONE_HOP, self.params.timing.neighb_hold, MessageBody::CHello(body))
    }

    pub(super) fn on_chello(&mut self, now: SimTime, from: NodeId, m: &MessageRepr, c: &CHelloRepr) {
        if !self.role.is_head() {
            return;
        }
        let validity = SimDuration::from_secs_f64(decode_vtime(m.vtime));
        let links: Vec<(NodeId, LinkCode)> =
            c.groups.iter().filter(|g| g.code.is_valid()).map(|g| (g.head, g.code)).collect();
        // A C-HELLO carries no Htime: heads share T_C-HELLO.
        let timing = self.params.timing.hello_timing(Channel::Long, self.params.c_hello_interval);
        self.routes.dirty |=
            self.long.process_hello(self.id, now, from, validity, timing, willingness::DEFAULT, &links);
        let groups = &mut self.formation.groups;
        let previous_velocity = groups.get(&from).filter(|g| g.expires >= now).map(|g| g.velocity);
        groups.insert(
            from,
            GroupInfo {
                center: dv(c.center),
                radius: f64::from(c.radius),
                velocity: dv(c.velocity),
                members: c.members,
                previous_velocity,
                change: match c.follow.followed_group {
                    Some(origin) => ChangeId { origin, seq: c.follow.followed_seq },
                    None => ChangeId { origin: from, seq: c.follow.velocity_seq },
                },
                heard_at: now,
                expires: now + validity,
            },
        );
    }
}
