//! `binc reproduce --slurm DIR`: the scripts that run a reproduction as a
//! Slurm job array. Each array task runs one shard of the planned runs
//! (`--shard I/K`) into the same output directory, named runs and all, as a
//! local reproduction; a collect job, started once every task has ended
//! well, runs `binc reproduce` without a shard, which finds every run
//! finished and only aggregates. Only a shared filesystem is assumed: no
//! daemon of binc's own, no network between tasks.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use crate::{ReproError, io_err};

/// What the scripts ask Slurm for.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlurmOptions {
    /// Array tasks (shards). Default: 8, or fewer when there are fewer runs.
    pub shards: usize,
    /// `--partition`, if given.
    pub partition: Option<String>,
    /// `--time` of each task, if given (Slurm's formats, such as `2:00:00`).
    pub time: Option<String>,
    /// `--cpus-per-task`: each task runs this many runs at a time.
    pub cpus_per_task: usize,
    /// At most this many tasks at once (`--array=...%M`), if given.
    pub throttle: Option<usize>,
}

/// The `binc reproduce` command every script runs, without `--shard`,
/// `--jobs` or `--quiet`: the binary, its arguments, and the directory to
/// run it from.
#[derive(Debug, Clone, PartialEq)]
pub struct Invocation {
    /// The binc executable (absolute).
    pub binc: PathBuf,
    /// `reproduce` and its arguments.
    pub args: Vec<String>,
    /// The working directory of the local invocation (absolute), so that
    /// relative paths mean the same on the cluster.
    pub chdir: PathBuf,
}

/// `s` quoted for a POSIX shell.
fn quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:,%+@".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

fn command(inv: &Invocation, extra: &[&str]) -> String {
    let mut c = quote(&inv.binc.to_string_lossy());
    for a in inv.args.iter().map(String::as_str).chain(extra.iter().copied()) {
        c.push(' ');
        c.push_str(&if a.contains('$') { format!("\"{a}\"") } else { quote(a) });
    }
    c
}

/// `--array` of the tasks: ranges of consecutive indices, then the
/// throttle.
fn array_spec(tasks: &[usize], throttle: Option<usize>) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut k = 0;
    while k < tasks.len() {
        let start = tasks[k];
        while k + 1 < tasks.len() && tasks[k + 1] == tasks[k] + 1 {
            k += 1;
        }
        parts.push(if tasks[k] == start { start.to_string() } else { format!("{start}-{}", tasks[k]) });
        k += 1;
    }
    let mut s = parts.join(",");
    if let Some(m) = throttle {
        let _ = write!(s, "%{m}");
    }
    s
}

fn header(name: &str, o: &SlurmOptions, chdir: &Path, log: &Path) -> String {
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(s, "#SBATCH --job-name={}", quote(name));
    let _ = writeln!(s, "#SBATCH --chdir={}", quote(&chdir.to_string_lossy()));
    let _ = writeln!(s, "#SBATCH --output={}", quote(&log.to_string_lossy()));
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", o.cpus_per_task.max(1));
    if let Some(p) = &o.partition {
        let _ = writeln!(s, "#SBATCH --partition={}", quote(p));
    }
    if let Some(t) = &o.time {
        let _ = writeln!(s, "#SBATCH --time={}", quote(t));
    }
    s
}

