//! Control laws for binc, as pure functions.
//!
//! A control law maps what one UAV knows (its own state, the neighbour
//! reports its protocol received, the obstacles its own sensor sees and its
//! mission) to the force (acceleration, m/s^2) it applies for the next control
//! step. Nothing here sees the simulated world.

mod boids;
pub mod formation;
pub mod guard;
pub mod pigeon;
pub mod starling;
mod types;

pub use boids::{BoidsParams, boids_force};
pub use formation::{FormationParams, Inputs, Place, binc_force};
pub use types::{Mission, Neighbour, Obstacle, OwnState};
