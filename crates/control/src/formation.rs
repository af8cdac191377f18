//! The BINC controller of one UAV (Sections III-B and IV-C): the leader
//! flies the formation velocity, driven by the group force F_m its head
//! computed with the starling-like law and by a migration term toward the
//! destination; every other member follows its superiors with the
//! pigeon-like law. Every input arrives in received messages: the mates'
//! positions, velocities and levels in HELLOs, F_m and the own level in
//! CMNs.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::guard::{GuardParams, guard_force, guard_term, with_priority};
use crate::pigeon::{Flockmate, PigeonParams, neighbour_force, pigeon_force};
use crate::starling::Hazard;
use crate::{Mission, Neighbour, Obstacle, OwnState};

/// Gains of the BINC controller that the paper leaves open.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FormationParams {
    /// Migration gain of the leader, 1/s: the term is
    /// `gain * (v_c * unit(dest - p) - v)`. Default 0.2.
    pub migration_gain: f64,
    /// Gain on the group force F_m the leader applies, dimensionless.
    /// Default 1.
    pub group_force_gain: f64,
    /// The head keeps its leader until another member is this much further
    /// forward, m. Default 20.
    pub leader_margin_m: f64,
    /// The repulsion zone of f^N (within r_rep) acts on every neighbour
    /// heard, not only on the same formation's. Default true: the paper's
    /// same-group f^N lets UAVs of two formations pressed together collide.
    pub repel_all: bool,
    /// The collision guard ([`crate::guard`]) brakes approaches and is
    /// served first from the acceleration budget. Default true: the law
    /// alone lets squeezed formations collide (docs/model.md, "Collision
    /// guard").
    pub guard: bool,
    /// The guard's keep-out distance d_g, m. Default 20: four times the
    /// 5 m safety distance, which leaves room for the error of a neighbour
    /// position extrapolated from a HELLO up to 2 s old.
    pub guard_distance_m: f64,
    /// The guard ignores neighbours further than this, m. Default 200 (the
    /// short channel's range: every neighbour heard).
    pub guard_range_m: f64,
    /// An approach needing at least this braking is a threat, and the guard
    /// then also cancels the law's pull toward that neighbour, m/s^2.
    /// Default 0.5 (a tenth of the default a_max).
    pub guard_threat_mps2: f64,
}

impl Default for FormationParams {
    fn default() -> Self {
        FormationParams {
            migration_gain: 0.2,
            group_force_gain: 1.0,
            leader_margin_m: 20.0,
            repel_all: true,
            guard: true,
            guard_distance_m: 20.0,
            guard_range_m: 200.0,
            guard_threat_mps2: 0.5,
        }
    }
}

/// A UAV's place in its formation, as its messages tell it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Place {
    /// The formation leader (level 0), with the group force F_m from the
    /// last CMN (or computed, when the leader is the head).
    Leader {
        /// F_m, m/s^2.
        group_force: DVec2,
    },
    /// A member at this social level (1 or more).
    Follower {
        /// Hops from the leader.
        level: u8,
    },
    /// Unclustered, or a member that has no level yet.
    Alone,
}

/// The direction toward `dest` from `at`, routed around the avoidance
/// circles of the obstacles the UAV senses: when the straight line enters
/// a circle, the tangent to it on the destination's side; inside a circle,
/// the circle's tangent on that side while the destination lies beyond the
/// centre (the straight line once it leads away from it).
pub fn route_around(at: DVec2, dest: DVec2, hazards: &[Hazard]) -> DVec2 {
    let Some(mut dir) = (dest - at).try_normalize() else { return DVec2::ZERO };
    for h in hazards {
        let to_c = h.center - at;
        let d = to_c.length();
        let Some(c_dir) = to_c.try_normalize() else { continue };
        // The side of the obstacle the destination lies on (left: +1).
        let side = if c_dir.perp_dot(dir) >= 0.0 { 1.0 } else { -1.0 };
        if d <= h.avoid_radius {
            // Inside: follow the circle only while the destination lies
            // beyond it; once past, fly straight out.
            if dir.dot(c_dir) > 0.0 {
                dir = c_dir.perp() * side;
            }
            continue;
        }
        let half = (h.avoid_radius / d).asin();
        let off = c_dir.angle_to(dir).abs();
        if off < half {
            dir = DVec2::from_angle(side * half).rotate(c_dir);
        }
    }
    dir
}

