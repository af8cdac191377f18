//! The world: the bodies (positions and velocities), the spatial grids the
//! radio and the measurements query, and the obstacle bookkeeping. Phases
//! **integrate** and **index** of the step, and the kinematics the other
//! phases read.

use binc_control::starling::Hazard;
use binc_proto::{Kinematics, SimTime};
use glam::DVec2;

use super::Simulation;
use crate::config::Config;
use crate::grid::Grid;

/// The bodies and their spatial index.
pub(super) struct World {
    /// Positions at the start of the current step, m.
    pub pos: Vec<DVec2>,
    /// Velocities during the current step, m/s.
    pub vel: Vec<DVec2>,
    /// All nodes (short channel) and the nodes with their long radio on
    /// (long channel), with cells of the channel's reach plus `margin`.
    pub grids: [Grid; 2],
    /// Cells of swarm.safety_distance_m, for the close-pair count.
    pub safety_grid: Grid,
    /// Cells of sensing.proximity_range_m, for the proximity sensors;
    /// `None` when no controller reads them.
    pub proximity_grid: Option<Grid>,
    /// How far two nodes can close in on each other within a step, m.
    pub margin: f64,
    /// Nodes that have been inside the obstacle body at least once.
    pub ever_inside: Vec<bool>,
    /// Nodes a fault holds down: they neither move nor steer.
    pub frozen: Vec<bool>,
    /// Nodes still in the world (a fallen node is not: no sensor sees it,
    /// and it counts in no collision or obstacle measure).
    pub present: Vec<bool>,
}

impl World {
    /// The world at t = 0, with grids for channels of the given reaches.
    pub fn new(cfg: &Config, pos: Vec<DVec2>, vel: Vec<DVec2>, reach: [f64; 2]) -> World {
        let n = pos.len();
        // Both ends move at most v_max during a step.
        let margin = 2.0 * cfg.swarm.v_max_mps * cfg.sim.dt_s;
        let safety = cfg.swarm.safety_distance_m;
        World {
            pos,
            vel,
            grids: [Grid::new(reach[0] + margin), Grid::new(reach[1] + margin)],
            safety_grid: Grid::new(if safety > 0.0 { safety } else { 1.0 }),
            proximity_grid: proximity_sensed(cfg).then(|| Grid::new(cfg.sensing.proximity_range_m)),
            margin,
            ever_inside: vec![false; n],
            frozen: vec![false; n],
            present: vec![true; n],
        }
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Node `i`'s position at `t`, `age` after the start of the step.
    pub fn position_at(&self, i: u32, age: f64) -> DVec2 {
        self.pos[i as usize] + self.vel[i as usize] * age
    }

    /// Phase **integrate**: p += v dt, v += f dt, with f clamped to a_max
    /// and |v| to v_max. No forces: nothing moves (static mobility).
    pub fn integrate(&mut self, forces: &[DVec2], cfg: &Config) {
        if forces.is_empty() {
            return;
        }
        let dt = cfg.sim.dt_s;
        let (a_max, v_max) = (cfg.swarm.a_max_mps2, cfg.swarm.v_max_mps);
        for (((p, v), f), frozen) in self.pos.iter_mut().zip(self.vel.iter_mut()).zip(forces).zip(&self.frozen) {
            if *frozen {
                *v = DVec2::ZERO;
                continue;
            }
            *p += *v * dt;
            *v = (*v + f.clamp_length_max(a_max) * dt).clamp_length_max(v_max);
        }
    }

    /// Phase **index**: rebuilds the channel grids (the long one holds only
    /// the nodes whose long radio is on).
    pub fn index(&mut self, on: &[Vec<bool>; 2]) {
        let (pos, present) = (&self.pos, &self.present);
        self.grids[0].rebuild_positions(pos, |i| on[0][i]);
        self.grids[1].rebuild_positions(pos, |i| on[1][i]);
        if let Some(g) = &mut self.proximity_grid {
            g.rebuild_positions(pos, |i| present[i]);
        }
    }

    /// The obstacle a UAV at `position` senses: its edge within the
    /// sensing range.
    pub fn sensed(cfg: &Config, position: DVec2) -> Option<Hazard> {
        let o = &cfg.obstacle;
        let center = DVec2::from(o.center_m);
        (o.enabled && position.distance(center) - o.radius_m <= cfg.sensing.obstacle_range_m)
            .then_some(Hazard { center, avoid_radius: o.avoid_radius_m })
    }

    /// The smallest distance of a body to the obstacle centre and how many
    /// are inside its body (marking them in `ever_inside`).
    pub fn obstacle_check(&mut self, center: DVec2, radius: f64) -> (f64, u64) {
        let mut min = f64::INFINITY;
        let mut inside = 0u64;
        for (i, p) in self.pos.iter().enumerate().filter(|(i, _)| self.present[*i]) {
            let d = p.distance(center);
            min = min.min(d);
            if d < radius {
                inside += 1;
                self.ever_inside[i] = true;
            }
        }
        (min, inside)
    }
}

/// Whether any controller reads the proximity sensors: BINC control with
/// its collision guard and a positive sensing.proximity_range_m.
fn proximity_sensed(cfg: &Config) -> bool {
    cfg.control.algorithm == crate::config::ControlAlgorithm::Binc
        && cfg.control.binc.guard
        && cfg.sensing.proximity_range_m > 0.0
}

impl Simulation {
    /// Node `i`'s own position and velocity at `t` within the current step,
    /// and the obstacle it senses there.
    /// The position it reports and uses carries the GPS error of any
    /// active `gps_error` fault; the obstacle sensor sees the true one.
    pub(super) fn kinematics(&self, i: u32, t: SimTime) -> Kinematics {
        let age = t.saturating_since(self.now).as_secs_f64();
        let truth = self.world.position_at(i, age);
        let position = truth + self.faults.gps_error(self.cfg.seed, i, t);
        Kinematics { position, velocity: self.world.vel[i as usize], hazard: World::sensed(&self.cfg, truth) }
    }

    /// Phase **index**: reads which radios are on, then rebuilds the grids
    /// for the next step.
    pub(super) fn index(&mut self) {
        for i in 0..self.protocols.len() {
            self.refresh_radios(i as u32);
        }
        self.world.index(&self.medium.on);
    }

    /// Whether node `i`'s radios are on: the short one unless a fault took
    /// the node or that radio, the long one likewise and while its protocol
    /// enables it.
    pub(super) fn refresh_radios(&mut self, i: u32) {
        let u = i as usize;
        self.medium.on[0][u] = self.faults.radio_ok(i, 0);
        self.medium.on[1][u] = self.faults.radio_ok(i, 1) && self.protocols[u].long_channel_enabled();
    }
}
