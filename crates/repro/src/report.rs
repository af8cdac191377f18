//! report.html (self-contained: figures embedded) and report.md (the same
//! tables, for REPRODUCTION.md).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use base64::Engine as _;

use crate::figures::{ExperimentResult, FigureResult};
use crate::spec::PlotKind;
use crate::stats::Spread;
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
                .filter_map(|p| {
                    let b = base.points.iter().find(|b| b.x == p.x).filter(|b| b.est.mean != 0.0)?;
                    Some(p.est.mean / b.est.mean - 1.0)
                })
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
            let mut v: Vec<f64> = f.lines.iter().flat_map(|l| l.points.iter().map(|p| p.x)).collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            v
        }
        PlotKind::Time => {
            let end = f.lines.iter().flat_map(|l| l.points.last().map(|p| p.x)).fold(0.0, f64::max);
            [0.0, 0.1, 0.2, 0.5, 1.0].iter().map(|k| (k * end / 10.0).round() * 10.0).collect()
        }
        PlotKind::Trajectories => return s,
    };
    let x = if f.plot.kind == PlotKind::Sweep { "N" } else { "t (s)" };
    let _ = write!(s, "| {x} |");
    for l in &f.lines {
        let _ = write!(s, " {} ({}) |", l.label, seeds(l));
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(f.lines.len()));
    s.push('\n');
    for xv in xs {
        let _ = write!(s, "| {xv} |");
        for l in &f.lines {
            // The point at or just before x (none past the line's end).
            let past_end = l.points.last().is_none_or(|p| xv > p.x + 1e-9);
            match l.points.iter().rev().find(|p| p.x <= xv + 1e-9).filter(|_| !past_end) {
                Some(p) if p.est.spread != Spread::None => {
                    let e = &p.est;
                    let _ = write!(s, " {} [{}, {}] |", sig(e.mean), sig(e.lo), sig(e.hi));
                }
                Some(p) => {
                    let _ = write!(s, " {} |", sig(p.est.mean));
                }
                None => s.push_str(" |"),
            }
        }
        s.push('\n');
    }
    s
}

/// A line's seed count for its column head: `5 seeds`, `2 to 10 seeds`.
fn seeds(l: &crate::plot::Line) -> String {
    let lo = l.points.iter().map(|p| p.est.count).min().unwrap_or(0);
    let hi = l.points.iter().map(|p| p.est.count).max().unwrap_or(0);
    let word = if hi == 1 { "seed" } else { "seeds" };
    if lo == hi { format!("{lo} {word}") } else { format!("{lo} to {hi} {word}") }
}

fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (3 - v.abs().log10().floor() as i32 - 1).clamp(0, 6) as usize;
    format!("{v:.digits$}")
}

/// `12345` as `12,345`.
fn thousands(v: f64) -> String {
    let digits = format!("{:.0}", v.abs());
    let mut s = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            s.push(',');
        }
        s.push(c);
    }
    if v < -0.5 { format!("-{s}") } else { s }
}

/// What the report covers, in plain words.
pub fn header(results: &[ExperimentResult], quick: bool) -> String {
    let mut wall: BTreeMap<&str, f64> = BTreeMap::new();
    for r in results {
        wall.extend(r.run_wall_s.iter().map(|(id, w)| (id.as_str(), *w)));
    }
    let runs = wall.len();
    let total: f64 = wall.values().sum();
    let what = if quick {
        "A quick check (`binc reproduce --quick`): a smoke test of the pipeline with small swarms and short runs. \
         These are not the paper's figures; run without `--quick` for those."
    } else {
        "A full reproduction: the paper's swarm sizes and run lengths."
    };
    format!(
        "{what} {} simulation {} (each configuration and seed is run once and shared between the figures that use it), \
         {} s of compute in total (the runs' own times, added up). Every value is a mean over seeds (the count \
         heads each column); in brackets, the spread the figure draws: with 5 seeds or more the 95 % percentile \
         bootstrap interval of the mean, with fewer the smallest and largest seed's value.",
        thousands(runs as f64),
        if runs == 1 { "run" } else { "runs" },
        thousands(total)
    )
}

/// Where an experiment's figures stand in the paper, and the command that
/// makes them again.
fn provenance(figure: &str, name: &str) -> (String, String) {
    let figure = if figure.starts_with("Fig") {
        format!("The paper's {figure}")
    } else if figure.is_empty() {
        "Not in the paper".to_string()
    } else {
        let mut c = figure.chars();
        c.next().map(|f| f.to_uppercase().chain(c).collect()).unwrap_or_default()
    };
    (figure, format!("binc reproduce {name}"))
}

