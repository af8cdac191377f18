//! Starling-like inter-formation control (Section IV-D): neighbouring
//! groups in 5 observed sectors, the logarithmic neighbour force of
//! equation (sneighbor) with the directions intended (docs/model.md, "BINC
//! control": the printed signs do the opposite), and the
//! collective, evasion and local-following patterns with the adaptive
//! threshold T_m; `F_m = F^N + F^P`.

use std::collections::BTreeMap;

pub use binc_proto::law::{
    ChangeId, FollowMemory, Group, GroupDecision as StarlingOutcome, GroupLaw, GroupSituation, Hazard, Pattern,
};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Parameters of the starling-like law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StarlingParams {
    /// R_rep, m. Default 200 (Table I).
    pub r_rep_m: f64,
    /// R_al, m. Default 400 (Table I).
    pub r_al_m: f64,
    /// R_att, m. Default 600 (Table I).
    pub r_att_m: f64,
    /// Coefficient alpha of the adaptive threshold. Default 1 (Table I).
    pub alpha: f64,
    /// Bound on the magnitude of each logarithmic force term (the printed
    /// terms diverge at the zone edges; docs/model.md, "BINC control").
    /// Default 3 (= ln 20).
    pub max_log_force: f64,
    /// Gain on the evasion term, m/s^2 per unit of `|ln(edge / R_obs)|`.
    /// Default 8: the printed law alone (gain 1) gives 0.17 m/s^2 at the
    /// body of the scenario's obstacle, too weak to turn a 20 m/s formation.
    pub evasion_gain: f64,
    /// Evasion steers around the obstacle (the outward normal plus the
    /// tangent toward the heading, as Boids does) instead of pushing
    /// straight out, which stalls a formation head-on. Default true.
    pub evasion_steer: bool,
}

impl Default for StarlingParams {
    fn default() -> Self {
        StarlingParams {
            r_rep_m: 200.0,
            r_al_m: 400.0,
            r_att_m: 600.0,
            alpha: 1.0,
            max_log_force: 3.0,
            evasion_gain: 8.0,
            evasion_steer: true,
        }
    }
}

/// The sector (0..8, 45 degrees each, counter-clockwise from straight
/// ahead, sector 0 centred on the heading) of offset `d` seen from a group
/// flying along `heading`; `None` for the 3 rear, blind sectors (3, 4, 5)
/// and when the heading is zero.
pub fn sector(d: DVec2, heading: DVec2) -> Option<usize> {
    let h = heading.try_normalize()?;
    let angle = h.perp_dot(d).atan2(h.dot(d)); // (-pi, pi], 0 ahead, positive to the left
    let s = ((angle + std::f64::consts::PI / 8.0).rem_euclid(std::f64::consts::TAU) / (std::f64::consts::PI / 4.0))
        as usize
        % 8;
    (!(3..=5).contains(&s)).then_some(s)
}

/// The neighbouring set G_m^N: the nearest group (by edge-to-edge gap) in
/// each observed sector around `heading` (the formation velocity, or the
/// direction to the destination while it is zero), at most 5, ordered by
/// sector.
pub fn neighbour_groups(me: &Group, heading: DVec2, others: &[Group]) -> Vec<Group> {
    let mut best: BTreeMap<usize, (f64, Group)> = BTreeMap::new();
    for g in others.iter().filter(|g| g.id != me.id) {
        let d = g.center - me.center;
        let Some(s) = sector(d, heading) else { continue };
        let gap = d.length() - me.radius - g.radius;
        if best.get(&s).is_none_or(|(b, bg)| gap < *b || (gap == *b && g.id < bg.id)) {
            best.insert(s, (gap, *g));
        }
    }
    best.into_values().map(|(_, g)| g).collect()
}

fn capped_ln(p: &StarlingParams, x: f64) -> f64 {
    if x <= 0.0 { p.max_log_force } else { x.ln().abs().min(p.max_log_force) }
}