fn migration(p: &FormationParams, own: &OwnState, mission: &Mission, hazards: &[Hazard]) -> DVec2 {
    let Some(dest) = mission.destination else { return DVec2::ZERO };
    let dir = route_around(own.position, dest, hazards);
    p.migration_gain * (mission.cruise_speed * dir - own.velocity)
}

/// f^N over the neighbours at `positions` outside the blind area and no
/// further than `reach`.
fn visible_neighbour_force(
    pg: &PigeonParams,
    own: &OwnState,
    positions: impl Iterator<Item = DVec2>,
    reach: f64,
) -> DVec2 {
    positions
        .map(|q| q - own.position)
        .filter(|d| d.length() <= reach && !crate::pigeon::in_blind_area(pg, *d, own.velocity))
        .map(|d| neighbour_force(pg, d))
        .sum()
}

/// What one UAV's controller knows this step.
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    /// Its own state.
    pub own: &'a OwnState,
    /// Same-formation neighbours (every neighbour heard, for
    /// [`Place::Alone`]), as their last HELLOs describe them.
    pub mates: &'a [Flockmate],
    /// The other neighbours heard (other formations).
    pub strangers: &'a [Neighbour],
    /// Obstacles its own sensor sees.
    pub hazards: &'a [Hazard],
    /// The mission.
    pub mission: &'a Mission,
    /// What the collision guard acts on: the UAVs the own proximity
    /// sensor sees, and the neighbour reports of every other UAV heard.
    pub guarded: &'a [Neighbour],
    /// The obstacle bodies its own sensor sees, which the guard keeps out
    /// of as well.
    pub bodies: &'a [Obstacle],
    /// The acceleration limit a_max, m/s^2 (the guard's budget).
    pub accel_limit: f64,
}

/// The force (m/s^2) on one UAV under BINC control.
///
/// - Leader: `f^N + gain * F_m + migration`, where migration is
///   `migration_gain * (v_c * route_around(p, dest) - v)`.
/// - Follower: `f^N + f^F` (equation pneighbor plus position following and
///   velocity alignment toward superiors within `follow_levels`). A
///   follower that hears none of its superiors adds the migration term, so
///   it keeps its course until it hears them again.
/// - Alone: `f^N` over every neighbour heard, plus migration.
///
/// With `repel_all`, the repulsion zone of f^N also acts on the
/// neighbours of other formations. The migration term is routed around
/// the sensed obstacles ([`route_around`]). With `guard`, the collision
/// guard over `guarded` comes first and the law gets what is left of
/// `accel_limit` ([`with_priority`]).
pub fn binc_force(p: &FormationParams, pg: &PigeonParams, place: Place, input: &Inputs<'_>) -> DVec2 {
    let law = law_force(p, pg, place, input);
    if !p.guard {
        return law;
    }
    let Inputs { own, guarded, bodies, accel_limit, .. } = *input;
    let gp = GuardParams {
        distance_m: p.guard_distance_m,
        range_m: p.guard_range_m,
        threat_mps2: p.guard_threat_mps2,
        accel_limit,
    };
    let uavs = guard_force(&gp, own, guarded.iter().map(|n| (n.position, n.velocity)), law);
    let g = (uavs + body_guard(&gp, own, bodies, law)).clamp_length_max(accel_limit);
    with_priority(g, law, accel_limit)
}

