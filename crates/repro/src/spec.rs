//! Experiment files: `experiments/<name>.toml`, one per figure of the
//! paper's Section V (docs/reproduce.md documents every key).

use serde::Deserialize;

use crate::ReproError;

/// One experiment: a declared list of runs and the figures drawn from them.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Name used on the command line and for the output directory.
    pub name: String,
    /// The paper's figure label (for the report).
    #[serde(default)]
    pub figure: String,
    /// Figure title.
    pub title: String,
    /// What the paper claims for it (shown beside our figure).
    #[serde(default)]
    pub paper: String,
    /// Built-in scenario of every run unless a series names another.
    #[serde(default = "default_scenario")]
    pub scenario: String,
    /// Swarm sizes.
    pub n: Vec<u32>,
    /// Keep the density of this many UAVs in the configured square: each
    /// run's `swarm.area_side_m` is multiplied by sqrt(n / density_of), so
    /// that a sweep over N is at constant density. Unset: the same square
    /// for every N.
    #[serde(default)]
    pub density_of: Option<u32>,
    /// Seeds 1..=seeds for every (series, n).
    pub seeds: u64,
    /// `KEY=VALUE` settings applied to every run.
    #[serde(default)]
    pub set: Vec<String>,
    /// The compared configurations.
    pub series: Vec<Series>,
    /// Smaller sizes, fewer seeds and extra settings for `--quick`.
    #[serde(default)]
    pub quick: Option<Quick>,
    /// The figures drawn from the runs.
    pub plot: Vec<Plot>,
    /// The file it was read from (for messages): `experiments/<name>.toml`
    /// for a built-in one, the user's path otherwise.
    #[serde(skip)]
    pub source: String,
}

fn default_scenario() -> String {
    "straight".into()
}

/// One compared configuration (a line of the figures).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Built-in scenario, if not the experiment's.
    #[serde(default)]
    pub scenario: Option<String>,
    /// `KEY=VALUE` settings, after the experiment's.
    #[serde(default)]
    pub set: Vec<String>,
    /// Fewer seeds than the experiment's for this series (1..=seeds, at
    /// most the experiment's or `--quick`'s), for a costly configuration.
    #[serde(default)]
    pub seeds: Option<u64>,
    /// `[[series.faults]]`: faults injected in every run of the series
    /// (the `[[faults]]` entries of a scenario file).
    #[serde(default)]
    pub faults: Vec<binc_sim::config::FaultConfig>,
}

/// What `--quick` changes.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quick {
    /// Swarm sizes instead of `n`.
    #[serde(default)]
    pub n: Option<Vec<u32>>,
    /// Seeds instead of `seeds`.
    #[serde(default)]
    pub seeds: Option<u64>,
    /// Settings applied after everything else.
    #[serde(default)]
    pub set: Vec<String>,
}

/// The kinds of figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlotKind {
    /// A summary.json value against N, mean and 95 % CI over seeds.
    Sweep,
    /// A timeseries.csv column against time, mean and 95 % CI over seeds.
    Time,
    /// UAV positions from trajectories.csv, coloured by cluster, one panel
    /// per series (first N, seed 1), with the obstacle.
    Trajectories,
}

/// One figure.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plot {
    /// File stem of the SVG and PNG.
    pub file: String,
    /// Kind of figure.
    pub kind: PlotKind,
    /// Values drawn: summary.json paths (sweep, dotted) or timeseries.csv
    /// columns (time). Several give one line per (series, value).
    #[serde(default)]
    pub y: Vec<String>,
    /// Legend names of the values (default: the paths).
    #[serde(default)]
    pub y_names: Vec<String>,
    /// Only these series (default: all).
    #[serde(default)]
    pub only: Vec<String>,
    /// Y axis label.
    #[serde(default)]
    pub y_label: String,
    /// X axis label (default "Number of UAVs" or "Time (s)").
    #[serde(default)]
    pub x_label: String,
    /// Panel title (default: the experiment's title on its first plot, the
    /// y label's metric on the others).
    #[serde(default)]
    pub title: String,
    /// For sweeps: report each line's mean relative difference to these
    /// lines (series labels).
    #[serde(default)]
    pub relative_to: Vec<String>,
    /// Draw, instead of the values, each other line's difference to its
    /// `relative_to` line in percent, `100 (mean / mean_ref - 1)` at each
    /// N or time (no interval).
    #[serde(default)]
    pub relative: bool,
    /// Values the paper states, drawn as dashed grey horizontal lines.
    #[serde(default)]
    pub paper_lines: Vec<PaperLine>,
    /// Values the paper states, drawn as hollow grey points.
    #[serde(default)]
    pub paper_points: Vec<PaperPoint>,
}

