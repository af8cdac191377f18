//! Pigeon-like intra-formation control (Section IV-C): the neighbour force
//! of equation (pneighbor) over same-group neighbours outside a blind area,
//! and the following force toward superiors (position following and
//! velocity alignment), `f = f^N + f^F`.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Parameters of the pigeon-like law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PigeonParams {
    /// r_rep, m. Default 100 (Table I).
    pub r_rep_m: f64,
    /// r_al, m. Default 150 (Table I).
    pub r_al_m: f64,
    /// r_att, m. Default 200 (Table I).
    pub r_att_m: f64,
    /// Coefficient A of equation (pneighbor). Default 0.5 (Table I).
    pub a: f64,
    /// Full angle of the blind area behind the UAV, degrees. Default 60.
    pub blind_angle_deg: f64,
    /// Largest social-level gap to a superior that is followed: 0 < S_i -
    /// S_j <= this (the printed condition selects inferiors; docs/model.md,
    /// "BINC control"). Default 2.
    pub follow_levels: u8,
    /// Position following is the mean of the unit vectors toward the
    /// superiors instead of their sum. Default true: the sum grows with the
    /// number of superiors and overpowers the bounded repulsion (at most
    /// 1 + A), so formations collapse onto their leaders.
    pub follow_mean: bool,
}

impl Default for PigeonParams {
    fn default() -> Self {
        PigeonParams {
            r_rep_m: 100.0,
            r_al_m: 150.0,
            r_att_m: 200.0,
            a: 0.5,
            blind_angle_deg: 60.0,
            follow_levels: 2,
            follow_mean: true,
        }
    }
}

/// A same-group neighbour as the UAV knows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flockmate {
    /// Position, m.
    pub position: DVec2,
    /// Velocity, m/s.
    pub velocity: DVec2,
    /// Social level (0 = the leader).
    pub level: u8,
}

/// Equation (pneighbor) for one neighbour at offset `d = p_j - p_i`:
/// repulsion `-(cos(pi/2 |d|/r_rep) + A)` inside r_rep, nothing in the
/// alignment band, attraction `cos(pi/2 (r_att - |d|)/(r_att - r_al)) + A`
/// between r_al and r_att, nothing beyond; along `d / |d|`.
pub fn neighbour_force(p: &PigeonParams, d: DVec2) -> DVec2 {
    let dist = d.length();
    if dist <= 0.0 || dist > p.r_att_m {
        return DVec2::ZERO;
    }
    let unit = d / dist;
    let half_pi = std::f64::consts::FRAC_PI_2;
    if dist <= p.r_rep_m {
        -unit * ((half_pi * dist / p.r_rep_m).cos() + p.a)
    } else if dist <= p.r_al_m {
        DVec2::ZERO
    } else {
        unit * ((half_pi * (p.r_att_m - dist) / (p.r_att_m - p.r_al_m)).cos() + p.a)
    }
}

/// Whether offset `d` lies in the blind area behind a UAV flying along `v`
/// (a cone of `blind_angle_deg` centred on `-v`). With no velocity nothing
/// is blind.
pub fn in_blind_area(p: &PigeonParams, d: DVec2, v: DVec2) -> bool {
    let (Some(d), Some(v)) = (d.try_normalize(), v.try_normalize()) else { return false };
    let half = (p.blind_angle_deg / 2.0).to_radians();
    d.dot(-v) > half.cos()
}

