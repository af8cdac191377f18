//! Formation state carried by the messages (Sections IV-C and IV-D): the
//! head names the forefront leader and the social levels (hops from the
//! leader) and computes the group force F_m from the group's shape and the
//! neighbouring groups; all of it goes out in the CMN, and the velocity-loop
//! suppression tag in HELLO and C-HELLO.

use std::collections::{BTreeMap, VecDeque};

use binc_wire::{CmnRepr, FollowTag, MemberEntry, MessageBody, MessageRepr};
use glam::DVec2;

use super::{Binc, dv, f32x2};
use crate::law::{ChangeId, FollowMemory, Group, GroupSituation, Pattern};
use crate::olsr::ttl;
use crate::{Kinematics, NodeId, SimDuration, SimTime};

/// A node's formation state.
#[derive(Debug, Clone, Default)]
pub(super) struct Formation {
    /// The formation leader (named by the head, learnt from its CMN).
    pub leader: Option<NodeId>,
    /// Own social level: hops from the leader inside the cluster (255
    /// unassigned).
    pub level: u8,
    /// The group force F_m: computed by a head, learnt from its CMN by a
    /// member.
    pub group_force: DVec2,
    /// The pattern of the last F_m (heads).
    pub pattern: Option<Pattern>,
    /// Velocity changes of neighbouring groups already followed.
    pub follow_memory: FollowMemory,
    /// A head's velocity-identification sequence number: counts the
    /// changes of its formation velocity that began in its own group.
    pub velocity_seq: u16,
    /// The formation velocity at the last C-HELLO (to spot a change).
    pub tagged_velocity: Option<DVec2>,
    /// The neighbour's change being copied (local following), if any.
    pub followed: Option<ChangeId>,
    /// Until when the copied change stays advertised: the turn it causes
    /// reaches the C-HELLO only after F_m went out in a CMN and the leader's
    /// next HELLO reported its new velocity (2 T_CMN + T_HELLO); without
    /// the hold the turn would be tagged as a change of this group's own.
    pub followed_until: SimTime,
    /// Neighbouring groups heard in C-HELLOs (heads only).
    pub groups: BTreeMap<NodeId, GroupInfo>,
}

impl Formation {
    /// A node outside any formation.
    pub fn new() -> Formation {
        Formation { level: u8::MAX, ..Formation::default() }
    }

    /// Joining a cluster: leader, level, force, pattern and the copied
    /// change are the old cluster's and go.
    pub fn reset(&mut self) {
        self.level = u8::MAX;
        self.leader = None;
        self.group_force = DVec2::ZERO;
        self.pattern = None;
        self.followed = None;
    }
}

/// A neighbouring group as its head's C-HELLO describes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct GroupInfo {
    /// Group centre, m.
    pub center: DVec2,
    /// Equivalent radius, m.
    pub radius: f64,
    /// Group velocity, m/s.
    pub velocity: DVec2,
    /// UAVs in the group.
    pub members: u16,
    /// The group velocity of the C-HELLO before (for the velocity-change
    /// indicator A_mk).
    pub previous_velocity: Option<DVec2>,
    /// The velocity change the group's velocity shows (its own
    /// identification sequence number, or the change it copies).
    pub change: ChangeId,
    /// When the C-HELLO was heard.
    pub heard_at: SimTime,
    /// When this report expires.
    pub expires: SimTime,
}

/// Where the head believes its members are: from their own HELLOs (1 hop)
/// or as a 1-hop neighbour reported them (2 hops; the first report in id
/// order of the reporting neighbours). Built once per CMN or C-HELLO.
pub(super) struct MemberPositions<'a> {
    node: &'a Binc,
    now: SimTime,
    reported: BTreeMap<NodeId, DVec2>,
}