/// Writes `dir/array.sbatch` (the tasks `tasks` of `o.shards`),
/// `dir/collect.sbatch` and `dir/submit.sh`, which submits the array and
/// the collect job depending on it (`afterok`). Returns submit.sh's path.
pub fn write_scripts(dir: &Path, o: &SlurmOptions, inv: &Invocation, tasks: &[usize]) -> Result<PathBuf, ReproError> {
    let dir = if dir.is_absolute() { dir.to_path_buf() } else { inv.chdir.join(dir) };
    let logs = dir.join("logs");
    fs::create_dir_all(&logs).map_err(io_err(&logs))?;
    let k = o.shards;
    let jobs = "${SLURM_CPUS_PER_TASK:-1}";

    let mut array = header("binc-reproduce", o, &inv.chdir, &logs.join("shard-%a.out"));
    let _ = writeln!(array, "#SBATCH --array={}", array_spec(tasks, o.throttle));
    array.push_str("set -euo pipefail\n");
    let shard = format!("$SLURM_ARRAY_TASK_ID/{k}");
    let _ = writeln!(array, "exec {}", command(inv, &["--shard", &shard, "--jobs", jobs, "--quiet"]));

    let mut collect = header("binc-reproduce-collect", o, &inv.chdir, &logs.join("collect.out"));
    collect.push_str("set -euo pipefail\n");
    let _ = writeln!(collect, "exec {}", command(inv, &["--jobs", jobs, "--quiet"]));

    let a = dir.join("array.sbatch");
    let c = dir.join("collect.sbatch");
    let mut submit = String::from(
        "#!/bin/sh\n# Submits the shards as a job array, then the collect job once they all end well.\nset -e\n",
    );
    let _ = writeln!(submit, "array=$(sbatch --parsable {})", quote(&a.to_string_lossy()));
    submit.push_str("array=${array%%;*}\n");
    let _ = writeln!(
        submit,
        "collect=$(sbatch --parsable --dependency=afterok:\"$array\" {})",
        quote(&c.to_string_lossy())
    );
    submit.push_str("echo \"array job $array, collect job ${collect%%;*}\"\n");
    let s = dir.join("submit.sh");
    for (path, text) in [(&a, &array), (&c, &collect), (&s, &submit)] {
        fs::write(path, text).map_err(io_err(path))?;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        for p in [&a, &c, &s] {
            fs::set_permissions(p, fs::Permissions::from_mode(0o755)).map_err(io_err(p))?;
        }
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_specs_join_consecutive_tasks() {
        assert_eq!(array_spec(&[0, 1, 2, 3], None), "0-3");
        assert_eq!(array_spec(&[1, 3, 4, 5, 7], Some(2)), "1,3-5,7%2");
        assert_eq!(array_spec(&[2], None), "2");
    }

    #[test]
    fn arguments_are_quoted_for_the_shell() {
        assert_eq!(quote("all"), "all");
        assert_eq!(quote("my runs"), "'my runs'");
        assert_eq!(quote("it's"), "'it'\\''s'");
        assert_eq!(quote(""), "''");
    }

    #[test]
    fn the_scripts_run_each_shard_and_collect_after_them() {
        let dir = std::env::temp_dir().join(format!("binc-slurm-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let inv = Invocation {
            binc: "/opt/binc/bin/binc".into(),
            args: ["reproduce", "all", "--quick", "--out", "my out"].map(String::from).to_vec(),
            chdir: "/home/me/study".into(),
        };
        let o = SlurmOptions {
            shards: 4,
            partition: Some("short".into()),
            time: Some("1:00:00".into()),
            cpus_per_task: 2,
            throttle: Some(3),
        };
        let submit = write_scripts(&dir, &o, &inv, &[0, 1, 2, 3]).unwrap();
        let array = fs::read_to_string(dir.join("array.sbatch")).unwrap();
        for line in [
            "#SBATCH --array=0-3%3",
            "#SBATCH --partition=short",
            "#SBATCH --time=1:00:00",
            "#SBATCH --cpus-per-task=2",
            "#SBATCH --chdir=/home/me/study",
            "exec /opt/binc/bin/binc reproduce all --quick --out 'my out' --shard \"$SLURM_ARRAY_TASK_ID/4\" --jobs \"${SLURM_CPUS_PER_TASK:-1}\" --quiet",
        ] {
            assert!(array.lines().any(|l| l == line), "{line} not in\n{array}");
        }
        let collect = fs::read_to_string(dir.join("collect.sbatch")).unwrap();
        assert!(!collect.contains("--shard") && !collect.contains("--array"), "{collect}");
        assert!(collect.contains("reproduce all --quick --out 'my out' --jobs"), "{collect}");
        let submit = fs::read_to_string(submit).unwrap();
        assert!(submit.contains("--dependency=afterok:\"$array\""), "{submit}");
        let _ = fs::remove_dir_all(&dir);
    }
}
