//! Criterion benches of packet parsing on a realistic flat-OLSR packet: a
//! HELLO with seven neighbours, its BEACON and a relayed TC, as a node of
//! the olsr-static-1000 case sends them.
//!
//! `cargo bench -p binc-wire` runs them; `cargo bench --workspace --no-run`
//! only builds them.

use std::hint::black_box;

use binc_wire::{
    BeaconRepr, HelloRepr, LinkBlock, LinkCode, LinkType, MessageBody, MessageRepr, NeighborType, Packet, PacketRepr,
    TcRepr, node_to_addr,
};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn packet() -> Vec<u8> {
    let addrs = |ids: &[u32]| ids.iter().map(|&i| node_to_addr(i)).collect::<Vec<_>>();
    let header = |sequence: u16, ttl: u8, body: MessageBody| MessageRepr {
        vtime: 0x86,
        originator: node_to_addr(17),
        ttl,
        hop_count: 0,
        sequence,
        body,
    };
    let hello = header(
        41,
        1,
        MessageBody::Hello(HelloRepr {
            htime: 0x05,
            willingness: 3,
            blocks: vec![
                LinkBlock { code: LinkCode::new(LinkType::Sym, NeighborType::MprNeigh), addrs: addrs(&[3, 250]) },
                LinkBlock {
                    code: LinkCode::new(LinkType::Sym, NeighborType::SymNeigh),
                    addrs: addrs(&[12, 88, 411, 702]),
                },
                LinkBlock { code: LinkCode::new(LinkType::Asym, NeighborType::NotNeigh), addrs: addrs(&[960]) },
            ],
        }),
    );
    let beacon = header(42, 1, MessageBody::Beacon(BeaconRepr { position: [1520.5, -310.25], velocity: [12.0, 0.5] }));
    let mut tc = header(7, 254, MessageBody::Tc(TcRepr { ansn: 9, advertised: addrs(&[5, 44, 130, 131, 600]) }));
    tc.originator = node_to_addr(250);
    tc.hop_count = 1;
    PacketRepr { sequence: 300, messages: vec![hello, beacon, tc] }.to_bytes().expect("a valid packet")
}

fn parse(c: &mut Criterion) {
    let bytes = packet();
    let mut g = c.benchmark_group("packet_hello_beacon_tc");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("parse_bytes", |b| b.iter(|| PacketRepr::parse_bytes(black_box(&bytes)).expect("parses")));
    g.bench_function("checked_view_and_message_parse", |b| {
        b.iter(|| {
            let p = Packet::new_checked(black_box(&bytes[..])).expect("parses");
            p.messages()
                .map(|m| u32::from(MessageRepr::parse(&m.expect("message")).expect("body").sequence))
                .sum::<u32>()
        })
    });
    g.bench_function("checked_view_headers_only", |b| {
        b.iter(|| {
            let p = Packet::new_checked(black_box(&bytes[..])).expect("parses");
            p.messages().map(|m| m.map_or(0, |m| u32::from(m.message_size()))).sum::<u32>()
        })
    });
    let repr = PacketRepr::parse_bytes(&bytes).expect("parses");
    g.bench_function("emit", |b| b.iter(|| black_box(&repr).to_bytes().expect("emits")));
    g.finish();
}

criterion_group!(benches, parse);
criterion_main!(benches);
