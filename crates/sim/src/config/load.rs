//! Resolving a configuration from built-in defaults, a file and overrides.

use std::path::{Path, PathBuf};

use thiserror::Error;
use toml::{Table, Value};

use super::{Config, ControlAlgorithm, ProtocolKind, ScenarioKind};

/// A configuration that cannot be used. Every message is one line naming the
/// key or file at fault and what is allowed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConfigError {
    /// A file could not be read or is not valid in its format.
    #[error("{file}: {message}")]
    File {
        /// The file at fault.
        file: String,
        /// What is wrong with it.
        message: String,
    },
    /// A key is unknown or has a value of the wrong type.
    #[error("config key `{key}`: {message}")]
    Key {
        /// Dotted key path.
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A value is out of its allowed range.
    #[error("config key `{key}` = {value}: {allowed}")]
    Range {
        /// Dotted key path.
        key: String,
        /// The offending value.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// A `--set` argument without `=`.
    #[error("--set `{0}`: expected KEY=VALUE, for example --set swarm.n=1000")]
    BadSet(String),
}

/// Where a configuration comes from, in increasing precedence.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// A TOML scenario file.
    pub file: Option<PathBuf>,
    /// A built-in scenario name (`--scenario`).
    pub scenario: Option<String>,
    /// `KEY=VALUE` overrides (`--set`), applied in order.
    pub set: Vec<String>,
    /// The scenario file's contents, when the caller has them already
    /// (a fuzzer, a Python dict): then `file` is not read, but still names
    /// the file in errors and is the base of its relative paths.
    pub file_text: Option<String>,
}

/// `s` with its control characters escaped (`\n` for a newline), for a
/// user's text quoted in a one-line error.
pub(crate) fn printable(s: &str) -> String {
    s.chars().flat_map(|c| if c.is_control() { c.escape_default().collect::<Vec<_>>() } else { vec![c] }).collect()
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn read_file(path: &Path, text: Option<&str>) -> Result<Table, ConfigError> {
    let file = printable(&path.display().to_string());
    let read;
    let text = match text {
        Some(t) => t,
        None => {
            read = std::fs::read_to_string(path)
                .map_err(|e| ConfigError::File { file: file.clone(), message: one_line(&e.to_string()) })?;
            &read
        }
    };
    text.parse::<Table>().map_err(|e| {
        let line = e.span().map(|s| text[..s.start].matches('\n').count() + 1);
        let message = one_line(e.message());
        match line {
            Some(l) => ConfigError::File { file: format!("{file}:{l}"), message },
            None => ConfigError::File { file, message },
        }
    })
}

fn parse_set(arg: &str) -> Result<(Vec<String>, Value), ConfigError> {
    let (key, raw) = arg.split_once('=').ok_or_else(|| ConfigError::BadSet(arg.to_string()))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(ConfigError::BadSet(arg.to_string()));
    }
    let raw = raw.trim();
    // A TOML literal if it is one (numbers, booleans, arrays, quoted
    // strings), otherwise the bare text as a string.
    let value = format!("v = {raw}")
        .parse::<Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(raw.to_string()));
    Ok((key.split('.').map(str::to_string).collect(), value))
}

fn set_path(root: &mut Table, path: &[String], value: Value) -> Result<(), ConfigError> {
    let mut table = root;
    for (i, part) in path[..path.len() - 1].iter().enumerate() {
        let entry = table.entry(part.clone()).or_insert_with(|| Value::Table(Table::new()));
        table = entry.as_table_mut().ok_or_else(|| ConfigError::Key {
            key: path[..=i].join("."),
            message: "is a value, not a table of keys".to_string(),
        })?;
    }
    table.insert(path[path.len() - 1].clone(), value);
    Ok(())
}

