//! The interface between BINC networking and the law a head applies
//! between formations (Section IV-D). The protocol gathers the inputs from
//! received C-HELLOs and its own sensor, hands them to a [`GroupLaw`], and
//! carries the decision (F_m, and the change it copies) in its CMN and
//! C-HELLO. The starling-like law itself lives in the control crate; the
//! protocol depends only on this trait.

use std::collections::BTreeMap;
use std::fmt::Debug;

use glam::DVec2;

/// A formation as another sees it: from a C-HELLO, or its own head's view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Group {
    /// Head id.
    pub id: u32,
    /// Centre P, m.
    pub center: DVec2,
    /// Equivalent radius R, m.
    pub radius: f64,
    /// Velocity V, m/s.
    pub velocity: DVec2,
}

/// Which velocity change a group's velocity shows: the group that first
/// made it and that group's identification sequence number. A group that
/// copies a neighbour's change passes the neighbour's id on unchanged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ChangeId {
    /// Head id of the group where the change began.
    pub origin: u32,
    /// That group's velocity-identification sequence number.
    pub seq: u16,
}

/// The pattern a formation is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pattern {
    /// Velocity balancing with the neighbours.
    Collective,
    /// Obstacle avoidance.
    Evasion,
    /// Copying the velocity change of the group with this head id.
    LocalFollowing(u32),
}

/// A circular obstacle as a UAV's own sensor reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hazard {
    /// Centre P_obs, m.
    pub center: DVec2,
    /// Avoidance radius R_obs, m.
    pub avoid_radius: f64,
}

/// Remembers which velocity changes (group, identification sequence
/// number) a head has already followed, so it never follows one twice
/// (velocity-loop suppression, IV-D-3).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FollowMemory {
    followed: BTreeMap<u32, u16>,
}

impl FollowMemory {
    /// Whether the change `seq` of group `group` may be followed; if so it
    /// is remembered. A change not newer than the last one followed from
    /// the same group (RFC 3626 sequence-number order) is refused.
    pub fn allow(&mut self, group: u32, seq: u16) -> bool {
        match self.followed.get(&group) {
            Some(&s) if s == seq || s.wrapping_sub(seq) < 0x8000 => false,
            _ => {
                self.followed.insert(group, seq);
                true
            }
        }
    }
}

/// What a head knows when it decides its group force.
#[derive(Debug, Clone, Copy)]
pub struct GroupSituation<'a> {
    /// Its own group: centre and radius from members' HELLOs, the leader's
    /// velocity.
    pub me: Group,
    /// The forward direction the sectors are measured from.
    pub heading: DVec2,
    /// The neighbouring groups, centres extrapolated to now.
    pub others: &'a [Group],
    /// Each neighbour's velocity in its C-HELLO before, by head id.
    pub previous: &'a BTreeMap<u32, DVec2>,
    /// The velocity change each neighbour's velocity shows, by head id.
    pub changes: &'a BTreeMap<u32, ChangeId>,
    /// The obstacles the head's own sensor sees.
    pub hazards: &'a [Hazard],
}

/// What the law decided for one formation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupDecision {
    /// F_m, m/s^2.
    pub force: DVec2,
    /// The pattern chosen.
    pub pattern: Pattern,
    /// In local following: the change being copied (to advertise in
    /// C-HELLO and HELLO).
    pub followed: Option<ChangeId>,
}

/// A law between formations. `memory` is the head's record of changes it
/// has followed; a law that follows a change must ask it first.
pub trait GroupLaw: Send + Sync + Debug {
    /// F_m and the pattern for `situation`.
    fn decide(&self, situation: &GroupSituation<'_>, memory: &mut FollowMemory) -> GroupDecision;
}

/// No law between formations: F_m is zero and the pattern collective
/// (the baselines, and formations flown without inter-group control).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoGroupLaw;

impl GroupLaw for NoGroupLaw {
    fn decide(&self, _: &GroupSituation<'_>, _: &mut FollowMemory) -> GroupDecision {
        GroupDecision { force: DVec2::ZERO, pattern: Pattern::Collective, followed: None }
    }
}
