//! `binc reproduce all --quick`: every experiment's figures, tables and the
//! report exist and have the structure they promise (not tuned numbers);
//! a second invocation finds every run finished and makes none; bad
//! experiment input exits 2.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use binc_repro::spec::PlotKind;

fn binc(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_binc")).args(args).current_dir(cwd).output().expect("binc runs")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("binc-repro-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

/// (header, rows) of a CSV file, checking every row has the header's width.
fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<Vec<String>> = r
        .records()
        .map(|rec| rec.unwrap_or_else(|e| panic!("{}: {e}", p.display())).iter().map(String::from).collect())
        .collect();
    assert!(rows.iter().all(|row| row.len() == header.len()), "{}", p.display());
    (header, rows)
}

#[test]
fn quick_reproduction_has_every_figure_table_and_series_and_resumes() {
    let d = scratch("quick");
    let o = binc(&["reproduce", "all", "--quick", "--out", "q", "--quiet"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = d.join("q");
    let experiments = binc_repro::load_experiments(None).unwrap();
    assert_eq!(experiments.len(), 10);
    let html = fs::read_to_string(out.join("report.html")).unwrap();
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    // The header says in plain words what was run.
    for text in [&html, &md] {
        assert!(text.contains("smoke test") && text.contains("not the paper's figures"), "quick said plainly");
        assert!(text.contains("simulation runs") && !text.contains("run references") && !text.contains("Mode:"));
    }
    assert!(experiments.iter().any(|e| e.plot.iter().any(|p| !p.paper_lines.is_empty())), "paper values drawn");
    // Each run with trajectories has its playback, linked from the report.
    let links: Vec<&str> = html.split("<a href=\"").skip(1).filter_map(|s| s.split('"').next()).collect();
    let views: Vec<&&str> = links.iter().filter(|l| l.ends_with("view.html")).collect();
    assert!(views.len() >= 4, "playbacks linked: {views:?}");
    for v in &views {
        let page = fs::read_to_string(out.join(v)).unwrap_or_else(|e| panic!("{v}: {e}"));
        assert!(page.contains("bincView"), "{v} is a playback");
    }
    for e in &experiments {
        let dir = out.join(&e.name);
        // Titles give the N run (`N = 520` becomes the quick size).
        let title = e.title.split("N = ").next().unwrap();
        assert!(html.contains(title) && md.contains(title), "{} in the report", e.name);
        assert!(!e.title.contains("N = ") || !md.contains(&e.title), "{}: the quick N in the title", e.name);
        // Every run of every series is in the tidy table.
        let (header, run_rows) = read_csv(&dir.join("runs.csv"));
        assert_eq!(&header[..5], ["series", "scenario", "n", "seed", "run"]);
        let rows = &run_rows;
        let (sizes, seeds) = e.sizes(true);
        assert_eq!(rows.len(), e.series.len() * sizes.len() * seeds as usize, "{}", e.name);
        for s in &e.series {
            assert!(rows.iter().any(|r| r[0] == s.label), "{}: series {} in runs.csv", e.name, s.label);
        }
        for p in &e.plot {
            for ext in ["svg", "png"] {
                let f = dir.join(format!("{}.{ext}", p.file));
                assert!(
                    fs::metadata(&f).map(|m| m.len() > 1000).unwrap_or(false),
                    "{} is missing or empty",
                    f.display()
                );
            }
            let svg = fs::read_to_string(dir.join(format!("{}.svg", p.file))).unwrap();
            assert!(svg.contains("<svg"), "{}", p.file);
            let (header, rows) = read_csv(&dir.join(format!("{}.csv", p.file)));
            let series: Vec<&str> = e
                .series
                .iter()
                .map(|s| s.label.as_str())
                .filter(|l| p.only.is_empty() || p.only.iter().any(|o| o == l))
                .collect();
            match p.kind {
                PlotKind::Trajectories => {
                    assert_eq!(header, ["panel", "time_s", "x_m", "y_m", "head"]);
                    for s in &series {
                        assert!(rows.iter().any(|r| r[0].starts_with(s)), "{}: panel {s}", p.file);
                    }
                    assert!(html.contains("data:image/png;base64,"), "trajectories embedded");
                }
                kind => {
                    let lines: std::collections::BTreeSet<&str> = rows.iter().map(|r| r[0].as_str()).collect();
                    let per_size = if kind == PlotKind::Time && sizes.len() > 1 { sizes.len() } else { 1 };
                    // A sweep line is drawn for every (series, y) that has a
                    // value in at least one run: a value can be null by
                    // design (a recovery that never happened).
                    let has_value = |s: &str, y: &str| {
                        kind == PlotKind::Time
                            || run_rows.iter().filter(|r| r[0] == s).any(|r| {
                                let text =
                                    fs::read_to_string(out.join("runs").join(&r[4]).join("summary.json")).unwrap();
                                let v: serde_json::Value = serde_json::from_str(&text).unwrap();
                                binc_repro::figures::lookup(&v, y).is_some()
                            })
                    };
                    let drawn = series.iter().map(|s| p.y.iter().filter(|y| has_value(s, y)).count()).sum::<usize>();
                    // A `relative` plot draws each other line against each
                    // `relative_to` line, labelled "<line> vs <reference>".
                    let compared = series.iter().filter(|s| !p.relative_to.iter().any(|r| r == *s)).count();
                    let expected = if p.relative { compared * p.relative_to.len() * p.y.len() } else { drawn };
                    assert_eq!(lines.len(), expected * per_size, "{}: lines {lines:?}", p.file);
                    assert!(drawn > 0, "{}: no line at all", p.file);
                    if p.relative {
                        assert!(lines.iter().all(|l| l.contains(" vs ")), "{}: {lines:?}", p.file);
                    }
                    // The paper's values are in the legend.
                    let marks = p.paper_lines.iter().map(|l| &l.label).chain(p.paper_points.iter().map(|q| &q.label));
                    for m in marks {
                        let xml = format!("paper: {m}")
                            .replace('&', "&amp;")
                            .replace('<', "&lt;")
                            .replace('>', "&gt;")
                            .replace('\'', "&apos;")
                            .replace('"', "&quot;");
                        assert!(svg.contains(&xml), "{}: legend {xml}", p.file);
                    }
                    for s in &series {
                        if !p.relative && (series.len() > 1 || p.y.len() == 1) && p.y.iter().any(|y| has_value(s, y)) {
                            assert!(lines.iter().any(|l| l.starts_with(s)), "{}: series {s} in {lines:?}", p.file);
                        }
                    }
                    let mean = header.iter().position(|h| h == "mean").unwrap();
                    assert!(rows.iter().all(|r| r[mean].parse::<f64>().is_ok()), "{}: means parse", p.file);
                    for l in &lines {
                        let xml = l
                            .replace('&', "&amp;")
                            .replace('<', "&lt;")
                            .replace('>', "&gt;")
                            .replace('\'', "&apos;")
                            .replace('"', "&quot;");
                        assert!(svg.contains(&xml), "{}: legend {l}", p.file);
                    }
                }
            }
        }
    }
    // Resumable: everything is found finished, nothing runs again, and
    // the run directories are untouched.
    let stamp = |dir: &Path| {
        let mut v: Vec<_> = fs::read_dir(dir.join("runs"))
            .unwrap()
            .map(|e| {
                let p = e.unwrap().path().join("summary.json");
                (p.clone(), fs::metadata(&p).unwrap().modified().unwrap())
            })
            .collect();
        v.sort();
        v
    };
    let before = stamp(&out);
    let o = binc(&["reproduce", "all", "--quick", "--out", "q"], &d);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("0 to run"), "{err}");
    assert_eq!(before, stamp(&out));
}

#[test]
fn bad_experiments_exit_2_with_one_line() {
    let d = scratch("bad");
    fs::create_dir_all(d.join("mine")).unwrap();
    fs::write(d.join("mine/x.toml"), "name = \"x\"\ntitle = \"X\"\nn = [10]\nseeds = 1\n[[series]]\nlabel = \"A\"\n[[plot]]\nfile = \"x\"\nkind = \"pie\"\n").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["reproduce", "nonesuch", "--quick", "--out", "never"], "nonesuch"),
        (&["reproduce", "x", "--experiments", "mine", "--out", "never"], "x.toml"),
        (&["reproduce", "radial", "--quick", "--out", "never", "--slurm", "never", "--shards", "0"], "--shards 0"),
        (
            &["reproduce", "radial", "--quick", "--out", "never", "--slurm", "never", "--cpus-per-task", "0"],
            "--cpus-per-task 0",
        ),
        (
            &["reproduce", "radial", "--quick", "--out", "never", "--slurm", "never", "--array-throttle", "0"],
            "--array-throttle 0",
        ),
        (&["reproduce", "radial", "--quick", "--out", "never", "--slurm", "afile"], "--slurm afile: is a file"),
        (&["reproduce", "radial", "--jobs", "many", "--out", "never"], "'many' for '--jobs <JOBS>'"),
        (&["reproduce", "--shards", "3", "--out", "never"], "--slurm"),
    ];
    fs::write(d.join("afile"), "mine").unwrap();
    for (args, needle) in cases {
        let o = binc(args, &d);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{err}");
        assert!(!d.join("never").exists());
    }
    // A series whose settings are refused names the experiment and key.
    fs::write(
        d.join("mine/x.toml"),
        "name = \"x\"\ntitle = \"X\"\nn = [10]\nseeds = 1\n[[series]]\nlabel = \"A\"\nset = [\"swarm.colour=red\"]\n[[plot]]\nfile = \"x\"\nkind = \"sweep\"\ny = [\"collisions\"]\n",
    )
    .unwrap();
    let o = binc(&["reproduce", "x", "--experiments", "mine", "--out", "never"], &d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("experiment `x`") && err.contains("swarm.colour"), "{err}");
    // A value no run has is refused by name once the runs are made.
    fs::write(
        d.join("mine/x.toml"),
        "name = \"x\"\ntitle = \"X\"\nn = [10]\nseeds = 1\nset = [\"sim.duration_s=2\"]\n[[series]]\nlabel = \"A\"\n[[plot]]\nfile = \"x\"\nkind = \"sweep\"\ny = [\"colisions\"]\n",
    )
    .unwrap();
    let o = binc(&["reproduce", "x", "--experiments", "mine", "--out", "typo", "--quiet"], &d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("x.toml") && err.contains("colisions"), "{err}");
}

