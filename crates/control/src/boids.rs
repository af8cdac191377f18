//! Reynolds' Boids (separation, alignment, cohesion) plus migration toward
//! the destination and radial obstacle avoidance: the paper's control
//! baseline.
//!
//! Every term is a velocity correction in m/s; its weight (1/s) turns it
//! into an acceleration, and the terms add up:
//!
//! - separation: `v_c * sum_j unit(p_i - p_j) * (1 - d_ij / r_sep)` over
//!   neighbours closer than `r_sep`;
//! - alignment: `mean_j(v_j) - v_i` over neighbours within `r_nb`;
//! - cohesion: `v_c * (mean_j(p_j) - p_i) / r_nb` over the same neighbours;
//! - migration: `v_c * unit(dest - p_i) - v_i`;
//! - obstacle: `v_c * unit(n + t) * (1 - gap / r_obs)` for each sensed
//!   obstacle whose edge is nearer than `r_obs` (full strength inside it),
//!   where `n` is the outward normal `unit(p_i - c)` and `t` the tangent of
//!   the obstacle that points toward the destination (or along the current
//!   velocity in free flight): a steer-to-avoid that flows around the
//!   obstacle instead of stalling in front of it;
//!
//! where `v_c` is the mission's cruise speed.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::{Mission, Neighbour, Obstacle, OwnState};

/// Weights and radii of the Boids controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoidsParams {
    /// Separation radius r_sep, m. Default 100 (r_rep of Table I).
    pub separation_radius_m: f64,
    /// Neighbourhood radius r_nb for alignment and cohesion, m. Default 200
    /// (d_tr): every neighbour the short channel can hear.
    pub neighbour_radius_m: f64,
    /// Obstacle reaction distance r_obs from the obstacle edge, m.
    /// Default 1000.
    pub obstacle_radius_m: f64,
    /// Separation weight, 1/s. Default 1.0.
    pub separation_weight: f64,
    /// Alignment weight, 1/s. Default 0.5.
    pub alignment_weight: f64,
    /// Cohesion weight, 1/s. Default 0.2.
    pub cohesion_weight: f64,
    /// Migration weight, 1/s. Default 0.05.
    pub migration_weight: f64,
    /// Obstacle weight, 1/s. Default 1.0.
    pub obstacle_weight: f64,
}

impl Default for BoidsParams {
    fn default() -> Self {
        BoidsParams {
            separation_radius_m: 100.0,
            neighbour_radius_m: 200.0,
            obstacle_radius_m: 1000.0,
            separation_weight: 1.0,
            alignment_weight: 0.5,
            cohesion_weight: 0.2,
            migration_weight: 0.05,
            obstacle_weight: 1.0,
        }
    }
}

