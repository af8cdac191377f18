//! Wireshark's own dissector reads our captures: no malformed packets, and
//! its per-type message counts equal the simulator's. Needs `tshark` (Debian
//! package `tshark`); ignored by plain `cargo test`, run by `.ci/run`.

use std::collections::BTreeMap;
use std::fs;
use std::path::PathBuf;
use std::process::Command;

fn tshark(args: &[&str]) -> String {
    let o = Command::new("tshark").args(args).output().expect("tshark is installed (apt-get install tshark)");
    assert!(o.status.success(), "tshark {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stdout).unwrap()
}

struct Capture {
    dir: PathBuf,
    pcap: String,
    summary: serde_json::Value,
    /// tshark's count of OLSR messages by type.
    counts: BTreeMap<u32, u64>,
}

impl Capture {
    fn ours(&self, name: &str) -> u64 {
        self.summary["messages_by_type"][name].as_u64().unwrap_or(0)
    }
    fn theirs(&self, t: u32) -> u64 {
        self.counts.get(&t).copied().unwrap_or(0)
    }
}

/// Runs 50 UAVs with `protocol`, captures, and dissects.
fn capture(protocol: &str) -> Capture {
    capture_with(protocol, protocol, &[])
}

/// [`capture`] with extra settings, in a directory named after `name`.
fn capture_with(name: &str, protocol: &str, set: &[&str]) -> Capture {
    let dir = std::env::temp_dir().join(format!("binc-tshark-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_binc"))
        .args(["run", "--quiet", "--out", "run", "--pcap", "capture.pcap"])
        .args(["--set", "swarm.n=50", "--set", "swarm.area_side_m=800", "--set", "sim.duration_s=60"])
        .args(["--set", &format!("network.protocol={protocol}")])
        .args(["--set", "traffic.flows=5", "--set", "traffic.start_s=20"])
        .args(set.iter().flat_map(|s| ["--set", s]))
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pcap = dir.join("capture.pcap").to_str().unwrap().to_string();
    let bad = tshark(&[
        "-r",
        &pcap,
        "-Y",
        "_ws.malformed || _ws.expert.severity == error",
        "-T",
        "fields",
        "-e",
        "frame.number",
    ]);
    assert!(bad.trim().is_empty(), "{protocol}: malformed frames: {bad}");
    let mut counts = BTreeMap::new();
    for line in tshark(&["-r", &pcap, "-Y", "olsr", "-T", "fields", "-e", "olsr.message_type"]).lines() {
        for t in line.split(',').filter(|t| !t.is_empty()) {
            *counts.entry(t.parse().unwrap()).or_default() += 1;
        }
    }
    let summary = serde_json::from_str(&fs::read_to_string(dir.join("run/summary.json")).unwrap()).unwrap();
    Capture { dir, pcap, summary, counts }
}

#[test]
#[ignore = "needs tshark; .ci/run runs it"]
fn tshark_dissects_a_50_node_olsr_capture() {
    let c = capture("olsr");
    assert!(c.ours("HELLO") > 1000 && c.ours("TC") > 100, "{}", c.summary["messages_by_type"]);
    for (t, name) in [(1, "HELLO"), (2, "TC"), (128, "BEACON")] {
        assert_eq!(c.theirs(t), c.ours(name), "{name}");
    }
    // Data packets are in the capture too, as UDP to port 5001.
    let data = tshark(&["-r", &c.pcap, "-Y", "udp.dstport == 5001", "-T", "fields", "-e", "frame.number"]);
    assert!(data.lines().count() as u64 >= c.summary["data"]["delivered"].as_u64().unwrap());
    fs::remove_dir_all(&c.dir).unwrap();
}

#[test]
#[ignore = "needs tshark; .ci/run runs it"]
fn tshark_dissects_olsr_on_both_radios_with_mid() {
    let c = capture_with("olsr-both", "olsr", &["network.olsr_interfaces=both"]);
    assert!(c.ours("MID") > 100 && c.ours("HELLO") > 1000, "{}", c.summary["messages_by_type"]);
    for (t, name) in [(1, "HELLO"), (2, "TC"), (3, "MID"), (128, "BEACON")] {
        assert_eq!(c.theirs(t), c.ours(name), "{name}");
    }
    // Each interface sends its own HELLOs, from its own address: the short
    // radio's from main addresses (10/8), the long radio's from
    // second-interface addresses (100.64/10).
    let hello_sources = tshark(&["-r", &c.pcap, "-Y", "olsr.message_type == 1", "-T", "fields", "-e", "ip.src"]);
    let from = |prefix: &str| hello_sources.lines().filter(|a| a.starts_with(prefix)).count();
    assert!(from("10.0.") > 100 && from("100.64.") > 100, "{} {}", from("10.0."), from("100.64."));
    assert_eq!(from("10.0.") + from("100.64."), hello_sources.lines().count());
    // A MID from a main address declares that node's second interface.
    let mids = tshark(&[
        "-r",
        &c.pcap,
        "-Y",
        "olsr.message_type == 3",
        "-T",
        "fields",
        "-e",
        "olsr.origin_addr",
        "-e",
        "olsr.interface_addr",
    ]);
    let mut checked = 0;
    for line in mids.lines() {
        // Several messages a packet: tshark lists each field's values in
        // order; a packet whose MIDs are its only messages with those
        // fields pairs them up.
        let mut cols = line.split('\t');
        let (origins, ifaces) = (cols.next().unwrap_or(""), cols.next().unwrap_or(""));
        let (origins, ifaces): (Vec<&str>, Vec<&str>) = (origins.split(',').collect(), ifaces.split(',').collect());
        if origins.len() != ifaces.len() {
            continue;
        }
        for (o, i) in origins.iter().zip(&ifaces) {
            let o: std::net::Ipv4Addr = o.parse().unwrap();
            let i: std::net::Ipv4Addr = i.parse().unwrap();
            let main = u32::from(o).checked_sub(0x0a00_0000);
            assert_eq!(u32::from(i).checked_sub(0x6440_0000), main, "{o} declares {i}");
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} MIDs checked");
    fs::remove_dir_all(&c.dir).unwrap();
}

#[test]
#[ignore = "needs tshark; .ci/run runs it"]
fn tshark_dissects_a_50_node_binc_capture() {
    let c = capture("binc");
    assert!(
        c.ours("BINC_HELLO") > 1000 && c.ours("CMN") > 10 && c.ours("C_HELLO") > 10,
        "{}",
        c.summary["messages_by_type"]
    );
    for (t, name) in [(129, "BINC_HELLO"), (131, "C_HELLO"), (132, "CMN"), (133, "HTC"), (2, "TC")] {
        assert_eq!(c.theirs(t), c.ours(name), "{name}");
    }
    fs::remove_dir_all(&c.dir).unwrap();
}

#[test]
#[ignore = "needs tshark; .ci/run runs it"]
fn tshark_dissects_a_50_node_holsr_capture() {
    let c = capture("holsr");
    assert!(
        c.ours("HELLO") > 1000 && c.ours("CIA") > 10 && c.ours("CLUSTER_STATE") > 1000,
        "{}",
        c.summary["messages_by_type"]
    );
    for (t, name) in [(1, "HELLO"), (128, "BEACON"), (133, "HTC"), (134, "CLUSTER_STATE"), (135, "CIA"), (2, "TC")] {
        assert_eq!(c.theirs(t), c.ours(name), "{name}");
    }
    fs::remove_dir_all(&c.dir).unwrap();
}

#[test]
#[ignore = "needs tshark; .ci/run runs it"]
fn tshark_dissects_a_50_node_clsr_capture() {
    let c = capture("clsr");
    assert!(c.ours("HTC") > 10 && c.ours("CIA") > 10, "{}", c.summary["messages_by_type"]);
    assert_eq!(c.summary["packets"]["sent_long"], 0, "one channel only");
    for (t, name) in [(1, "HELLO"), (128, "BEACON"), (133, "HTC"), (134, "CLUSTER_STATE"), (135, "CIA"), (2, "TC")] {
        assert_eq!(c.theirs(t), c.ours(name), "{name}");
    }
    fs::remove_dir_all(&c.dir).unwrap();
}
