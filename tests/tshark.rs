//! Wireshark's own dissector reads our capture: no malformed packets, and
//! its HELLO and TC counts equal the simulator's. Needs `tshark` (Debian
//! package `tshark`); ignored by plain `cargo test`, run by `.ci/run`.

use std::collections::BTreeMap;
use std::fs;
use std::process::Command;

fn tshark(args: &[&str]) -> String {
    let o = Command::new("tshark").args(args).output().expect("tshark is installed (apt-get install tshark)");
    assert!(o.status.success(), "tshark {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

#[test]
#[ignore = "needs tshark; .ci/run runs it"]
fn tshark_dissects_a_50_node_olsr_capture() {
    let d = std::env::temp_dir().join(format!("binc-tshark-{}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_binc"))
        .args(["run", "--quiet", "--out", "run", "--pcap", "olsr.pcap"])
        .args(["--set", "swarm.n=50", "--set", "swarm.area_side_m=800", "--set", "sim.duration_s=60"])
        .args(["--set", "network.protocol=olsr", "--set", "traffic.flows=5", "--set", "traffic.start_s=20"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pcap = d.join("olsr.pcap");
    let pcap = pcap.to_str().unwrap();

    let bad = tshark(&[
        "-r",
        pcap,
        "-Y",
        "_ws.malformed || _ws.expert.severity == error",
        "-T",
        "fields",
        "-e",
        "frame.number",
    ]);
    assert!(bad.trim().is_empty(), "malformed frames: {bad}");

    let mut counts: BTreeMap<u32, u64> = BTreeMap::new();
    for line in tshark(&["-r", pcap, "-Y", "olsr", "-T", "fields", "-e", "olsr.message_type"]).lines() {
        for t in line.split(',').filter(|t| !t.is_empty()) {
            *counts.entry(t.parse().unwrap()).or_default() += 1;
        }
    }
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("run/summary.json")).unwrap()).unwrap();
    let ours = |k: &str| summary["messages_by_type"][k].as_u64().unwrap_or(0);
    assert!(ours("HELLO") > 1000 && ours("TC") > 100, "{}", summary["messages_by_type"]);
    assert_eq!(counts.get(&1).copied().unwrap_or(0), ours("HELLO"), "HELLO");
    assert_eq!(counts.get(&2).copied().unwrap_or(0), ours("TC"), "TC");
    assert_eq!(counts.get(&128).copied().unwrap_or(0), ours("BEACON"), "BEACON");
    // Data packets are in the capture too, as UDP to port 5001.
    let data = tshark(&["-r", pcap, "-Y", "udp.dstport == 5001", "-T", "fields", "-e", "frame.number"]);
    assert!(data.lines().count() as u64 >= summary["data"]["delivered"].as_u64().unwrap());
    fs::remove_dir_all(&d).unwrap();
}
