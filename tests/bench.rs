//! `binc bench --suite` as a smoke test: the cases run (briefly), the table
//! and the JSON file have every field, and bad input exits 2. Speed itself
//! is never asserted.

use std::path::PathBuf;
use std::process::{Command, Output};

fn binc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_binc")).args(args).output().expect("binc runs")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("binc-bench-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const FIELDS: [&str; 16] = [
    "case",
    "n",
    "protocol",
    "area_side_m",
    "initial_mean_degree",
    "setup_time_s",
    "wall_time_s",
    "sim_time_s",
    "events",
    "events_per_s",
    "packet_receptions",
    "message_receptions",
    "ns_per_message_reception",
    "peak_memory_kib",
    "overhead_kbps_per_node",
    "connected_delivery_ratio",
];

#[test]
fn the_suite_writes_a_table_and_every_json_field() {
    let dir = scratch("suite");
    let json = dir.join("bench.json");
    let o = binc(&[
        "bench",
        "--suite",
        "--cases",
        "olsr-static-1000,binc-1000",
        "--duration-scale",
        "0.02",
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 3, "{stdout}");
    assert!(lines[0].starts_with("case") && lines[0].contains("ns/msg") && lines[0].contains("peak_MiB"));
    assert!(lines[1].starts_with("olsr-static-1000") && lines[2].starts_with("binc-1000"));

    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["duration_scale"], 0.02);
    assert!(v["threads"].as_u64().unwrap() >= 1);
    assert!(!v["version"].as_str().unwrap().is_empty());
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for (c, (name, protocol, sim_s)) in
        cases.iter().zip([("olsr-static-1000", "olsr", 1.2), ("binc-1000", "binc", 6.0)])
    {
        for f in FIELDS {
            assert!(c.get(f).is_some(), "{name}: no {f}");
        }
        let num = |f: &str| c[f].as_f64().unwrap_or_else(|| panic!("{name}: {f} is not a number"));
        assert_eq!(c["case"], name);
        assert_eq!(c["protocol"], protocol);
        assert_eq!(c["n"], 1000);
        assert_eq!(num("sim_time_s"), sim_s);
        assert!(num("wall_time_s") > 0.0 && num("setup_time_s") >= 0.0);
        assert!(num("events") > 0.0 && num("events_per_s") > 0.0);
        let (packets, messages) = (num("packet_receptions"), num("message_receptions"));
        assert!(packets > 0.0 && messages >= packets, "{name}: {packets} packets, {messages} messages");
        let ns = num("ns_per_message_reception");
        assert!((ns - num("wall_time_s") * 1e9 / messages).abs() <= 1e-6 * ns);
        assert!(num("peak_memory_kib") > 1000.0);
    }
    // The static case is placed for a mean degree of about 6.5; the
    // BINC one is the 6 km square.
    let degree = cases[0]["initial_mean_degree"].as_f64().unwrap();
    assert!((6.0..7.0).contains(&degree), "{degree}");
    assert_eq!(cases[1]["area_side_m"], 6000.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_suite_input_exits_2_with_one_line() {
    let cases: [(&[&str], &str); 5] = [
        (&["bench", "--suite", "--cases", "binc-1000,nope"], "--cases nope: unknown case; allowed: olsr-static-1000"),
        (&["bench", "--suite", "--duration-scale", "0"], "--duration-scale 0: must be a number greater than 0"),
        (&["bench", "--suite", "--duration-scale", "fast"], "--duration-scale fast: must be a number"),
        (&["bench", "--suite", "--cases", "olsr-static-1000", "--duration-scale", "0.0001"], "less than one 0.1 s"),
        (&["bench", "--duration-scale", "0.5"], "--duration-scale and --quick go with --suite"),
    ];
    for (args, needle) in cases {
        let o = binc(args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
}