/// Equation (sneighbor) with the intended directions: with the gap
/// `g = |D| - R_m - R_k`, repulsion `|ln(g / R_rep)|` away from k for
/// g <= R_rep (overlap included), nothing up to R_al, attraction
/// `|ln((R_att - g) / (R_att - R_al))|` toward k up to R_att, nothing
/// beyond; each magnitude bounded by `max_log_force`.
pub fn neighbour_force(p: &StarlingParams, me: &Group, k: &Group) -> DVec2 {
    let d = k.center - me.center;
    let Some(unit) = d.try_normalize() else { return DVec2::ZERO };
    let gap = d.length() - me.radius - k.radius;
    if gap <= p.r_rep_m {
        -unit * capped_ln(p, gap / p.r_rep_m)
    } else if gap <= p.r_al_m {
        DVec2::ZERO
    } else if gap <= p.r_att_m {
        unit * capped_ln(p, (p.r_att_m - gap) / (p.r_att_m - p.r_al_m))
    } else {
        DVec2::ZERO
    }
}

/// The velocity-change indicator A_mk = (1 - cos(V_k(t), V_k(t - dt))) /
/// |D_mk|; zero when a velocity is zero.
pub fn change_indicator(me: &Group, k: &Group, previous_velocity: DVec2) -> f64 {
    let (Some(a), Some(b)) = (k.velocity.try_normalize(), previous_velocity.try_normalize()) else { return 0.0 };
    let dist = (k.center - me.center).length();
    if dist <= 0.0 { 0.0 } else { (1.0 - a.dot(b)) / dist }
}

/// The adaptive threshold T_m = exp(-alpha / (|G| + 1) * |V_m/|V_m| +
/// sum V_k/|V_k||) (equation alpha): low when the neighbours are aligned.
pub fn threshold(p: &StarlingParams, me: &Group, neighbours: &[Group]) -> f64 {
    let s: DVec2 = std::iter::once(me.velocity)
        .chain(neighbours.iter().map(|g| g.velocity))
        .map(|v| v.try_normalize().unwrap_or(DVec2::ZERO))
        .sum();
    (-p.alpha / (neighbours.len() as f64 + 1.0) * s.length()).exp()
}

/// The evasion force: `evasion_gain * |ln((|D_mo| - R_m) / R_obs)|` (R_obs
/// an avoidance radius, the sign the intended one: docs/model.md, "BINC
/// control"), bounded, when `|D_mo| - R_m <= R_obs`; `None` outside. It points
/// away from the obstacle centre, or, with `evasion_steer`, along
/// `unit(n + t)`: the outward normal plus the obstacle's tangent on the side
/// of `heading`.
pub fn evasion_force(p: &StarlingParams, me: &Group, o: &Hazard, heading: DVec2) -> Option<DVec2> {
    let d = o.center - me.center;
    let edge = d.length() - me.radius;
    if edge > o.avoid_radius {
        return None;
    }
    let away = -d.try_normalize().unwrap_or(DVec2::X);
    let dir = if p.evasion_steer {
        let t = away.perp();
        let t = if t.dot(heading) < 0.0 { -t } else { t };
        (away + t) / std::f64::consts::SQRT_2
    } else {
        away
    };
    Some(dir * p.evasion_gain * capped_ln(p, edge / o.avoid_radius))
}

/// The inter-formation force `F_m = F^N + F^P` and the pattern chosen, with
/// sectors around `heading`. `previous` gives each neighbour's velocity at
/// the previous report (A_mk); `changes` the velocity change each one shows
/// (loop suppression: a change that began in this group, or one already
/// followed, is never followed).
#[allow(clippy::too_many_arguments)]
pub fn starling_force(
    p: &StarlingParams,
    me: &Group,
    heading: DVec2,
    others: &[Group],
    previous: &BTreeMap<u32, DVec2>,
    changes: &BTreeMap<u32, ChangeId>,
    hazards: &[Hazard],
    memory: &mut FollowMemory,
) -> StarlingOutcome {
    let ns = neighbour_groups(me, heading, others);
    let f_n: DVec2 = ns.iter().map(|k| neighbour_force(p, me, k)).sum();
    if let Some(f) = hazards.iter().filter_map(|o| evasion_force(p, me, o, heading)).reduce(|a, b| a + b) {
        return StarlingOutcome { force: f_n + f, pattern: Pattern::Evasion, followed: None };
    }
    let best = ns
        .iter()
        .filter_map(|k| previous.get(&k.id).map(|v| (change_indicator(me, k, *v), k)))
        .max_by(|(a, ka), (b, kb)| a.total_cmp(b).then(kb.id.cmp(&ka.id)));
    if let Some((a, k)) = best {
        let change = changes.get(&k.id).copied().unwrap_or(ChangeId { origin: k.id, seq: 0 });
        if a > threshold(p, me, &ns) && change.origin != me.id && memory.allow(change.origin, change.seq) {
            return StarlingOutcome {
                force: f_n + (k.velocity - me.velocity),
                pattern: Pattern::LocalFollowing(k.id),
                followed: Some(change),
            };
        }
    }
    let sum: DVec2 = ns.iter().map(|k| k.velocity - me.velocity).sum();
    StarlingOutcome {
        force: f_n + sum.try_normalize().unwrap_or(DVec2::ZERO),
        pattern: Pattern::Collective,
        followed: None,
    }
}

