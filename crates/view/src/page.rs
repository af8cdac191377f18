//! view.html: the player (assets/view.html, view.css and the scripts
//! stream.js, draw.js, markers.js, plots.js and controls.js, included at
//! build time) with the run's description as JSON and its frames as a
//! base64 gzip stream ([`crate::stream`]).

use base64::Engine;
use serde_json::{Value, json};

use crate::run::Run;
use crate::stream;

const TEMPLATE: &str = include_str!("../assets/view.html");
const CSS: &str = include_str!("../assets/view.css");
/// The player's scripts, in this order, as the body of one function: they
/// share its scope, controls.js (the last) starts the player once the others
/// have declared theirs, and the page gets no global but `window.bincView`.
const JS: &str = concat!(
    "\"use strict\";\n(() => {\n",
    include_str!("../assets/stream.js"),
    include_str!("../assets/draw.js"),
    include_str!("../assets/markers.js"),
    include_str!("../assets/plots.js"),
    include_str!("../assets/controls.js"),
    "})();\n",
);

/// `v` kept to 5 significant digits (the plots need no more; the page gets
/// smaller).
fn round(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let digits = 4 - v.abs().log10().floor() as i32;
    let k = 10f64.powi(digits.clamp(-10, 12));
    (v * k).round() / k
}

fn column<'a>(run: &'a Run, name: &str) -> Option<&'a Vec<Option<f64>>> {
    run.timeseries.get(name).filter(|c| c.iter().any(Option::is_some))
}

fn values(c: &[Option<f64>]) -> Value {
    Value::Array(c.iter().map(|v| v.map_or(Value::Null, |v| json!(round(v)))).collect())
}

/// Per-node rate of a cumulative kbit column: kbit/s per node between
/// consecutive rows (the first row: none).
fn rate(t: &[Option<f64>], c: &[Option<f64>], n: usize) -> Vec<Option<f64>> {
    let mut out = vec![None];
    for k in 1..c.len() {
        out.push(match (t[k - 1], t[k], c[k - 1], c[k]) {
            (Some(t0), Some(t1), Some(a), Some(b)) if t1 > t0 => Some((b - a) / (t1 - t0) / n as f64),
            _ => None,
        });
    }
    out
}

/// The side panel's plots: label, unit and lines of (name, values).
fn series(run: &Run) -> Value {
    let Some(t) = column(run, "time_s") else { return json!([]) };
    let n = run.frames.n.max(1);
    let mut plots = Vec::new();
    let mut plot = |label: &str, unit: &str, lines: Vec<(&str, Vec<Option<f64>>)>| {
        let lines: Vec<Value> = lines.iter().map(|(name, v)| json!({"name": name, "v": values(v)})).collect();
        if !lines.is_empty() {
            plots.push(json!({"label": label, "unit": unit, "lines": lines}));
        }
    };
    let pick = |names: &[(&'static str, &'static str)]| -> Vec<(&'static str, Vec<Option<f64>>)> {
        names.iter().filter_map(|(col, name)| column(run, col).map(|c| (*name, c.clone()))).collect()
    };
    plot("Clusters", "", pick(&[("clusters", "clusters"), ("unclustered", "unclustered UAVs")]));
    plot("Route reachability", "share of pairs", pick(&[("route_reachability", "reachability")]));
    let layers: Vec<_> =
        [("cumulative_overhead_short_kbit", "short radio"), ("cumulative_overhead_long_kbit", "long radio")]
            .iter()
            .filter_map(|(col, name)| column(run, col).map(|c| (*name, rate(t, c, n))))
            .collect();
    let overhead = if layers.is_empty() {
        column(run, "cumulative_overhead_kbit").map(|c| vec![("all radios", rate(t, c, n))]).unwrap_or_default()
    } else {
        layers
    };
    plot("Overhead by layer", "kbit/s per UAV", overhead);
    plot("Velocity variance", "m\u{b2}/s\u{b2}", pick(&[("velocity_variance", "variance")]));
    plot("Minimum obstacle distance", "m (from the centre)", pick(&[("min_obstacle_distance_m", "distance")]));
    json!({"t": values(t), "plots": plots})
}

/// The run's description for the page.
pub fn meta(run: &Run) -> Value {
    let c = &run.config;
    let f = &run.frames;
    let protocol = format!("{:?}", c.network.protocol).to_lowercase();
    let control = format!("{:?}", c.control.algorithm).to_lowercase();
    json!({
        "title": format!("{} scenario, {protocol} networking, {control} control, N = {}, seed {}", c.scenario.name(), f.n, c.seed),
        "n": f.n,
        "times": f.times,
        "has_roles": f.has_roles,
        "position_step_m": stream::POSITION_STEP_M,
        "velocity_step_mps": stream::VELOCITY_STEP_MPS,
        "sections": stream::SECTIONS.iter().map(|(name, size)| json!([name, size])).collect::<Vec<_>>(),
        "links": run.links.iter().map(|l| json!([l.time, l.short.len(), l.long.len()])).collect::<Vec<_>>(),
        "links_interval_s": c.output.links_interval_s,
        "obstacle": c.obstacle.enabled.then(|| json!({
            "center": c.obstacle.center_m, "radius": c.obstacle.radius_m, "avoid_radius": c.obstacle.avoid_radius_m,
        })),
        "destination": c.mission.destination_m,
        "ranges": [c.radio.short.range_m, c.radio.long.range_m],
        "faults": run.node_faults.iter().map(|x| json!([x.time, x.node, x.up])).collect::<Vec<_>>(),
        "series": series(run),
    })
}

/// view.html for `run`.
pub fn render(run: &Run) -> String {
    let data = stream::compress(&stream::raw(&run.frames, &run.links));
    let b64 = base64::engine::general_purpose::STANDARD.encode(data);
    let meta = meta(run);
    // JSON inside a script element must not close it.
    let meta_text = meta.to_string().replace("</", "<\\/");
    let title = meta["title"].as_str().unwrap_or("binc view").replace('&', "&amp;").replace('<', "&lt;");
    TEMPLATE
        .replace("{{TITLE}}", &title)
        .replace("/*CSS*/", CSS)
        .replace("/*META*/", &meta_text)
        .replace("/*DATA*/", &b64)
        .replace("/*JS*/", JS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_are_per_node_per_second_between_rows() {
        let t = [Some(0.0), Some(1.0), Some(3.0)];
        let c = [Some(0.0), Some(10.0), Some(30.0)];
        assert_eq!(rate(&t, &c, 5), vec![None, Some(2.0), Some(2.0)]);
    }

    #[test]
    fn rounding_keeps_five_significant_digits() {
        assert_eq!(round(5565.4321), 5565.4);
        assert_eq!(round(0.000123456), 0.00012346);
        assert_eq!(round(0.0), 0.0);
    }
}
