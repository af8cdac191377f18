//! Hostile input to every protocol: any byte string received as a packet,
//! and every real packet of a run with bytes changed, leave the protocol
//! running (no panic; it still sends, routes and answers afterwards).

use std::sync::{Arc, Mutex};

use binc_proto::{Channel, Kinematics, Protocol, Received, SimTime};
use binc_sim::config::{Config, OlsrInterfaces, ProtocolKind, ScenarioKind};
use binc_sim::engine::{FrameKind, PacketTap, TxRecord};
use binc_sim::network::build_protocol;
use binc_sim::{InitialState, NullObserver, SimError, Simulation};
use glam::DVec2;
use proptest::prelude::*;

/// Every protocol configuration a run can have.
fn configs() -> Vec<Config> {
    let kinds = [ProtocolKind::Beacon, ProtocolKind::Olsr, ProtocolKind::Binc, ProtocolKind::Holsr, ProtocolKind::Clsr];
    let mut out: Vec<Config> = kinds
        .iter()
        .map(|&k| {
            let mut c = Config::builtin(ScenarioKind::Straight);
            c.swarm.n = 40;
            c.swarm.area_side_m = 600.0;
            c.set_protocol(k);
            c
        })
        .collect();
    let mut both = out[1].clone();
    both.network.olsr_interfaces = OlsrInterfaces::Both;
    out.push(both);
    out
}

/// Packets seen on air: (channel, bytes).
type Seen = Arc<Mutex<Vec<(Channel, Vec<u8>)>>>;

struct Capture(Seen);

impl PacketTap for Capture {
    fn frame(&mut self, rec: &TxRecord<'_>) -> Result<(), SimError> {
        let mut v = self.0.lock().unwrap();
        if rec.kind == FrameKind::Protocol && v.len() < 400 {
            v.push((rec.channel, rec.bytes.to_vec()));
        }
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<(), SimError> {
        Ok(())
    }
}

/// Up to 400 real packets of a 30 s run of each configuration.
fn real_packets() -> Vec<(usize, Channel, Vec<u8>)> {
    let mut all = Vec::new();
    for (k, mut cfg) in configs().into_iter().enumerate() {
        cfg.sim.duration_s = 30.0;
        let init = InitialState::from_config(&cfg).unwrap();
        let mut sim = Simulation::new(cfg, init);
        let seen: Seen = Arc::new(Mutex::new(Vec::new()));
        sim.set_packet_tap(Box::new(Capture(seen.clone())));
        while !sim.finished() {
            sim.step_once(&mut NullObserver).unwrap();
        }
        all.extend(seen.lock().unwrap().drain(..).map(|(c, b)| (k, c, b)));
    }
    all
}

fn own() -> Kinematics {
    Kinematics { position: DVec2::new(10.0, 20.0), velocity: DVec2::new(3.0, 0.0), hazard: None }
}

/// Feeds `bytes` to a fresh node 0 of configuration `k` (after it has run a
/// while), then checks it still runs: its timers fire and send, and it
/// answers route queries.
fn survives(k: usize, channel: Channel, bytes: &[u8]) {
    let cfg = &configs()[k];
    let mut p: Box<dyn Protocol> = build_protocol(cfg, 0);
    let mut out = Vec::new();
    let mut t = SimTime(1);
    for _ in 0..20 {
        t = p.poll_at().max(t);
        p.on_timer(t, &own(), &mut out);
    }
    for source in [1u32, 0, 39, 4_000_000] {
        p.on_receive(t, Received { channel, source, bytes }, &own(), &mut out);
    }
    out.clear();
    for _ in 0..20 {
        t = p.poll_at().max(t);
        p.on_timer(t, &own(), &mut out);
    }
    assert!(!out.is_empty(), "configuration {k} stopped sending");
    let _ = p.next_hop(t, 1);
    let _ = p.cluster();
    let _ = p.routing_snapshot(t);
}

fn packets() -> &'static Vec<(usize, Channel, Vec<u8>)> {
    static P: std::sync::OnceLock<Vec<(usize, Channel, Vec<u8>)>> = std::sync::OnceLock::new();
    P.get_or_init(real_packets)
}

#[test]
fn every_configuration_sent_packets_to_mutate() {
    for k in 0..configs().len() {
        assert!(packets().iter().filter(|p| p.0 == k).count() >= 20, "configuration {k}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_leave_every_protocol_running(
        k in 0usize..6,
        long in any::<bool>(),
        bytes in proptest::collection::vec(any::<u8>(), 0..300),
    ) {
        survives(k, if long { Channel::Long } else { Channel::Short }, &bytes);
    }

    #[test]
    fn changed_real_packets_leave_every_protocol_running(
        pick in any::<prop::sample::Index>(),
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let all = packets();
        let (k, channel, original) = &all[pick.index(all.len())];
        let mut b = original.clone();
        for (at, v) in &edits {
            let i = at.index(b.len());
            b[i] = *v;
        }
        // Sometimes truncated, at any length.
        if edits.len() % 3 == 0 {
            b.truncate(cut.index(b.len() + 1));
        }
        survives(*k, *channel, &b);
    }
}
