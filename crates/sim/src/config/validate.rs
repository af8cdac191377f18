//! Range checks: every value a run cannot use is refused before anything is
//! written.

use super::{ChannelConfig, Config, ConfigError, ControlAlgorithm, DcfConfig, ProtocolKind};

struct Checker<'a> {
    first: Option<ConfigError>,
    /// Which layer set a key: 2 `--set`, 1 a file, 0 the built-in default.
    layer: &'a dyn Fn(&str) -> u8,
}

impl Checker<'_> {
    /// A rule linking two keys, broken: the key the user set (the later
    /// layer) is blamed, each with the rule in its own terms.
    fn linked(&mut self, (key, v, rule): (&str, f64, String), (other, ov, other_rule): (&str, f64, String)) {
        if (self.layer)(other) > (self.layer)(key) {
            self.fail(other, ov, &other_rule);
        } else {
            self.fail(key, v, &rule);
        }
    }

    fn fail(&mut self, key: &str, value: impl ToString, allowed: &str) {
        if self.first.is_none() {
            self.first = Some(ConfigError::Range {
                key: key.to_string(),
                value: value.to_string(),
                allowed: allowed.to_string(),
            });
        }
    }

    /// `lo <= v <= hi` (use infinities for open ends), and finite.
    fn within(&mut self, key: &str, v: f64, lo: f64, hi: f64) {
        if !(v.is_finite() && v >= lo && v <= hi) {
            let allowed = match (lo.is_finite(), hi.is_finite()) {
                (true, true) => format!("must be between {lo} and {hi}"),
                (true, false) => format!("must be a finite number >= {lo}"),
                _ => format!("must be a finite number <= {hi}"),
            };
            self.fail(key, v, &allowed);
        }
    }

    fn positive(&mut self, key: &str, v: f64) {
        if !(v.is_finite() && v > 0.0) {
            self.fail(key, v, "must be a finite number > 0");
        }
    }

    fn non_negative(&mut self, key: &str, v: f64) {
        self.within(key, v, 0.0, f64::INFINITY);
    }

    fn finite(&mut self, key: &str, v: &[f64]) {
        if v.iter().any(|x| !x.is_finite()) {
            self.fail(key, format!("{v:?}"), "must be finite numbers");
        }
    }

    fn ordered_radii(&mut self, prefix: &str, rep: f64, al: f64, att: f64) {
        self.positive(&format!("{prefix}.r_rep_m"), rep);
        if al.is_nan() || al < rep {
            self.fail(&format!("{prefix}.r_al_m"), al, "must be >= r_rep_m");
        }
        if att.is_nan() || att <= al {
            self.fail(&format!("{prefix}.r_att_m"), att, "must be > r_al_m");
        }
    }

    fn channel(&mut self, name: &str, c: &ChannelConfig) {
        let k = |f: &str| format!("radio.{name}.{f}");
        self.positive(&k("range_m"), c.range_m);
        self.positive(&k("bitrate_bps"), c.bitrate_bps);
        self.within(&k("fading_m"), c.fading_m, 0.5, 1000.0);
        if !(c.fading_min_probability > 0.0 && c.fading_min_probability < 0.5) {
            self.fail(&k("fading_min_probability"), c.fading_min_probability, "must be in (0, 0.5)");
        }
        self.within(&k("carrier_sense_factor"), c.carrier_sense_factor, 0.1, 10.0);
    }

    fn dcf(&mut self, d: &DcfConfig) {
        let k = |f: &str| format!("radio.dcf.{f}");
        let between = |c: &mut Self, key: &str, v: u32, lo: u32, hi: u32| {
            if v < lo || v > hi {
                c.fail(&k(key), v, &format!("must be an integer from {lo} to {hi}"));
            }
        };
        between(self, "slot_us", d.slot_us, 1, 10_000);
        between(self, "sifs_us", d.sifs_us, 1, 10_000);
        between(self, "cw_min", d.cw_min, 1, 65_535);
        if d.cw_max < d.cw_min || d.cw_max > 65_535 {
            self.fail(&k("cw_max"), d.cw_max, "must be from cw_min to 65535");
        }
        if d.retry_limit > 100 {
            self.fail(&k("retry_limit"), d.retry_limit, "must be an integer from 0 to 100");
        }
        between(self, "preamble_us", d.preamble_us, 0, 100_000);
        between(self, "ack_bytes", d.ack_bytes, 1, 10_000);
        between(self, "queue_frames", d.queue_frames, 1, 1_000_000);
    }
}

