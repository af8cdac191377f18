use glam::DVec2;

/// The controlled UAV's own state, from its own sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OwnState {
    /// Position, m.
    pub position: DVec2,
    /// Velocity, m/s.
    pub velocity: DVec2,
}

/// What a UAV believes about one neighbour, from received messages: the
/// reported position extrapolated to now (p + v * age) and the reported
/// velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour {
    /// Estimated position now, m.
    pub position: DVec2,
    /// Last reported velocity, m/s.
    pub velocity: DVec2,
}

/// A circular obstacle seen by the UAV's own sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// Centre, m.
    pub center: DVec2,
    /// Radius of the obstacle body, m.
    pub radius: f64,
}

/// The mission of the swarm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mission {
    /// Where the swarm is going; `None` for free flight.
    pub destination: Option<DVec2>,
    /// Cruise speed toward the destination, m/s (v_max by default).
    pub cruise_speed: f64,
}
