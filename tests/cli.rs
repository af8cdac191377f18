//! The `binc` command as a user meets it: runs, outputs, determinism and
//! bad input.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Bad input: one line, exit status 2, nothing written.
#[path = "cli/bad_input.rs"]
mod bad_input;
use bad_input::assert_bad_input;

fn binc(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_binc")).args(args).current_dir(cwd).output().expect("binc runs")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("binc-cli-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

const SMALL: &[&str] = &["--set", "swarm.n=60", "--set", "sim.duration_s=20", "--set", "swarm.area_side_m=1500"];

fn run_small(dir: &Path, out: &str, extra: &[&str]) -> Output {
    let mut args = vec!["run", "--quiet", "--out", out];
    args.extend_from_slice(SMALL);
    args.extend_from_slice(extra);
    binc(&args, dir)
}

/// summary.json without its one non-deterministic value.
fn summary_without_wall_time(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("wall_time_s").expect("wall_time_s present");
    v
}

#[test]
fn same_seed_same_bytes_whatever_the_thread_count() {
    let d = scratch("det");
    // Every protocol with the MAC (the default); BINC control; flat OLSR
    // on both radios; BINC with three levels; and without a MAC.
    let protocols = ["beacon", "olsr", "binc", "holsr", "clsr"];
    let mut cases: Vec<(&str, &str, &str, &str)> =
        protocols.iter().map(|p| (*p, "boids", "csma", "network.olsr_interfaces=short")).collect();
    cases.extend([
        ("binc", "binc", "csma", "network.olsr_interfaces=short"),
        ("olsr", "boids", "csma", "network.olsr_interfaces=both"),
        ("binc", "binc", "csma", "network.binc_levels=3"),
        ("olsr", "boids", "none", "network.olsr_interfaces=short"),
        ("binc", "binc", "none", "network.olsr_interfaces=short"),
    ]);
    for (protocol, control, mac, iface) in cases {
        let name = format!("{protocol}-{control}-{mac}-{}", iface.rsplit('=').next().unwrap_or_default());
        for (out, threads) in [("a", "1"), ("b", "2")] {
            let out = format!("{name}-{out}");
            let p = format!("network.protocol={protocol}");
            let c = format!("control.algorithm={control}");
            let m = format!("radio.mac={mac}");
            // The MAC cases also run link hysteresis.
            let h = if mac == "csma" { "network.link_hysteresis=on" } else { "network.link_hysteresis=off" };
            let mut args = vec!["--threads", threads, "run", "--quiet", "--out", &out, "--pcap", "x.pcap"];
            args.extend_from_slice(SMALL);
            args.extend_from_slice(&["--set", "swarm.initial_velocity=random", "--set", &p, "--set", &c, "--set", &m]);
            args.extend_from_slice(&["--set", h, "--set", iface]);
            args.extend_from_slice(&[
                "--set",
                "traffic.flows=4",
                "--set",
                "traffic.start_s=5",
                "--dump-routing",
                "--view",
            ]);
            let o = binc(&args, &d);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            fs::rename(d.join("x.pcap"), d.join(&out).join("capture.pcap")).unwrap();
        }
        let (a, b) = (d.join(format!("{name}-a")), d.join(format!("{name}-b")));
        for f in [
            "config.toml",
            "timeseries.csv",
            "trajectories.csv",
            "cluster_events.csv",
            "routes.csv",
            "mpr.csv",
            "capture.pcap",
            "links.csv",
            "view.html",
        ] {
            let x = fs::read(a.join(f)).unwrap();
            assert!(!x.is_empty());
            assert!(x == fs::read(b.join(f)).unwrap(), "{name}: {f} differs between runs");
        }
        assert_eq!(summary_without_wall_time(&a), summary_without_wall_time(&b), "{name}");
    }
    fs::rename(d.join("beacon-boids-csma-short-a"), d.join("a")).unwrap();

    // A different seed gives a different run.
    let o = run_small(&d, "c", &["--set", "seed=2", "--set", "swarm.initial_velocity=random"]);
    assert!(o.status.success());
    assert_ne!(fs::read(d.join("a/trajectories.csv")).unwrap(), fs::read(d.join("c/trajectories.csv")).unwrap());
}

#[test]
fn a_run_writes_every_documented_output() {
    let d = scratch("outputs");
    let o = run_small(&d, "out", &["--scenario", "obstacle"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("outputs: out"));
    let out = d.join("out");
    let s = summary_without_wall_time(&out);
    for key in [
        "n",
        "seed",
        "sim_time_s",
        "mean_degree",
        "largest_component_fraction",
        "overhead_kbps_per_node",
        "packets_lost",
        "packets_lost_by_channel",
        "min_obstacle_distance_m",
        "obstacle_intrusions",
        "collisions",
        "final_velocity_variance",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(s["n"], 60);
    assert_eq!(s["sim_time_s"], 20.0);
    assert!(s["overhead_kbps_per_node"]["total"].as_f64().unwrap() > 0.0);
    // The default run is the co-design: its HELLOs carry the control data.
    assert!(s["overhead_kbps_per_node"]["by_type"]["BINC_HELLO"].as_f64().unwrap() > 0.0);
    assert_eq!((&s["protocol"], &s["control"], &s["data"]["flows"]), (&"binc".into(), &"binc".into(), &20.into()));
    for cause in ["fading", "collision", "half_duplex", "total"] {
        assert!(s["packets_lost"][cause].is_u64(), "packets_lost.{cause}");
        let by = &s["packets_lost_by_channel"];
        let sum = by["short"][cause].as_u64().unwrap() + by["long"][cause].as_u64().unwrap();
        assert_eq!(Some(sum), s["packets_lost"][cause].as_u64(), "the channels add up to packets_lost.{cause}");
    }
    assert!(s["min_obstacle_distance_m"].as_f64().unwrap() > 0.0);

    let mut ts = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let header: Vec<String> = ts.headers().unwrap().iter().map(String::from).collect();
    for col in [
        "time_s",
        "velocity_variance",
        "polarization",
        "mean_degree",
        "components",
        "min_obstacle_distance_m",
        "cumulative_overhead_kbit",
    ] {
        assert!(header.iter().any(|h| h == col), "timeseries.csv lacks {col}");
    }
    assert_eq!(ts.records().count(), 21, "one row per second from 0 to 20 s");
    let traj = fs::read_to_string(out.join("trajectories.csv")).unwrap();
    // Snapshots at 0, 5, 10, 15, 20 s of 60 UAVs, plus the header.
    assert_eq!(traj.lines().count(), 1 + 5 * 60);

    // config.toml reruns the same configuration.
    let o = binc(&["run", "--quiet", "--out", "again", "out/config.toml"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(fs::read(d.join("again/timeseries.csv")).unwrap(), fs::read(out.join("timeseries.csv")).unwrap());

    // No temporary directory is left behind.
    let leftovers: Vec<_> = fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn scenario_print_is_a_complete_runnable_file() {
    let d = scratch("print");
    for name in ["straight", "obstacle"] {
        let o = binc(&["scenario", "print", name], &d);
        assert!(o.status.success());
        let text = String::from_utf8(o.stdout).unwrap();
        for key in [
            "seed",
            "[sim]",
            "duration_s",
            "dt_s",
            "[swarm]",
            "positions_file",
            "mobility",
            "[radio.short]",
            "[radio.long]",
            "model",
            "range_m",
            "[network]",
            "protocol",
            "[control]",
            "algorithm",
            "[control.pigeon]",
            "[control.starling]",
        ] {
            assert!(text.contains(key), "{name}: no {key}");
        }
        fs::write(d.join(format!("{name}.toml")), &text).unwrap();
    }
    let o = binc(
        &["run", "--quiet", "--out", "o", "obstacle.toml", "--set", "swarm.n=20", "--set", "sim.duration_s=2"],
        &d,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(fs::read_to_string(d.join("o/config.toml")).unwrap().contains("scenario = \"obstacle\""));
}

#[test]
fn positions_file_and_static_mode_keep_nodes_in_place() {
    let d = scratch("static");
    fs::write(d.join("p.csv"), "x,y\n0,0\n150,0\n300,0\n").unwrap();
    let o = binc(
        &[
            "run",
            "--quiet",
            "--out",
            "o",
            "--set",
            "swarm.positions_file=p.csv",
            "--set",
            "swarm.n=3",
            "--set",
            "swarm.mobility=static",
            "--set",
            "sim.duration_s=10",
            "--set",
            "radio.short.model=disk",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let traj = fs::read_to_string(d.join("o/trajectories.csv")).unwrap();
    let last: Vec<&str> = traj.lines().rev().take(3).collect();
    assert!(last.iter().any(|l| l.starts_with("10,1,150.000,0.000,")), "{last:?}");
    let s = summary_without_wall_time(&d.join("o"));
    // A chain 0-1-2 with 150 m spacing: mean degree 4/3, one component.
    assert!((s["final_mean_degree"].as_f64().unwrap() - 4.0 / 3.0).abs() < 1e-12);
    assert_eq!(s["final_components"], 1);
}

/// Names in `dir` that start with a dot: temporary or old directories.
fn hidden(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect()
}

#[test]
fn out_on_a_directory_binc_did_not_write_keeps_every_file() {
    let d = scratch("foreign");
    fs::create_dir_all(d.join("results/sub")).unwrap();
    fs::write(d.join("results/sub/k"), "x").unwrap();
    fs::write(d.join("results/notes.txt"), "mine").unwrap();
    for extra in [&[][..], &["--force"][..]] {
        let o = run_small(&d, "results", extra);
        assert_bad_input(&o, "results");
        assert_eq!(fs::read_to_string(d.join("results/sub/k")).unwrap(), "x");
        assert_eq!(fs::read_to_string(d.join("results/notes.txt")).unwrap(), "mine");
        assert!(!d.join("results/summary.json").exists());
        assert!(hidden(&d).is_empty(), "{:?}", hidden(&d));
    }
    // An empty directory is fine.
    fs::create_dir(d.join("empty")).unwrap();
    let o = run_small(&d, "empty", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(d.join("empty/summary.json").is_file());
}

#[test]
fn an_earlier_run_is_replaced_only_with_force() {
    let d = scratch("force");
    let o = run_small(&d, "out", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(d.join("out/.binc-run").is_file(), "a run directory is marked");
    let first = fs::read(d.join("out/timeseries.csv")).unwrap();
    let o = run_small(&d, "out", &["--set", "seed=2"]);
    assert_bad_input(&o, "--force");
    assert_eq!(fs::read(d.join("out/timeseries.csv")).unwrap(), first, "kept without --force");
    let o = run_small(&d, "out", &["--set", "seed=2", "--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_ne!(fs::read(d.join("out/timeseries.csv")).unwrap(), first, "replaced with --force");
    assert!(hidden(&d).is_empty(), "{:?}", hidden(&d));
}

/// Starts `binc` with `args` in `cwd`, waits until `ready` holds (the run
/// has begun writing), sends `signal` and returns the exit status.
fn interrupt(args: &[&str], cwd: &Path, ready: impl Fn() -> bool, signal: &str) -> std::process::ExitStatus {
    let mut child = Command::new(env!("CARGO_BIN_EXE_binc"))
        .args(args)
        .current_dir(cwd)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("binc starts");
    // Polls for the run to start; the bound only keeps a broken binary from
    // hanging the suite.
    let mut waited = 0;
    while !ready() {
        assert!(child.try_wait().unwrap().is_none(), "binc ended before it was interrupted");
        std::thread::sleep(std::time::Duration::from_millis(20));
        waited += 1;
        assert!(waited < 30_000, "the run never started writing");
    }
    let k = Command::new("kill").args([signal, &child.id().to_string()]).status().expect("kill runs");
    assert!(k.success());
    child.wait().unwrap()
}

fn has_tmp(dir: &Path) -> bool {
    fs::read_dir(dir).map(|r| r.flatten().any(|e| e.file_name().to_string_lossy().contains(".tmp-"))).unwrap_or(false)
}

#[test]
fn an_interrupted_run_leaves_nothing_and_exits_128_plus_the_signal() {
    let d = scratch("signal");
    let mut args = vec!["run", "--out", "o", "--pcap", "x.pcap"];
    args.extend_from_slice(SMALL);
    args.extend_from_slice(&["--set", "sim.duration_s=1000000"]);
    for (signal, code) in [("-INT", 130), ("-TERM", 143)] {
        let status = interrupt(&args, &d, || has_tmp(&d), signal);
        assert_eq!(status.code(), Some(code), "{signal}");
        assert!(hidden(&d).is_empty(), "{signal}: {:?}", hidden(&d));
        assert!(!d.join("o").exists() && !d.join("x.pcap").exists());
    }
}

#[test]
fn stale_temporaries_of_dead_processes_are_removed() {
    let d = scratch("stale");
    // No process has this id (above Linux's largest pid).
    fs::create_dir(d.join(".o.tmp-99999999")).unwrap();
    fs::write(d.join(".o.tmp-99999999/.binc-run"), "").unwrap();
    fs::create_dir(d.join(".other.tmp-99999999")).unwrap();
    fs::write(d.join(".other.tmp-99999999/.binc-run"), "").unwrap();
    fs::write(d.join(".x.pcap.tmp-99999999"), "").unwrap();
    // Named with this host (as binc names them now): removed too.
    let host = fs::read_to_string("/proc/sys/kernel/hostname").unwrap();
    let host: String = host.trim().chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    fs::create_dir(d.join(format!(".p.tmp-{host}-99999999"))).unwrap();
    fs::write(d.join(format!(".p.tmp-{host}-99999999/.binc-run")), "").unwrap();
    // Not binc's (no marker), or another host's on a shared filesystem
    // (its process cannot be seen from here): kept.
    fs::create_dir(d.join(".mine.tmp-99999999")).unwrap();
    fs::create_dir(d.join(".q.tmp-othernode7-99999999")).unwrap();
    fs::write(d.join(".q.tmp-othernode7-99999999/.binc-run"), "").unwrap();
    let o = run_small(&d, "o", &["--pcap", "x.pcap"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut left = hidden(&d);
    left.sort();
    assert_eq!(left, vec![".mine.tmp-99999999".to_string(), ".q.tmp-othernode7-99999999".to_string()]);
}

#[test]
fn a_run_directory_with_a_positions_file_reruns_from_anywhere() {
    let d = scratch("rerun");
    fs::create_dir_all(d.join("scn")).unwrap();
    fs::create_dir_all(d.join("elsewhere")).unwrap();
    fs::write(d.join("scn/p.csv"), "# x,y\n\n0,0  # the first\n150,0\n").unwrap();
    fs::write(
        d.join("scn/s.toml"),
        "[swarm]\nn = 2\npositions_file = \"p.csv\"\nmobility = \"static\"\n[sim]\nduration_s = 4\n",
    )
    .unwrap();
    // A path in a scenario file is relative to that file.
    let o = binc(&["run", "--quiet", "--out", "o", "scn/s.toml"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cfg = fs::read_to_string(d.join("o/config.toml")).unwrap();
    let abs = d.join("scn/p.csv");
    assert!(cfg.contains(&format!("positions_file = \"{}\"", abs.display())), "{cfg}");
    let o = binc(&["run", "--quiet", "--out", "again", "../o/config.toml"], &d.join("elsewhere"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        fs::read(d.join("o/timeseries.csv")).unwrap(),
        fs::read(d.join("elsewhere/again/timeseries.csv")).unwrap()
    );
    // A --set path is relative to the current directory.
    let o = binc(
        &["run", "--quiet", "--out", "s", "--set", "swarm.positions_file=../scn/p.csv", "--set", "swarm.n=2"],
        &d.join("elsewhere"),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(fs::read_to_string(d.join("elsewhere/s/config.toml")).unwrap().contains(&abs.display().to_string()));
}

#[test]
fn default_run_names_differ_by_protocol_and_control() {
    let d = scratch("names");
    for p in ["beacon", "olsr"] {
        let mut args = vec!["run", "--quiet"];
        args.extend_from_slice(SMALL);
        let set = format!("network.protocol={p}");
        args.extend_from_slice(&["--set", &set]);
        let o = binc(&args, &d);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(d.join(format!("runs/straight-{p}-boids-n60-seed1/summary.json")).is_file());
    }
}

#[test]
fn binc_view_writes_the_playback_of_a_run_and_refuses_what_is_not_one() {
    let d = scratch("view");
    let o = run_small(&d, "run", &["--set", "network.protocol=binc", "--set", "output.links_interval_s=5"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!d.join("run/view.html").exists(), "only --view or binc view writes it");
    let o = binc(&["view", "run"], &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("view: run/view.html"));
    let html = fs::read_to_string(d.join("run/view.html")).unwrap();
    assert!(html.contains("binc view") && html.contains("N = 60"), "the page names its run");
    assert!(!html.contains("<script src") && !html.contains("http://") && !html.contains("https://"), "self-contained");
    // The same run gives the same page.
    let o = binc(&["view", "run"], &d);
    assert!(o.status.success());
    assert_eq!(fs::read_to_string(d.join("run/view.html")).unwrap(), html);
    assert!(hidden(&d.join("run")).iter().all(|h| h == ".binc-run"), "no temporary left: {:?}", hidden(&d.join("run")));

    // Not a run directory; a run without trajectories; a damaged file.
    fs::create_dir_all(d.join("plain")).unwrap();
    fs::write(d.join("plain/notes.txt"), "mine").unwrap();
    assert_bad_input(&binc(&["view", "plain"], &d), "not a binc run directory");
    assert_bad_input(&binc(&["view", "nowhere"], &d), "nowhere");
    let o = run_small(&d, "still", &["--set", "output.trajectory_interval_s=0"]);
    assert!(o.status.success());
    assert_bad_input(&binc(&["view", "still"], &d), "output.trajectory_interval_s");
    assert!(!d.join("still/view.html").exists());
    let traj = fs::read_to_string(d.join("run/trajectories.csv")).unwrap();
    let cut: String = traj.lines().take(90).map(|l| format!("{l}\n")).collect();
    fs::write(d.join("run/trajectories.csv"), cut).unwrap();
    fs::remove_file(d.join("run/view.html")).unwrap();
    assert_bad_input(&binc(&["view", "run"], &d), "trajectories.csv");
    assert!(!d.join("run/view.html").exists(), "nothing half-written");
}

#[test]
fn links_are_the_protocols_symmetric_links_within_range() {
    // Static UAVs on the disk channel: a symmetric link can only join two
    // UAVs within the short range, and long links join heads.
    let d = scratch("links");
    let o = run_small(
        &d,
        "run",
        &[
            "--set",
            "network.protocol=binc",
            "--set",
            "swarm.mobility=static",
            "--set",
            "radio.short.model=disk",
            "--set",
            "radio.long.model=disk",
            "--set",
            "output.links_interval_s=10",
            "--set",
            "output.trajectory_interval_s=5",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let traj = fs::read_to_string(d.join("run/trajectories.csv")).unwrap();
    // (time, node) -> (x, y, role, neighbours)
    let mut at: std::collections::BTreeMap<(String, u32), (f64, f64, String, u32)> = Default::default();
    for row in traj.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        at.insert(
            (f[0].into(), f[1].parse().unwrap()),
            (f[2].parse().unwrap(), f[3].parse().unwrap(), f[7].into(), f[10].parse().unwrap()),
        );
    }
    let links = fs::read_to_string(d.join("run/links.csv")).unwrap();
    let mut degree: std::collections::BTreeMap<(String, u32), u32> = Default::default();
    let (mut short, mut long) = (0, 0);
    for row in links.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        assert!(["10", "20"].contains(&f[0]), "link snapshots at 10 and 20 s: {row}");
        let (a, b): (u32, u32) = (f[2].parse().unwrap(), f[3].parse().unwrap());
        assert!(a < b, "{row}");
        let (pa, pb) = (&at[&(f[0].into(), a)], &at[&(f[0].into(), b)]);
        let dist = (pa.0 - pb.0).hypot(pa.1 - pb.1);
        if f[1] == "short" {
            short += 1;
            assert!(dist <= 200.0 + 1e-6, "{row}: {dist} m apart");
            *degree.entry((f[0].into(), a)).or_default() += 1;
            *degree.entry((f[0].into(), b)).or_default() += 1;
        } else {
            long += 1;
            assert_eq!(f[1], "long");
            assert!(dist <= 1000.0 + 1e-6, "{row}: {dist} m apart");
            assert!(pa.2 == "head" && pb.2 == "head", "{row}: long links join heads ({} {})", pa.2, pb.2);
        }
    }
    assert!(short > 50 && long > 0, "{short} short, {long} long links");
    // Each node's own count of symmetric neighbours is at most its links
    // (a link is listed when either end holds it).
    for ((t, i), (_, _, _, k)) in &at {
        if t == "10" || t == "20" {
            assert!(*k <= degree.get(&(t.clone(), *i)).copied().unwrap_or(0), "node {i} at {t} s: {k}");
        }
    }
    let counted: u32 = at.iter().filter(|((t, _), _)| t == "20").map(|(_, v)| v.3).sum();
    let listed: u32 = degree.iter().filter(|((t, _), _)| t == "20").map(|(_, k)| k).sum();
    assert!(counted >= listed / 2 && counted > 0, "{counted} counted, {listed} link ends");
}