/// A value the paper states for every x (or for `x = [from, to]`): a
/// dashed grey horizontal line labelled `paper: <label>`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperLine {
    /// The value, in the plot's y unit.
    pub y: f64,
    /// Legend text after `paper: `.
    pub label: String,
    /// Only from x = from to x = to (default: across the figure).
    #[serde(default)]
    pub x: Option<[f64; 2]>,
}

/// A value the paper states at one x: a hollow grey point labelled
/// `paper: <label>`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperPoint {
    /// N (sweeps) or time in s (time plots).
    pub x: f64,
    /// The value, in the plot's y unit.
    pub y: f64,
    /// Legend text after `paper: `.
    pub label: String,
}

impl Experiment {
    /// Parses and checks an experiment file (`file` names it in errors).
    pub fn parse(file: &str, text: &str) -> Result<Experiment, ReproError> {
        let mut e: Experiment = toml::from_str(text).map_err(|err| toml_error(file, text, &err))?;
        e.source = file.to_string();
        let fail = |m: String| Err(ReproError::spec(file, m));
        if e.n.is_empty() || e.seeds == 0 || e.series.is_empty() || e.plot.is_empty() {
            return fail("`n`, `seeds`, `series` and `plot` must not be empty".into());
        }
        if e.density_of == Some(0) {
            return fail("`density_of` must be at least 1 (the swarm size whose density every size keeps)".into());
        }
        if let Some(s) = e.series.iter().find(|s| s.seeds == Some(0)) {
            return fail(format!("series `{}`: `seeds` must be at least 1", s.label));
        }
        let mut labels: Vec<&str> = e.series.iter().map(|s| s.label.as_str()).collect();
        labels.sort_unstable();
        if let Some(w) = labels.windows(2).find(|w| w[0] == w[1]) {
            return fail(format!("two series are labelled `{}`", w[0]));
        }
        let mut files: Vec<&str> = e.plot.iter().map(|p| p.file.as_str()).collect();
        files.sort_unstable();
        if let Some(w) = files.windows(2).find(|w| w[0] == w[1]) {
            return fail(format!("two plots write `{}`", w[0]));
        }
        for p in &e.plot {
            if p.kind != PlotKind::Trajectories && p.y.is_empty() {
                return fail(format!("plot `{}`: `y` must name at least one value", p.file));
            }
            if !p.y_names.is_empty() && p.y_names.len() != p.y.len() {
                return fail(format!("plot `{}`: `y_names` must have one name per `y`", p.file));
            }
            for s in p.only.iter().chain(p.relative_to.iter()) {
                if !e.series.iter().any(|x| &x.label == s) {
                    return fail(format!("plot `{}`: no series `{s}`", p.file));
                }
            }
            if p.relative && (p.kind == PlotKind::Trajectories || p.relative_to.is_empty()) {
                return fail(format!("plot `{}`: `relative` needs a sweep or time plot with `relative_to`", p.file));
            }
            let marks = !p.paper_lines.is_empty() || !p.paper_points.is_empty();
            if marks && p.kind == PlotKind::Trajectories {
                let m = format!("plot `{}`: `paper_lines` and `paper_points` need a sweep or time plot", p.file);
                return fail(m);
            }
            for l in &p.paper_lines {
                let xs = l.x.unwrap_or([0.0, 1.0]);
                if !l.y.is_finite() || !xs.iter().all(|v| v.is_finite()) || xs[0] >= xs[1] {
                    let m = format!(
                        "plot `{}`: `paper_lines`: `y` must be a number and `x` [from, to] with from < to",
                        p.file
                    );
                    return fail(m);
                }
            }
            if p.paper_points.iter().any(|q| !q.x.is_finite() || !q.y.is_finite()) {
                return fail(format!("plot `{}`: `paper_points`: `x` and `y` must be numbers", p.file));
            }
            let labels = p.paper_lines.iter().map(|l| &l.label).chain(p.paper_points.iter().map(|q| &q.label));
            if labels.into_iter().any(|l| l.trim().is_empty()) {
                let m = format!("plot `{}`: every `paper_lines` and `paper_points` entry needs a `label`", p.file);
                return fail(m);
            }
        }
        Ok(e)
    }