impl Config {
    /// Settings that are allowed but break a constraint of the paper; each
    /// a one-line message naming the keys.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        // Section IV-D: two groups must not close more than half the
        // repulsion radius within one C-HELLO period.
        let moved = self.network.c_hello_interval_s * self.swarm.v_max_mps;
        let half = self.control.starling.r_rep_m / 2.0;
        if moved >= half {
            w.push(format!(
                "network.c_hello_interval_s x swarm.v_max_mps = {moved} m is not below control.starling.r_rep_m / 2 = {half} m (the paper's T_C-HELLO * v_max < R_rep / 2)"
            ));
        }
        w
    }

    /// Checks every value; the first offending key is reported.
    /// The size trajectories.csv, links.csv and timeseries.csv will reach,
    /// MB: 64 bytes per trajectory row (one per UAV and snapshot), 400 bytes
    /// per UAV and link snapshot (20 links of 20 bytes), and 400 per
    /// timeseries row (a 150-UAV obstacle run measured 42 and 260; the
    /// 1,000-UAV BINC obstacle run 61 bytes per trajectory row and 320 per
    /// UAV and link snapshot, 18 links of 18 bytes).
    pub fn predicted_output_mb(&self) -> f64 {
        let o = &self.output;
        let d = self.sim.duration_s;
        let every = |i: f64| if i > 0.0 { (d / i).floor() + 1.0 } else { 0.0 };
        let snapshots = every(o.trajectory_interval_s);
        let link_snapshots = if snapshots > 0.0 { every(o.links_interval_s.max(o.trajectory_interval_s)) } else { 0.0 };
        let link_snapshots = if o.links_interval_s > 0.0 { link_snapshots } else { 0.0 };
        let samples = if o.sample_interval_s > 0.0 { (d / o.sample_interval_s).floor() + 2.0 } else { 0.0 };
        let n = f64::from(self.swarm.n);
        (snapshots * n * 64.0 + link_snapshots * n * 400.0 + samples * 400.0) / 1e6
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_layers(&|_| 0)
    }

    /// [`Config::validate`], told which layer set each dotted key (2 a
    /// `--set`, 1 a file, 0 the built-in default), so that a broken rule
    /// between two keys names the one the user set.
    pub fn validate_layers(&self, layer: &dyn Fn(&str) -> u8) -> Result<(), ConfigError> {
        let mut c = Checker { first: None, layer };
        let (dt, duration) = (self.sim.dt_s, self.sim.duration_s);
        c.within("sim.dt_s", dt, 0.001, 10.0);
        c.within("sim.duration_s", duration, 0.0, 1e7);
        let steps = duration / dt;
        if duration < dt || (steps - steps.round()).abs() > 1e-9 * steps.max(1.0) {
            let tidy = |x: f64| (x * 1e9).round() / 1e9;
            let (lo, hi) = (tidy(steps.floor().max(1.0) * dt), tidy(steps.ceil().max(1.0) * dt));
            c.linked(
                (
                    "sim.duration_s",
                    duration,
                    format!(
                        "must be a whole number (at least 1) of control steps sim.dt_s = {dt}, such as {lo} or {hi}"
                    ),
                ),
                ("sim.dt_s", dt, format!("must divide sim.duration_s = {duration} into whole control steps")),
            );
        }
        if self.swarm.n == 0 || self.swarm.n > 10_000_000 {
            c.fail("swarm.n", self.swarm.n, "must be between 1 and 10000000");
        }
        if crate::network::second_interfaces(self) && self.swarm.n > binc_wire::MAX_SECOND_IFACE_NODES {
            c.fail(
                "swarm.n",
                self.swarm.n,
                "must be at most 4194302 with network.olsr_interfaces = \"both\" (second-interface addresses are 100.64.0.0/10)",
            );
        }
        c.positive("swarm.area_side_m", self.swarm.area_side_m);
        c.finite("swarm.area_center_m", &self.swarm.area_center_m);
        let (v0, v_max) = (self.swarm.initial_speed_mps, self.swarm.v_max_mps);
        c.positive("swarm.v_max_mps", v_max);
        c.non_negative("swarm.initial_speed_mps", v0);
        if v0 > v_max {
            c.linked(
                (
                    "swarm.initial_speed_mps",
                    v0,
                    format!("must not exceed swarm.v_max_mps = {v_max} (no UAV starts above the speed limit)"),
                ),
                (
                    "swarm.v_max_mps",
                    v_max,
                    format!(
                        "must be at least swarm.initial_speed_mps = {v0} (no UAV starts above the speed limit); lower that too"
                    ),
                ),
            );
        }
        c.positive("swarm.a_max_mps2", self.swarm.a_max_mps2);
        c.within("swarm.safety_distance_m", self.swarm.safety_distance_m, 0.0, 1000.0);
        c.finite("mission.destination_m", &self.mission.destination_m);
        c.finite("obstacle.center_m", &self.obstacle.center_m);
        c.positive("obstacle.radius_m", self.obstacle.radius_m);
        c.non_negative("obstacle.avoid_radius_m", self.obstacle.avoid_radius_m);
        c.non_negative("sensing.obstacle_range_m", self.sensing.obstacle_range_m);
        c.within("sensing.proximity_range_m", self.sensing.proximity_range_m, 0.0, 1000.0);
        c.channel("short", &self.radio.short);
        c.channel("long", &self.radio.long);
        c.dcf(&self.radio.dcf);
        let n = &self.network;
        for (key, v) in [
            ("network.hello_interval_s", n.hello_interval_s),
            ("network.c_hello_interval_s", n.c_hello_interval_s),
            ("network.tc_interval_s", n.tc_interval_s),
            ("network.htc_interval_s", n.htc_interval_s),
            ("network.cmn_interval_s", n.cmn_interval_s),
            ("network.max_waiting_time_s", n.max_waiting_time_s),
        ] {
            c.within(key, v, 0.001, 3600.0);
        }
        c.within("network.htc_trigger_s", n.htc_trigger_s, 0.0, 3600.0);
        // Vtime cannot express more than 3968 s (RFC 3626 section 18.3).
        c.within("network.neighbour_hold_s", n.neighbour_hold_s, 0.0625, 3968.0);
        c.within("network.max_jitter_fraction", n.max_jitter_fraction, 0.0, 0.99);
        c.within("network.topology_hold_s", n.topology_hold_s, 0.0625, 3968.0);
        c.within("network.duplicate_hold_s", n.duplicate_hold_s, 0.001, 3968.0);
        if !(2..=3).contains(&n.binc_levels) {
            c.fail(
                "network.binc_levels",
                n.binc_levels,
                "must be 2 (the paper's hierarchy) or 3 (heads cluster again)",
            );
        } else if n.binc_levels == 3 && !matches!(n.protocol, ProtocolKind::Binc | ProtocolKind::Holsr) {
            c.fail("network.binc_levels", n.binc_levels, "3 needs network.protocol = \"binc\" or \"holsr\"");
        }
        if n.willingness > 7 {
            c.fail("network.willingness", n.willingness, "must be between 0 (never) and 7 (always)");
        }
        c.within("network.hyst_scaling", n.hyst_scaling, 0.01, 0.99);
        c.within("network.hyst_threshold_low", n.hyst_threshold_low, 0.01, 0.99);
        if !(n.hyst_threshold_high.is_finite()
            && n.hyst_threshold_high > n.hyst_threshold_low
            && n.hyst_threshold_high < 1.0)
        {
            c.fail(
                "network.hyst_threshold_high",
                n.hyst_threshold_high,
                "must be above hyst_threshold_low and below 1",
            );
        }
        let t = &self.traffic;
        if t.flows > 65_535 {
            c.fail("traffic.flows", t.flows, "must be between 0 and 65535");
        }
        if t.flows > 0 && self.swarm.n < 2 {
            c.fail("traffic.flows", t.flows, "needs swarm.n >= 2");
        }
        c.within("traffic.rate_pps", t.rate_pps, 0.001, 10_000.0);
        if t.packet_bytes > 65_000 {
            c.fail("traffic.packet_bytes", t.packet_bytes, "must be between 0 and 65000");
        }
        c.within("traffic.start_s", t.start_s, 0.0, 1e7);
        if t.ttl == 0 {
            c.fail("traffic.ttl", t.ttl, "must be between 1 and 255");
        }
        if t.link_retries > 15 {
            c.fail("traffic.link_retries", t.link_retries, "must be between 0 and 15");
        }
        let b = &self.control.boids;
        c.positive("control.boids.separation_radius_m", b.separation_radius_m);
        c.positive("control.boids.neighbour_radius_m", b.neighbour_radius_m);
        c.positive("control.boids.obstacle_radius_m", b.obstacle_radius_m);
        for (key, v) in [
            ("control.boids.separation_weight", b.separation_weight),
            ("control.boids.alignment_weight", b.alignment_weight),
            ("control.boids.cohesion_weight", b.cohesion_weight),
            ("control.boids.migration_weight", b.migration_weight),
            ("control.boids.obstacle_weight", b.obstacle_weight),
        ] {
            c.within(key, v, 0.0, 1000.0);
        }
        let p = &self.control.pigeon;
        c.ordered_radii("control.pigeon", p.r_rep_m, p.r_al_m, p.r_att_m);
        c.non_negative("control.pigeon.a", p.a);
        c.within("control.pigeon.blind_angle_deg", p.blind_angle_deg, 0.0, 359.0);
        if p.follow_levels == 0 {
            c.fail("control.pigeon.follow_levels", p.follow_levels, "must be at least 1");
        }
        let s = &self.control.starling;
        c.ordered_radii("control.starling", s.r_rep_m, s.r_al_m, s.r_att_m);
        c.positive("control.starling.alpha", s.alpha);
        c.positive("control.starling.max_log_force", s.max_log_force);
        c.within("control.starling.evasion_gain", s.evasion_gain, 0.0, 1000.0);
        c.within("control.binc.migration_gain", self.control.binc.migration_gain, 0.0, 1000.0);
        c.within("control.binc.leader_margin_m", self.control.binc.leader_margin_m, 0.0, 10_000.0);
        c.within("control.binc.group_force_gain", self.control.binc.group_force_gain, 0.0, 1000.0);
        c.positive("control.binc.guard_distance_m", self.control.binc.guard_distance_m);
        c.positive("control.binc.guard_range_m", self.control.binc.guard_range_m);
        c.non_negative("control.binc.guard_threat_mps2", self.control.binc.guard_threat_mps2);
        if self.control.algorithm == ControlAlgorithm::Binc && self.network.protocol != ProtocolKind::Binc {
            c.fail(
                "control.algorithm",
                "\"binc\"",
                "\"binc\" needs network.protocol = \"binc\" (its inputs ride in BINC messages); use \"boids\" with other protocols",
            );
        }
        let sample = self.output.sample_interval_s;
        c.within("output.sample_interval_s", sample, 0.0, 1e7);
        if sample < dt {
            c.linked(
                ("output.sample_interval_s", sample, format!("must be at least one control step, sim.dt_s = {dt}")),
                ("sim.dt_s", dt, format!("must not exceed output.sample_interval_s = {sample}")),
            );
        }
        c.non_negative("output.trajectory_interval_s", self.output.trajectory_interval_s);
        let links = self.output.links_interval_s;
        c.non_negative("output.links_interval_s", links);
        if links > 0.0 && self.output.trajectory_interval_s == 0.0 {
            c.fail(
                "output.links_interval_s",
                links,
                "needs trajectory snapshots (links are taken with them): set output.trajectory_interval_s > 0, or 0 here",
            );
        }
        if self.output.reachability_pairs > 1_000_000 {
            c.fail("output.reachability_pairs", self.output.reachability_pairs, "must be between 0 and 1000000");
        }
        let p = self.output.reach_min_link_probability;
        if !(p > 0.0 && p <= 1.0) {
            c.fail("output.reach_min_link_probability", p, "must be in (0, 1]");
        }
        c.positive("output.max_output_mb", self.output.max_output_mb);
        let mb = self.predicted_output_mb();
        if mb > self.output.max_output_mb && c.first.is_none() {
            let every = self.output.trajectory_interval_s;
            c.linked(
                (
                    "output.trajectory_interval_s",
                    every,
                    format!(
                        "the run would write about {mb:.0} MB of trajectories.csv and timeseries.csv (N = {}, {} s, a snapshot every {every} s), more than output.max_output_mb = {}; snapshot less often (0: none) or raise output.max_output_mb",
                        self.swarm.n, duration, self.output.max_output_mb
                    ),
                ),
                (
                    "output.max_output_mb",
                    self.output.max_output_mb,
                    format!("is below the {mb:.0} MB of trajectories.csv and timeseries.csv this run would write"),
                ),
            );
        }
        for (k, f) in self.faults.iter().enumerate() {
            if let Err((key, value, allowed)) = f.check(&format!("faults[{k}]"), self.swarm.n, duration) {
                c.fail(&key, value, &allowed);
            }
        }
        match c.first {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::config::{Config, ConfigError, ScenarioKind};

    #[test]
    fn defaults_are_valid() {
        Config::builtin(ScenarioKind::Straight).validate().unwrap();
        Config::builtin(ScenarioKind::Obstacle).validate().unwrap();
        assert!(Config::builtin(ScenarioKind::Straight).warnings().is_empty(), "2 s x 20 m/s = 40 m < 100 m");
    }

    #[test]
    fn the_c_hello_period_constraint_warns() {
        let mut c = Config::builtin(ScenarioKind::Straight);
        c.network.c_hello_interval_s = 5.0;
        let w = c.warnings();
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("network.c_hello_interval_s") && w[0].contains("100 m"), "{}", w[0]);
        c.network.c_hello_interval_s = 4.99;
        assert!(c.warnings().is_empty(), "99.8 m < 100 m");
    }

    #[test]
    fn out_of_range_names_key_and_allowed() {
        let mut c = Config::builtin(ScenarioKind::Straight);
        c.sim.dt_s = 0.0;
        let e = c.validate().unwrap_err();
        assert_eq!(
            e,
            ConfigError::Range {
                key: "sim.dt_s".into(),
                value: "0".into(),
                allowed: "must be between 0.001 and 10".into()
            }
        );
        let mut c = Config::builtin(ScenarioKind::Straight);
        c.control.pigeon.r_att_m = 120.0;
        assert!(c.validate().unwrap_err().to_string().contains("control.pigeon.r_att_m"));
        let mut c = Config::builtin(ScenarioKind::Straight);
        c.radio.long.range_m = f64::NAN;
        assert!(c.validate().unwrap_err().to_string().contains("radio.long.range_m"));
    }
}