/// Recursively overlays `top` onto `base`.
fn merge(base: &mut Table, top: Table) {
    for (k, v) in top {
        match (base.get_mut(&k), v) {
            (Some(Value::Table(b)), Value::Table(t)) => merge(b, t),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// BINC control rides in BINC messages, so with another protocol the
/// controller is Boids, unless `control.algorithm = "binc"` was set in the
/// same layer as the protocol or a later one (then validation refuses the
/// pair). Layers are 0 the defaults, 1 the file, 2 a `--set`. A note says
/// so when the controller came from a file.
fn follow_protocol(cfg: &mut Config, control_layer: u8, protocol_layer: u8) -> Option<String> {
    if cfg.control.algorithm != ControlAlgorithm::Binc
        || cfg.network.protocol == ProtocolKind::Binc
        || control_layer >= protocol_layer
    {
        return None;
    }
    cfg.control.algorithm = ControlAlgorithm::Boids;
    (control_layer > 0).then(|| {
        let protocol = toml::Value::try_from(cfg.network.protocol).map(|v| v.to_string()).unwrap_or_default();
        format!(
            "control.algorithm = \"binc\" from the file needs network.protocol = \"binc\"; the --set network.protocol = {protocol} flies Boids (set control.algorithm to silence this)"
        )
    })
}

fn scenario_kind(name: &str) -> Result<ScenarioKind, ConfigError> {
    ScenarioKind::from_name(name).ok_or_else(|| ConfigError::Key {
        key: "scenario".to_string(),
        message: format!("unknown scenario `{}`; allowed: straight, obstacle", printable(name)),
    })
}

/// The value at a dotted key of a table.
fn lookup<'a>(t: &'a Table, key: &str) -> Option<&'a Value> {
    let (head, rest) = key.split_once('.').map_or((key, None), |(h, r)| (h, Some(r)));
    let v = t.get(head)?;
    match rest {
        None => Some(v),
        Some(r) => lookup(v.as_table()?, r),
    }
}

/// Every dotted leaf key of a configuration.
fn all_keys(cfg: &Config) -> Vec<String> {
    fn walk(prefix: &str, t: &Table, out: &mut Vec<String>) {
        for (k, v) in t {
            let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            match v {
                Value::Table(t) => walk(&key, t, out),
                _ => out.push(key),
            }
        }
    }
    let mut out = Vec::new();
    walk("", &Table::try_from(cfg).expect("defaults serialise"), &mut out);
    out
}

/// Makes a relative, non-empty `swarm.positions_file` absolute against
/// `base` (relative itself to the current directory), so that the stored
/// configuration reruns from anywhere.
fn resolve_positions_file(table: &mut Table, base: &Path) {
    let Some(Value::String(p)) =
        table.get_mut("swarm").and_then(Value::as_table_mut).and_then(|t| t.get_mut("positions_file"))
    else {
        return;
    };
    if p.is_empty() || Path::new(p.as_str()).is_absolute() {
        return;
    }
    let joined = base.join(p.as_str());
    let resolved = std::fs::canonicalize(&joined).or_else(|_| std::path::absolute(&joined)).unwrap_or(joined);
    *p = resolved.display().to_string();
}

impl Config {
    /// Resolves a configuration: built-in scenario, then file, then `--set`
    /// overrides; then checks every value.
    pub fn resolve(o: &Overrides) -> Result<Config, ConfigError> {
        Config::resolve_with_notes(o).map(|(c, _)| c)
    }

    /// [`Config::resolve`], with warnings about the layers: `--scenario`
    /// naming another scenario than the file's own `scenario` key, and the
    /// file's keys that override that scenario's defaults (the file's layer
    /// comes after the built-in scenario).
    pub fn resolve_with_notes(o: &Overrides) -> Result<(Config, Vec<String>), ConfigError> {
        let file = o.file.as_deref().map(|p| read_file(p, o.file_text.as_deref())).transpose()?.unwrap_or_default();
        let sets = o.set.iter().map(|s| parse_set(s)).collect::<Result<Vec<_>, _>>()?;

        // Which built-in scenario the layers start from: --set beats
        // --scenario beats the file's own `scenario` key.
        let mut name = "straight".to_string();
        if let Some(v) = file.get("scenario") {
            name = v.as_str().map(str::to_string).ok_or_else(|| ConfigError::Key {
                key: "scenario".to_string(),
                message: "expected a string: straight or obstacle".to_string(),
            })?;
        }
        if let Some(s) = &o.scenario {
            name = s.clone();
        }
        for (path, v) in &sets {
            if path.len() == 1 && path[0] == "scenario" {
                name = v.as_str().unwrap_or_default().to_string();
            }
        }
        let kind = scenario_kind(&name)?;
        let mut notes = Vec::new();
        let own = file.get("scenario").and_then(Value::as_str);
        if let (Some(flag), Some(path), Some(own)) = (&o.scenario, &o.file, own) {
            if flag == kind.name() && own != flag {
                let own_kind = scenario_kind(own)?;
                let (mine, theirs) = (Config::builtin(kind), Config::builtin(own_kind));
                let (a, b) =
                    (Table::try_from(&mine).expect("serialises"), Table::try_from(&theirs).expect("serialises"));
                let overridden: Vec<String> = all_keys(&mine)
                    .into_iter()
                    .filter(|k| k != "scenario" && lookup(&a, k) != lookup(&b, k))
                    .filter_map(|k| {
                        lookup(&file, &k).filter(|v| Some(*v) != lookup(&a, &k)).map(|v| format!("{k} = {v}"))
                    })
                    .collect();
                let file = path.display();
                let mut note =
                    format!("--scenario {flag} replaces {file}'s scenario = \"{own}\" (the flag beats the file's key)");
                if !overridden.is_empty() {
                    note.push_str(&format!(
                        ", but {file} sets {}, which override {flag}'s defaults (the file is applied after the built-in scenario); remove them from the file or drop --scenario",
                        overridden.join(", ")
                    ));
                }
                notes.push(note);
            }
        }

        // Which layer set each key: 2 a --set, 1 the file, 0 the default.
        let set_keys: Vec<String> = sets.iter().map(|(p, _)| p.join(".")).collect();
        let file_has = |key: &str| lookup(&file, key).is_some();
        let layers: Vec<(String, u8)> = all_keys(&Config::builtin(kind))
            .into_iter()
            .map(|k| {
                let l = if set_keys.contains(&k) { 2 } else { u8::from(file_has(&k)) };
                (k, l)
            })
            .collect();
        // A relative positions file is relative to the layer that named it:
        // the current directory for --set, the file's directory for a file.
        let positions_base = match layers.iter().find(|(k, _)| k == "swarm.positions_file").map(|(_, l)| *l) {
            Some(2) => Some(PathBuf::new()),
            Some(1) => o.file.as_deref().and_then(Path::parent).map(Path::to_path_buf),
            _ => None,
        };

        let mut table = Table::try_from(Config::builtin(kind)).expect("defaults serialise");
        merge(&mut table, file);
        for (path, v) in sets {
            set_path(&mut table, &path, v)?;
        }
        if let Some(base) = positions_base {
            resolve_positions_file(&mut table, &base);
        }
        table.insert("scenario".to_string(), Value::String(kind.name().to_string()));

        let mut cfg: Config = serde_path_to_error::deserialize(Value::Table(table)).map_err(|e| {
            // The path names the key itself, unknown keys included.
            ConfigError::Key { key: e.path().to_string(), message: one_line(&e.inner().to_string()) }
        })?;
        let layer = |key: &str| layers.iter().find(|(k, _)| k == key).map_or(0, |(_, l)| *l);
        if let Some(note) = follow_protocol(&mut cfg, layer("control.algorithm"), layer("network.protocol")) {
            notes.push(note);
        }
        cfg.validate_layers(&layer)?;
        Ok((cfg, notes))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_sets(sets: &[&str]) -> Result<Config, ConfigError> {
        Config::resolve(&Overrides { set: sets.iter().map(|s| s.to_string()).collect(), ..Default::default() })
    }

    #[test]
    fn defaults_round_trip_through_toml() {
        for kind in [ScenarioKind::Straight, ScenarioKind::Obstacle] {
            let c = Config::builtin(kind);
            let back: Config = toml::from_str(&c.to_toml()).unwrap();
            assert_eq!(back, c);
        }
    }

    #[test]
    fn overrides_apply_in_order() {
        let c = with_sets(&["swarm.n=1000", "seed=3", "network.protocol=beacon", "swarm.n=7"]).unwrap();
        assert_eq!(c.swarm.n, 7);
        assert_eq!(c.seed, 3);
        let c = with_sets(&["scenario=obstacle", "sim.duration_s=60"]).unwrap();
        assert!(c.obstacle.enabled);
        assert_eq!(c.sim.duration_s, 60.0);
        let c = with_sets(&["mission.destination_m=[5000, 10]"]).unwrap();
        assert_eq!(c.mission.destination_m, [5000.0, 10.0]);
    }

    #[test]
    fn errors_name_the_key() {
        let e = with_sets(&["swarm.nn=3"]).unwrap_err();
        assert!(matches!(&e, ConfigError::Key { key, .. } if key == "swarm.nn"), "{e}");
        let e = with_sets(&["swarm.n=abc"]).unwrap_err();
        assert!(matches!(&e, ConfigError::Key { key, .. } if key == "swarm.n"), "{e}");
        let e = with_sets(&["radio.short.model=laser"]).unwrap_err();
        assert!(e.to_string().contains("disk") && e.to_string().contains("fading"), "{e}");
        let e = with_sets(&["seed.x=1"]).unwrap_err();
        assert!(matches!(&e, ConfigError::Key { key, .. } if key == "seed"), "{e}");
        let e = with_sets(&["scenario=moon"]).unwrap_err();
        assert!(e.to_string().contains("straight, obstacle"), "{e}");
        assert!(matches!(with_sets(&["swarm.n"]).unwrap_err(), ConfigError::BadSet(_)));
        // Outputs too large for the limit are refused before the run,
        // naming the key that was set.
        let big = ["swarm.n=100000", "sim.duration_s=3000"];
        let e = with_sets(&big).unwrap_err().to_string();
        assert!(e.contains("output.trajectory_interval_s") && e.contains("3848 MB"), "{e}");
        let e = with_sets(&[big[0], big[1], "output.max_output_mb=100"]).unwrap_err().to_string();
        assert!(e.starts_with("config key `output.max_output_mb`"), "{e}");
        assert!(with_sets(&[big[0], big[1], "output.trajectory_interval_s=0"]).is_ok());
        for e in [with_sets(&["swarm.nn=3"]).unwrap_err(), with_sets(&["sim.dt_s=0"]).unwrap_err()] {
            assert!(!e.to_string().contains('\n'));
        }
    }

    #[test]
    fn user_text_in_an_error_stays_on_one_line() {
        // Found by the scenario fuzz target: a scenario name with a newline
        // (TOML drops the one right after the opening quotes).
        let text = "scenario = '''\n[som]\nscenab'''";
        let o = Overrides { file: Some("f.toml".into()), file_text: Some(text.into()), ..Overrides::default() };
        let e = Config::resolve(&o).unwrap_err().to_string();
        assert_eq!(e, "config key `scenario`: unknown scenario `[som]\\nscenab`; allowed: straight, obstacle");
        let o = Overrides { file: Some("a\nb.toml".into()), ..Overrides::default() };
        assert!(!Config::resolve(&o).unwrap_err().to_string().contains('\n'));
    }

    #[test]
    fn a_file_given_in_memory_is_not_read_but_named() {
        let missing = PathBuf::from("/nonexistent/dir/mine.toml");
        let o = |text: &str| Overrides {
            file: Some(missing.clone()),
            file_text: Some(text.into()),
            ..Overrides::default()
        };
        let c = Config::resolve(&o("[swarm]\nn = 77\n")).unwrap();
        assert_eq!(c.swarm.n, 77);
        let e = Config::resolve(&o("[swarm]\nn = \n")).unwrap_err().to_string();
        assert!(e.starts_with("/nonexistent/dir/mine.toml:2"), "{e}");
        // Without the text, the file is read (and is missing).
        let e = Config::resolve(&Overrides { file: Some(missing.clone()), ..Overrides::default() }).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/dir/mine.toml"), "{e}");
    }

    #[test]
    fn the_default_is_the_co_design_and_the_controller_follows_a_later_protocol() {
        let c = with_sets(&[]).unwrap();
        assert_eq!(
            (c.network.protocol, c.control.algorithm, c.traffic.flows),
            (ProtocolKind::Binc, ControlAlgorithm::Binc, 20)
        );
        // One --set for a baseline: the default controller becomes Boids.
        let c = with_sets(&["network.protocol=olsr"]).unwrap();
        assert_eq!(c.control.algorithm, ControlAlgorithm::Boids);
        // Both named in one layer: the pair is refused.
        let e = with_sets(&["control.algorithm=binc", "network.protocol=olsr"]).unwrap_err();
        assert!(e.to_string().contains("control.algorithm"), "{e}");
        // A file's controller (as `scenario print` writes) and a later
        // --set of the protocol: Boids, with a note.
        let o = Overrides {
            file: Some("f.toml".into()),
            file_text: Some("[control]\nalgorithm = \"binc\"\n".into()),
            set: vec!["network.protocol=clsr".into()],
            ..Overrides::default()
        };
        let (c, notes) = Config::resolve_with_notes(&o).unwrap();
        assert_eq!(c.control.algorithm, ControlAlgorithm::Boids);
        assert!(notes.iter().any(|n| n.contains("\"clsr\" flies Boids")), "{notes:?}");
        // The file sets both: refused.
        let o = Overrides {
            file: Some("f.toml".into()),
            file_text: Some("[control]\nalgorithm = \"binc\"\n[network]\nprotocol = \"holsr\"\n".into()),
            ..Overrides::default()
        };
        assert!(Config::resolve(&o).is_err());
    }
}
