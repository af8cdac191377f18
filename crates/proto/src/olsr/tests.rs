//! OLSR driven directly, sans IO: a tiny harness delivers every packet
//! instantly and losslessly along a scripted set of links.

use std::collections::BTreeSet;

use binc_wire::{
    LinkBlock, LinkCode, LinkType, MessageBody, MessageRepr, NeighborType, PacketRepr, TcRepr, msg_type, node_to_addr,
};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use super::*;
use crate::Route;
use crate::testnet::{Links, TestNet, secs};

type Net = TestNet<Olsr>;

fn net(n: u32, seed: u64) -> Net {
    TestNet::new(
        (0..n)
            .map(|i| Olsr::new(i, OlsrParams::default(), Pcg64Mcg::seed_from_u64(seed * 1000 + u64::from(i))))
            .collect(),
    )
}

trait OlsrLog {
    fn codes(&self, from: NodeId, about: NodeId) -> Vec<(LinkType, NeighborType)>;
}

impl OlsrLog for Net {
    /// The link codes `from` advertised about `about`, consecutive repeats
    /// merged, in order.
    fn codes(&self, from: NodeId, about: NodeId) -> Vec<(LinkType, NeighborType)> {
        let addr = node_to_addr(about);
        let mut v: Vec<(LinkType, NeighborType)> = Vec::new();
        for sent in self.log.iter().filter(|s| s.from == from) {
            for m in &sent.packet.messages {
                if let MessageBody::Hello(h) = &m.body {
                    for b in h.blocks.iter().filter(|b| b.addrs.contains(&addr)) {
                        let c = (b.code.link_type(), b.code.neighbor_type());
                        if v.last() != Some(&c) {
                            v.push(c);
                        }
                    }
                }
            }
        }
        v
    }
}

const ASYM: (LinkType, NeighborType) = (LinkType::Asym, NeighborType::NotNeigh);
const SYM: (LinkType, NeighborType) = (LinkType::Sym, NeighborType::SymNeigh);
const MPR: (LinkType, NeighborType) = (LinkType::Sym, NeighborType::MprNeigh);

#[test]
fn three_node_chain_link_codes_progress_and_only_the_middle_sends_tc() {
    for seed in 1..=5 {
        let mut net = net(3, seed);
        // Phase 1: only 0 - 1. The node that speaks second heard the other
        // first: it reports ASYM, then SYM once its HELLO has been heard.
        net.run(20.0, &Links::short(&[(0, 1)]));
        let first = if net.log.iter().find(|s| s.from < 2).unwrap().from == 0 { 0 } else { 1 };
        let second = 1 - first;
        assert_eq!(net.codes(second, first), vec![ASYM, SYM], "seed {seed}");
        assert_eq!(net.codes(first, second), vec![SYM], "seed {seed}");
        // Phase 2: 2 joins on the far side of 1; the ends select 1 as MPR.
        net.run(40.0, &Links::short(&[(0, 1), (1, 2)]));
        assert_eq!(net.codes(0, 1).last(), Some(&MPR), "seed {seed}");
        assert_eq!(net.codes(2, 1).last(), Some(&MPR), "seed {seed}");
        assert_eq!(net.codes(1, 0).last(), Some(&SYM));
        assert_eq!(net.codes(1, 2).last(), Some(&SYM));
        assert_eq!(net.nodes[0].mpr_set(net.now), BTreeSet::from([1]));
        assert!(net.nodes[1].mpr_set(net.now).is_empty());
        // Only the middle node has MPR selectors, so only it sends TC, and
        // it advertises both ends.
        let tcs: Vec<_> = net.messages(msg_type::TC).collect();
        assert!(!tcs.is_empty());
        assert!(tcs.iter().all(|(s, m)| *s == 1 && m.originator == node_to_addr(1)), "seed {seed}");
        let MessageBody::Tc(last) = &tcs.last().unwrap().1.body else { unreachable!() };
        assert_eq!(last.advertised, vec![node_to_addr(0), node_to_addr(2)]);
        // The ends route to each other through 1.
        let r = net.nodes[0].routing_snapshot(net.now);
        assert_eq!(
            r.routes,
            vec![Route { destination: 1, next_hop: 1, hops: 1 }, Route { destination: 2, next_hop: 1, hops: 2 }]
        );
        // A HELLO carries a BEACON in the same packet.
        let p = &net.log.iter().find(|s| s.packet.messages[0].msg_type() == msg_type::HELLO).unwrap().packet;
        assert_eq!(p.messages[1].msg_type(), msg_type::BEACON);
    }
}

