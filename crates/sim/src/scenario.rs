//! Initial state of a run: random placement in a square, or a CSV file.

use std::path::Path;

use glam::DVec2;
use rand::RngExt;

use crate::config::{Config, ConfigError, InitialVelocity};
use crate::grid::CellMap;
use crate::rng::{Stream, node_stream};

/// Positions and velocities at t = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialState {
    /// Positions, m.
    pub positions: Vec<DVec2>,
    /// Velocities, m/s.
    pub velocities: Vec<DVec2>,
}

impl InitialState {
    /// Builds the initial state: node i draws its own position (and velocity)
    /// from its own placement stream, so adding nodes never moves others.
    pub fn from_config(cfg: &Config) -> Result<InitialState, ConfigError> {
        if !cfg.swarm.positions_file.is_empty() {
            let s = read_positions(Path::new(&cfg.swarm.positions_file))?;
            if s.positions.len() != cfg.swarm.n as usize {
                return Err(ConfigError::File {
                    file: cfg.swarm.positions_file.clone(),
                    message: format!(
                        "has {} rows but swarm.n = {}; set swarm.n = {}",
                        s.positions.len(),
                        cfg.swarm.n,
                        s.positions.len()
                    ),
                });
            }
            return Ok(s);
        }
        let half = cfg.swarm.area_side_m / 2.0;
        let center = DVec2::from(cfg.swarm.area_center_m);
        let mut placed = Spacing::new(cfg.swarm.safety_distance_m);
        let mut courses = Courses::new(cfg);
        let mut positions = Vec::with_capacity(cfg.swarm.n as usize);
        let mut velocities = Vec::with_capacity(cfg.swarm.n as usize);
        for i in 0..cfg.swarm.n {
            let mut rng = node_stream(cfg.seed, i, Stream::Placement);
            let draw = |rng: &mut rand_pcg::Pcg64Mcg| {
                center + DVec2::new(rng.random_range(-half..=half), rng.random_range(-half..=half))
            };
            let mut p = draw(&mut rng);
            let velocity = |rng: &mut rand_pcg::Pcg64Mcg| match cfg.swarm.initial_velocity {
                InitialVelocity::Zero => DVec2::ZERO,
                InitialVelocity::Random => {
                    let a = rng.random_range(0.0..std::f64::consts::TAU);
                    let s = rng.random_range(0.0..=cfg.swarm.initial_speed_mps);
                    DVec2::from_angle(a) * s
                }
            };
            let mut v = velocity(&mut rng);
            // A position closer than the safety distance to an earlier
            // node's is drawn again, further along the node's own stream
            // (its velocity stays the one first drawn).
            let mut tries = 0;
            while placed.too_close(p) {
                tries += 1;
                if tries > MAX_PLACEMENT_TRIES {
                    return Err(ConfigError::Key {
                        key: "swarm.area_side_m".into(),
                        message: format!(
                            "{} m is too small to place {} UAVs at least swarm.safety_distance_m = {} m apart",
                            cfg.swarm.area_side_m, cfg.swarm.n, cfg.swarm.safety_distance_m
                        ),
                    });
                }
                p = draw(&mut rng);
            }
            // A random velocity that puts the node on a collision course
            // with an earlier node, too fast for the two to brake apart, is
            // drawn again, further along the node's own stream.
            let mut tries = 0;
            while !courses.can_brake(p, v) {
                tries += 1;
                if tries > MAX_PLACEMENT_TRIES {
                    return Err(ConfigError::Key {
                        key: "swarm.initial_speed_mps".into(),
                        message: format!(
                            "{} m/s is too fast for {} UAVs in a {} m square: no velocity lets them all brake apart before swarm.safety_distance_m = {} m; lower it or enlarge swarm.area_side_m",
                            cfg.swarm.initial_speed_mps,
                            cfg.swarm.n,
                            cfg.swarm.area_side_m,
                            cfg.swarm.safety_distance_m
                        ),
                    });
                }
                v = velocity(&mut rng);
            }
            placed.insert(p);
            courses.insert(p, v);
            positions.push(p);
            velocities.push(v);
        }
        Ok(InitialState { positions, velocities })
    }
}

/// Redraws a node's position at most this many times before the area is
/// declared too small for the swarm.
const MAX_PLACEMENT_TRIES: u32 = 1000;

/// The positions placed so far, in square cells of the minimum spacing.
struct Spacing {
    min: f64,
    cells: CellMap<DVec2>,
}

impl Spacing {
    fn new(min: f64) -> Spacing {
        Spacing { min, cells: CellMap::new(min) }
    }

    /// Whether a placed position lies closer than the minimum spacing.
    fn too_close(&self, p: DVec2) -> bool {
        if self.min <= 0.0 {
            return false;
        }
        self.cells.near(p).any(|q| q.distance(p) < self.min)
    }

    fn insert(&mut self, p: DVec2) {
        if self.min > 0.0 {
            self.cells.insert(p, p);
        }
    }
}