/// The Boids force (m/s^2) on one UAV. Neighbours at exactly the UAV's own
/// position exert no separation (no direction is defined).
pub fn boids_force(
    p: &BoidsParams,
    own: &OwnState,
    neighbours: &[Neighbour],
    obstacles: &[Obstacle],
    mission: &Mission,
) -> DVec2 {
    let vc = mission.cruise_speed;
    let mut sep = DVec2::ZERO;
    let mut sum_v = DVec2::ZERO;
    let mut sum_p = DVec2::ZERO;
    let mut count = 0u32;
    for n in neighbours {
        let away = own.position - n.position;
        let d = away.length();
        if d > p.neighbour_radius_m {
            continue;
        }
        count += 1;
        sum_v += n.velocity;
        sum_p += n.position;
        if d > 0.0 && d < p.separation_radius_m {
            sep += away / d * (1.0 - d / p.separation_radius_m);
        }
    }
    let mut f = p.separation_weight * vc * sep;
    if count > 0 {
        let k = f64::from(count);
        f += p.alignment_weight * (sum_v / k - own.velocity);
        f += p.cohesion_weight * vc * (sum_p / k - own.position) / p.neighbour_radius_m;
    }
    if let Some(dest) = mission.destination {
        let to = dest - own.position;
        let dir = to.try_normalize().unwrap_or(DVec2::ZERO);
        f += p.migration_weight * (vc * dir - own.velocity);
    }
    let heading = match mission.destination {
        Some(dest) => dest - own.position,
        None => own.velocity,
    };
    for o in obstacles {
        let out = own.position - o.center;
        let dist = out.length();
        let gap = dist - o.radius;
        if gap < p.obstacle_radius_m && dist > 0.0 {
            let strength = (1.0 - gap / p.obstacle_radius_m).min(1.0);
            let normal = out / dist;
            let mut tangent = normal.perp();
            if tangent.dot(heading) < 0.0 {
                tangent = -tangent;
            }
            f += p.obstacle_weight * vc * strength * (normal + tangent) / std::f64::consts::SQRT_2;
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    fn own(x: f64, y: f64, vx: f64, vy: f64) -> OwnState {
        OwnState { position: DVec2::new(x, y), velocity: DVec2::new(vx, vy) }
    }
    fn nb(x: f64, y: f64, vx: f64, vy: f64) -> Neighbour {
        Neighbour { position: DVec2::new(x, y), velocity: DVec2::new(vx, vy) }
    }
    const FREE: Mission = Mission { destination: None, cruise_speed: 20.0 };

    fn only(mut p: BoidsParams, keep: &str) -> BoidsParams {
        for (name, w) in [
            ("sep", &mut p.separation_weight),
            ("ali", &mut p.alignment_weight),
            ("coh", &mut p.cohesion_weight),
            ("mig", &mut p.migration_weight),
            ("obs", &mut p.obstacle_weight),
        ] {
            if name != keep {
                *w = 0.0;
            }
        }
        p
    }

    #[test]
    fn separation_pushes_away_linearly() {
        let p = only(BoidsParams::default(), "sep");
        // Neighbour 50 m to the right: half strength, pointing left.
        let f = boids_force(&p, &own(0.0, 0.0, 0.0, 0.0), &[nb(50.0, 0.0, 0.0, 0.0)], &[], &FREE);
        assert!((f - DVec2::new(-10.0, 0.0)).length() < 1e-12, "{f}");
        // Beyond r_sep: nothing.
        let f = boids_force(&p, &own(0.0, 0.0, 0.0, 0.0), &[nb(150.0, 0.0, 0.0, 0.0)], &[], &FREE);
        assert_eq!(f, DVec2::ZERO);
    }

    #[test]
    fn alignment_and_cohesion() {
        let p = only(BoidsParams::default(), "ali");
        let ns = [nb(100.0, 0.0, 10.0, 0.0), nb(0.0, 100.0, 0.0, 10.0)];
        let f = boids_force(&p, &own(0.0, 0.0, 0.0, 0.0), &ns, &[], &FREE);
        assert!((f - DVec2::new(2.5, 2.5)).length() < 1e-12);
        let p = only(BoidsParams::default(), "coh");
        let f = boids_force(&p, &own(0.0, 0.0, 0.0, 0.0), &ns, &[], &FREE);
        // centroid (50, 50), scaled by 0.2 * 20 / 200.
        assert!((f - DVec2::new(1.0, 1.0)).length() < 1e-12);
        // A neighbour beyond r_nb is ignored.
        let f = boids_force(&p, &own(0.0, 0.0, 0.0, 0.0), &[nb(300.0, 0.0, 0.0, 0.0)], &[], &FREE);
        assert_eq!(f, DVec2::ZERO);
    }

    #[test]
    fn migration_and_obstacle() {
        let p = only(BoidsParams::default(), "mig");
        let m = Mission { destination: Some(DVec2::new(1000.0, 0.0)), cruise_speed: 20.0 };
        let f = boids_force(&p, &own(0.0, 0.0, 0.0, 0.0), &[], &[], &m);
        assert!((f - DVec2::new(1.0, 0.0)).length() < 1e-12);
        let p = only(BoidsParams::default(), "obs");
        let o = [Obstacle { center: DVec2::new(1000.0, 0.0), radius: 500.0 }];
        let r = std::f64::consts::FRAC_1_SQRT_2;
        // Edge 250 m ahead, flying up: strength 0.75, half back, half along
        // the tangent that follows the velocity.
        let up = own(250.0, 0.0, 0.0, 5.0);
        let f = boids_force(&p, &up, &[], &o, &FREE);
        assert!((f - 15.0 * DVec2::new(-r, r)).length() < 1e-12, "{f}");
        // Flying down, the other tangent.
        let f = boids_force(&p, &own(250.0, 0.0, 0.0, -5.0), &[], &o, &FREE);
        assert!((f - 15.0 * DVec2::new(-r, -r)).length() < 1e-12, "{f}");
        // Inside the body: full strength. The destination picks the tangent.
        let m = Mission { destination: Some(DVec2::new(1000.0, 5000.0)), cruise_speed: 20.0 };
        let f = boids_force(&p, &own(900.0, 0.0, 0.0, -5.0), &[], &o, &m);
        assert!((f - 20.0 * DVec2::new(-r, r)).length() < 1e-12, "{f}");
        // Beyond r_obs: nothing.
        assert_eq!(boids_force(&p, &own(-600.0, 0.0, 0.0, 1.0), &[], &o, &FREE), DVec2::ZERO);
    }
}