impl<'a> MemberPositions<'a> {
    fn new(node: &'a Binc, now: SimTime) -> MemberPositions<'a> {
        let mut reported = BTreeMap::new();
        for i in node.info.values() {
            for e in &i.entries {
                reported.entry(e.0).or_insert_with(|| dv(e.3));
            }
        }
        MemberPositions { node, now, reported }
    }

    fn get(&self, n: NodeId, hops: u8) -> Option<DVec2> {
        if hops == 1 {
            self.node.motion.get(n).map(|r| r.position_at(self.now))
        } else {
            self.reported.get(&n).copied()
        }
    }
}

/// Whether the direction of a velocity changed from `a` to `b` by more
/// than about 2.6 degrees (1 - cos > 1e-3), or it started or stopped.
pub(super) fn turned(a: DVec2, b: DVec2) -> bool {
    match (a.try_normalize(), b.try_normalize()) {
        (Some(a), Some(b)) => 1.0 - a.dot(b) > 1e-3,
        (None, None) => false,
        _ => true,
    }
}

/// The group's centre and radius (equations for P_m and R_m) and its size,
/// from the positions members reported in their HELLOs.
pub(super) fn group_shape(
    own: &Kinematics,
    members: &BTreeMap<NodeId, u8>,
    positions: &MemberPositions<'_>,
) -> (DVec2, f64, u16) {
    let mut pts = vec![own.position];
    pts.extend(members.iter().filter_map(|(&n, &hops)| positions.get(n, hops)));
    let center = pts.iter().copied().sum::<DVec2>() / pts.len() as f64;
    let radius = pts.iter().map(|p| p.distance(center)).fold(0.0, f64::max);
    (center, radius, u16::try_from(pts.len()).unwrap_or(u16::MAX))
}

impl Binc {
    /// The follow tag a head advertises: its own sequence number and the
    /// change it copies. Other nodes send an empty tag.
    pub(super) fn follow_tag(&self) -> FollowTag {
        if !self.role.is_head() {
            return FollowTag::default();
        }
        let f = &self.formation;
        let (group, seq) = f.followed.map_or((None, 0), |c| (Some(c.origin), c.seq));
        FollowTag { velocity_seq: f.velocity_seq, followed_group: group, followed_seq: seq }
    }

    /// The formation velocity V_m: the leader's, as its HELLO reported it.
    pub(super) fn formation_velocity(&self, own: &Kinematics) -> DVec2 {
        self.formation
            .leader
            .filter(|l| *l != self.id)
            .and_then(|l| self.motion.get(l))
            .map_or(own.velocity, |r| r.velocity)
    }

    /// The positions of the head's members, for one message.
    pub(super) fn member_positions(&self, now: SimTime) -> MemberPositions<'_> {
        MemberPositions::new(self, now)
    }

    pub(super) fn cmn(&mut self, now: SimTime, own: &Kinematics) -> MessageRepr {
        let members = self.members(now);
        let positions = self.member_positions(now);
        let (leader, levels) = self.name_leader(now, own, &members, &positions);
        let (center, radius, _) = group_shape(own, &members, &positions);
        drop(positions);
        self.formation.leader = Some(leader);
        self.formation.level = levels.get(&self.id).copied().unwrap_or(u8::MAX);
        self.formation.group_force = self.compute_group_force(now, own, center, radius);
        let (degree, round, members) = self.membership_list(now, members, &levels);
        let body = CmnRepr { force: f32x2(self.formation.group_force), degree, round, members };
        self.emitter.message(ttl::CLUSTER, self.params.timing.neighb_hold, MessageBody::Cmn(body))
    }

