//! report.html (self-contained: figures embedded) and report.md (the same
//! tables, for REPRODUCTION.md).

use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use base64::Engine as _;

use crate::figures::{ExperimentResult, FigureResult};
use crate::spec::PlotKind;
use crate::{ReproError, io_err};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// For a sweep with `relative_to`: for each reference line, each other
/// line's mean over N of `y / y_ref - 1`, in percent.
pub fn relative(f: &FigureResult) -> Vec<(String, String, f64)> {
    if f.plot.kind != PlotKind::Sweep || f.plot.relative {
        return Vec::new();
    }
    f.plot.relative_to.iter().flat_map(|r| relative_to(f, r)).collect()
}

fn relative_to(f: &FigureResult, reference: &str) -> Vec<(String, String, f64)> {
    f.lines
        .iter()
        .filter(|l| !f.plot.relative_to.contains(&l.series))
        .filter_map(|l| {
            // Like with like: the same value, the same scenario.
            let base = f.lines.iter().find(|b| b.series == reference && b.y == l.y && b.scenario == l.scenario)?;
            let d: Vec<f64> = l
                .points
                .iter()
                .filter_map(|p| base.points.iter().find(|b| b.0 == p.0).filter(|b| b.1 != 0.0).map(|b| p.1 / b.1 - 1.0))
                .collect();
            let name = base.label.clone();
            (!d.is_empty()).then(|| (l.label.clone(), name, 100.0 * d.iter().sum::<f64>() / d.len() as f64))
        })
        .collect()
}

/// A markdown table of a sweep (rows N, a column per line) or of a time
/// line's value at a few times.
pub fn table(f: &FigureResult) -> String {
    let mut s = String::new();
    let xs: Vec<f64> = match f.plot.kind {
        PlotKind::Sweep => {
            let mut v: Vec<f64> = f.lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)).collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            v
        }
        PlotKind::Time => {
            let end = f.lines.iter().flat_map(|l| l.points.last().map(|p| p.0)).fold(0.0, f64::max);
            [0.0, 0.1, 0.2, 0.5, 1.0].iter().map(|k| (k * end / 10.0).round() * 10.0).collect()
        }
        PlotKind::Trajectories => return s,
    };
    let x = if f.plot.kind == PlotKind::Sweep { "N" } else { "t (s)" };
    let _ = write!(s, "| {x} |");
    for l in &f.lines {
        let _ = write!(s, " {} |", l.label);
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(f.lines.len()));
    s.push('\n');
    for xv in xs {
        let _ = write!(s, "| {xv} |");
        for l in &f.lines {
            // The point at or just before x (none past the line's end).
            let past_end = l.points.last().is_none_or(|p| xv > p.0 + 1e-9);
            match l.points.iter().rev().find(|p| p.0 <= xv + 1e-9).filter(|_| !past_end) {
                Some(p) if p.3 > 1 && p.2.is_finite() => {
                    let _ = write!(s, " {} ± {} |", sig(p.1), sig(p.2));
                }
                Some(p) => {
                    let _ = write!(s, " {} |", sig(p.1));
                }
                None => s.push_str(" |"),
            }
        }
        s.push('\n');
    }
    s
}

fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32 - 1).clamp(0, 6) as usize;
    format!("{v:.digits$}")
}

/// Writes report.md and report.html into `out`.
pub fn write(out: &Path, results: &[ExperimentResult], quick: bool) -> Result<(), ReproError> {
    let mut md = String::new();
    let mut html = String::from(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>binc reproduction</title><style>body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #aaa;padding:2px 8px;text-align:right}svg,img{max-width:100%;height:auto}.paper{background:#f4f4f4;padding:0.5em;border-left:4px solid #888}</style></head><body>\n",
    );
    let runs: usize = results.iter().map(|r| r.uses).sum();
    let wall: f64 = results.iter().map(|r| r.run_wall_s.values().sum::<f64>()).sum();
    let mode = if quick { "--quick (smoke test: small swarms, short runs; not the paper's figures)" } else { "full" };
    let _ =
        writeln!(md, "# binc reproduction\n\nMode: {mode}. {runs} run references, summed run wall time {wall:.0} s.\n");
    let _ = writeln!(
        html,
        "<h1>binc reproduction</h1><p>Mode: {}. {runs} run references, summed run wall time {wall:.0} s.</p>",
        esc(mode)
    );
    for r in results {
        let e = &r.experiment;
        let _ = writeln!(md, "## {} ({})\n\n{}\n", e.title, e.figure, if e.paper.is_empty() { "" } else { &e.paper });
        let _ = writeln!(
            html,
            "<h2>{} <small>({}, <code>{}</code>)</small></h2>",
            esc(&e.title),
            esc(&e.figure),
            esc(&e.name)
        );
        if !e.paper.is_empty() {
            let _ = writeln!(html, "<p class=\"paper\">Paper: {}</p>", esc(&e.paper));
        }
        for f in &r.figures {
            let _ = writeln!(md, "![{}]({}/{})\n", f.plot.file, e.name, file_name(&f.files[0]));
            if f.plot.kind == PlotKind::Trajectories {
                let png = fs::read(&f.files[1]).map_err(io_err(&f.files[1]))?;
                let b64 = base64::engine::general_purpose::STANDARD.encode(png);
                let _ =
                    writeln!(html, "<p><img alt=\"{}\" src=\"data:image/png;base64,{b64}\"></p>", esc(&f.plot.file));
            } else {
                let svg = fs::read_to_string(&f.files[0]).map_err(io_err(&f.files[0]))?;
                let svg = svg.trim_start_matches(|c| c != '<').to_string();
                let _ = writeln!(html, "<div>{svg}</div>");
            }
            let t = table(f);
            if !t.is_empty() {
                md.push_str(&t);
                md.push('\n');
                html.push_str(&md_table_to_html(&t));
            }
            for (label, reference, pct) in relative(f) {
                let line = format!("{label} vs {reference}: {pct:+.1} % on average over N");
                let _ = writeln!(md, "- {line}");
                let _ = writeln!(html, "<p>{}</p>", esc(&line));
            }
            md.push('\n');
        }
    }
    html.push_str("</body></html>\n");
    let p = out.join("report.md");
    fs::write(&p, md).map_err(io_err(&p))?;
    let p = out.join("report.html");
    fs::write(&p, html).map_err(io_err(&p))
}

fn file_name(p: &Path) -> String {
    p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}

fn md_table_to_html(t: &str) -> String {
    let mut h = String::from("<table>");
    for (i, line) in t.lines().enumerate() {
        if i == 1 {
            continue;
        }
        let cells: Vec<&str> = line.trim_matches('|').split('|').map(str::trim).collect();
        let tag = if i == 0 { "th" } else { "td" };
        h.push_str("<tr>");
        for c in cells {
            let _ = write!(h, "<{tag}>{}</{tag}>", esc(c));
        }
        h.push_str("</tr>");
    }
    h.push_str("</table>\n");
    h
}