    /// Sizes and seeds under `quick`.
    pub fn sizes(&self, quick: bool) -> (Vec<u32>, u64) {
        let q = self.quick.as_ref().filter(|_| quick);
        (q.and_then(|q| q.n.clone()).unwrap_or_else(|| self.n.clone()), q.and_then(|q| q.seeds).unwrap_or(self.seeds))
    }
}

/// A TOML or type error of an experiment file as one line: the file and
/// line, the key whose value is wrong (and the key holding it, for an
/// entry of an inline table such as `paper_lines`), and what was expected.
fn toml_error(file: &str, text: &str, err: &toml::de::Error) -> ReproError {
    let message = err.message().split_whitespace().collect::<Vec<_>>().join(" ");
    let Some(span) = err.span().filter(|s| s.start <= text.len()) else { return ReproError::spec(file, message) };
    let line_no = text[..span.start].matches('\n').count() + 1;
    let where_ = format!("{file}:{line_no}");
    if !message.starts_with("invalid ") {
        // Unknown and missing keys are named by the message itself.
        return ReproError::spec(&where_, message);
    }
    let line_start = text[..span.start].rfind('\n').map_or(0, |i| i + 1);
    let before = &text[line_start..span.start];
    let key_before = |s: &str| {
        let k = s.trim_end().trim_end_matches('=').trim_end();
        let key_char = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.';
        // The character before the key may take more than one byte.
        let start = k.char_indices().rev().find(|(_, c)| !key_char(*c)).map_or(0, |(i, c)| i + c.len_utf8());
        k[start..].to_string()
    };
    // The `=` signs outside quoted strings: the key right before the
    // value, and the line's first key.
    let mut quote = None;
    let mut equals = Vec::new();
    for (i, c) in before.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), _) if c == q => quote = None,
            (None, '=') => equals.push(i),
            _ => {}
        }
    }
    let inner = equals.last().map(|&i| key_before(&before[..=i])).filter(|k| !k.is_empty());
    let outer = equals.first().map(|&i| key_before(&before[..=i])).filter(|k| !k.is_empty());
    let key = match (outer, inner) {
        (Some(o), Some(i)) if o != i => format!("key `{i}` of `{o}`"),
        (_, Some(i)) => format!("key `{i}`"),
        _ => return ReproError::spec(&where_, message),
    };
    ReproError::spec(&where_, format!("{key}: {message}"))
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_key_after_a_multibyte_character_is_named_without_a_panic() {
        // Found by the experiment fuzz target: a two-byte character right
        // before an `=` on the line of an error.
        let e = Experiment::parse("x.toml", "# a\u{2bb}= \u{0}\n").unwrap_err().to_string();
        assert!(e.starts_with("x.toml:1") && !e.contains('\n'), "{e}");
    }

    use super::*;

    const MIN: &str = r#"