    /// Names the formation leader, the member furthest forward along the
    /// formation velocity (the leader's, or toward the destination while it
    /// is zero; ties to the lower id), and the social levels: hops from the
    /// leader over the cluster links the head knows (at most 4). Returns
    /// the leader and every level.
    fn name_leader(
        &self,
        now: SimTime,
        own: &Kinematics,
        members: &BTreeMap<NodeId, u8>,
        positions: &MemberPositions<'_>,
    ) -> (NodeId, BTreeMap<NodeId, u8>) {
        let current = self.formation.leader;
        let velocity_of =
            |n: NodeId| if n == self.id { Some(own.velocity) } else { self.motion.get(n).map(|r| r.velocity) };
        let forward = current
            .and_then(velocity_of)
            .and_then(|v| v.try_normalize())
            .or_else(|| self.params.destination.and_then(|d| (d - own.position).try_normalize()));
        let mut leader = self.id;
        if let Some(dir) = forward {
            let ahead = |n: NodeId| {
                if n == self.id {
                    Some(own.position.dot(dir))
                } else {
                    members.get(&n).and_then(|&h| positions.get(n, h)).map(|p| p.dot(dir))
                }
            };
            let mut best = own.position.dot(dir);
            for &n in members.keys() {
                if let Some(x) = ahead(n) {
                    if x > best || (x == best && n < leader) {
                        best = x;
                        leader = n;
                    }
                }
            }
            // The current leader stays while it is still in the cluster and
            // not clearly behind the best candidate.
            if let Some(current) = current.filter(|l| *l != leader) {
                if ahead(current).is_some_and(|x| x >= best - self.params.leader_margin_m) {
                    leader = current;
                }
            }
        }
        // The cluster graph as the head knows it: its links to 1-hop
        // members, and theirs to members they report in the same cluster.
        let mut adj: BTreeMap<NodeId, Vec<NodeId>> = BTreeMap::new();
        for (&n, &hops) in members {
            if hops != 1 {
                continue;
            }
            adj.entry(self.id).or_default().push(n);
            adj.entry(n).or_default().push(self.id);
            for &(z, flags, _, _) in self.info_of(n, now).map(|i| i.entries.as_slice()).unwrap_or(&[]) {
                if flags.same_cluster() && members.contains_key(&z) {
                    adj.entry(n).or_default().push(z);
                    adj.entry(z).or_default().push(n);
                }
            }
        }
        let mut level: BTreeMap<NodeId, u8> = BTreeMap::from([(leader, 0)]);
        let mut queue = VecDeque::from([leader]);
        while let Some(a) = queue.pop_front() {
            let d = level[&a];
            for &b in adj.get(&a).map(Vec::as_slice).unwrap_or(&[]) {
                if let std::collections::btree_map::Entry::Vacant(e) = level.entry(b) {
                    e.insert(d.saturating_add(1));
                    queue.push_back(b);
                }
            }
        }
        (leader, level)
    }

    /// F_m from the node's group law (the starling-like law of IV-D in
    /// BINC) over the groups heard in C-HELLOs, with this group's centre,
    /// radius and the leader's velocity. Evasion uses the obstacle the
    /// head's own sensor sees.
    fn compute_group_force(&mut self, now: SimTime, own: &Kinematics, center: DVec2, radius: f64) -> DVec2 {
        let velocity = self.formation_velocity(own);
        let me = Group { id: self.id, center, radius, velocity };
        let f = &mut self.formation;
        let live = f.groups.iter().filter(|(_, g)| g.expires >= now);
        // A group's centre is extrapolated from its C-HELLO: P + V * age.
        let others: Vec<Group> = live
            .clone()
            .map(|(&id, g)| {
                let center = g.center + g.velocity * now.saturating_since(g.heard_at).as_secs_f64();
                Group { id, center, radius: g.radius, velocity: g.velocity }
            })
            .collect();
        let previous: BTreeMap<u32, DVec2> =
            live.clone().filter_map(|(&id, g)| g.previous_velocity.map(|v| (id, v))).collect();
        let changes: BTreeMap<u32, ChangeId> = live.map(|(&id, g)| (id, g.change)).collect();
        let heading = velocity
            .try_normalize()
            .or_else(|| self.params.destination.and_then(|d| (d - center).try_normalize()))
            .unwrap_or(DVec2::ZERO);
        let hazards = own.hazard.as_slice();
        let situation =
            GroupSituation { me, heading, others: &others, previous: &previous, changes: &changes, hazards };
        let out = self.law.decide(&situation, &mut f.follow_memory);
        f.pattern = Some(out.pattern);
        // A copied change stays advertised while the turn it causes plays
        // out (see `followed_until`).
        f.followed = match out.pattern {
            Pattern::LocalFollowing(_) => {
                let hold = 2 * self.params.cmn_interval.0 + self.params.timing.hello_interval.0;
                f.followed_until = now + SimDuration(hold);
                out.followed
            }
            _ if now < f.followed_until => f.followed,
            _ => None,
        };
        out.force
    }

    /// The formation fields of the own head's CMN: F_m, the own social
    /// level and the leader (the member at level 0, or the head itself).
    pub(super) fn formation_from_cmn(&mut self, head: NodeId, ranks: &[MemberEntry], force: Option<[f32; 2]>) {
        if self.role.head(self.id) != Some(head) {
            return;
        }
        if let Some(f) = force.filter(|_| head != self.id) {
            self.formation.group_force = dv(f);
        }
        if !ranks.is_empty() {
            self.formation.level = ranks.iter().find(|r| r.member == self.id).and_then(|r| r.rank).unwrap_or(u8::MAX);
            let leader = ranks.iter().find(|r| r.rank == Some(0)).map(|r| r.member);
            self.formation.leader = Some(leader.unwrap_or(head));
        }
    }
}
