//! `binc reproduce --slurm` on a real Slurm cluster: the single-node one
//! of tools/slurm/local-cluster.sh (`SLURM_CONF` names it). Ignored by
//! plain `cargo test`; `.ci/run` starts the cluster, runs this, and stops
//! it.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn run(cmd: &str, args: &[&str], cwd: &Path) -> Output {
    let o = Command::new(cmd).args(args).current_dir(cwd).output().unwrap_or_else(|e| panic!("{cmd}: {e}"));
    assert!(
        o.status.success(),
        "{cmd} {args:?}: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn binc(args: &[&str], cwd: &Path) -> Output {
    run(env!("CARGO_BIN_EXE_binc"), args, cwd)
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A job's state, as `scontrol show job` gives it (each array task's for an
/// array).
fn states(job: &str, cwd: &Path) -> Vec<String> {
    let o = run("scontrol", &["show", "job", job], cwd);
    stdout(&o).split_whitespace().filter_map(|w| w.strip_prefix("JobState=")).map(String::from).collect()
}

/// Waits until every task of `job` has ended; returns their states.
fn wait(job: &str, cwd: &Path, limit: Duration) -> Vec<String> {
    let start = Instant::now();
    loop {
        let s = states(job, cwd);
        let ended = |x: &String| {
            ["COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY"].contains(&x.as_str())
        };
        if !s.is_empty() && s.iter().all(ended) {
            return s;
        }
        assert!(start.elapsed() < limit, "job {job} still {s:?} after {limit:?}");
        std::thread::sleep(Duration::from_millis(500));
    }
}

/// Every aggregate file (CSV and SVG) of every experiment directory of
/// `out`: path -> bytes.
fn aggregates(out: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    for e in fs::read_dir(out).unwrap().map(|e| e.unwrap().path()).filter(|p| p.is_dir()) {
        if e.file_name().is_some_and(|n| n == "runs") {
            continue;
        }
        for f in fs::read_dir(&e).unwrap().map(|f| f.unwrap().path()) {
            if f.extension().is_some_and(|x| x == "csv" || x == "svg") {
                files.insert(f.strip_prefix(out).unwrap().to_path_buf(), fs::read(&f).unwrap());
            }
        }
    }
    files
}

/// The ids `submit.sh` printed: (array, collect).
fn submitted(o: &Output) -> (String, String) {
    let text = stdout(o);
    let w: Vec<&str> = text.split_whitespace().collect();
    let after = |k: &str| w.iter().position(|x| *x == k).map(|i| w[i + 2].trim_end_matches(',').to_string());
    (after("array").expect("array job id"), after("collect").expect("collect job id"))
}

#[test]
#[ignore = "needs a Slurm cluster (SLURM_CONF); .ci/run starts one"]
fn a_reproduction_through_a_slurm_job_array_equals_a_local_one_and_missing_shards_recover() {
    assert!(std::env::var("SLURM_CONF").is_ok(), "start tools/slurm/local-cluster.sh and export SLURM_CONF");
    let d = std::env::temp_dir().join(format!("binc-slurm-{}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    let limit = Duration::from_secs(900);

    // The local runner, for the reference and its wall time.
    let start = Instant::now();
    binc(&["reproduce", "all", "--quick", "--quiet", "--out", "local"], &d);
    let local_s = start.elapsed().as_secs_f64();

    // Four shards, one at a time; the third is cancelled before it starts,
    // so the collect job can never run.
    let start = Instant::now();
    let args = ["reproduce", "all", "--quick", "--out", "cluster", "--slurm", "jobs", "--shards", "4"];
    let o = binc(&[&args[..], &["--array-throttle", "1", "--cpus-per-task", "2"]].concat(), &d);
    assert!(stdout(&o).contains("4 to submit"), "{}", stdout(&o));
    let (array, collect) = submitted(&run("sh", &["jobs/submit.sh"], &d));
    run("scancel", &[&format!("{array}_2")], &d);
    let ended = wait(&array, &d, limit);
    // (Slurm lists a task cancelled while pending as CANCELLED, or not at all.)
    assert_eq!(ended.iter().filter(|s| *s == "COMPLETED").count(), 3, "{ended:?}");
    assert!(ended.iter().all(|s| s == "COMPLETED" || s == "CANCELLED"), "{ended:?}");
    assert!(!d.join("cluster/report.html").exists(), "no aggregation while a shard is missing");
    let pending = stdout(&run("scontrol", &["show", "job", &collect], &d));
    assert!(pending.contains("JobState=PENDING") && pending.contains("Dependency"), "{pending}");
    run("scancel", &[&collect], &d);

    // --missing submits shard 2 alone, and the collect job after it.
    let o = binc(&[&args[..], &["--missing", "--cpus-per-task", "2"]].concat(), &d);
    assert!(stdout(&o).contains("1 to submit"), "{}", stdout(&o));
    let script = fs::read_to_string(d.join("jobs/array.sbatch")).unwrap();
    assert!(script.lines().any(|l| l == "#SBATCH --array=2"), "{script}");
    let (array, collect) = submitted(&run("sh", &["jobs/submit.sh"], &d));
    assert_eq!(wait(&array, &d, limit), ["COMPLETED"]);
    assert_eq!(wait(&collect, &d, limit), ["COMPLETED"]);
    let cluster_s = start.elapsed().as_secs_f64();
    let log = fs::read_to_string(d.join("jobs/logs/collect.out")).unwrap();
    assert!(log.contains("experiments in"), "{log}");

    let (a, b) = (aggregates(&d.join("local")), aggregates(&d.join("cluster")));
    assert!(a.len() > 20, "{} aggregate files", a.len());
    assert!(a.keys().eq(b.keys()), "{:?}\n{:?}", a.keys(), b.keys());
    for (f, bytes) in &a {
        assert!(bytes == &b[f], "{} differs between the local and the Slurm reproduction", f.display());
    }
    println!(
        "binc reproduce all --quick: {local_s:.1} s locally, {cluster_s:.1} s through the single-node Slurm cluster \
         (4 shards one at a time, 2 CPUs each, one cancelled and resubmitted with --missing)"
    );
}