#[test]
fn chain_floods_tc_through_mprs_once_and_routes_every_hop() {
    let chain: Vec<(NodeId, NodeId)> = (0..5).map(|i| (i, i + 1)).collect();
    let mut net = net(6, 9);
    net.run(60.0, &Links::short(&chain));
    for a in 0..6u32 {
        let r = net.nodes[a as usize].routing_snapshot(net.now);
        let got: Vec<(NodeId, u32)> = r.routes.iter().map(|r| (r.destination, r.hops)).collect();
        let want: Vec<(NodeId, u32)> = (0..6u32).filter(|&b| b != a).map(|b| (b, a.abs_diff(b))).collect();
        assert_eq!(got, want, "routes of {a}");
        for route in &r.routes {
            let toward = if route.destination > a { a + 1 } else { a - 1 };
            assert_eq!(route.next_hop, toward);
        }
    }
    // No node relays the same (originator, sequence) twice.
    let mut seen = BTreeSet::new();
    for (s, m) in net.messages(msg_type::TC) {
        if m.originator != node_to_addr(s) {
            assert!(seen.insert((s, m.originator, m.sequence)), "{s} relayed {:?} twice", (m.originator, m.sequence));
            assert!(m.hop_count >= 1 && m.ttl < 255);
        }
    }
    assert!(!seen.is_empty(), "TCs were relayed");
}

#[test]
fn unknown_message_types_are_forwarded_by_the_default_algorithm() {
    let chain: Vec<(NodeId, NodeId)> = (0..4).map(|i| (i, i + 1)).collect();
    let mut net = net(5, 3);
    net.run(30.0, &Links::short(&chain));
    let private = MessageRepr {
        vtime: 0x86,
        originator: node_to_addr(0),
        ttl: 255,
        hop_count: 0,
        sequence: 60_000,
        body: MessageBody::Unknown { msg_type: 200, bytes: vec![1, 2, 3, 4] },
    };
    let bytes = PacketRepr { sequence: 1, messages: vec![private] }.to_bytes().unwrap();
    net.log.clear();
    net.inject(0, Channel::Short, bytes, &Links::short(&chain));
    net.run(40.0, &Links::short(&chain));
    let relays: Vec<(NodeId, u8)> = net.messages(200).map(|(s, m)| (s, m.hop_count)).collect();
    // Sent by 0, relayed once by each MPR 1, 2, 3; 4 (the end) does not relay.
    assert_eq!(relays, vec![(0, 0), (1, 1), (2, 2), (3, 3)]);
}

#[test]
fn lost_neighbour_expires_and_empty_tc_follows() {
    let mut net = net(3, 4);
    net.run(30.0, &Links::short(&[(0, 1), (1, 2)]));
    assert!(net.nodes[1].repositories().nb.selectors(net.now).count() == 2);
    // Both ends vanish: after NEIGHB_HOLD_TIME 1 has no neighbour left and
    // announces an empty TC (section 9.3).
    net.log.clear();
    net.run(60.0, &Links::short(&[]));
    assert!(net.nodes[1].routing_snapshot(net.now).routes.is_empty());
    let empty_tc =
        net.messages(msg_type::TC).any(|(_, m)| matches!(&m.body, MessageBody::Tc(t) if t.advertised.is_empty()));
    assert!(empty_tc, "an empty TC withdraws the old topology");
    let last_hello = net.messages(msg_type::HELLO).filter(|(s, _)| *s == 1).last().unwrap().1.clone();
    let MessageBody::Hello(h) = last_hello.body else { unreachable!() };
    assert!(h.blocks.is_empty(), "expired links are no longer advertised");
}