/// The nodes placed so far with their random initial velocities, in
/// square cells of the distance within which two of them could need to
/// brake: a pair whose straight courses would pass closer than the safety
/// distance must be able to stop closing first, both braking at `a_max`
/// after one control step (docs/model.md, Deployment).
struct Courses {
    on: bool,
    safety: f64,
    a_max: f64,
    dt: f64,
    cells: CellMap<(DVec2, DVec2)>,
}

impl Courses {
    fn new(cfg: &Config) -> Courses {
        let s = &cfg.swarm;
        let closing = 2.0 * s.initial_speed_mps;
        let dt = cfg.sim.dt_s;
        let on = s.initial_velocity == InitialVelocity::Random && s.safety_distance_m > 0.0 && closing > 0.0;
        let cell = s.safety_distance_m + closing * closing / (4.0 * s.a_max_mps2) + closing * dt;
        Courses { on, safety: s.safety_distance_m, a_max: s.a_max_mps2, dt, cells: CellMap::new(cell) }
    }

    /// Whether a node at `p` moving at `v` and every placed node can avoid
    /// coming closer than the safety distance.
    fn can_brake(&self, p: DVec2, v: DVec2) -> bool {
        if !self.on {
            return true;
        }
        let ok = |&(q, u): &(DVec2, DVec2)| {
            let (rel, dv) = (q - p, u - v);
            let d = rel.length();
            let closing = -rel.dot(dv) / d.max(f64::MIN_POSITIVE);
            if closing <= 0.0 {
                return true;
            }
            let t = (closing * d / dv.length_squared()).max(0.0);
            let miss = (rel + dv * t).length();
            miss >= self.safety || d - self.safety >= closing * closing / (4.0 * self.a_max) + closing * self.dt
        };
        self.cells.near(p).all(ok)
    }

    fn insert(&mut self, p: DVec2, v: DVec2) {
        if self.on {
            self.cells.insert(p, (p, v));
        }
    }
}

/// Reads `x,y[,vx,vy]` rows (m, m/s). A first row of column names is
/// skipped; blank lines and `#` comments (whole lines or after a row) are
/// ignored. Errors name the file and its line (blank lines counted).
pub fn read_positions(path: &Path) -> Result<InitialState, ConfigError> {
    let file = crate::config::printable(&path.display().to_string());
    let text =
        std::fs::read_to_string(path).map_err(|e| ConfigError::File { file: file.clone(), message: e.to_string() })?;
    parse_positions(&file, &text)
}

