//! `binc reproduce`: the paper's evaluation, locally, in shards, or as the
//! scripts of a Slurm job array.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::args::{BadArgument, count, handle_interrupts, memory_limit, plural, show};

#[derive(Args)]
pub(crate) struct ReproduceArgs {
    /// Experiments to run: overhead, layers, switches, clusters, radial,
    /// variance, obstacle, faults, codesign, or all (default), or your own
    /// from --experiments.
    names: Vec<String>,
    /// Small swarms, few seeds, short runs: a smoke test of the pipeline.
    #[arg(long)]
    quick: bool,
    /// Runs at a time (default: all cores). Results do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// Where runs, tables, figures and the report go.
    #[arg(long, default_value = "reproduction")]
    out: PathBuf,
    /// A directory of experiment files that replace or join the built-in
    /// ones (same name: replaces). Default: ./experiments if it exists.
    #[arg(long)]
    experiments: Option<PathBuf>,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
    /// Refuse a run predicted to need more memory than this, MB (default:
    /// the memory available now, MemAvailable in /proc/meminfo).
    #[arg(long, value_name = "MB")]
    max_memory_mb: Option<f64>,
    /// Run only shard I of K (from 0) of the distinct runs, in run-id
    /// order, and stop without aggregating: for job arrays.
    #[arg(long, value_name = "I/K", conflicts_with = "slurm")]
    shard: Option<String>,
    #[command(flatten)]
    slurm: SlurmArgs,
}

/// `binc reproduce --slurm DIR`: scripts for a Slurm job array.
#[derive(Args)]
struct SlurmArgs {
    /// Write DIR/array.sbatch (a job array, one shard per task),
    /// DIR/collect.sbatch (aggregates once every task has ended well) and
    /// DIR/submit.sh (submits both) instead of running.
    #[arg(long, value_name = "DIR")]
    slurm: Option<PathBuf>,
    /// With --slurm: array tasks (shards). Default 8, or fewer with fewer runs.
    #[arg(long, value_name = "K", requires = "slurm")]
    shards: Option<usize>,
    /// With --slurm: only the shards that hold unfinished runs (after failed
    /// or cancelled tasks). Use the --shards of the first submission.
    #[arg(long, requires = "slurm")]
    missing: bool,
    /// With --slurm: the partition.
    #[arg(long, requires = "slurm")]
    partition: Option<String>,
    /// With --slurm: each task's time limit, in Slurm's format (e.g. 2:00:00).
    #[arg(long, value_name = "TIME", requires = "slurm")]
    time: Option<String>,
    /// With --slurm: CPUs per task; each task runs that many runs at a time.
    /// Default 1.
    #[arg(long, value_name = "C", requires = "slurm")]
    cpus_per_task: Option<usize>,
    /// With --slurm: at most this many tasks at once.
    #[arg(long, value_name = "M", requires = "slurm")]
    array_throttle: Option<usize>,
}

