//! Phase **control**: each node's controller computes its force from its
//! own state, its own obstacle sensor and its protocol's neighbour table,
//! in parallel (each node reads only its own protocol instance).

use binc_control::pigeon::Flockmate;
use binc_control::{Inputs, Mission, Neighbour, Obstacle, OwnState, Place, binc_force, boids_force};
use binc_proto::{ClusterRole, SimTime};
use glam::DVec2;
use rayon::prelude::*;

use super::Simulation;
use super::world::World;
use crate::config::{ControlAlgorithm, Mobility};

/// Per-thread scratch space of the control phase.
#[derive(Default)]
struct ControlBufs {
    neighbours: Vec<Neighbour>,
    mates: Vec<Flockmate>,
    strangers: Vec<Neighbour>,
    /// The nodes the proximity sensor sees, sorted.
    sensed: Vec<u32>,
    /// What the collision guard acts on: the sensed UAVs, then the reports
    /// of the others heard.
    guarded: Vec<Neighbour>,
}

impl Simulation {
    /// The force on every node (none for static mobility, zero for
    /// ballistic), judged at `at`, the end of the step.
    pub(super) fn control(&self, at: SimTime) -> Vec<DVec2> {
        let n = self.world.len();
        match self.cfg.swarm.mobility {
            Mobility::Static => return Vec::new(),
            Mobility::Ballistic => return vec![DVec2::ZERO; n],
            Mobility::Controlled => {}
        }
        let dt = self.cfg.sim.dt_s;
        let mission = Mission {
            destination: Some(DVec2::from(self.cfg.mission.destination_m)),
            cruise_speed: self.cfg.swarm.v_max_mps,
        };
        let algorithm = self.cfg.control.algorithm;
        (0..n)
            .into_par_iter()
            .map_init(ControlBufs::default, |bufs: &mut ControlBufs, i| {
                if self.world.frozen[i] {
                    return DVec2::ZERO; // held down by a fault
                }
                // The own position as the UAV's GPS gives it (faults).
                let position =
                    self.world.position_at(i as u32, dt) + self.faults.gps_error(self.cfg.seed, i as u32, at);
                let own = OwnState { position, velocity: self.world.vel[i] };
                match algorithm {
                    ControlAlgorithm::Boids => self.boids_control(i, at, &own, &mut bufs.neighbours, &mission),
                    ControlAlgorithm::Binc => self.binc_control(i as u32, at, &own, bufs, &mission),
                }
            })
            .collect()
    }

    /// One UAV's Boids input, from its protocol's neighbour table and the
    /// obstacle its own sensor sees.
    fn boids_control(&self, i: usize, at: SimTime, own: &OwnState, buf: &mut Vec<Neighbour>, m: &Mission) -> DVec2 {
        buf.clear();
        buf.extend(
            self.protocols[i]
                .neighbours()
                .valid_at(at)
                .map(|(_, r)| Neighbour { position: r.position_at(at), velocity: r.velocity }),
        );
        let seen = World::sensed(&self.cfg, own.position)
            .map(|h| Obstacle { center: h.center, radius: self.cfg.obstacle.radius_m });
        boids_force(&self.cfg.control.boids, own, buf, seen.as_slice(), m)
    }

    /// One UAV's BINC control input, from what its protocol received: its
    /// place in the formation (CMN), F_m (CMN) and its neighbours with
    /// their formations and levels (HELLO).
    fn binc_control(&self, i: u32, at: SimTime, own: &OwnState, bufs: &mut ControlBufs, m: &Mission) -> DVec2 {
        let p = self.protocols[i as usize].as_ref();
        let view = p.cluster().filter(|v| v.role != ClusterRole::Unclustered);
        let ControlBufs { mates, strangers, sensed, guarded, .. } = bufs;
        mates.clear();
        strangers.clear();
        sensed.clear();
        guarded.clear();
        // The collision guard's view: the UAVs the own proximity sensor sees,
        // then the reports of the others heard.
        let guard = self.cfg.control.binc.guard;
        if let Some(g) = self.world.proximity_grid.as_ref().filter(|_| guard) {
            g.for_each_within(own.position, self.cfg.sensing.proximity_range_m, |j, _, _| {
                if j != i {
                    sensed.push(j);
                }
            });
            sensed.sort_unstable();
            let dt = self.cfg.sim.dt_s;
            guarded.extend(
                sensed.iter().map(|&j| Neighbour {
                    position: self.world.position_at(j, dt),
                    velocity: self.world.vel[j as usize],
                }),
            );
        }
        for (n, r) in p.neighbours().valid_at(at) {
            let (position, velocity) = (r.position_at(at), r.velocity);
            if guard && sensed.binary_search(&n).is_err() {
                guarded.push(Neighbour { position, velocity });
            }
            match view.map(|_| p.formation_level(n, at)) {
                Some(Some(level)) => mates.push(Flockmate { position, velocity, level }),
                Some(None) => strangers.push(Neighbour { position, velocity }),
                None => mates.push(Flockmate { position, velocity, level: u8::MAX }),
            }
        }
        let place = match view {
            Some(v) if v.leader == Some(i) => Place::Leader { group_force: v.group_force },
            Some(v) if v.level != u8::MAX && v.level > 0 => Place::Follower { level: v.level },
            // A member without a level yet: one below the best it hears.
            Some(_) => match mates.iter().map(|f| f.level).filter(|l| *l != u8::MAX).min() {
                Some(l) => Place::Follower { level: l.saturating_add(1) },
                None => Place::Alone,
            },
            None => Place::Alone,
        };
        let hazard = World::sensed(&self.cfg, own.position);
        let body = hazard.map(|h| Obstacle { center: h.center, radius: self.cfg.obstacle.radius_m });
        let input = Inputs {
            own,
            mates,
            strangers,
            hazards: hazard.as_slice(),
            mission: m,
            guarded,
            bodies: body.as_slice(),
            accel_limit: self.cfg.swarm.a_max_mps2,
        };
        binc_force(&self.cfg.control.binc, &self.cfg.control.pigeon, place, &input)
    }
}