/// The guard against obstacle bodies: each body whose edge is within the
/// guard's range counts as a still neighbour at the nearest point of its
/// edge, so an approach is braked to stop `distance_m` off the body and a
/// UAV inside it (or closer than that) is pushed out along the normal. The
/// evasion law alone weakens toward the body (its logarithm is about 0.2
/// there), and formations pressed against it by their neighbours slid in.
fn body_guard(gp: &GuardParams, own: &OwnState, bodies: &[Obstacle], law: DVec2) -> DVec2 {
    bodies
        .iter()
        .filter_map(|b| {
            let out = (own.position - b.center).try_normalize()?;
            let gap = own.position.distance(b.center) - b.radius;
            // Inside the body the nearest edge point is behind the
            // outward normal: count it as just touching, pushed out.
            let d = -out * gap.max(1e-6);
            Some(guard_term(gp, d, -own.velocity, own.velocity, law))
        })
        .sum()
}

/// The paper's law (with its named repairs), without the guard.
fn law_force(p: &FormationParams, pg: &PigeonParams, place: Place, input: &Inputs<'_>) -> DVec2 {
    let Inputs { own, mates, strangers, hazards, mission, .. } = *input;
    // The repulsion zone of f^N alone, over neighbours of other formations.
    let safety = if p.repel_all {
        visible_neighbour_force(pg, own, strangers.iter().map(|s| s.position), pg.r_rep_m)
    } else {
        DVec2::ZERO
    };
    let mates_force = || visible_neighbour_force(pg, own, mates.iter().map(|m| m.position), f64::INFINITY);
    safety
        + match place {
            Place::Leader { group_force } => {
                mates_force() + p.group_force_gain * group_force + migration(p, own, mission, hazards)
            }
            Place::Follower { level } => {
                let f = pigeon_force(pg, own.position, own.velocity, level, mates);
                let hears_superior = mates.iter().any(|m| {
                    let gap = i32::from(level) - i32::from(m.level);
                    gap > 0 && gap <= i32::from(pg.follow_levels)
                });
                if hears_superior { f } else { f + migration(p, own, mission, hazards) }
            }
            Place::Alone => mates_force() + migration(p, own, mission, hazards),
        }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec2, b: DVec2) -> bool {
        (a - b).length() < 1e-12
    }
    fn mate(x: f64, y: f64, vx: f64, level: u8) -> Flockmate {
        Flockmate { position: DVec2::new(x, y), velocity: DVec2::new(vx, 0.0), level }
    }
    const TO_EAST: Mission = Mission { destination: Some(DVec2::new(1e6, 0.0)), cruise_speed: 20.0 };
    fn input<'a>(own: &'a OwnState, mates: &'a [Flockmate]) -> Inputs<'a> {
        Inputs {
            own,
            mates,
            strangers: &[],
            hazards: &[],
            mission: &TO_EAST,
            guarded: &[],
            bodies: &[],
            accel_limit: 5.0,
        }
    }

    #[test]
    fn leader_flies_group_force_plus_migration() {
        let p = FormationParams::default();
        let pg = PigeonParams::default();
        let own = OwnState { position: DVec2::ZERO, velocity: DVec2::new(10.0, 0.0) };
        // Migration 0.2 * (20 - 10) = 2 east; F_m (0, 1); a mate at 50 m
        // north repels by cos(pi/4) + 0.5.
        let f = binc_force(&p, &pg, Place::Leader { group_force: DVec2::Y }, &input(&own, &[mate(0.0, 50.0, 10.0, 1)]));
        let rep = std::f64::consts::FRAC_1_SQRT_2 + 0.5;
        assert!(close(f, DVec2::new(2.0, 1.0 - rep)), "{f}");
        // A mate in the blind area behind exerts nothing.
        let f =
            binc_force(&p, &pg, Place::Leader { group_force: DVec2::ZERO }, &input(&own, &[mate(-50.0, 0.0, 10.0, 1)]));
        assert!(close(f, DVec2::new(2.0, 0.0)), "{f}");
    }

    #[test]
    fn other_formations_only_repel() {
        let p = FormationParams::default();
        let pg = PigeonParams::default();
        let own = OwnState { position: DVec2::ZERO, velocity: DVec2::new(20.0, 0.0) };
        let at = |x, y| Neighbour { position: DVec2::new(x, y), velocity: DVec2::new(20.0, 0.0) };
        let near = [at(0.0, 50.0), at(0.0, -180.0)];
        let i = Inputs { strangers: &near, ..input(&own, &[]) };
        // The stranger at 50 m repels (cos(pi/4) + 0.5); the one at 180 m,
        // in the attraction band, does not attract. No migration at v_c.
        let f = binc_force(&p, &pg, Place::Alone, &i);
        assert!(close(f, DVec2::new(0.0, -(std::f64::consts::FRAC_1_SQRT_2 + 0.5))), "{f}");
        let off = FormationParams { repel_all: false, ..p };
        assert_eq!(binc_force(&off, &pg, Place::Alone, &i), DVec2::ZERO);
    }

    #[test]
    fn migration_routes_around_sensed_obstacles() {
        let h = [Hazard { center: DVec2::new(1000.0, 0.0), avoid_radius: 500.0 }];
        // Head-on from 1000 m: the tangent 30 degrees off (asin 0.5).
        let d = route_around(DVec2::ZERO, DVec2::new(5000.0, 0.0), &h);
        assert!(close(d, DVec2::new(3f64.sqrt() / 2.0, 0.5)), "{d}");
        // A destination to the right: the right-hand tangent.
        let d = route_around(DVec2::ZERO, DVec2::new(5000.0, -100.0), &h);
        assert!(close(d, DVec2::new(3f64.sqrt() / 2.0, -0.5)), "{d}");
        // A line that clears the circle is kept.
        let d = route_around(DVec2::ZERO, DVec2::new(1000.0, 2000.0), &h);
        assert!(close(d, DVec2::new(1.0, 2.0).normalize()), "{d}");
        // Inside the circle: along the tangent toward the destination side.
        let d = route_around(DVec2::new(1000.0, 400.0), DVec2::new(5000.0, 400.0), &h);
        assert!(close(d, DVec2::new(1.0, 0.0)), "{d}");
        // Inside, past the centre: straight to the destination, not back
        // along the circle (which traps a UAV on the far side).
        let d = route_around(DVec2::new(1300.0, 150.0), DVec2::new(5000.0, 150.0), &h);
        assert!(close(d, DVec2::new(1.0, 0.0)), "{d}");
        assert_eq!(route_around(DVec2::ZERO, DVec2::ZERO, &h), DVec2::ZERO);
    }

    #[test]
    fn follower_follows_superiors_and_migrates_only_without_them() {
        let p = FormationParams::default();
        let pg = PigeonParams { a: 0.0, ..PigeonParams::default() };
        let own = OwnState { position: DVec2::ZERO, velocity: DVec2::new(10.0, 0.0) };
        // Leader 120 m ahead (alignment band) at 14 m/s: f^p = (1, 0),
        // f^v = (4, 0); no migration.
        let f = binc_force(&p, &pg, Place::Follower { level: 1 }, &input(&own, &[mate(120.0, 0.0, 14.0, 0)]));
        assert!(close(f, DVec2::new(5.0, 0.0)), "{f}");
        // Only an inferior heard: migration 0.2 * (20 - 10).
        let f = binc_force(&p, &pg, Place::Follower { level: 1 }, &input(&own, &[mate(120.0, 0.0, 14.0, 2)]));
        assert!(close(f, DVec2::new(2.0, 0.0)), "{f}");
        // Alone: neighbour force over everyone plus migration.
        let f = binc_force(&p, &pg, Place::Alone, &input(&own, &[mate(120.0, 0.0, 14.0, u8::MAX)]));
        assert!(close(f, DVec2::new(2.0, 0.0)), "{f}");
    }

    #[test]
    fn the_guard_comes_first_and_only_where_needed() {
        let p = FormationParams::default();
        let pg = PigeonParams::default();
        let own = OwnState { position: DVec2::ZERO, velocity: DVec2::new(10.0, 0.0) };
        // A superior 120 m ahead, flying as fast: the guard is idle and the
        // follower's force is the law's (f^p = (1, 0), no f^v).
        let lead = [mate(120.0, 0.0, 10.0, 0)];
        let seen = [Neighbour { position: lead[0].position, velocity: lead[0].velocity }];
        let i = Inputs { guarded: &seen, ..input(&own, &lead) };
        let law = binc_force(&FormationParams { guard: false, ..p }, &pg, Place::Follower { level: 1 }, &i);
        let f = binc_force(&p, &pg, Place::Follower { level: 1 }, &i);
        assert!(close(f, law) && close(f, DVec2::new(1.0, 0.0)), "{f} {law}");
        // A UAV of another formation 30 m ahead, stopped: the law alone
        // still pushes an unclustered UAV forward (migration 2 against a
        // repulsion of cos(0.3 pi / 2) + 0.5 = 1.39), the guard brakes at the
        // full 5 m/s^2 (closing at 10 m/s on a 10 m gap) and leaves the law
        // nothing.
        let s = [Neighbour { position: DVec2::new(30.0, 0.0), velocity: DVec2::ZERO }];
        let i = Inputs { strangers: &s, guarded: &s, ..input(&own, &[]) };
        let law = binc_force(&FormationParams { guard: false, ..p }, &pg, Place::Alone, &i);
        assert!(law.x > 0.5, "{law}");
        let f = binc_force(&p, &pg, Place::Alone, &i);
        assert!(close(f, DVec2::new(-5.0, 0.0)), "{f}");
        // Other formations' UAVs are guarded against as well.
        let s = [Neighbour { position: DVec2::new(0.0, 10.0), velocity: DVec2::new(10.0, 0.0) }];
        let i = Inputs { strangers: &s, guarded: &s, ..input(&own, &[]) };
        let f = binc_force(&p, &pg, Place::Alone, &i);
        assert!(f.y < -2.0, "pushed south, away from the UAV 10 m north: {f}");
    }

    #[test]
    fn the_guard_keeps_out_of_obstacle_bodies() {
        let p = FormationParams::default();
        let pg = PigeonParams::default();
        // A body of radius 1000 m centred 1060 m east: its edge is 60 m
        // ahead. Flying at it at 10 m/s the guard brakes 10^2 / (2 * 40)
        // = 1.25 m/s^2 and, as that is a threat, cancels the law's
        // eastward migration of 2: 3.25 west. The law gets the 1.75 left
        // of a_max, so -1.5 in all: the UAV stops before 20 m.
        let body = [Obstacle { center: DVec2::new(1060.0, 0.0), radius: 1000.0 }];
        let own = OwnState { position: DVec2::ZERO, velocity: DVec2::new(10.0, 0.0) };
        let i = Inputs { bodies: &body, ..input(&own, &[]) };
        let f = binc_force(&p, &pg, Place::Alone, &i);
        assert!(close(f, DVec2::new(-1.5, 0.0)), "{f}");
        // Flying along the edge: nothing to brake, the law is unchanged.
        let along = OwnState { position: DVec2::ZERO, velocity: DVec2::new(0.0, 10.0) };
        let i = Inputs { bodies: &body, ..input(&along, &[]) };
        let law = binc_force(&FormationParams { guard: false, ..p }, &pg, Place::Alone, &i);
        assert!(close(binc_force(&p, &pg, Place::Alone, &i), law));
        // Inside the body, 50 m deep and still: pushed straight out at a_max.
        let inside = OwnState { position: DVec2::new(110.0, 0.0), velocity: DVec2::ZERO };
        let i = Inputs { bodies: &body, ..input(&inside, &[]) };
        let f = binc_force(&p, &pg, Place::Alone, &i);
        assert!(close(f, DVec2::new(-5.0, 0.0)), "{f}");
        // Beyond the guard's range (200 m), the body is the law's alone.
        let far = OwnState { position: DVec2::new(-300.0, 0.0), velocity: DVec2::new(10.0, 0.0) };
        let i = Inputs { bodies: &body, ..input(&far, &[]) };
        let law = binc_force(&FormationParams { guard: false, ..p }, &pg, Place::Alone, &i);
        assert!(close(binc_force(&p, &pg, Place::Alone, &i), law));
    }
}