pub(crate) fn reproduce(a: ReproduceArgs) -> Result<()> {
    let jobs = count("--jobs", a.jobs)?.unwrap_or_else(rayon::current_num_threads);
    let out =
        if a.quick && a.out == Path::new("reproduction") { PathBuf::from("reproduction-quick") } else { a.out.clone() };
    binc_repro::check_out(&out)?;
    if let Some(dir) = a.slurm.slurm.as_deref().filter(|d| d.exists() && !d.is_dir()) {
        return Err(BadArgument(format!(
            "--slurm {}: is a file; --slurm takes a directory for the job scripts (new, or one written before)",
            dir.display()
        ))
        .into());
    }
    let default_dir = Path::new("experiments");
    let dir = a.experiments.as_deref().or_else(|| default_dir.is_dir().then_some(default_dir));
    let all = binc_repro::load_experiments(dir)?;
    let chosen = binc_repro::select(all.clone(), &a.names)?;
    let full = binc_repro::Plan::new(chosen, a.quick)?;
    binc_repro::check_plots(&full)?;
    if let Some(dir) = &a.slurm.slurm {
        return slurm_scripts(&a, dir, &out, &full);
    }
    let shard = a.shard.as_deref().map(binc_repro::Shard::parse).transpose().map_err(BadArgument)?;
    let plan = match shard {
        Some(s) => full.shard(s),
        None => full,
    };
    binc_repro::check_memory(&plan, &out, jobs, memory_limit(a.max_memory_mb)?)?;
    handle_interrupts()?;
    binc_repro::prepare_out(&out)?;
    let todo = plan.runs.keys().filter(|id| !binc_repro::runs::finished(&out, id)).count();
    if !a.quiet {
        eprintln!(
            "{} distinct {}, {} already finished, {todo} to run on {jobs} {}",
            plan.runs.len(),
            plural(plan.runs.len(), "run"),
            plan.runs.len() - todo,
            plural(jobs, "thread")
        );
    }
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(todo as u64), ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} runs, eta {eta}")
            .expect("valid template"),
    );
    show(&bar);
    let start = Instant::now();
    binc_repro::execute(&plan, &out, jobs, &|done, _| bar.set_position(done as u64))?;
    bar.finish_and_clear();
    if let Some(s) = shard {
        // The figures need every shard's runs: `binc reproduce` without
        // --shard aggregates once they are all finished.
        println!(
            "shard {}/{}: {} {} finished in {:.0} s under {}",
            s.index,
            s.count,
            plan.runs.len(),
            plural(plan.runs.len(), "run"),
            start.elapsed().as_secs_f64(),
            out.display()
        );
        return Ok(());
    }
    // The report covers the experiments made now and every other one whose
    // outputs are complete in `out` (made by an earlier invocation).
    let mut results = Vec::new();
    for e in all {
        if let Some((e, refs)) = plan.experiments.iter().find(|(x, _)| x.name == e.name) {
            results.push(binc_repro::analyse(e, refs, &plan.runs, &out, &out.join(&e.name))?);
            continue;
        }
        if !out.join(&e.name).join("runs.csv").is_file() {
            continue;
        }
        let Ok(other) = binc_repro::Plan::new(vec![e], a.quick) else { continue };
        let (e, refs) = &other.experiments[0];
        if refs.iter().all(|r| binc_repro::runs::finished(&out, &r.id)) {
            results.push(binc_repro::analyse(e, refs, &other.runs, &out, &out.join(&e.name))?);
        }
    }
    binc_repro::report::write(&out, &results, a.quick)?;
    println!(
        "{} {} in {:.0} s: {}",
        results.len(),
        plural(results.len(), "experiment"),
        start.elapsed().as_secs_f64(),
        out.join("report.html").display()
    );
    Ok(())
}

/// `binc reproduce ... --slurm DIR`: writes the job array's scripts.
fn slurm_scripts(a: &ReproduceArgs, dir: &Path, out: &Path, plan: &binc_repro::Plan) -> Result<()> {
    let runs = plan.runs.len();
    let shards = match a.slurm.shards {
        Some(0) => return Err(BadArgument("--shards 0: must be at least 1".into()).into()),
        Some(k) => k,
        None => runs.clamp(1, 8),
    };
    for (flag, v) in [("--cpus-per-task", a.slurm.cpus_per_task), ("--array-throttle", a.slurm.array_throttle)] {
        if v == Some(0) {
            return Err(BadArgument(format!("{flag} 0: must be at least 1")).into());
        }
    }
    let cpus = a.slurm.cpus_per_task.unwrap_or(1);
    let tasks: Vec<usize> = if a.slurm.missing { plan.unfinished_shards(out, shards) } else { (0..shards).collect() };
    if tasks.is_empty() {
        println!("every run is finished in {}: `binc reproduce` without --slurm aggregates them", out.display());
        return Ok(());
    }
    let mut args = vec!["reproduce".to_string()];
    args.extend(a.names.iter().cloned());
    if a.quick {
        args.push("--quick".into());
    }
    args.extend(["--out".to_string(), out.display().to_string()]);
    if let Some(e) = &a.experiments {
        args.extend(["--experiments".to_string(), e.display().to_string()]);
    }
    if let Some(mb) = a.max_memory_mb {
        args.extend(["--max-memory-mb".to_string(), mb.to_string()]);
    }
    let inv = binc_repro::slurm::Invocation {
        binc: std::env::current_exe().context("finding the binc executable")?,
        args,
        chdir: std::env::current_dir().context("finding the working directory")?,
    };
    let o = binc_repro::slurm::SlurmOptions {
        shards,
        partition: a.slurm.partition.clone(),
        time: a.slurm.time.clone(),
        cpus_per_task: cpus,
        throttle: a.slurm.array_throttle,
    };
    let submit = binc_repro::slurm::write_scripts(dir, &o, &inv, &tasks)?;
    println!(
        "{runs} distinct {} in {shards} {}, {} to submit: sh {}",
        plural(runs, "run"),
        plural(shards, "shard"),
        tasks.len(),
        submit.display()
    );
    Ok(())
}
