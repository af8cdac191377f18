//! Criterion benches of flat OLSR's repositories on a synthetic 1,000-node
//! topology: the duplicate set, the topology set and the routing table
//! rebuild. Written against the public API only (constructors and the
//! RFC procedures), so that the data structures behind it can change.
//!
//! `cargo bench -p binc-proto` runs them; `cargo bench --workspace --no-run`
//! only builds them.

use std::hint::black_box;

use binc_proto::olsr::state::HelloTiming;
use binc_proto::olsr::{DuplicateSet, Neighbourhood, TopologySet, route_to, routes_from};
use binc_proto::{Channel, NodeId, SimDuration, SimTime};
use binc_wire::{LinkCode, LinkType, NeighborType};
use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};

/// Nodes of the synthetic topology.
const N: u32 = 1000;
/// Side of its square, m: a mean degree of about 6.5 at 200 m (the
/// olsr-static-1000 case of `binc bench --suite`).
const SIDE_M: f64 = 4308.0;
const RANGE_M: f64 = 200.0;

/// A random geometric graph from a fixed seed (xorshift64*, so the bench
/// needs no RNG API): `adj[i]` are node i's neighbours, ascending.
fn graph() -> Vec<Vec<NodeId>> {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64 * SIDE_M
    };
    let pos: Vec<(f64, f64)> = (0..N).map(|_| (next(), next())).collect();
    let mut adj = vec![Vec::new(); N as usize];
    for i in 0..N as usize {
        for j in i + 1..N as usize {
            let (dx, dy) = (pos[i].0 - pos[j].0, pos[i].1 - pos[j].1);
            if dx * dx + dy * dy <= RANGE_M * RANGE_M {
                adj[i].push(j as NodeId);
                adj[j].push(i as NodeId);
            }
        }
    }
    adj
}

const NOW: SimTime = SimTime(10_000_000);
const HOLD: SimDuration = SimDuration::from_micros(30_000_000);
const VALIDITY: SimDuration = SimDuration::from_micros(6_000_000);
const WILL_DEFAULT: u8 = 3;

/// The node with the most neighbours (the routing bench's `me`).
fn busiest(adj: &[Vec<NodeId>]) -> NodeId {
    (0..N).max_by_key(|&i| adj[i as usize].len()).unwrap_or(0)
}

/// `me`'s neighbourhood after one HELLO from each neighbour, each listing
/// every neighbour of its own as symmetric.
fn neighbourhood(adj: &[Vec<NodeId>], me: NodeId) -> Neighbourhood {
    let mut nb = Neighbourhood::default();
    let sym = LinkCode::new(LinkType::Sym, NeighborType::SymNeigh);
    for &n in &adj[me as usize] {
        let entries: Vec<(NodeId, LinkCode)> = adj[n as usize].iter().map(|&z| (z, sym)).collect();
        let timing = HelloTiming { neighb_hold: VALIDITY, interval: VALIDITY, hysteresis: None };
        nb.process_hello(me, NOW, n, VALIDITY, timing, WILL_DEFAULT, &entries);
    }
    nb
}

/// A topology set holding one TC (ANSN `ansn`) from every node,
/// advertising all of its neighbours.
fn topology_set(adj: &[Vec<NodeId>], ansn: u16) -> TopologySet {
    let mut t = TopologySet::default();
    for (o, ns) in adj.iter().enumerate() {
        t.process_tc(NOW, o as NodeId, ansn, ns.iter().copied(), HOLD);
    }
    t
}

fn duplicate_set(c: &mut Criterion) {
    // Steady state: 16 remembered messages from each of the 1,000 nodes.
    let mut d = DuplicateSet::default();
    for o in 0..N {
        for s in 0..16 {
            d.record_processed(NOW, o, s, HOLD);
        }
    }
    let hits: Vec<(NodeId, u16)> = (0..N).map(|o| (o, (o % 16) as u16)).collect();
    let misses: Vec<(NodeId, u16)> = (0..N).map(|o| (o, 16 + (o % 16) as u16)).collect();
    let mut g = c.benchmark_group("duplicate_set");
    g.throughput(Throughput::Elements(u64::from(N)));
    g.bench_function("processed_hit_x1000", |b| {
        b.iter(|| hits.iter().filter(|&&(o, s)| d.processed(NOW, o, s)).count())
    });
    g.bench_function("processed_miss_x1000", |b| {
        b.iter(|| misses.iter().filter(|&&(o, s)| d.processed(NOW, o, s)).count())
    });
    g.bench_function("record_processed_new_x1000", |b| {
        b.iter_batched(
            || d.clone(),
            |mut d| {
                for &(o, s) in &misses {
                    d.record_processed(NOW, o, s, HOLD);
                }
                d
            },
            BatchSize::LargeInput,
        )
    });
    g.bench_function("consider_x1000", |b| {
        b.iter_batched(
            || d.clone(),
            |mut d| {
                let mut relayed = 0;
                for &(o, s) in hits.iter().chain(&misses).step_by(2) {
                    relayed += usize::from(d.consider(NOW, o, s, Channel::Short, o % 3 == 0, 64, HOLD));
                }
                (d, relayed)
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

fn topology_sets(c: &mut Criterion) {
    let adj = graph();
    let full = topology_set(&adj, 1);
    let mut g = c.benchmark_group("topology_set");
    g.throughput(Throughput::Elements(u64::from(N)));
    // Every node's next TC: same advertised set, newer ANSN (the old
    // tuples go, the new ones come).
    g.bench_function("process_tc_newer_x1000", |b| {
        b.iter_batched(
            || full.clone(),
            |mut t| {
                for (o, ns) in adj.iter().enumerate() {
                    black_box(t.process_tc(NOW, o as NodeId, 2, ns.iter().copied(), HOLD));
                }
                t
            },
            BatchSize::LargeInput,
        )
    });
    // The same TC again (a duplicate ANSN refreshes the tuples).
    g.bench_function("process_tc_refresh_x1000", |b| {
        b.iter_batched(
            || full.clone(),
            |mut t| {
                for (o, ns) in adj.iter().enumerate() {
                    black_box(t.process_tc(NOW, o as NodeId, 1, ns.iter().copied(), HOLD));
                }
                t
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

fn routing(c: &mut Criterion) {
    let adj = graph();
    let me = busiest(&adj);
    let nb = neighbourhood(&adj, me);
    let topo = topology_set(&adj, 1);
    // A realistic rebuild: the table reaches most of the 1,000 nodes.
    let (table, _) = routes_from(me, NOW, &nb, &topo, false);
    assert!(table.len() > N as usize / 2, "the synthetic topology is too sparse: {} routes", table.len());
    let far = table.iter().max_by_key(|r| r.hops).map_or(me, |r| r.destination);
    let mut g = c.benchmark_group("routing_1000_nodes");
    g.bench_function("routes_from", |b| b.iter(|| routes_from(me, NOW, &nb, &topo, false)));
    g.bench_function("route_to_farthest", |b| b.iter(|| route_to(me, NOW, &nb, &topo, false, far)));
    g.finish();
}

criterion_group!(benches, duplicate_set, topology_sets, routing);
criterion_main!(benches);
