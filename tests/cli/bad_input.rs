//! The `binc` command line refusing bad input: one line, exit status 2,
//! nothing written.

use std::fs;
use std::process::Output;

use super::{SMALL, binc, hidden, scratch};

/// Each case: arguments, files to create, and text the error must contain.
#[test]
fn bad_input_exits_2_with_one_line_and_writes_nothing() {
    let d = scratch("bad");
    fs::write(d.join("syntax.toml"), "[swarm\nn = 3\n").unwrap();
    fs::write(d.join("unknown.toml"), "[swarm]\nnodes = 3\n").unwrap();
    fs::write(d.join("positions.csv"), "0,0\n10,abc\n").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--set", "swarm.colour=red"], "swarm.colour"),
        (&["--set", "swarm.n=many"], "swarm.n"),
        (&["--set", "swarm.n=0"], "swarm.n"),
        (&["--set", "sim.dt_s=-1"], "sim.dt_s"),
        (&["--set", "radio.short.model=laser"], "radio.short.model"),
        (&["--set", "network.protocol=carrier-pigeon"], "network.protocol"),
        (&["--set", "swarm.n"], "KEY=VALUE"),
        (&["--scenario", "moon"], "scenario"),
        (&["missing.toml"], "missing.toml"),
        (&["syntax.toml"], "syntax.toml:1"),
        (&["unknown.toml"], "swarm.nodes"),
        (&["--set", "swarm.positions_file=positions.csv", "--set", "swarm.n=2"], "positions.csv:2"),
        (&["--set", "swarm.positions_file=nowhere.csv"], "nowhere.csv"),
        (&["--set", "control.algorithm=binc", "--set", "network.protocol=olsr"], "control.algorithm"),
        (&["--set", "control.algorithm=flocking"], "control.algorithm"),
        (&["--set", "control.pigeon.follow_levels=0"], "control.pigeon.follow_levels"),
        (&["--set", "output.links_interval_s=-1"], "output.links_interval_s"),
        (
            &["--set", "output.links_interval_s=10", "--set", "output.trajectory_interval_s=0"],
            "output.links_interval_s",
        ),
        (&["--view", "--set", "output.trajectory_interval_s=0"], "output.trajectory_interval_s"),
        // Usage errors of the command line itself, one line as well.
        (&["--forse"], "unexpected argument '--forse' found"),
        (&["--max-memory-mb", "lots"], "'lots' for '--max-memory-mb <MB>'"),
        (&["a.toml", "b.toml"], "unexpected argument 'b.toml'"),
    ];
    for (args, needle) in cases {
        let mut all = vec!["run", "--quiet", "--out", "never"];
        all.extend_from_slice(args);
        let o = binc(&all, &d);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: one line, got {err}");
        assert!(err.contains(needle), "{args:?}: `{needle}` not in {err}");
        assert!(!d.join("never").exists(), "{args:?} created the output directory");
    }
    assert!(!d.join("runs").exists());
    for (args, needle) in [
        (&["fly"][..], "unrecognized subcommand 'fly'"),
        (&["--threads", "x", "run"], "'x' for '--threads <THREADS>'"),
        (&["scenario", "print", "a", "b"], "unexpected argument 'b'"),
        (&["bench", "--n", "ten"], "'ten' for '--n"),
    ] {
        let o = binc(args, &d);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: one line, got {err}");
        assert!(err.starts_with("error: ") && err.contains(needle), "{args:?}: `{needle}` not in {err}");
    }
}

pub(crate) fn assert_bad_input(o: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line, got {err}");
    assert!(err.contains(needle), "`{needle}` not in {err}");
}

#[test]
fn output_paths_are_checked_before_anything_runs() {
    let d = scratch("paths");
    fs::write(d.join("afile"), "keep").unwrap();
    fs::create_dir(d.join("adir")).unwrap();
    // A long run: the checks must come before it.
    let long = ["--set", "sim.duration_s=100000"];
    let cases: &[(&[&str], &str)] = &[
        (&["--out", "afile"], "afile"),
        (&["--out", "afile/x"], "afile"),
        (&["--out", "."], "--out"),
        (&["--out", "o", "--pcap", "adir"], "adir"),
        (&["--out", "o", "--pcap", "afile/x.pcap"], "afile"),
    ];
    for (args, needle) in cases {
        let mut all = vec!["run", "--quiet"];
        all.extend_from_slice(args);
        all.extend_from_slice(SMALL);
        all.extend_from_slice(&long);
        let o = binc(&all, &d);
        assert_bad_input(&o, needle);
        assert_eq!(fs::read_to_string(d.join("afile")).unwrap(), "keep", "{args:?}");
        assert!(!d.join("o").exists() && !d.join("runs").exists(), "{args:?}");
        assert!(hidden(&d).is_empty(), "{args:?}: {:?}", hidden(&d));
        assert_eq!(fs::read_dir(d.join("adir")).unwrap().count(), 0, "{args:?}");
    }
}

