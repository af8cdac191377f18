//! The collision guard of BINC control, a repair beyond the paper
//! (docs/model.md, "Collision guard"). The pigeon-like repulsion is bounded
//! by 1 + A and nearly flat inside r_rep, so in a crowd a neighbour 5 m away
//! weighs little more than one 60 m away, and no term of the law grows with
//! the closing speed: squeezed formations overran their spacing. The guard
//! brakes every approach that would end inside a keep-out distance, pushes
//! apart neighbours already inside it, and is served first from the
//! acceleration budget. Its inputs are the same neighbour reports (from
//! received HELLOs) the law uses, seen all around (no blind area).

use glam::DVec2;

use crate::OwnState;

/// Parameters of the guard.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardParams {
    /// Keep-out distance d_g, m: approaches are braked to stop here, and a
    /// neighbour inside it is pushed out.
    pub distance_m: f64,
    /// Neighbours further than this are ignored, m.
    pub range_m: f64,
    /// An approach that needs at least this braking is a threat, m/s^2:
    /// the guard then also cancels the law's pull toward that neighbour.
    pub threat_mps2: f64,
    /// The acceleration limit a_max, m/s^2.
    pub accel_limit: f64,
}

/// The guard's acceleration away from one neighbour at offset `d = q - p`
/// with relative velocity `w = v_q - v_p`, for a UAV flying at `v`, at most
/// `accel_limit`:
///
/// - braking `share * s^2 / (2 (|d| - d_g))` for a closing speed
///   `s = -(d . w) / |d|` (the constant relative deceleration that stops
///   the approach at d_g), full `accel_limit` once within d_g and still
///   closing. `share = min(1, (v . d/|d|) / s)` is the part of the closing
///   speed the UAV's own motion makes: two UAVs flying into each other
///   brake half each, one closing on a slower one ahead brakes alone, and
///   one that is caught up does not brake (its pursuer does);
/// - plus a push `accel_limit (1 - |d| / d_g)` inside d_g;
/// - for a threat (braking at least `threat_mps2`, or inside d_g), plus the
///   component of the law's force `law` toward the neighbour, so that the
///   law, served from what the guard leaves, cannot cancel the braking.
pub fn guard_term(p: &GuardParams, d: DVec2, w: DVec2, v: DVec2, law: DVec2) -> DVec2 {
    let dist = d.length();
    if dist <= 0.0 || dist > p.range_m {
        return DVec2::ZERO;
    }
    let away = -d / dist;
    let closing = (-d.dot(w) / dist).max(0.0);
    let share = if closing > 0.0 { (v.dot(-away) / closing).clamp(0.0, 1.0) } else { 0.0 };
    let gap = dist - p.distance_m;
    let brake = if share <= 0.0 {
        0.0
    } else if gap > 0.0 {
        share * closing * closing / (2.0 * gap)
    } else {
        p.accel_limit
    };
    let push = if gap < 0.0 { p.accel_limit * (1.0 - dist / p.distance_m) } else { 0.0 };
    let threat = gap < 0.0 || brake >= p.threat_mps2;
    let pull = if threat { (-law.dot(away)).max(0.0) } else { 0.0 };
    away * (brake + push + pull).min(p.accel_limit)
}

/// The guard's acceleration over the neighbours `(position, velocity)`
/// known, against the law's force `law`, at most `accel_limit`.
pub fn guard_force(p: &GuardParams, own: &OwnState, others: impl Iterator<Item = (DVec2, DVec2)>, law: DVec2) -> DVec2 {
    others
        .map(|(q, v)| guard_term(p, q - own.position, v - own.velocity, own.velocity, law))
        .sum::<DVec2>()
        .clamp_length_max(p.accel_limit)
}