/// The force on a follower at `position` with velocity `velocity` and
/// social level `level`: f^N over visible flockmates within r_att, plus
/// f^F = f^p + f^v over its superiors (0 < level - S_j <= follow_levels):
/// f^p the sum (or, with `follow_mean`, the mean) of the unit vectors
/// toward them, f^v the mean velocity difference.
pub fn pigeon_force(p: &PigeonParams, position: DVec2, velocity: DVec2, level: u8, mates: &[Flockmate]) -> DVec2 {
    let mut f_n = DVec2::ZERO;
    let mut f_p = DVec2::ZERO;
    let mut dv = DVec2::ZERO;
    let mut superiors = 0u32;
    for m in mates {
        let d = m.position - position;
        if !in_blind_area(p, d, velocity) {
            f_n += neighbour_force(p, d);
        }
        let gap = i32::from(level) - i32::from(m.level);
        if gap > 0 && gap <= i32::from(p.follow_levels) {
            f_p += d.try_normalize().unwrap_or(DVec2::ZERO);
            dv += m.velocity - velocity;
            superiors += 1;
        }
    }
    let k = f64::from(superiors.max(1));
    let f_p = if p.follow_mean { f_p / k } else { f_p };
    f_n + f_p + dv / k
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec2, b: DVec2) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn neighbour_force_zones() {
        let p = PigeonParams::default();
        // Repulsion at 50 m: cos(pi/4) + 0.5, pointing away.
        let f = neighbour_force(&p, DVec2::new(50.0, 0.0));
        assert!(close(f, DVec2::new(-(std::f64::consts::FRAC_1_SQRT_2 + 0.5), 0.0)), "{f}");
        // At r_rep the repulsion is A alone.
        assert!(close(neighbour_force(&p, DVec2::new(0.0, 100.0)), DVec2::new(0.0, -0.5)));
        // Alignment band: nothing.
        assert_eq!(neighbour_force(&p, DVec2::new(120.0, 0.0)), DVec2::ZERO);
        assert_eq!(neighbour_force(&p, DVec2::new(150.0, 0.0)), DVec2::ZERO);
        // Attraction at 175 m: cos(pi/4) + 0.5 toward; at r_att 1 + A.
        let f = neighbour_force(&p, DVec2::new(-175.0, 0.0));
        assert!(close(f, DVec2::new(-(std::f64::consts::FRAC_1_SQRT_2 + 0.5), 0.0)), "{f}");
        assert!(close(neighbour_force(&p, DVec2::new(200.0, 0.0)), DVec2::new(1.5, 0.0)));
        // Beyond r_att, and at zero distance: nothing.
        assert_eq!(neighbour_force(&p, DVec2::new(201.0, 0.0)), DVec2::ZERO);
        assert_eq!(neighbour_force(&p, DVec2::ZERO), DVec2::ZERO);
    }

    #[test]
    fn blind_area_is_behind() {
        let p = PigeonParams::default();
        let v = DVec2::new(10.0, 0.0);
        assert!(in_blind_area(&p, DVec2::new(-50.0, 0.0), v));
        assert!(in_blind_area(&p, DVec2::new(-50.0, 25.0), v), "26.6 deg off the tail, inside the 30 deg half-angle");
        assert!(!in_blind_area(&p, DVec2::new(-50.0, 40.0), v), "38.7 deg off the tail");
        assert!(!in_blind_area(&p, DVec2::new(50.0, 0.0), v));
        assert!(!in_blind_area(&p, DVec2::new(-50.0, 0.0), DVec2::ZERO));
    }

    #[test]
    fn followers_follow_superiors_within_two_levels() {
        let p = PigeonParams { a: 0.0, follow_mean: false, ..PigeonParams::default() };
        let me = (DVec2::ZERO, DVec2::new(10.0, 0.0), 3u8);
        // Level 1 (2 above: followed), level 2 (1 above: followed), level 0
        // (3 above: not followed), level 4 (below: not followed). All in the
        // alignment band (120 m) so that f^N is zero.
        let mates = [
            Flockmate { position: DVec2::new(120.0, 0.0), velocity: DVec2::new(14.0, 0.0), level: 1 },
            Flockmate { position: DVec2::new(0.0, 120.0), velocity: DVec2::new(10.0, 2.0), level: 2 },
            Flockmate { position: DVec2::new(0.0, -120.0), velocity: DVec2::new(50.0, 0.0), level: 0 },
            Flockmate { position: DVec2::new(85.0, -85.0), velocity: DVec2::new(-50.0, 0.0), level: 4 },
        ];
        let f = pigeon_force(&p, me.0, me.1, me.2, &mates);
        // f^p = (1, 0) + (0, 1); f^v = mean((4, 0), (0, 2)) = (2, 1).
        assert!(close(f, DVec2::new(3.0, 2.0)), "{f}");
        // The leader (level 0) follows nobody.
        let f = pigeon_force(&p, me.0, me.1, 0, &mates);
        assert_eq!(f, DVec2::ZERO);
        // With follow_mean, f^p is the mean of the unit vectors: (0.5, 0.5).
        let p = PigeonParams { follow_mean: true, ..p };
        let f = pigeon_force(&p, me.0, me.1, me.2, &mates);
        assert!(close(f, DVec2::new(2.5, 1.5)), "{f}");
    }
}