#[test]
fn reproduce_out_keeps_foreign_files_and_experiments_dir_must_exist() {
    let d = scratch("foreign");
    fs::create_dir_all(d.join("mine/sub")).unwrap();
    fs::write(d.join("mine/sub/k"), "x").unwrap();
    let o = binc(&["reproduce", "variance", "--quick", "--quiet", "--out", "mine"], &d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("mine"), "{err}");
    assert_eq!(fs::read_to_string(d.join("mine/sub/k")).unwrap(), "x");
    assert!(!d.join("mine/runs").exists());

    let o = binc(&["reproduce", "variance", "--quick", "--experiments", "/nonexistent", "--out", "never"], &d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("/nonexistent"), "{err}");
    assert!(!d.join("never").exists());
}

#[test]
fn an_interrupted_reproduction_leaves_no_temporary_run() {
    let d = scratch("signal");
    fs::create_dir_all(d.join("mine")).unwrap();
    fs::write(
        d.join("mine/long.toml"),
        "name = \"long\"\ntitle = \"L\"\nn = [60]\nseeds = 1\nset = [\"sim.duration_s=1000000\", \"swarm.area_side_m=1500\"]\n[[series]]\nlabel = \"A\"\n[[plot]]\nfile = \"x\"\nkind = \"sweep\"\ny = [\"collisions\"]\n",
    )
    .unwrap();
    let runs = d.join("q/runs");
    let has_tmp = || {
        fs::read_dir(&runs)
            .map(|r| r.flatten().any(|e| e.file_name().to_string_lossy().contains(".tmp-")))
            .unwrap_or(false)
    };
    let mut child = Command::new(env!("CARGO_BIN_EXE_binc"))
        .args(["reproduce", "long", "--experiments", "mine", "--out", "q", "--quiet"])
        .current_dir(&d)
        .spawn()
        .unwrap();
    let mut waited = 0;
    while !has_tmp() {
        assert!(child.try_wait().unwrap().is_none(), "ended before it was interrupted");
        std::thread::sleep(std::time::Duration::from_millis(20));
        waited += 1;
        assert!(waited < 30_000, "the run never started");
    }
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
    let left: Vec<_> = fs::read_dir(&runs).unwrap().flatten().map(|e| e.file_name()).collect();
    assert!(left.is_empty(), "{left:?}");
}