name = "x"
title = "X"
n = [10]
seeds = 2
[[series]]
label = "A"
[[plot]]
file = "x"
kind = "sweep"
y = ["collisions"]
"#;

    #[test]
    fn parses_and_checks() {
        let e = Experiment::parse("x.toml", MIN).unwrap();
        assert_eq!(e.scenario, "straight");
        assert_eq!(e.sizes(true), (vec![10], 2));
        let bad = MIN.replace("kind = \"sweep\"", "kind = \"pie\"");
        let err = Experiment::parse("x.toml", &bad).unwrap_err().to_string();
        assert!(err.contains("x.toml") && err.contains("pie"), "{err}");
        let bad = MIN.replace("y = [\"collisions\"]", "y = []");
        assert!(Experiment::parse("x.toml", &bad).unwrap_err().to_string().contains("`y`"));
        let bad = format!("{MIN}only = [\"B\"]\n");
        assert!(Experiment::parse("x.toml", &bad).unwrap_err().to_string().contains("no series `B`"));
        let bad = MIN.replace("[[plot]]", "[[series]]\nlabel = \"A\"\n[[plot]]");
        assert!(Experiment::parse("x.toml", &bad).unwrap_err().to_string().contains("two series"));
        let bad = format!("{MIN}[[plot]]\nfile = \"x\"\nkind = \"time\"\ny = [\"clusters\"]\n");
        assert!(Experiment::parse("x.toml", &bad).unwrap_err().to_string().contains("two plots"));
        let bad = MIN.replace("label = \"A\"", "label = \"A\"\nseeds = 0");
        assert!(Experiment::parse("x.toml", &bad).unwrap_err().to_string().contains("series `A`: `seeds`"));
    }

    #[test]
    fn paper_values_are_parsed_and_checked() {
        let text = format!(
            "{MIN}relative_to = [\"A\"]\nrelative = true\npaper_lines = [{{ y = -85.2, label = \"-85.2 %\" }}, {{ y = 2, x = [0, 60], label = \"b\" }}]\npaper_points = [{{ x = 520, y = 5565, label = \"5,565 m\" }}]\n"
        );
        let e = Experiment::parse("x.toml", &text).unwrap();
        let p = &e.plot[0];
        assert!(p.relative);
        assert_eq!(p.paper_lines[0], PaperLine { y: -85.2, label: "-85.2 %".into(), x: None });
        assert_eq!(p.paper_lines[1].x, Some([0.0, 60.0]));
        assert_eq!(p.paper_points, vec![PaperPoint { x: 520.0, y: 5565.0, label: "5,565 m".into() }]);
        // Optional: a plot without them has none.
        let e = Experiment::parse("x.toml", MIN).unwrap();
        assert!(e.plot[0].paper_lines.is_empty() && e.plot[0].paper_points.is_empty() && !e.plot[0].relative);
        let err = |t: &str| Experiment::parse("x.toml", t).unwrap_err().to_string();
        // A wrong type names the key, and the key holding it.
        let e = err(&format!("{MIN}paper_lines = [{{ y = \"a=b\", label = \"l\" }}]\n"));
        assert!(
            e.starts_with("x.toml:12: ") && e.contains("key `y` of `paper_lines`") && e.contains("invalid type"),
            "{e}"
        );
        let e = err(&format!("{MIN}paper_points = [{{ x = 520, y = 1, label = 7 }}]\n"));
        assert!(e.contains("key `label` of `paper_points`"), "{e}");
        let e = err(&format!("{MIN}paper_lines = 5565\n"));
        assert!(e.contains("key `paper_lines`") && !e.contains(" of "), "{e}");
        let e = err(&MIN.replace("title = \"X\"", "title = 3"));
        assert!(e.starts_with("x.toml:3: key `title`:"), "{e}");
        assert!(!e.contains('\n'), "one line: {e}");
        // Unknown keys and missing labels are named too.
        let e = err(&format!("{MIN}paper_lines = [{{ y = 1, label = \"l\", colour = \"red\" }}]\n"));
        assert!(e.contains("unknown field `colour`"), "{e}");
        let e = err(&format!("{MIN}paper_points = [{{ x = 1, y = 1 }}]\n"));
        assert!(e.contains("missing field `label`"), "{e}");
        let e = err(&format!("{MIN}paper_lines = [{{ y = 1, label = \" \" }}]\n"));
        assert!(e.contains("needs a `label`"), "{e}");
        let e = err(&format!("{MIN}paper_lines = [{{ y = 1, x = [60, 0], label = \"l\" }}]\n"));
        assert!(e.contains("from < to"), "{e}");
        let e = err(&format!("{MIN}paper_lines = [{{ y = nan, label = \"l\" }}]\n"));
        assert!(e.contains("`y` must be a number"), "{e}");
        // `relative` needs a reference line; marks need axes.
        let e = err(&format!("{MIN}relative = true\n"));
        assert!(e.contains("`relative` needs"), "{e}");
        let traj = MIN.replace("kind = \"sweep\"\ny = [\"collisions\"]", "kind = \"trajectories\"");
        let e = err(&format!("{traj}paper_lines = [{{ y = 1, label = \"l\" }}]\n"));
        assert!(e.contains("need a sweep or time plot"), "{e}");
    }

    #[test]
    fn a_series_may_run_fewer_seeds_than_the_experiment() {
        let two =
            MIN.replace("seeds = 2", "seeds = 3").replace("[[plot]]", "[[series]]\nlabel = \"B\"\nseeds = 1\n[[plot]]");
        let e = Experiment::parse("x.toml", &two).unwrap();
        let plan = crate::runs::Plan::new(vec![e], false).unwrap();
        let refs = &plan.experiments[0].1;
        let count = |l: &str| refs.iter().filter(|r| r.series == l).count();
        assert_eq!((count("A"), count("B")), (3, 1));
        assert_eq!(refs.iter().filter(|r| r.series == "B").map(|r| r.seed).collect::<Vec<_>>(), vec![1]);
    }
}