/// [`read_positions`] on a file's contents; `file` names it in errors.
pub fn parse_positions(file: &str, text: &str) -> Result<InitialState, ConfigError> {
    let err = |line: usize, message: String| ConfigError::File { file: format!("{file}:{line}"), message };
    let mut positions = Vec::new();
    let mut velocities = Vec::new();
    let mut first = true;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let row = raw.split_once('#').map_or(raw, |(data, _)| data).trim();
        if row.is_empty() {
            continue;
        }
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        let header = first && fields[0].eq_ignore_ascii_case("x");
        first = false;
        if header {
            continue;
        }
        let nums: Vec<f64> = fields
            .iter()
            .map(|f| f.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| err(line, "expected numbers x,y[,vx,vy]".into()))?;
        if nums.iter().any(|v| !v.is_finite()) {
            return Err(err(line, "values must be finite".into()));
        }
        match nums.as_slice() {
            [x, y] => {
                positions.push(DVec2::new(*x, *y));
                velocities.push(DVec2::ZERO);
            }
            [x, y, vx, vy] => {
                positions.push(DVec2::new(*x, *y));
                velocities.push(DVec2::new(*vx, *vy));
            }
            _ => return Err(err(line, format!("has {} columns; allowed: 2 (x,y) or 4 (x,y,vx,vy)", nums.len()))),
        }
    }
    if positions.is_empty() {
        return Err(ConfigError::File {
            file: file.to_string(),
            message: "has no rows; expected x,y[,vx,vy] per UAV".into(),
        });
    }
    Ok(InitialState { positions, velocities })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ScenarioKind;

    #[test]
    fn random_initial_velocities_let_every_pair_brake_apart() {
        // 2,000 UAVs in a 1 km square at up to 20 m/s: a pair on a course
        // closer than 5 m must be able to stop closing, both braking at
        // 5 m/s^2 after one 0.1 s step.
        let mut c = Config::builtin(ScenarioKind::Straight);
        c.swarm.n = 2000;
        c.swarm.area_side_m = 1000.0;
        c.swarm.initial_velocity = InitialVelocity::Random;
        let unsafe_pairs = |s: &InitialState| {
            let (p, v) = (&s.positions, &s.velocities);
            let mut bad = 0;
            for i in 0..p.len() {
                for j in i + 1..p.len() {
                    let (rel, dv) = (p[j] - p[i], v[j] - v[i]);
                    let d = rel.length();
                    let closing = -rel.dot(dv) / d;
                    if closing <= 0.0 {
                        continue;
                    }
                    let miss = (rel + dv * (closing * d / dv.length_squared())).length();
                    if miss < 5.0 && d - 5.0 < closing * closing / 20.0 + closing * 0.1 {
                        bad += 1;
                    }
                }
            }
            bad
        };
        let s = InitialState::from_config(&c).unwrap();
        assert_eq!(unsafe_pairs(&s), 0);
        assert!(s.velocities.iter().all(|v| v.length() <= 20.0));
        // Drawn without the rule (no safety distance), some pairs are.
        c.swarm.safety_distance_m = 0.0;
        assert!(unsafe_pairs(&InitialState::from_config(&c).unwrap()) > 10);
        // A swarm too crowded for its speed is refused, naming the key.
        c.swarm.safety_distance_m = 5.0;
        c.swarm.area_side_m = 60.0;
        c.swarm.n = 100;
        let e = InitialState::from_config(&c).unwrap_err().to_string();
        assert!(e.starts_with("config key `swarm.initial_speed_mps`"), "{e}");
    }

    #[test]
    fn random_placement_keeps_the_safety_distance() {
        // 2,000 UAVs in a 1 km square: about 157 pairs would be closer
        // than 5 m if drawn independently.
        let mut c = Config::builtin(ScenarioKind::Straight);
        c.swarm.n = 2000;
        c.swarm.area_side_m = 1000.0;
        c.swarm.initial_velocity = InitialVelocity::Random;
        let s = InitialState::from_config(&c).unwrap();
        let g = &s.positions;
        let close = (0..g.len())
            .flat_map(|i| (i + 1..g.len()).map(move |j| (i, j)))
            .filter(|&(i, j)| g[i].distance(g[j]) < 5.0)
            .count();
        assert_eq!(close, 0);
        assert!(g.iter().all(|p| p.x.abs() <= 500.0 && p.y.abs() <= 500.0));
        // Only the nodes that had to move did: with no minimum spacing the
        // first draws are the same, and so are the velocities of the nodes
        // that kept their first position and were on no collision course.
        c.swarm.safety_distance_m = 0.0;
        let free = InitialState::from_config(&c).unwrap();
        let moved = (0..g.len()).filter(|&i| g[i] != free.positions[i]).count();
        assert!(moved > 50 && moved < 400, "{moved} moved");
        let kept = (0..g.len()).filter(|&i| g[i] == free.positions[i]).collect::<Vec<_>>();
        let same = kept.iter().filter(|&&i| s.velocities[i] == free.velocities[i]).count();
        // (87 % here, where UAVs are 22 m apart on average.)
        assert!(same > kept.len() * 8 / 10 && same < kept.len(), "{same} of {}", kept.len());
        // A square too small for the swarm is refused, naming the key
        // (at rest: moving, the braking rule would refuse it first).
        c.swarm.safety_distance_m = 5.0;
        c.swarm.area_side_m = 100.0;
        c.swarm.initial_velocity = InitialVelocity::Zero;
        let e = InitialState::from_config(&c).unwrap_err().to_string();
        assert!(e.contains("swarm.area_side_m") && e.contains("too small"), "{e}");
    }

    #[test]
    fn placement_is_per_node() {
        let mut c = Config::builtin(ScenarioKind::Straight);
        c.swarm.n = 10;
        let a = InitialState::from_config(&c).unwrap();
        c.swarm.n = 20;
        let b = InitialState::from_config(&c).unwrap();
        assert_eq!(a.positions[..], b.positions[..10]);
        assert!(a.positions.iter().all(|p| p.x.abs() <= 3000.0 && p.y.abs() <= 3000.0));
        assert!(a.velocities.iter().all(|v| *v == DVec2::ZERO));
        c.swarm.initial_velocity = InitialVelocity::Random;
        let r = InitialState::from_config(&c).unwrap();
        assert!(r.velocities.iter().all(|v| v.length() <= 20.0));
        assert!(r.velocities.iter().any(|v| v.length() > 1.0));
    }

    #[test]
    fn csv_rows_and_errors() {
        let dir = std::env::temp_dir().join(format!("binc-scn-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.csv");
        std::fs::write(&good, "x,y,vx,vy\n0,0,1,0\n100, 0, 0, 1\n").unwrap();
        let s = read_positions(&good).unwrap();
        assert_eq!(s.positions, vec![DVec2::ZERO, DVec2::new(100.0, 0.0)]);
        assert_eq!(s.velocities[1], DVec2::new(0.0, 1.0));
        let bad = dir.join("bad.csv");
        std::fs::write(&bad, "0,0\n1,2,3\n").unwrap();
        let e = read_positions(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.csv:2") && e.contains("3 columns"), "{e}");
        // Line numbers count blank and comment lines; a row may end in a
        // comment.
        let blanks = dir.join("blanks.csv");
        std::fs::write(&blanks, "# positions\n\nx,y\n\n0,0 # first\n\n1,abc\n").unwrap();
        let e = read_positions(&blanks).unwrap_err().to_string();
        assert!(e.contains("blanks.csv:7:"), "{e}");
        std::fs::write(&blanks, "# positions\n\nx,y\n\n0,0 # first\n\n1,2   # second\n").unwrap();
        assert_eq!(read_positions(&blanks).unwrap().positions, vec![DVec2::ZERO, DVec2::new(1.0, 2.0)]);
        let e = read_positions(&dir.join("missing.csv")).unwrap_err().to_string();
        assert!(e.contains("missing.csv"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