#[test]
fn lost_link_code_removes_symmetry_at_once() {
    // A HELLO listing us with LOST_LINK makes the link asymmetric now.
    let mut a = Olsr::new(0, OlsrParams::default(), Pcg64Mcg::seed_from_u64(1));
    let t = secs(1.0);
    let hello = |code: LinkCode| MessageRepr {
        vtime: 0x86,
        originator: node_to_addr(1),
        ttl: 1,
        hop_count: 0,
        sequence: 1,
        body: MessageBody::Hello(HelloRepr {
            htime: 5,
            willingness: 3,
            blocks: vec![LinkBlock { code, addrs: vec![node_to_addr(0)] }],
        }),
    };
    let send = |a: &mut Olsr, m: MessageRepr, at: SimTime| {
        let bytes = PacketRepr { sequence: 1, messages: vec![m] }.to_bytes().unwrap();
        a.on_receive(
            at,
            Received { channel: Channel::Short, source: 1, bytes: &bytes },
            &Kinematics::default(),
            &mut Vec::new(),
        );
    };
    send(&mut a, hello(LinkCode::new(LinkType::Asym, NeighborType::NotNeigh)), t);
    assert!(a.repositories().nb.is_sym_neighbour(1, t));
    send(&mut a, hello(LinkCode::new(LinkType::Lost, NeighborType::NotNeigh)), secs(2.0));
    assert!(!a.repositories().nb.is_sym_neighbour(1, secs(2.0)));
    // Invalid link codes are ignored entirely.
    send(&mut a, hello(LinkCode(0x12)), secs(3.0));
    assert!(!a.repositories().nb.is_sym_neighbour(1, secs(3.0)));
}

#[test]
fn a_tc_from_a_non_symmetric_relay_is_discarded_unrecorded_and_a_symmetric_copy_counts() {
    // RFC 3626 sections 3.4 and 9.5: a TC relayed by a node that is not a
    // symmetric neighbour is discarded before processing, so it does not
    // enter the duplicate set: the same TC relayed by a symmetric
    // neighbour is processed, once.
    let mut a = Olsr::new(0, OlsrParams::default(), Pcg64Mcg::seed_from_u64(1));
    let tc = MessageRepr {
        vtime: 0x86,
        originator: node_to_addr(9),
        ttl: 200,
        hop_count: 3,
        sequence: 77,
        body: MessageBody::Tc(TcRepr { ansn: 1, advertised: vec![node_to_addr(8)] }),
    };
    let hello = MessageRepr {
        vtime: 0x86,
        originator: node_to_addr(5),
        ttl: 1,
        hop_count: 0,
        sequence: 1,
        body: MessageBody::Hello(HelloRepr {
            htime: 5,
            willingness: 3,
            blocks: vec![LinkBlock {
                code: LinkCode::new(LinkType::Sym, NeighborType::SymNeigh),
                addrs: vec![node_to_addr(0)],
            }],
        }),
    };
    let send = |a: &mut Olsr, source: NodeId, m: &MessageRepr| {
        let bytes = PacketRepr { sequence: 1, messages: vec![m.clone()] }.to_bytes().unwrap();
        let rx = Received { channel: Channel::Short, source, bytes: &bytes };
        a.on_receive(secs(1.0), rx, &Kinematics::default(), &mut Vec::new());
    };
    send(&mut a, 4, &tc);
    assert!(a.repositories().topology.is_empty() && a.repositories().duplicates.is_empty());
    send(&mut a, 5, &hello);
    assert!(a.repositories().nb.is_sym_neighbour(5, secs(1.0)));
    send(&mut a, 5, &tc);
    assert_eq!(a.repositories().topology.len(), 1, "processed from the symmetric relay");
    send(&mut a, 4, &tc);
    send(&mut a, 5, &tc);
    assert_eq!(a.stats().rx_stale, 2, "then every copy is a duplicate");
}

