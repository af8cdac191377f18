//! Dotted paths into summary.json (`faults.0.start_s`): what the figures
//! read and what the plan checks before any run.

/// One step of a dotted path: a key of an object, or an index of an array
/// (`faults.0.start_s`).
fn step<'a>(v: &'a serde_json::Value, k: &str) -> Option<&'a serde_json::Value> {
    match v {
        serde_json::Value::Array(a) => k.parse::<usize>().ok().and_then(|i| a.get(i)),
        _ => v.get(k),
    }
}

/// A value at a dotted path of summary.json; `None` for null or absent.
pub fn lookup(v: &serde_json::Value, path: &str) -> Option<f64> {
    path.split('.').try_fold(v, step)?.as_f64()
}

/// Whether a dotted path exists in summary.json (its value may be null).
pub(crate) fn has_path(v: &serde_json::Value, path: &str) -> bool {
    path.split('.').try_fold(v, step).is_some()
}