/// The paper's claim, with its `R<k>: ` tag (the claims of
/// REPRODUCTION.md) said in words.
fn claim(paper: &str) -> String {
    match paper.split_once(": ") {
        Some((tag, rest)) if tag.len() > 1 && tag.starts_with('R') && tag[1..].bytes().all(|b| b.is_ascii_digit()) => {
            format!("The paper's claim ({tag} in REPRODUCTION.md): {rest}")
        }
        _ => format!("The paper: {paper}"),
    }
}

/// A line under a figure naming the paper's values it draws.
fn references_note(f: &FigureResult) -> Option<String> {
    if f.references.is_empty() {
        return None;
    }
    let names: Vec<String> =
        f.references.iter().map(|r| r.legend().trim_start_matches("paper: ").to_string()).collect();
    Some(format!("In grey (dashed lines, hollow points): the paper's values, {}.", names.join("; ")))
}

/// What a figure's table holds.
fn caption(f: &FigureResult) -> String {
    let what = if f.plot.y_label.is_empty() { "values".to_string() } else { f.plot.y_label.clone() };
    // The title is often the quantity itself: say it once.
    let metric = what.split(" (").next().unwrap_or_default();
    let mut c = if metric.eq_ignore_ascii_case(&f.title) { what.clone() } else { format!("{}: {what}", f.title) };
    if f.plot.relative {
        c.push_str(", the difference of the means at each point (no interval)");
    }
    c.push_str(". ");
    c.push_str(&f.note);
    c
}

/// Writes report.md and report.html into `out`.
pub fn write(out: &Path, results: &[ExperimentResult], quick: bool) -> Result<(), ReproError> {
    let mut md = String::new();
    let mut html = String::from(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>binc reproduction</title><style>body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #aaa;padding:2px 8px;text-align:right}svg,img{max-width:100%;height:auto}.paper{background:#f4f4f4;padding:0.5em;border-left:4px solid #888}.meta{color:#555}</style></head><body>\n",
    );
    let head = header(results, quick);
    let _ = writeln!(md, "# binc reproduction\n\n{head}\n");
    let _ = writeln!(html, "<h1>binc reproduction</h1><p>{}</p>", esc(&head).replace('`', ""));
    for r in results {
        let e = &r.experiment;
        let (figure, command) = provenance(&e.figure, &e.name);
        let _ = writeln!(md, "## {}\n\n{figure}; made by `{command}`.\n", e.title);
        if !e.paper.is_empty() {
            let _ = writeln!(md, "{}\n", claim(&e.paper));
        }
        let _ = writeln!(html, "<h2>{}</h2>", esc(&e.title));
        let _ = writeln!(html, "<p class=\"meta\">{}; made by <code>{}</code>.</p>", esc(&figure), esc(&command));
        if !e.paper.is_empty() {
            let _ = writeln!(html, "<p class=\"paper\">{}</p>", esc(&claim(&e.paper)));
        }
        for f in &r.figures {
            let _ = writeln!(md, "![{}]({}/{})\n", f.title, e.name, file_name(&f.files[0]));
            if f.plot.kind == PlotKind::Trajectories {
                let png = fs::read(&f.files[1]).map_err(io_err(&f.files[1]))?;
                let b64 = base64::engine::general_purpose::STANDARD.encode(png);
                let _ = writeln!(html, "<p><img alt=\"{}\" src=\"data:image/png;base64,{b64}\"></p>", esc(&f.title));
            } else {
                let svg = fs::read_to_string(&f.files[0]).map_err(io_err(&f.files[0]))?;
                let svg = svg.trim_start_matches(|c| c != '<').to_string();
                let _ = writeln!(html, "<div>{svg}</div>");
            }
            if let Some(note) = references_note(f) {
                let _ = writeln!(md, "{note}\n");
                let _ = writeln!(html, "<p>{}</p>", esc(&note));
            }
            let t = table(f);
            if !t.is_empty() {
                let c = caption(f);
                let _ = writeln!(md, "{c}\n");
                let _ = writeln!(html, "<p class=\"meta\">{}</p>", esc(&c));
                md.push_str(&t);
                md.push('\n');
                html.push_str(&md_table_to_html(&t));
            }
            let sizes: Vec<f64> = {
                let mut v: Vec<f64> = f.lines.iter().flat_map(|l| l.points.iter().map(|p| p.x)).collect();
                v.sort_by(f64::total_cmp);
                v.dedup();
                v
            };
            let over = match sizes.as_slice() {
                [n] => format!("at N = {n}"),
                _ => "on average over the swarm sizes".to_string(),
            };
            for (label, reference, pct) in relative(f) {
                let line = format!("{label} against {reference}: {pct:+.1} % {over}.");
                let _ = writeln!(md, "- {line}");
                let _ = writeln!(html, "<p>{}</p>", esc(&line));
            }
            md.push('\n');
        }
        if !r.views.is_empty() {
            let _ = writeln!(
                md,
                "Each run's playback (open in a browser): runs/<run>/view.html; report.html links them.\n"
            );
            html.push_str(&views_table(&r.views));
        }
    }
    html.push_str("</body></html>\n");
    let p = out.join("report.md");
    fs::write(&p, md).map_err(io_err(&p))?;
    let p = out.join("report.html");
    fs::write(&p, html).map_err(io_err(&p))
}