#[test]
fn a_motion_report_and_the_link_it_came_with_expire_at_the_same_instant() {
    // One rule for every validity time: a tuple is valid until and
    // including its time. The HELLO and the BEACON of one packet share a
    // Vtime, so the link tuple and the motion report end together.
    let mut b = Olsr::new(1, OlsrParams::default(), Pcg64Mcg::seed_from_u64(2));
    let mut out = Vec::new();
    let mut t0 = SimTime::ZERO;
    while out.is_empty() {
        t0 = b.poll_at();
        b.on_timer(t0, &Kinematics::default(), &mut out);
    }
    let mut a = Olsr::new(0, OlsrParams::default(), Pcg64Mcg::seed_from_u64(1));
    let rx = Received { channel: Channel::Short, source: 1, bytes: &out[0].bytes };
    a.on_receive(t0, rx, &Kinematics::default(), &mut Vec::new());
    let end = t0 + SimDuration::from_secs_f64(binc_wire::decode_vtime(binc_wire::encode_vtime(6.0)));
    for (t, valid) in [(end, true), (end + SimDuration(1), false)] {
        let heard = a.repositories().nb.links[&1].asym_time >= t;
        let reported = a.neighbours().valid_at(t).count() == 1;
        assert_eq!((heard, reported), (valid, valid), "at {t:?}");
    }
}

fn both_net(n: u32, seed: u64) -> Net {
    let params = OlsrParams { interfaces: Interfaces::Both, ..OlsrParams::default() };
    TestNet::new((0..n).map(|i| Olsr::new(i, params, Pcg64Mcg::seed_from_u64(seed * 1000 + u64::from(i)))).collect())
}

#[test]
fn two_interface_nodes_declare_their_long_address_and_route_over_either_radio() {
    use binc_wire::second_iface_addr;
    // 0 - 1 and 2 - 3 on the short radio; 1 - 2 and 1 - 4 on the long one.
    let links = Links::short(&[(0, 1), (2, 3)]).with_long(&[(1, 2), (1, 4)]);
    for seed in 1..=3 {
        let mut net = both_net(5, seed);
        net.run(40.0, &links);
        let now = net.now;
        // Every node floods MIDs declaring exactly its second interface,
        // on both radios.
        let mut declared = BTreeSet::new();
        for (_, m) in net.messages(msg_type::MID) {
            let MessageBody::Mid(mid) = &m.body else { panic!("a MID body") };
            let origin = binc_wire::addr_to_node(m.originator).unwrap();
            assert_eq!(mid.interfaces, vec![second_iface_addr(origin)]);
            declared.insert(origin);
        }
        assert_eq!(declared, (0..5).collect::<BTreeSet<_>>());
        let own_mid = |m: &MessageRepr| m.msg_type() == msg_type::MID && m.originator == node_to_addr(1);
        let mid_channels: BTreeSet<Channel> = net
            .log
            .iter()
            .filter(|s| s.from == 1 && s.packet.messages.iter().any(own_mid))
            .map(|s| s.channel)
            .collect();
        assert_eq!(mid_channels.len(), 2, "sent on both interfaces");
        // Node 0 knows every long address from the MIDs.
        let assoc = &net.nodes[0].second_interface().unwrap().associations;
        for k in 1..5 {
            assert_eq!(assoc.main_of(now, second_iface_addr(k)), Some(k), "seed {seed}");
        }
        // 1's long HELLOs list 4 under its long address only: 2 has 4 as a
        // 2-hop neighbour through 1 because the MID said whose it is.
        let nb2 = &net.nodes[2].second_interface().unwrap().nb;
        assert!(nb2.two_hop_pairs(now).any(|p| p == (1, 4)), "seed {seed}");
        // 1's short HELLOs list 0 as a short link and 2 and 4, linked on
        // the other radio, under their main addresses as UNSPEC_LINK.
        let last_short_hello = net
            .log
            .iter()
            .rev()
            .filter(|s| s.from == 1 && s.channel == Channel::Short)
            .find_map(|s| {
                s.packet
                    .messages
                    .iter()
                    .find_map(|m| if let MessageBody::Hello(h) = &m.body { Some(h.clone()) } else { None })
            })
            .unwrap();
        let code_of = |a| last_short_hello.blocks.iter().find(|b| b.addrs.contains(&a)).map(|b| b.code.link_type());
        assert_eq!(code_of(node_to_addr(0)), Some(LinkType::Sym));
        assert_eq!(code_of(node_to_addr(2)), Some(LinkType::Unspec));
        assert_eq!(code_of(node_to_addr(4)), Some(LinkType::Unspec));
        assert_eq!(code_of(second_iface_addr(2)), None, "long addresses stay on the long radio");
        // Routes take the radio that reaches the next hop.
        let hop = |net: &mut Net, a: NodeId, d: NodeId| net.nodes[a as usize].next_hop(now, d);
        let via = |node, channel| Some(NextHop { node, channel });
        assert_eq!(hop(&mut net, 0, 3), via(1, Channel::Short));
        assert_eq!(hop(&mut net, 1, 3), via(2, Channel::Long));
        assert_eq!(hop(&mut net, 2, 0), via(1, Channel::Long));
        assert_eq!(hop(&mut net, 3, 4), via(2, Channel::Short));
        assert_eq!(hop(&mut net, 4, 0), via(1, Channel::Long));
        let r = net.nodes[3].routing_snapshot(now).routes;
        assert_eq!(r.iter().find(|r| r.destination == 4).map(|r| r.hops), Some(3));
    }
}

