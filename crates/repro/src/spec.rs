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
}

impl Experiment {
    /// Parses and checks an experiment file (`file` names it in errors).
    pub fn parse(file: &str, text: &str) -> Result<Experiment, ReproError> {
        let mut e: Experiment =
            toml::from_str(text).map_err(|err| ReproError::spec(file, err.message().trim().replace('\n', " ")))?;
        e.source = file.to_string();
        let fail = |m: String| Err(ReproError::spec(file, m));
        if e.n.is_empty() || e.seeds == 0 || e.series.is_empty() || e.plot.is_empty() {
            return fail("`n`, `seeds`, `series` and `plot` must not be empty".into());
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
        }
        Ok(e)
    }

    /// Sizes and seeds under `quick`.
    pub fn sizes(&self, quick: bool) -> (Vec<u32>, u64) {
        let q = self.quick.as_ref().filter(|_| quick);
        (q.and_then(|q| q.n.clone()).unwrap_or_else(|| self.n.clone()), q.and_then(|q| q.seeds).unwrap_or(self.seeds))
    }
}

#[cfg(test)]
mod tests {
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