/// No part of a `: `-separated message is said twice.
fn assert_no_repeats(err: &str) {
    let parts: Vec<&str> = err.trim().split(": ").collect();
    for (i, p) in parts.iter().enumerate() {
        assert!(!parts[i + 1..].contains(p), "`{p}` twice in {err}");
    }
}

#[test]
fn error_chains_say_each_thing_once() {
    let d = scratch("chain");
    fs::create_dir_all(d.join("mine")).unwrap();
    fs::write(
        d.join("mine/x.toml"),
        "name = \"x\"\ntitle = \"X\"\nn = [10]\nseeds = 1\nset = [\"sim.duration_s=2\"]\n[[series]]\nlabel = \"A\"\nset = [\"swarm.colour=red\"]\n[[plot]]\nfile = \"x\"\nkind = \"sweep\"\ny = [\"collisions\"]\n",
    )
    .unwrap();
    let o = binc(&["reproduce", "x", "--experiments", "mine", "--out", "never"], &d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("swarm.colour").count(), 1, "{err}");
    assert_no_repeats(&err);
    // A reproduction directory whose runs/ is a file: an I/O error, once.
    fs::write(
        d.join("mine/x.toml"),
        fs::read_to_string(d.join("mine/x.toml")).unwrap().replace("set = [\"swarm.colour=red\"]\n", ""),
    )
    .unwrap();
    fs::create_dir_all(d.join("q")).unwrap();
    fs::write(d.join("q/.binc-reproduction"), "").unwrap();
    fs::write(d.join("q/runs"), "not a directory").unwrap();
    let o = binc(&["reproduce", "x", "--experiments", "mine", "--out", "q", "--quiet"], &d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_no_repeats(&err);
}

fn tiny(name: &str, kind: &str, y: &str) -> String {
    format!(
        "name = \"{name}\"\ntitle = \"Tiny {name}\"\nn = [10]\nseeds = 1\nset = [\"sim.duration_s=2\", \"swarm.area_side_m=300\"]\n[[series]]\nlabel = \"A\"\n[[plot]]\nfile = \"p\"\nkind = \"{kind}\"\ny = [\"{y}\"]\n"
    )
}

#[test]
fn plot_values_are_checked_before_any_run_and_name_the_users_file() {
    let d = scratch("typo");
    fs::create_dir_all(d.join("mine")).unwrap();
    for (kind, y) in [("time", "mean_degre"), ("sweep", "colisions")] {
        // Named like a built-in experiment: the message must name the copy.
        fs::write(d.join("mine/variance.toml"), tiny("variance", kind, y)).unwrap();
        let o = binc(&["reproduce", "variance", "--experiments", "mine", "--out", "q", "--quiet"], &d);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("mine/variance.toml") && err.contains(y), "{err}");
        assert!(!d.join("q").exists(), "{kind}: nothing is written before the check");
    }
}