#[test]
fn a_listed_interface_address_is_read_through_the_association_set() {
    use super::interfaces::{InterfaceAssociationSet, listed_node};
    use binc_wire::second_iface_addr;
    let mut assoc = InterfaceAssociationSet::default();
    let t = secs(1.0);
    assert_eq!(listed_node(0, t, &assoc, second_iface_addr(0)), Some(0), "own addresses are the node");
    assert_eq!(listed_node(0, t, &assoc, node_to_addr(0)), Some(0));
    assert_eq!(listed_node(0, t, &assoc, node_to_addr(4)), Some(4), "a main address");
    let undeclared = listed_node(0, t, &assoc, second_iface_addr(4));
    assert_eq!(undeclared, Some(u32::from(second_iface_addr(4))), "not declared yet: stands for itself");
    assert!(!super::interfaces::is_node(undeclared.unwrap()));
    assert_eq!(listed_node(0, t, &assoc, std::net::Ipv4Addr::new(0, 0, 0, 9)), None, "no one's");
    assoc.process_mid(t, 4, &[second_iface_addr(4)], SimDuration::from_secs_f64(15.0));
    assert_eq!(listed_node(0, t, &assoc, second_iface_addr(4)), Some(4));
    assert_eq!(listed_node(0, secs(16.0), &assoc, second_iface_addr(4)), Some(4), "valid until and at its time");
    assert_eq!(listed_node(0, secs(16.000001), &assoc, second_iface_addr(4)), undeclared, "then expired");
}

#[test]
fn a_chain_on_the_long_radio_alone_routes_before_and_after_the_mids() {
    // 0 ~ 1 ~ 2 on the long radio only: 1's HELLOs list 0 and 2 under
    // their long addresses. Until a MID declares them, each end still has
    // the other as a strict 2-hop neighbour to cover, so it selects 1 as
    // MPR, and 1 relays the MIDs and TCs that give the routes.
    let links = Links::short(&[]).with_long(&[(0, 1), (1, 2)]);
    for seed in 1..=3 {
        let mut net = both_net(3, seed);
        net.run(30.0, &links);
        let now = net.now;
        assert_eq!(net.nodes[0].mpr_set(now), BTreeSet::from([1]), "seed {seed}");
        let via = Some(NextHop { node: 1, channel: Channel::Long });
        assert_eq!(net.nodes[0].next_hop(now, 2), via, "seed {seed}");
        assert_eq!(net.nodes[2].next_hop(now, 0), via, "seed {seed}");
        let assoc = &net.nodes[0].second_interface().unwrap().associations;
        assert_eq!(assoc.main_of(now, binc_wire::second_iface_addr(2)), Some(2), "2's MID came through 1");
        // 0's own MIDs keep MID_INTERVAL (5 s), up to MAXJITTER (0.5 s) early.
        let t = OlsrTiming::default();
        let mut sent: Vec<SimTime> = net
            .log
            .iter()
            .filter(|s| s.from == 0 && s.channel == Channel::Long)
            .filter(|s| {
                s.packet.messages.iter().any(|m| m.msg_type() == msg_type::MID && m.originator == node_to_addr(0))
            })
            .map(|s| s.at)
            .collect();
        sent.dedup();
        assert!(sent.len() >= 5, "seed {seed}: {sent:?}");
        for w in sent.windows(2) {
            let gap = SimDuration(w[1].0 - w[0].0);
            assert!(gap >= t.tc_interval - t.max_jitter && gap <= t.tc_interval, "seed {seed}: gap {gap:?}");
        }
    }
}