/// The starling-like law as the [`GroupLaw`] a BINC head applies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StarlingLaw(pub StarlingParams);

impl GroupLaw for StarlingLaw {
    fn decide(&self, s: &GroupSituation<'_>, memory: &mut FollowMemory) -> StarlingOutcome {
        starling_force(&self.0, &s.me, s.heading, s.others, s.previous, s.changes, s.hazards, memory)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(id: u32, x: f64, y: f64, r: f64, vx: f64, vy: f64) -> Group {
        Group { id, center: DVec2::new(x, y), radius: r, velocity: DVec2::new(vx, vy) }
    }
    fn close(a: DVec2, b: DVec2) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn sectors_and_the_blind_rear() {
        let h = DVec2::new(1.0, 0.0);
        assert_eq!(sector(DVec2::new(100.0, 0.0), h), Some(0));
        assert_eq!(sector(DVec2::new(100.0, 100.0), h), Some(1), "45 deg left");
        assert_eq!(sector(DVec2::new(0.0, 100.0), h), Some(2));
        assert_eq!(sector(DVec2::new(-100.0, 100.0), h), None, "135 deg: blind");
        assert_eq!(sector(DVec2::new(-100.0, 0.0), h), None);
        assert_eq!(sector(DVec2::new(-100.0, -100.0), h), None);
        assert_eq!(sector(DVec2::new(0.0, -100.0), h), Some(6));
        assert_eq!(sector(DVec2::new(100.0, -100.0), h), Some(7));
        assert_eq!(sector(DVec2::new(100.0, 0.0), DVec2::ZERO), None);
    }

    #[test]
    fn at_most_one_neighbour_per_sector_the_nearest() {
        let me = g(0, 0.0, 0.0, 50.0, 10.0, 0.0);
        let others = [
            g(1, 500.0, 0.0, 50.0, 10.0, 0.0),
            g(2, 300.0, 10.0, 50.0, 10.0, 0.0), // same sector, nearer
            g(3, -400.0, 0.0, 50.0, 10.0, 0.0), // blind
            g(4, 0.0, 400.0, 50.0, 10.0, 0.0),
            g(5, 0.0, -400.0, 50.0, 10.0, 0.0),
            g(6, 300.0, 300.0, 50.0, 10.0, 0.0),
            g(7, 300.0, -300.0, 50.0, 10.0, 0.0),
        ];
        let ids: Vec<u32> = neighbour_groups(&me, me.velocity, &others).iter().map(|g| g.id).collect();
        assert_eq!(ids, vec![2, 6, 4, 5, 7], "sectors 0, 1, 2, 6, 7");
    }

    #[test]
    fn logarithmic_force_zones_directions_and_bound() {
        let p = StarlingParams::default();
        let me = g(0, 0.0, 0.0, 100.0, 0.0, 0.0);
        // Gap 100 m (< R_rep 200): |ln(0.5)| away from k.
        let f = neighbour_force(&p, &me, &g(1, 300.0, 0.0, 100.0, 0.0, 0.0));
        assert!(close(f, DVec2::new(-(2f64).ln(), 0.0)), "{f}");
        // Gap 300 m: alignment, nothing.
        assert_eq!(neighbour_force(&p, &me, &g(1, 500.0, 0.0, 100.0, 0.0, 0.0)), DVec2::ZERO);
        // Gap 500 m: |ln((600 - 500) / 200)| = ln 2 toward k.
        let f = neighbour_force(&p, &me, &g(1, 0.0, 700.0, 100.0, 0.0, 0.0));
        assert!(close(f, DVec2::new(0.0, (2f64).ln())), "{f}");
        // Near the edges the terms diverge: bounded by max_log_force.
        let f = neighbour_force(&p, &me, &g(1, 200.001, 0.0, 100.0, 0.0, 0.0));
        assert!(close(f, DVec2::new(-3.0, 0.0)), "{f}");
        let f = neighbour_force(&p, &me, &g(1, 150.0, 0.0, 100.0, 0.0, 0.0));
        assert!(close(f, DVec2::new(-3.0, 0.0)), "overlapping groups repel at the bound");
        let f = neighbour_force(&p, &me, &g(1, 799.999, 0.0, 100.0, 0.0, 0.0));
        assert!(close(f, DVec2::new(3.0, 0.0)), "{f}");
        assert_eq!(neighbour_force(&p, &me, &g(1, 900.0, 0.0, 100.0, 0.0, 0.0)), DVec2::ZERO);
    }

    #[test]
    fn threshold_and_indicator_hand_values() {
        let p = StarlingParams::default();
        let me = g(0, 0.0, 0.0, 50.0, 10.0, 0.0);
        // Two aligned neighbours: |sum of unit velocities| = 3, T = e^(-1).
        let ns = [g(1, 500.0, 0.0, 50.0, 3.0, 0.0), g(2, 0.0, 500.0, 50.0, 7.0, 0.0)];
        assert!((threshold(&p, &me, &ns) - (-1f64).exp()).abs() < 1e-12);
        // Opposed: sum = 1, T = e^(-1/3).
        let ns = [g(1, 500.0, 0.0, 50.0, -3.0, 0.0), g(2, 0.0, 500.0, 50.0, 7.0, 0.0)];
        assert!((threshold(&p, &me, &ns) - (-1f64 / 3.0).exp()).abs() < 1e-12);
        // A 90 degree turn at 500 m: A = (1 - 0) / 500.
        let k = g(1, 300.0, 400.0, 50.0, 0.0, 10.0);
        assert!((change_indicator(&me, &k, DVec2::new(10.0, 0.0)) - 1.0 / 500.0).abs() < 1e-15);
        assert_eq!(change_indicator(&me, &k, DVec2::new(0.0, 5.0)), 0.0);
    }

    fn change(origin: u32, seq: u16) -> BTreeMap<u32, ChangeId> {
        BTreeMap::from([(1, ChangeId { origin, seq })])
    }

    #[test]
    fn pattern_choice_evasion_following_collective_and_loop_suppression() {
        let p = StarlingParams { alpha: 20.0, evasion_gain: 1.0, evasion_steer: false, ..StarlingParams::default() };
        let me = g(0, 0.0, 0.0, 50.0, 10.0, 0.0);
        // Neighbour 1 ahead (gap 300: no neighbour force) turned 90 deg.
        let others = [g(1, 400.0, 0.0, 50.0, 0.0, 10.0)];
        let prev = BTreeMap::from([(1, DVec2::new(10.0, 0.0))]);
        let mut mem = FollowMemory::default();
        // A = 1/400 = 0.0025; T = exp(-20/2 * |(1,0) + (0,1)|) = e^(-14.14).
        let out = starling_force(&p, &me, me.velocity, &others, &prev, &change(1, 7), &[], &mut mem);
        assert_eq!(out.pattern, Pattern::LocalFollowing(1));
        assert_eq!(out.followed, Some(ChangeId { origin: 1, seq: 7 }));
        assert!(close(out.force, DVec2::new(-10.0, 10.0)), "F^Pf = V_k - V_m: {}", out.force);
        // The same change (sequence 7) is not followed twice.
        let out = starling_force(&p, &me, me.velocity, &others, &prev, &change(1, 7), &[], &mut mem);
        assert_eq!(out.pattern, Pattern::Collective);
        assert_eq!(out.followed, None);
        assert!(close(out.force, DVec2::new(-1.0, 1.0) / 2f64.sqrt()), "normalised velocity difference");
        // A newer change is.
        let out = starling_force(&p, &me, me.velocity, &others, &prev, &change(1, 8), &[], &mut mem);
        assert_eq!(out.pattern, Pattern::LocalFollowing(1));
        // An obstacle within R_obs of the edge wins over everything:
        // edge distance 950 of 1900: |ln(0.5)| away.
        let o = [Hazard { center: DVec2::new(1000.0, 0.0), avoid_radius: 1900.0 }];
        let out = starling_force(&p, &me, me.velocity, &others, &prev, &change(1, 9), &o, &mut mem);
        assert_eq!(out.pattern, Pattern::Evasion);
        assert!(close(out.force, DVec2::new(-(2f64).ln(), 0.0)), "{}", out.force);
        // With the default alpha (1), T = e^(-0.707) = 0.49 > A: collective.
        let d = StarlingParams::default();
        let out = starling_force(&d, &me, me.velocity, &others, &prev, &change(1, 10), &[], &mut mem);
        assert_eq!(out.pattern, Pattern::Collective);
    }

    #[test]
    fn a_change_travels_once_around_a_loop() {
        // Group 1 copied group 0's change (0, 3) and advertises it. Group 0,
        // where the change began, does not follow its own change back.
        let p = StarlingParams { alpha: 20.0, ..StarlingParams::default() };
        let me = g(0, 0.0, 0.0, 50.0, 10.0, 0.0);
        let others = [g(1, 400.0, 0.0, 50.0, 0.0, 10.0)];
        let prev = BTreeMap::from([(1, DVec2::new(10.0, 0.0))]);
        let mut mem = FollowMemory::default();
        let out = starling_force(&p, &me, me.velocity, &others, &prev, &change(0, 3), &[], &mut mem);
        assert_eq!(out.pattern, Pattern::Collective, "its own change came back");
        // Group 2 followed (0, 3) from group 0 directly; the same change
        // arriving again through group 1 is not followed a second time.
        let me2 = g(2, 0.0, 0.0, 50.0, 10.0, 0.0);
        let mut mem2 = FollowMemory::default();
        assert!(mem2.allow(0, 3));
        let out = starling_force(&p, &me2, me2.velocity, &others, &prev, &change(0, 3), &[], &mut mem2);
        assert_eq!(out.pattern, Pattern::Collective, "already followed through another group");
        // A group that has not seen it follows it, and passes the origin on.
        let mut mem3 = FollowMemory::default();
        let out = starling_force(&p, &me2, me2.velocity, &others, &prev, &change(0, 3), &[], &mut mem3);
        assert_eq!(out.followed, Some(ChangeId { origin: 0, seq: 3 }));
    }

    #[test]
    fn evasion_steers_around_toward_the_heading() {
        let p = StarlingParams::default();
        let me = g(0, 0.0, 0.0, 50.0, 10.0, 0.0);
        // Obstacle centre 1000 m ahead, R_obs 1900: edge 950, ln 2 * gain 8.
        let o = Hazard { center: DVec2::new(1000.0, 0.0), avoid_radius: 1900.0 };
        let r = std::f64::consts::FRAC_1_SQRT_2;
        let f = evasion_force(&p, &me, &o, DVec2::new(1.0, 0.1)).unwrap();
        assert!(close(f, 8.0 * (2f64).ln() * DVec2::new(-r, r)), "{f}");
        let f = evasion_force(&p, &me, &o, DVec2::new(1.0, -0.1)).unwrap();
        assert!(close(f, 8.0 * (2f64).ln() * DVec2::new(-r, -r)), "{f}");
        // Beyond R_obs from the edge: no evasion.
        let far = Hazard { center: DVec2::new(3000.0, 0.0), avoid_radius: 1900.0 };
        assert_eq!(evasion_force(&p, &me, &far, DVec2::X), None);
    }

    #[test]
    fn follow_memory_handles_wrap_around() {
        let mut m = FollowMemory::default();
        assert!(m.allow(3, 65_535));
        assert!(!m.allow(3, 65_535));
        assert!(m.allow(3, 0), "0 is newer than 65535");
        assert!(!m.allow(3, 65_530), "older");
        assert!(m.allow(4, 0), "another group");
    }
}