/// The runs' playbacks as a table: one row per series, one column per N,
/// a link per seed.
fn views_table(views: &[(String, u32, u64, String)]) -> String {
    let mut series: Vec<&str> = Vec::new();
    let mut sizes: Vec<u32> = Vec::new();
    for (s, n, _, _) in views {
        if !series.contains(&s.as_str()) {
            series.push(s);
        }
        if !sizes.contains(n) {
            sizes.push(*n);
        }
    }
    sizes.sort_unstable();
    let mut h = format!(
        "<details><summary>Play back its runs ({} playbacks; each opens in a browser, no network needed)</summary><table><tr><th>series</th>",
        views.len()
    );
    for n in &sizes {
        let _ = write!(h, "<th>N = {n}</th>");
    }
    h.push_str("</tr>");
    for s in &series {
        let _ = write!(h, "<tr><td>{}</td>", esc(s));
        for n in &sizes {
            h.push_str("<td>");
            let cell: Vec<String> = views
                .iter()
                .filter(|(vs, vn, _, _)| vs == s && vn == n)
                .map(|(_, _, seed, path)| format!("<a href=\"{}\">seed {seed}</a>", esc(path)))
                .collect();
            h.push_str(&cell.join(" "));
            h.push_str("</td>");
        }
        h.push_str("</tr>");
    }
    h.push_str("</table></details>\n");
    h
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Experiment;

    fn result(runs: &[(&str, f64)], uses: usize) -> ExperimentResult {
        let text = "name = \"x\"\ntitle = \"X\"\nn = [10]\nseeds = 1\n[[series]]\nlabel = \"A\"\n[[plot]]\nfile = \"x\"\nkind = \"sweep\"\ny = [\"collisions\"]\n";
        ExperimentResult {
            experiment: Experiment::parse("x.toml", text).unwrap(),
            tidy: "runs.csv".into(),
            figures: Vec::new(),
            run_wall_s: runs.iter().map(|(id, w)| (id.to_string(), *w)).collect(),
            uses,
            views: Vec::new(),
        }
    }

    #[test]
    fn the_header_counts_each_run_once_in_plain_words() {
        // Two experiments sharing run "b": three runs, not four.
        let r = [result(&[("a", 1000.0), ("b", 10_000.0)], 2), result(&[("b", 10_000.0), ("c", 294.0)], 2)];
        let full = header(&r, false);
        assert!(full.contains("3 simulation runs") && full.contains("11,294 s of compute"), "{full}");
        assert!(full.contains("full reproduction") && !full.contains("smoke test"), "{full}");
        for internal in ["Mode:", "run references", "wall time", "--quick"] {
            assert!(!full.contains(internal), "{internal}: {full}");
        }
        let quick = header(&r[..1], true);
        assert!(quick.contains("smoke test") && quick.contains("not the paper's figures"), "{quick}");
        assert!(quick.contains("2 simulation runs") && quick.contains("11,000 s"), "{quick}");
        assert_eq!(thousands(999.4), "999");
        assert_eq!(thousands(1_234_567.0), "1,234,567");
    }

    #[test]
    fn claims_and_figures_are_said_in_words() {
        assert_eq!(claim("R7: BINC never enters"), "The paper's claim (R7 in REPRODUCTION.md): BINC never enters");
        assert_eq!(claim("The paper claims X: Y"), "The paper: The paper claims X: Y");
        assert_eq!(provenance("Fig. 13", "obstacle").0, "The paper's Fig. 13");
        assert_eq!(
            provenance("beyond the paper", "faults"),
            ("Beyond the paper".into(), "binc reproduce faults".into())
        );
    }
}

#[cfg(test)]
mod view_tests {
    use super::*;

    #[test]
    fn the_playback_table_links_every_run_by_series_and_size() {
        let v = |s: &str, n, seed, p: &str| (s.to_string(), n, seed, p.to_string());
        let views = vec![
            v("BINC", 520, 1, "runs/a/view.html"),
            v("BINC", 520, 2, "runs/b/view.html"),
            v("Boids", 1000, 1, "runs/c/view.html"),
        ];
        let t = views_table(&views);
        assert!(t.contains("3 playbacks"), "{t}");
        assert!(t.contains("<th>N = 520</th><th>N = 1000</th>"), "{t}");
        assert!(t.contains("<a href=\"runs/a/view.html\">seed 1</a> <a href=\"runs/b/view.html\">seed 2</a>"), "{t}");
        assert!(t.contains("<tr><td>Boids</td><td></td><td><a href=\"runs/c/view.html\">seed 1</a>"), "{t}");
    }
}