/// The guard first, the law from what is left of the acceleration budget:
/// `guard + clamp(law, a_max - |guard|)`. Where the guard is idle the law
/// is unchanged (beyond the a_max clamp the integrator applies anyway).
pub fn with_priority(guard: DVec2, law: DVec2, accel_limit: f64) -> DVec2 {
    let left = (accel_limit - guard.length()).max(0.0);
    guard + law.clamp_length_max(left)
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: GuardParams = GuardParams { distance_m: 20.0, range_m: 100.0, threat_mps2: 0.5, accel_limit: 5.0 };
    const NO_LAW: DVec2 = DVec2::ZERO;

    fn close(a: DVec2, b: DVec2) -> bool {
        (a - b).length() < 1e-12
    }

    const EAST: DVec2 = DVec2::new(10.0, 0.0);

    #[test]
    fn brakes_an_approach_to_stop_at_the_keep_out_distance() {
        // Flying east at 10 m/s at a UAV hovering 60 m ahead: 100 / (2 * 40).
        let f = guard_term(&P, DVec2::new(60.0, 0.0), -EAST, EAST, NO_LAW);
        assert!(close(f, DVec2::new(-1.25, 0.0)), "{f}");
        // Braking at that rate from 10 m/s covers exactly the 40 m gap.
        let a = -f.x;
        assert!((10.0f64.powi(2) / (2.0 * a) - 40.0).abs() < 1e-9);
        // Only the closing component counts: passing it at the same
        // distance, flying north, is not braked.
        assert_eq!(
            guard_term(&P, DVec2::new(60.0, 0.0), DVec2::new(0.0, -10.0), DVec2::new(0.0, 10.0), NO_LAW),
            DVec2::ZERO
        );
        // Opening: nothing. Beyond the range: nothing.
        assert_eq!(guard_term(&P, DVec2::new(60.0, 0.0), DVec2::new(3.0, 0.0), DVec2::ZERO, NO_LAW), DVec2::ZERO);
        assert_eq!(guard_term(&P, DVec2::new(101.0, 0.0), DVec2::new(-40.0, 0.0), EAST, NO_LAW), DVec2::ZERO);
        // A head-on approach too fast to stop: the full limit.
        let north = DVec2::new(0.0, 15.0);
        assert!(close(guard_term(&P, DVec2::new(0.0, 30.0), -2.0 * north, north, NO_LAW), DVec2::new(0.0, -5.0)));
    }

    #[test]
    fn each_brakes_for_the_closing_it_makes() {
        // Two UAVs flying into each other at 10 m/s each, 100 m apart: each
        // brakes half of 400 / (2 * 80).
        let f = guard_term(&P, DVec2::new(100.0, 0.0), -2.0 * EAST, EAST, NO_LAW);
        assert!(close(f, DVec2::new(-1.25, 0.0)), "{f}");
        // Caught up from behind while hovering: the pursuer brakes, not it.
        assert_eq!(guard_term(&P, DVec2::new(-60.0, 0.0), EAST, DVec2::ZERO, NO_LAW), DVec2::ZERO);
        // Closing at 20 m/s on one ahead flying at 10: it brakes for all of
        // the 10 m/s it gains.
        let f = guard_term(&P, DVec2::new(60.0, 0.0), -EAST, 2.0 * EAST, NO_LAW);
        assert!(close(f, DVec2::new(-1.25, 0.0)), "{f}");
    }

    #[test]
    fn pushes_out_a_neighbour_inside_the_keep_out_distance() {
        // At rest 5 m away: a_max * (1 - 5/20) = 3.75, away.
        let f = guard_term(&P, DVec2::new(0.0, -5.0), DVec2::ZERO, DVec2::ZERO, NO_LAW);
        assert!(close(f, DVec2::new(0.0, 3.75)), "{f}");
        // Closing on it inside it: the full limit.
        let south = DVec2::new(0.0, -0.1);
        assert!(close(guard_term(&P, DVec2::new(0.0, -5.0), -south, south, NO_LAW), DVec2::new(0.0, 5.0)));
        // At the same spot nothing can be said.
        assert_eq!(guard_term(&P, DVec2::ZERO, DVec2::new(1.0, 0.0), DVec2::ZERO, NO_LAW), DVec2::ZERO);
    }

    #[test]
    fn a_threat_also_cancels_the_laws_pull() {
        // Flying at a UAV hovering 60 m ahead at 10 m/s (braking 1.25, a
        // threat), while the law pulls toward it with 3: the guard asks
        // 1.25 + 3, and what the law gets of the budget leaves a net
        // braking of at least the 1.25 needed.
        let law = DVec2::new(3.0, 0.0);
        let g = guard_term(&P, DVec2::new(60.0, 0.0), -EAST, EAST, law);
        assert!(close(g, DVec2::new(-4.25, 0.0)), "{g}");
        let net = with_priority(g, law, 5.0);
        assert!(-net.x >= 1.25, "{net}");
        // A mild approach (braking 0.012) leaves the law alone.
        let slow = DVec2::new(1.3, 0.0);
        let g = guard_term(&P, DVec2::new(90.0, 0.0), -slow, slow, law);
        assert!(g.length() < 0.02, "{g}");
        // A pull away from the neighbour is not cancelled.
        let g = guard_term(&P, DVec2::new(60.0, 0.0), -EAST, EAST, -law);
        assert!(close(g, DVec2::new(-1.25, 0.0)), "{g}");
    }

    #[test]
    fn the_sum_is_bounded_and_served_first() {
        let own = OwnState { position: DVec2::ZERO, velocity: DVec2::ZERO };
        // Two neighbours inside d_g on the same side: 3.75 + 3.75, capped.
        let others = [(DVec2::new(5.0, 0.0), DVec2::ZERO), (DVec2::new(5.0, 0.1), DVec2::ZERO)];
        let g = guard_force(&P, &own, others.into_iter(), NO_LAW);
        assert!((g.length() - 5.0).abs() < 1e-12 && g.x < 0.0, "{g}");
        // The law gets what the guard leaves: 5 - 3.75 = 1.25 of its 4.
        let g = DVec2::new(-3.75, 0.0);
        let f = with_priority(g, DVec2::new(0.0, 4.0), 5.0);
        assert!(close(f, DVec2::new(-3.75, 1.25)), "{f}");
        // An idle guard leaves the law as it is, and a full one leaves it nothing.
        assert_eq!(with_priority(DVec2::ZERO, DVec2::new(1.0, 2.0), 5.0), DVec2::new(1.0, 2.0));
        assert_eq!(with_priority(DVec2::new(5.0, 0.0), DVec2::new(0.0, 4.0), 5.0), DVec2::new(5.0, 0.0));
    }
}