#[test]
fn the_report_covers_every_experiment_with_outputs() {
    let d = scratch("report");
    fs::create_dir_all(d.join("mine")).unwrap();
    fs::write(d.join("mine/one.toml"), tiny("one", "sweep", "collisions")).unwrap();
    fs::write(d.join("mine/two.toml"), tiny("two", "time", "mean_degree")).unwrap();
    for names in [&["one", "two"][..], &["one"][..]] {
        let mut args = vec!["reproduce", "--experiments", "mine", "--out", "q", "--quiet"];
        args.extend_from_slice(names);
        let o = binc(&args, &d);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let md = fs::read_to_string(d.join("q/report.md")).unwrap();
        assert!(md.contains("Tiny one") && md.contains("Tiny two"), "{names:?}: {md}");
    }
}

/// Every file of an experiment's aggregate directory: name -> bytes.
fn aggregate(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv" || x == "svg"))
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), fs::read(&p).unwrap()))
        .collect()
}

#[test]
fn shards_make_the_same_aggregates_as_one_local_run_and_missing_names_the_rest() {
    let d = scratch("shards");
    let exp = ["reproduce", "radial", "obstacle", "--quick", "--quiet"];
    let with = |out: &str, extra: &[&str]| {
        let mut a = exp.to_vec();
        a.extend(["--out", out]);
        a.extend(extra);
        binc(&a, &d)
    };
    // Shards 0 and 2 of 3 only: the scripts for the missing ones hold shard 1.
    for i in [0, 2] {
        let o = with("sharded", &["--shard", &format!("{i}/3")]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).starts_with(&format!("shard {i}/3: ")));
    }
    assert!(!d.join("sharded/report.html").exists(), "a shard does not aggregate");
    let o = with("sharded", &["--slurm", "jobs", "--shards", "3", "--missing"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let array = fs::read_to_string(d.join("jobs/array.sbatch")).unwrap();
    assert!(array.lines().any(|l| l == "#SBATCH --array=1"), "{array}");
    let o = with("sharded", &["--shard", "1/3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = with("sharded", &["--slurm", "jobs", "--shards", "3", "--missing"]);
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("every run is finished"), "{o:?}");
    // Collecting runs nothing more; the aggregates equal a local run's.
    let mut collect = exp.to_vec();
    collect.retain(|a| *a != "--quiet");
    collect.extend(["--out", "sharded"]);
    let o = binc(&collect, &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("0 to run"), "{}", String::from_utf8_lossy(&o.stderr));
    let o = with("local", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for e in ["radial", "obstacle"] {
        let (a, b) = (aggregate(&d.join("sharded").join(e)), aggregate(&d.join("local").join(e)));
        assert!(a.len() >= 3 && a.keys().eq(b.keys()), "{e}: {:?} / {:?}", a.keys(), b.keys());
        for (name, bytes) in &a {
            assert!(bytes == &b[name], "{e}/{name} differs between the sharded and the local reproduction");
        }
    }
    // Bad shards are refused with the flag named.
    for bad in ["3/3", "x"] {
        let o = with("sharded", &["--shard", bad]);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains(&format!("--shard {bad}: must be I/K")));
    }
}
