//! `binc._binc`: the native half of the `binc` Python package. It resolves
//! configurations exactly as the command line does (the same layers, the
//! same checks, the same one-line errors, raised as `binc.ConfigError` with
//! the key named) and runs them in-process with the GIL released, writing
//! the same run directory as `binc run`. The Python half (binc/__init__.py)
//! reads that directory into pandas.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use binc_sim::output::RunOutput;
use binc_sim::{Config, ConfigError as SimConfigError, InitialState, Overrides, Simulation};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    _binc,
    ConfigError,
    PyValueError,
    "A configuration binc refuses; `key` names the key at fault (None for a file)."
);

/// The name a configuration given as a dict has in errors.
const DICT_FILE: &str = "<config dict>";

fn config_error(py: Python<'_>, e: &SimConfigError) -> PyErr {
    let key = match e {
        SimConfigError::Key { key, .. } | SimConfigError::Range { key, .. } => Some(key.clone()),
        _ => None,
    };
    let err = ConfigError::new_err(e.to_string());
    let _ = err.value(py).setattr("key", key);
    err
}

/// A dict's JSON as the TOML text of a scenario file.
fn toml_text(json: &str) -> Result<String, SimConfigError> {
    let bad = |message: String| SimConfigError::File { file: DICT_FILE.into(), message };
    let v: serde_json::Value = serde_json::from_str(json).map_err(|e| bad(e.to_string()))?;
    if !v.is_object() {
        return Err(bad("must be a dict of sections and keys".into()));
    }
    toml::to_string(&v).map_err(|e| bad(format!("{e} (None is not a value; leave the key out for its default)")))
}

/// The configuration of a dict (JSON, or none: the built-in scenario) and
/// `KEY=VALUE` overrides, resolved and checked as `binc run` does.
fn resolve(json: Option<&str>, set: Vec<String>) -> Result<(Config, InitialState), SimConfigError> {
    let file_text = json.map(toml_text).transpose()?;
    let o = Overrides { file: file_text.as_ref().map(|_| PathBuf::from(DICT_FILE)), scenario: None, set, file_text };
    let cfg = Config::resolve(&o)?;
    let init = InitialState::from_config(&cfg)?;
    binc_sim::memory::check(&cfg, &init, None)?;
    Ok((cfg, init))
}

/// Runs a resolved configuration into the run directory `out`.
fn simulate(cfg: Config, init: InitialState, out: &Path) -> Result<(), String> {
    let mut output = RunOutput::create(out, &cfg, false).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut sim = Simulation::new(cfg, init);
    let start = Instant::now();
    sim.run(&mut output, |_| {}).map_err(|e| format!("{}: {e}", out.display()))?;
    let summary = sim.summary(start.elapsed().as_secs_f64());
    output.finish(&summary).map_err(|e| format!("{}: {e}", out.display()))?;
    Ok(())
}

/// The full configuration of a built-in scenario, as JSON.
#[pyfunction]
fn scenario_json(py: Python<'_>, name: &str) -> PyResult<String> {
    let cfg = Config::resolve(&Overrides { scenario: Some(name.to_string()), ..Overrides::default() })
        .map_err(|e| config_error(py, &e))?;
    serde_json::to_string(&cfg).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The resolved configuration of a dict and overrides, as JSON (what a run
/// of them would use), or `ConfigError`.
#[pyfunction]
#[pyo3(signature = (config_json, set))]
fn resolve_json(py: Python<'_>, config_json: Option<&str>, set: Vec<String>) -> PyResult<String> {
    let (cfg, _) = resolve(config_json, set).map_err(|e| config_error(py, &e))?;
    serde_json::to_string(&cfg).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Runs one configuration into the new directory `out`, without the GIL.
#[pyfunction]
#[pyo3(signature = (config_json, set, out))]
fn run(py: Python<'_>, config_json: Option<&str>, set: Vec<String>, out: &str) -> PyResult<()> {
    let (cfg, init) = resolve(config_json, set).map_err(|e| config_error(py, &e))?;
    let out = PathBuf::from(out);
    py.detach(|| simulate(cfg, init, &out)).map_err(PyRuntimeError::new_err)
}

/// Runs many configurations, `jobs` at a time, each into its own new
/// directory, without the GIL. Every configuration is checked before any
/// runs; an error names the index of the one at fault.
#[pyfunction]
#[pyo3(signature = (items, jobs))]
fn run_many(py: Python<'_>, items: Vec<(Option<String>, Vec<String>, String)>, jobs: usize) -> PyResult<()> {
    let mut resolved = Vec::new();
    for (k, (json, set, out)) in items.into_iter().enumerate() {
        let (cfg, init) = resolve(json.as_deref(), set).map_err(|e| {
            let err = config_error(py, &e);
            let msg = format!("configs[{k}]: {e}");
            let with_index = ConfigError::new_err(msg);
            let _ = with_index.value(py).setattr("key", err.value(py).getattr("key").ok());
            with_index
        })?;
        resolved.push(Mutex::new(Some((cfg, init, PathBuf::from(out)))));
    }
    let next = AtomicUsize::new(0);
    let failure: Mutex<Option<String>> = Mutex::new(None);
    py.detach(|| {
        std::thread::scope(|s| {
            for _ in 0..jobs.max(1) {
                s.spawn(|| {
                    loop {
                        let k = next.fetch_add(1, Ordering::SeqCst);
                        if k >= resolved.len() || failure.lock().unwrap().is_some() {
                            break;
                        }
                        let (cfg, init, out) = resolved[k].lock().unwrap().take().expect("each run is taken once");
                        if let Err(e) = simulate(cfg, init, &out) {
                            *failure.lock().unwrap() = Some(format!("configs[{k}]: {e}"));
                        }
                    }
                });
            }
        });
    });
    match failure.into_inner().unwrap() {
        Some(e) => Err(PyRuntimeError::new_err(e)),
        None => Ok(()),
    }
}

/// The binc version.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _binc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ConfigError", m.py().get_type::<ConfigError>())?;
    m.add_function(wrap_pyfunction!(scenario_json, m)?)?;
    m.add_function(wrap_pyfunction!(resolve_json, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(run_many, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
