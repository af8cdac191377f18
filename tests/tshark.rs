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

/// tshark with binc's Lua dissector (tools/wireshark/binc.lua) loaded.
fn tshark_binc(args: &[&str]) -> String {
    let lua = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/wireshark/binc.lua");
    let script = format!("lua_script:{lua}");
    let mut all = vec!["-X", script.as_str()];
    all.extend_from_slice(args);
    tshark(&all)
}

/// Node id of a main address 10.0.0.0 + id + 1.
fn node_of(addr: &str) -> u32 {
    let a: std::net::Ipv4Addr = addr.parse().unwrap();
    u32::from(a) - 0x0a00_0001
}

#[test]
#[ignore = "needs tshark; .ci/run runs it"]
fn binc_lua_dissector_reads_every_private_message_as_the_simulator_wrote_it() {
    // Static nodes, so that every HELLO's position is the sender's
    // position in trajectories.csv.
    let c = capture_with("binc-lua", "binc", &["swarm.mobility=static", "output.trajectory_interval_s=10"]);
    let pcap = c.pcap.as_str();
    let bad = tshark_binc(&["-r", pcap, "-Y", "binc.malformed || _ws.malformed || _ws.expert.severity == error"]);
    assert!(bad.trim().is_empty(), "malformed: {bad}");
    // Per-type counts: the plugin's, the simulator's.
    let mut counts: BTreeMap<u32, u64> = BTreeMap::new();
    for line in tshark_binc(&["-r", pcap, "-Y", "binc", "-T", "fields", "-e", "binc.msg.type"]).lines() {
        for t in line.split(',').filter(|t| !t.is_empty()) {
            *counts.entry(t.parse().unwrap()).or_default() += 1;
        }
    }
    for (t, name) in [(129, "BINC_HELLO"), (131, "C_HELLO"), (132, "CMN"), (133, "HTC")] {
        assert_eq!(counts.get(&t).copied().unwrap_or(0), c.ours(name), "{name}");
        assert!(c.ours(name) > 10, "{name}: {}", c.ours(name));
    }
    // Field values of each BINC HELLO against the simulator's records.
    let traj = fs::read_to_string(c.dir.join("run/trajectories.csv")).unwrap();
    let mut at: BTreeMap<u32, (f64, f64)> = BTreeMap::new();
    for row in traj.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        if f[0] == "0" {
            at.insert(f[1].parse().unwrap(), (f[2].parse().unwrap(), f[3].parse().unwrap()));
        }
    }
    // Each node's head changes (cluster_events.csv): time, new head.
    let events = fs::read_to_string(c.dir.join("run/cluster_events.csv")).unwrap();
    let mut changes: BTreeMap<u32, Vec<(f64, Option<u32>)>> = BTreeMap::new();
    for row in events.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        let head = (!f[5].is_empty()).then(|| f[5].parse().unwrap());
        changes.entry(f[1].parse().unwrap()).or_default().push((f[0].parse().unwrap(), head));
    }
    let fields = tshark_binc(&[
        "-r",
        pcap,
        "-Y",
        "binc.msg.type == 129",
        "-T",
        "fields",
        "-e",
        "frame.time_relative",
        "-e",
        "ip.src",
        "-e",
        "binc.msg.type",
        "-e",
        "binc.msg.originator",
        "-e",
        "binc.msg.seq",
        "-e",
        "binc.msg.hops",
        "-e",
        "binc.hello.head",
        "-e",
        "binc.hello.pos_x",
        "-e",
        "binc.hello.pos_y",
    ]);
    let (mut positions, mut heads) = (0, 0);
    let mut last_seq: BTreeMap<u32, u32> = BTreeMap::new();
    for line in fields.lines() {
        let col: Vec<Vec<&str>> = line.split('\t').map(|c| c.split(',').collect()).collect();
        let t: f64 = col[0][0].parse().unwrap();
        let k = col[2].iter().position(|x| *x == "129").unwrap();
        if col[2].iter().filter(|x| **x == "129").count() != 1 {
            continue;
        }
        // A HELLO is sent by its originator, with TTL 1, and each node's
        // message sequence numbers rise.
        let node = node_of(col[3][k]);
        assert_eq!(col[3][k], col[1][0], "{line}");
        assert_eq!(col[5][k], "0", "{line}");
        let seq: u32 = col[4][k].parse().unwrap();
        assert!(last_seq.insert(node, seq).is_none_or(|s| s < seq), "{line}");
        let (x, y): (f64, f64) = (col[7][0].parse().unwrap(), col[8][0].parse().unwrap());
        let (tx, ty) = at[&node];
        assert!((x - tx).abs() < 0.01 && (y - ty).abs() < 0.01, "node {node}: ({x}, {y}) against ({tx}, {ty})");
        positions += 1;
        // The head it names is the one the recorder saw, away from the
        // 0.1 s step in which the node's head changed.
        let ch = changes.get(&node).map(Vec::as_slice).unwrap_or(&[]);
        if ch.iter().any(|(e, _)| (t - e).abs() <= 0.15) {
            continue;
        }
        let head = ch.iter().take_while(|(e, _)| *e < t).last().and_then(|(_, h)| *h);
        let named = (col[6][0] != "0.0.0.0").then(|| node_of(col[6][0]));
        assert_eq!(named, head, "node {node} at {t} s: {line}");
        heads += 1;
    }
    assert!(positions > 1000 && heads > 1000, "{positions} positions, {heads} heads checked");
    fs::remove_dir_all(&c.dir).unwrap();
}

#[test]
#[ignore = "needs tshark; .ci/run runs it"]
fn binc_lua_dissector_reads_the_baselines_messages() {
    let c = capture_with("holsr-lua", "holsr", &[]);
    let bad = tshark_binc(&["-r", &c.pcap, "-Y", "binc.malformed || _ws.malformed || _ws.expert.severity == error"]);
    assert!(bad.trim().is_empty(), "malformed: {bad}");
    let mut counts: BTreeMap<u32, u64> = BTreeMap::new();
    for line in tshark_binc(&["-r", &c.pcap, "-Y", "binc", "-T", "fields", "-e", "binc.msg.type"]).lines() {
        for t in line.split(',').filter(|t| !t.is_empty()) {
            *counts.entry(t.parse().unwrap()).or_default() += 1;
        }
    }
    for (t, name) in [(128, "BEACON"), (133, "HTC"), (134, "CLUSTER_STATE"), (135, "CIA")] {
        assert_eq!(counts.get(&t).copied().unwrap_or(0), c.ours(name), "{name}");
        assert!(c.ours(name) > 10, "{name}");
    }
    // Display filters on the plugin's fields: CIAs that list a member two
    // hops from its head.
    let two = tshark_binc(&["-r", &c.pcap, "-Y", "binc.cia.hops == 2", "-T", "fields", "-e", "frame.number"]);
    assert!(two.lines().count() > 0);
    fs::remove_dir_all(&c.dir).unwrap();
}