#[test]
fn thread_and_job_counts_are_bounded() {
    let d = scratch("threads");
    for (args, needle) in [
        (&["--threads", "0", "run", "--out", "o"][..], "--threads"),
        (&["--threads", "100000", "run", "--out", "o"][..], "--threads"),
        (&["reproduce", "--quick", "--jobs", "0", "--out", "o"][..], "--jobs"),
        (&["reproduce", "--quick", "--jobs", "5000", "--out", "o"][..], "--jobs"),
    ] {
        let o = binc(args, &d);
        assert_bad_input(&o, needle);
        assert!(String::from_utf8_lossy(&o.stderr).contains("1024"), "{args:?}: names the bound");
        assert!(!d.join("o").exists(), "{args:?}");
    }
}

#[test]
fn linked_keys_name_the_key_set_and_the_rule() {
    let d = scratch("linked");
    let cases: &[(&[&str], &[&str], &str)] = &[
        // (arguments, texts the one line must contain, text it must not)
        (&["--set", "swarm.v_max_mps=0"], &["swarm.v_max_mps"], "between 0 and 0"),
        (&["--set", "swarm.v_max_mps=5"], &["swarm.v_max_mps", "swarm.initial_speed_mps"], "between 0 and 5"),
        (&["--set", "swarm.initial_speed_mps=30"], &["swarm.initial_speed_mps", "swarm.v_max_mps"], "@"),
        (&["--set", "sim.duration_s=5", "--set", "sim.dt_s=0.3"], &["sim.duration_s", "sim.dt_s"], "@"),
        (&["--set", "sim.duration_s=20.05"], &["sim.duration_s", "sim.dt_s"], "@"),
    ];
    for (args, needles, not) in cases {
        let mut all = vec!["run", "--quiet", "--out", "never"];
        all.extend_from_slice(args);
        let o = binc(&all, &d);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        for n in *needles {
            assert!(err.contains(n), "{args:?}: `{n}` not in {err}");
        }
        assert!(!err.contains(not), "{args:?}: {err}");
        assert!(err.starts_with(&format!("error: config key `{}`", needles[0])), "{args:?}: blames {err}");
    }
    assert!(!d.join("never").exists());
}

#[test]
fn a_scenario_flag_the_file_contradicts_is_warned_about() {
    let d = scratch("flag");
    let o = binc(&["scenario", "print", "straight"], &d);
    fs::write(d.join("my.toml"), o.stdout).unwrap();
    let mut args = vec!["run", "--quiet", "--out", "o", "my.toml", "--scenario", "obstacle"];
    args.extend_from_slice(SMALL);
    let o = binc(&args, &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning") && err.contains("--scenario obstacle") && err.contains("obstacle.enabled"),
        "{err}"
    );
    assert!(err.contains("my.toml"), "{err}");
    // No warning when they agree.
    let mut args = vec!["run", "--quiet", "--out", "p", "my.toml", "--scenario", "straight"];
    args.extend_from_slice(SMALL);
    let o = binc(&args, &d);
    assert!(o.stderr.is_empty(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_run_predicted_not_to_fit_in_memory_is_refused_up_front() {
    let d = scratch("memory");
    for (args, needle) in [
        (
            &["run", "--quiet", "--out", "o", "--max-memory-mb", "1"][..],
            "config key `swarm.n` = 520: BINC would need about",
        ),
        (&["run", "--out", "o", "--max-memory-mb", "0"][..], "--max-memory-mb 0: must be a positive number"),
        (&["reproduce", "--quick", "--quiet", "--out", "o", "--max-memory-mb", "1"][..], "config key `swarm.n`"),
    ] {
        let o = binc(args, &d);
        assert_bad_input(&o, needle);
        assert!(!d.join("o").exists(), "{args:?} wrote its output directory");
    }
    // The default limit is the machine's available memory: a built-in run fits.
    let o = binc(&["run", "--quiet", "--out", "o", "--set", "sim.duration_s=1"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
