//! BINC's clustering driven directly on scripted neighbourhoods (the
//! two-channel test network of [`crate::testnet`]): the election rounds,
//! merging, splitting and overlapping of Section IV-B-2/3, and the farewell
//! HTC of a head that steps down.

use std::sync::Arc;

use binc_wire::{MessageBody, msg_type, node_to_addr};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use super::cluster::Role;
use super::{Binc, BincParams};
use crate::law::NoGroupLaw;
use crate::testnet::{Links, TestNet, secs};
use crate::{Channel, NodeId, Protocol};

fn net(n: u32, seed: u64) -> TestNet<Binc> {
    let node = |i: u32| {
        let rng = Pcg64Mcg::seed_from_u64(seed * 1000 + u64::from(i));
        Binc::new(i, BincParams::default(), rng, Arc::new(NoGroupLaw))
    };
    TestNet::new((0..n).map(node).collect())
}

fn head_of(net: &TestNet<Binc>, i: NodeId) -> Option<(NodeId, u8)> {
    match net.nodes[i as usize].role() {
        Role::Member { head, hops, .. } => Some((head, hops)),
        Role::Head { .. } => Some((i, 0)),
        Role::Unclustered { .. } => None,
    }
}

fn round_of_head(net: &TestNet<Binc>, i: NodeId) -> Option<u8> {
    match net.nodes[i as usize].role() {
        Role::Head { round, .. } => Some(round),
        _ => None,
    }
}

#[test]
fn on_a_line_the_first_round_elects_the_highest_degree_and_the_far_end_heads_a_later_round() {
    for seed in 1..=4 {
        // 0 - 1 - 2 - 3 - 4: 1, 2 and 3 have degree 2; 1 wins on id within
        // its 2-hop neighbourhood (round 1 starts at 6 s). Its CMN reaches
        // 0 and 2 directly and 3 through 2. Node 4, three hops away, is
        // left out of round 1 and waits MAX_WAITING_TIME.
        let mut net = net(5, seed);
        let line = Links::short(&[(0, 1), (1, 2), (2, 3), (3, 4)]);
        net.run(14.0, &line);
        assert_eq!(round_of_head(&net, 1), Some(1), "seed {seed}");
        assert_eq!(head_of(&net, 0), Some((1, 1)));
        assert_eq!(head_of(&net, 2), Some((1, 1)));
        assert_eq!(head_of(&net, 3), Some((1, 2)));
        assert_eq!(head_of(&net, 4), None, "seed {seed}");
        // A later round ignores clustered nodes: 4 wins it, and 3, one hop
        // from 4 but two from 1, switches to the nearer head (overlap).
        net.run(60.0, &line);
        assert!(round_of_head(&net, 4).is_some_and(|r| r >= 2), "seed {seed}: {:?}", net.nodes[4].role());
        assert_eq!(head_of(&net, 3), Some((4, 1)));
        assert_eq!(head_of(&net, 2), Some((1, 1)), "a tie in hops stays put");
        // Only heads send CMNs, with TTL 2.
        for (from, m) in net.messages(msg_type::CMN) {
            if m.hop_count == 0 {
                assert!(from == 1 || from == 4, "CMN from {from}");
                assert_eq!(m.ttl, 2);
            }
        }
    }
}

#[test]
fn merge_the_head_with_the_lower_degree_steps_down_and_says_farewell() {
    // Star 0 (leaves 1, 2, 3) and star 10 (leaves 11, 12): two heads. Then
    // the heads meet: 10 hears 0's CMN, which advertises the higher degree,
    // and steps down into 0's cluster; its last HTC withdraws its cluster.
    let mut net = net(13, 7);
    let apart = Links::short(&[(0, 1), (0, 2), (0, 3), (10, 11), (10, 12)]);
    net.run(30.0, &apart);
    assert_eq!(round_of_head(&net, 0), Some(1));
    assert_eq!(round_of_head(&net, 10), Some(1));
    let together = Links::short(&[(0, 1), (0, 2), (0, 3), (10, 11), (10, 12), (0, 10)]).with_long(&[(0, 10)]);
    net.run(60.0, &together);
    assert_eq!(head_of(&net, 10), Some((0, 1)));
    assert_eq!(round_of_head(&net, 0), Some(1), "the stronger head stays");
    assert!(!net.nodes[10].long_channel_enabled(), "a member's long radio is off");
    let farewell = net.log.iter().any(|s| {
        s.from == 10
            && s.channel == Channel::Long
            && s.at > secs(30.0)
            && s.packet.messages.iter().any(|m| {
                m.originator == node_to_addr(10)
                    && matches!(&m.body, MessageBody::Htc(h) if h.heads.is_empty() && h.members.is_empty())
            })
    });
    assert!(farewell, "10 withdrew its cluster with an empty HTC on the long channel");
    // Its former members end up in 0's cluster, two hops from 0.
    net.run(120.0, &together);
    assert_eq!(head_of(&net, 11), Some((0, 2)));
    assert_eq!(head_of(&net, 12), Some((0, 2)));
}

#[test]
fn split_a_member_out_of_reach_waits_max_waiting_time_then_heads_its_own() {
    // 1 - 0 - 2: 0 heads. At 30 s node 2 loses its link: it stays a member
    // until no CMN has come for MAX_WAITING_TIME (10 s), then starts a new
    // round and, alone, heads its own cluster.
    let mut net = net(3, 3);
    let both = Links::short(&[(0, 1), (0, 2)]);
    net.run(30.0, &both);
    assert_eq!(head_of(&net, 2), Some((0, 1)));
    let Role::Member { last_cmn, .. } = net.nodes[2].role() else { unreachable!() };
    let alone = Links::short(&[(0, 1)]);
    let mut t = 30.0;
    while t < 60.0 {
        t += 0.25;
        net.run(t, &alone);
        let now = net.now;
        match net.nodes[2].role() {
            Role::Member { head: 0, .. } => {
                assert!(now <= last_cmn + BincParams::default().max_waiting_time + secs_d(2.0), "left too late")
            }
            Role::Unclustered { round, .. } => {
                assert!(round >= 2);
                assert!(now > last_cmn + BincParams::default().max_waiting_time, "left before MAX_WAITING_TIME");
            }
            Role::Head { round, since } => {
                assert!(round >= 2 && since > last_cmn + BincParams::default().max_waiting_time);
                break;
            }
            other => panic!("unexpected {other:?}"),
        }
    }
    assert!(net.nodes[2].role().is_head(), "2 heads its own cluster by 60 s");
    assert_eq!(head_of(&net, 1), Some((0, 1)), "the rest of the cluster is untouched");
}

fn secs_d(s: f64) -> crate::SimDuration {
    crate::SimDuration::from_secs_f64(s)
}

#[test]
fn overlap_a_member_switches_only_to_a_strictly_nearer_head() {
    // Cluster of 0: 1 and 2 at one hop, 5 at two hops (via 1). Star 10
    // with 11, 12, 13. At 30 s, 5 meets 10: 10's CMN reaches 5 directly
    // (1 hop < 2: 5 switches) and 1 through 5 (2 hops > 1: 1 stays).
    let mut net = net(14, 5);
    let before = Links::short(&[(0, 1), (0, 2), (1, 5), (10, 11), (10, 12), (10, 13)]);
    net.run(30.0, &before);
    assert_eq!(head_of(&net, 5), Some((0, 2)));
    assert_eq!(head_of(&net, 11), Some((10, 1)));
    let after = Links::short(&[(0, 1), (0, 2), (1, 5), (10, 11), (10, 12), (10, 13), (5, 10)]);
    net.run(45.0, &after);
    assert_eq!(head_of(&net, 5), Some((10, 1)), "5 switched to the nearer head");
    assert_eq!(head_of(&net, 1), Some((0, 1)), "1 stays: 10 is not nearer");
    assert!(net.nodes[0].role().is_head() && net.nodes[10].role().is_head(), "heads 3 hops apart do not merge");
}

#[test]
fn a_cmn_is_processed_once_whoever_relays_it() {
    // A CMN relayed twice, by two nodes not (yet) symmetric neighbours:
    // the first copy makes the node a member, the second is a duplicate
    // (RFC 3626 section 3.4), not a second membership.
    let mut net = net(6, 1);
    let cmn = binc_wire::MessageRepr {
        vtime: 0x86,
        originator: node_to_addr(1),
        ttl: 1,
        hop_count: 1,
        sequence: 5,
        body: MessageBody::Cmn(binc_wire::CmnRepr { force: [0.0; 2], degree: 3, round: 1, members: Vec::new() }),
    };
    let bytes = binc_wire::PacketRepr { sequence: 1, messages: vec![cmn] }.to_bytes().unwrap();
    let star = Links::short(&[(2, 5), (3, 5)]);
    net.run(1.0, &star);
    net.inject(2, Channel::Short, bytes.clone(), &star);
    net.inject(3, Channel::Short, bytes, &star);
    assert_eq!(head_of(&net, 5), Some((1, 2)));
    assert_eq!(net.nodes[5].stats().rx_stale, 1);
}

#[test]
fn a_triggered_htc_tells_the_other_heads_of_a_new_member_before_the_periodic_one() {
    // Stars 0 (leaves 1, 2, 3) and 10 (leaves 11, 12), the heads linked on
    // the long channel, HTCs only every 60 s. At 60 s node 4 joins 0. With
    // triggered HTCs (at most one per 1 s) 10 learns 4's cluster within
    // 8 s (4 hears a CMN within 2 s and 0's next HELLO round is within 2 s
    // after that); without, not before 0's next periodic HTC.
    let learnt = |trigger: Option<f64>| {
        let params = BincParams {
            htc_interval: secs_d(60.0),
            htc_trigger: trigger.map(secs_d),
            timing: crate::olsr::OlsrTiming { top_hold: secs_d(180.0), ..Default::default() },
            ..BincParams::default()
        };
        let node = |i: u32| Binc::new(i, params, Pcg64Mcg::seed_from_u64(40 + u64::from(i)), Arc::new(NoGroupLaw));
        let mut net = TestNet::new((0..13).map(node).collect());
        let star = |with_4: bool| {
            let mut l = vec![(0, 1), (0, 2), (0, 3), (10, 11), (10, 12)];
            if with_4 {
                l.push((0, 4));
            }
            Links::short(&l).with_long(&[(0, 10)])
        };
        net.run(60.0, &star(false));
        assert!(net.nodes[0].role().is_head() && net.nodes[10].role().is_head());
        let mut t = 60.0;
        while t < 100.0 {
            t += 0.5;
            net.run(t, &star(true));
            if net.nodes[10].topology.clusters.cluster_of(4, net.now) == Some(0) {
                return t - 60.0;
            }
        }
        f64::INFINITY
    };
    let fast = learnt(Some(1.0));
    assert!(fast <= 8.0, "with triggered HTCs: {fast} s");
    let slow = learnt(None);
    assert!(slow > 8.0, "periodic HTCs only: {slow} s");
}

#[test]
fn triggered_htcs_are_rate_limited() {
    // A leaf that comes and goes every 10 s changes 0's member list more
    // often than a 15 s limit allows: 0 sends triggered HTCs, never two
    // within 15 s (the periodic ones come every 300 s here).
    let params = BincParams {
        htc_interval: secs_d(300.0),
        htc_trigger: Some(secs_d(15.0)),
        timing: crate::olsr::OlsrTiming { top_hold: secs_d(900.0), ..Default::default() },
        ..BincParams::default()
    };
    let node = |i: u32| Binc::new(i, params, Pcg64Mcg::seed_from_u64(70 + u64::from(i)), Arc::new(NoGroupLaw));
    let mut net = TestNet::new((0..11).map(node).collect());
    let links = |k: u32| {
        let mut l = vec![(0, 1), (0, 2), (10, 3)];
        if k % 2 == 0 {
            l.push((0, 4));
        }
        Links::short(&l).with_long(&[(0, 10)])
    };
    net.run(30.0, &links(1));
    let before = net.log.len();
    for k in 0..12 {
        net.run(30.0 + 10.0 * f64::from(k + 1), &links(k));
    }
    let own_htc = |s: &&crate::testnet::Sent| {
        s.from == 0
            && s.channel == Channel::Long
            && s.packet
                .messages
                .iter()
                .any(|m| m.originator == node_to_addr(0) && matches!(m.body, MessageBody::Htc(_)))
    };
    let htcs: Vec<f64> = net.log[before..].iter().filter(own_htc).map(|s| s.at.as_secs_f64()).collect();
    assert!(htcs.len() >= 3, "membership changes trigger HTCs: {htcs:?}");
    for w in htcs.windows(2) {
        assert!(w[1] - w[0] >= 15.0 - 1e-6, "at most one per 15 s: {htcs:?}");
    }
}

fn net_with(n: u32, seed: u64, params: BincParams) -> TestNet<Binc> {
    let node = |i: u32| Binc::new(i, params, Pcg64Mcg::seed_from_u64(seed * 1000 + u64::from(i)), Arc::new(NoGroupLaw));
    TestNet::new((0..n).map(node).collect())
}

#[test]
fn a_cmn_heard_over_a_one_way_link_makes_a_member_only_under_the_papers_rule() {
    // Star 0 (leaves 1, 2, 3); 4 and 5 linked to each other, and 4 hears
    // 0 one way (0 never hears 4). Under the paper's rule 0's CMN makes 4
    // a member at one hop of a head it has no link with; on the links
    // routing uses, 4 stays out of 0's cluster and clusters with 5.
    let links = Links::short(&[(0, 1), (0, 2), (0, 3), (4, 5)]).with_one_way(&[(0, 4)]);
    for seed in 1..=3 {
        let mut paper = net(6, seed);
        paper.run(40.0, &links);
        assert_eq!(head_of(&paper, 4), Some((0, 1)), "seed {seed}: the paper's rule");
        for membership in [super::Membership::Symmetric, super::Membership::Links] {
            let mut linked = net_with(6, seed, BincParams { membership, ..BincParams::default() });
            linked.run(40.0, &links);
            let h = head_of(&linked, 4).map(|(h, _)| h);
            assert!(h == Some(4) || h == Some(5), "seed {seed}, {membership:?}: 4 is in {h:?}'s cluster");
            assert_eq!(head_of(&linked, 1), Some((0, 1)), "seed {seed}: the star is untouched");
        }
    }
}

#[test]
fn on_the_links_routing_uses_a_member_whose_head_left_its_two_hop_set_leaves_though_cmns_still_arrive() {
    // Star 0 (leaves 1, 2, 3), and 4 and 6 behind 1: members two hops
    // from 0, with 1 as 0's MPR. At 30 s the link 1-4 fades to one way: 4
    // still hears 1, and so 0's CMNs relayed by 1 (its MPR for 6), but 1
    // no longer hears 4. Under the paper's
    // rule the relayed CMNs keep 4 in a cluster it has no route into. When
    // only CMNs over symmetric links count, they no longer refresh 4's
    // membership, and it leaves MAX_WAITING_TIME after the last; on the links
    // routing uses, 4 leaves once its link to 1 is no longer symmetric
    // (within NEIGHB_HOLD, 6 s, and a HELLO interval).
    let before = Links::short(&[(0, 1), (0, 2), (0, 3), (1, 4), (1, 6)]);
    let after = Links::short(&[(0, 1), (0, 2), (0, 3), (1, 6)]).with_one_way(&[(1, 4)]);
    for seed in 1..=3 {
        let mut paper = net(7, seed);
        paper.run(30.0, &before);
        assert_eq!(head_of(&paper, 4), Some((0, 2)), "seed {seed}");
        paper.run(90.0, &after);
        assert_eq!(head_of(&paper, 4), Some((0, 2)), "seed {seed}: the paper's rule keeps 4");
        let left_after = |membership: super::Membership| {
            let mut linked = net_with(7, seed, BincParams { membership, ..BincParams::default() });
            linked.run(30.0, &before);
            assert_eq!(head_of(&linked, 4), Some((0, 2)), "seed {seed}");
            let mut t = 30.0;
            while head_of(&linked, 4) == Some((0, 2)) {
                t += 0.25;
                assert!(t <= 60.0, "seed {seed}, {membership:?}: 4 still in 0's cluster at {t} s");
                linked.run(t, &after);
            }
            linked.run(90.0, &after);
            assert_ne!(head_of(&linked, 4).map(|(h, _)| h), Some(0), "seed {seed}: 4 did not come back");
            t - 30.0
        };
        let links = left_after(super::Membership::Links);
        assert!(links <= 8.25, "seed {seed}: left {links} s after the link faded");
        let symmetric = left_after(super::Membership::Symmetric);
        // The link stays symmetric in 4's view for up to NEIGHB_HOLD, and
        // CMNs over it count until then; MAX_WAITING_TIME runs from there.
        assert!(symmetric > 10.0 && symmetric <= 6.0 + 10.0 + 2.25, "seed {seed}: left after {symmetric} s");
    }
}

#[test]
fn a_head_that_hears_htcs_over_a_link_not_yet_symmetric_takes_their_lists_only_when_the_directory_is_heard() {
    // Stars 0 (leaves 1, 2) and 10 (leaves 11, 12), heads linked on the
    // long channel; head 20, alone on the short channel, hears 10 one way
    // on the long channel (a link that has not passed link sensing: 10
    // never hears 20). Under the paper's rule 20 takes nothing from 10's
    // HTCs; with the heard directory it has 10's list within one T_HTC
    // (5 s) of the clusters forming, and still no route to them, since it
    // has no symmetric long link. 0's HTCs do not reach 20 either way: 0
    // has no reason to pick 10 as an MPR (20 is not 10's neighbour), so
    // 10 does not relay them.
    let links =
        Links::short(&[(0, 1), (0, 2), (10, 11), (10, 12)]).with_long(&[(0, 10)]).with_long_one_way(&[(10, 20)]);
    for seed in 1..=3 {
        for directory in [super::Directory::Paper, super::Directory::Heard] {
            let mut net = net_with(21, seed, BincParams { directory, ..BincParams::default() });
            // Elections at 6 s; CMNs, HELLOs and a first HTC within 5 s.
            net.run(20.0, &links);
            for h in [0, 10, 20] {
                assert!(net.nodes[h as usize].role().is_head(), "seed {seed}: {h} heads");
            }
            let now = net.now;
            let d = &net.nodes[20].topology.clusters;
            let learnt = [d.cluster_of(1, now), d.cluster_of(11, now), d.cluster_of(10, now)];
            match directory {
                super::Directory::Paper => assert_eq!(learnt, [None; 3], "seed {seed}"),
                super::Directory::Heard => assert_eq!(learnt, [None, Some(10), Some(10)], "seed {seed}"),
            }
            assert_eq!(
                net.nodes[20].route_failure(now, 11, None, Some(10)),
                Some(match directory {
                    super::Directory::Paper => crate::NoRouteCause::NoListFromDestinationsHead,
                    super::Directory::Heard => crate::NoRouteCause::DestinationHeadUnreachable,
                }),
                "seed {seed}, {directory:?}"
            );
            // The other heads, linked both ways, know each other either way.
            assert_eq!(net.nodes[0].topology.clusters.cluster_of(11, now), Some(10), "seed {seed}");
        }
    }
}

#[test]
fn a_new_head_link_is_routable_after_the_c_hellos_its_hysteresis_needs_and_one_htc() {
    // Stars 0 (leaves 1, 2) and 10 (leaves 11, 12), heads apart until 30 s,
    // when their long link comes up (lossless). 0 routes to 11 once the
    // link has passed hysteresis both ways and 10's next HTC has come over
    // it. With HYST_SCALING 0.5 a link is established after three
    // C-HELLOs in a row (quality 0.5, 0.75, 0.875 > 0.8), with 0.25 after
    // six (0.25, 0.44, 0.58, 0.68, 0.76, 0.82): at T_C-HELLO = 2 s that is
    // at least 4 s and 10 s after the first, and at most one more T_C-HELLO
    // (the other end's phase) and one T_HTC (5 s) later.
    use crate::olsr::state::Hysteresis;
    let routable_after = |scaling: f64| {
        let h = Some(Hysteresis { scaling, ..Hysteresis::default() });
        // Hysteresis on the long channel only, so the stars form as usual.
        let timing = crate::olsr::OlsrTiming { hysteresis: [None, h], ..Default::default() };
        let mut net = net_with(13, 5, BincParams { timing, ..BincParams::default() });
        let stars = [(0, 1), (0, 2), (10, 11), (10, 12)];
        net.run(30.0, &Links::short(&stars));
        assert!(net.nodes[0].role().is_head() && net.nodes[10].role().is_head());
        assert!(net.nodes[0].route(net.now, 11).is_none());
        let linked = Links::short(&stars).with_long(&[(0, 10)]);
        let mut t = 30.0;
        while net.nodes[0].route(net.now, 11).is_none() {
            t += 0.1;
            assert!(t < 60.0, "HYST_SCALING {scaling}: 11 not routable by {t} s");
            net.run(t, &linked);
        }
        assert_eq!(net.nodes[0].route(net.now, 11).map(|h| (h.node, h.channel)), Some((10, Channel::Long)));
        t - 30.0
    };
    let rfc = routable_after(0.5);
    assert!((4.0..=4.0 + 2.0 + 2.0 + 5.0 + 0.2).contains(&rfc), "HYST_SCALING 0.5: {rfc} s");
    let smooth = routable_after(0.25);
    assert!((10.0..=10.0 + 2.0 + 2.0 + 5.0 + 0.2).contains(&smooth), "HYST_SCALING 0.25: {smooth} s");
    assert!(smooth > rfc, "{smooth} s against {rfc} s");
}

#[test]
fn with_three_levels_heads_elect_tier_heads_and_htcs_stay_inside_the_tier_cluster() {
    // Nine UAVs with no short links: each heads its own cluster. On the
    // long channel 0 is linked to 1, 2 and 3, 3 to 4, 4 to 5, and 5 to 6,
    // 7 and 8. In the heads' own clustering 5 (degree 4) and 0 (degree
    // 3, three hops from 5) win round 1; 3 is one hop from 0, 4 one hop
    // from 5. HTCs then stay inside each tier cluster.
    let long = [(0, 1), (0, 2), (0, 3), (3, 4), (4, 5), (5, 6), (5, 7), (5, 8)];
    let links = Links::short(&[]).with_long(&long);
    for levels in [2, 3] {
        let mut net = net_with(9, 1, BincParams { levels, ..BincParams::default() });
        net.run(40.0, &links);
        let now = net.now;
        assert!(net.nodes.iter().all(|n| n.role().is_head()));
        let tier_heads: Vec<Option<NodeId>> = net.nodes.iter().map(|n| n.tier_head()).collect();
        let knows = |i: usize, h: NodeId| net.nodes[i].topology.clusters.has_list(h, now);
        if levels == 2 {
            assert!(tier_heads.iter().all(Option::is_none), "the paper's hierarchy has no tiers");
            assert!(knows(8, 1) && knows(1, 8), "every HTC floods the whole head graph");
            assert_eq!(net.messages(msg_type::TIER_HELLO).count(), 0);
            continue;
        }
        let want = [0, 0, 0, 0, 5, 5, 5, 5, 5].map(Some);
        assert_eq!(tier_heads, want.to_vec());
        for (i, n) in net.nodes.iter().enumerate() {
            let role = n.tier.as_ref().unwrap().role();
            match i {
                0 | 5 => assert!(matches!(role, Role::Head { round: 1, .. }), "{i}: {role:?}"),
                2 | 7 => assert!(matches!(role, Role::Member { hops: 1, .. }), "{i}: {role:?}"),
                _ => assert!(matches!(role, Role::Member { .. }), "{i}: {role:?}"),
            }
        }
        // Inside a tier cluster the lists go everywhere; across, nowhere.
        assert!(knows(2, 3) && knows(3, 1) && knows(0, 2), "inside 0's tier cluster");
        assert!(knows(4, 8) && knows(8, 4) && knows(6, 7), "inside 5's tier cluster");
        assert!(!knows(8, 1) && !knows(1, 8) && !knows(4, 3) && !knows(3, 4), "across the tier border");
    }
}

#[test]
fn with_three_levels_an_address_resolves_through_the_tier_heads() {
    // The head graph of the test above (tier heads 0 and 5), and two UAVs
    // in clusters: 9 (member of head 1) and 10 (member of head 8). Head 1
    // holds no list of 8's cluster, as it is in the other tier cluster: it
    // sends the packet to its tier head 0, which finds 10's tier cluster
    // (5's, from 5's TIER_HTC), takes the head of it that it reaches first
    // (4, through 3) as the waypoint, and the heads of 5's tier cluster
    // carry it on from their own lists.
    let long = [(0, 1), (0, 2), (0, 3), (3, 4), (4, 5), (5, 6), (5, 7), (5, 8)];
    let links = Links::short(&[(1, 9), (8, 10)]).with_long(&long);
    let mut net = net_with(11, 1, BincParams { levels: 3, ..BincParams::default() });
    net.run(60.0, &links);
    let now = net.now;
    assert_eq!((head_of(&net, 9), head_of(&net, 10)), (Some((1, 1)), Some((8, 1))));
    assert_eq!((net.nodes[1].tier_head(), net.nodes[8].tier_head()), (Some(0), Some(5)));
    assert!(!net.nodes[1].topology.clusters.has_list(8, now), "8's list stays in its tier cluster");
    assert!(net.messages(msg_type::TIER_HTC).any(|(from, _)| from == 5));
    let mut path = vec![9];
    let mut via = None;
    let mut vias = Vec::new();
    while *path.last().unwrap() != 10 {
        let at = *path.last().unwrap();
        let hop = net.nodes[at as usize].next_hop_via(now, 10, &mut via).expect("a route at every hop");
        vias.push(via);
        path.push(hop.node);
        assert!(path.len() < 20, "{path:?}");
    }
    assert_eq!(path, vec![9, 1, 0, 3, 4, 5, 8, 10]);
    assert_eq!(vias, vec![None, None, Some(4), Some(4), None, None, None], "0 names 4, and 4 clears it");
    // Gone from the directory, the destination is unreachable, and says so.
    let mut gone = None;
    assert!(net.nodes[0].next_hop_via(now, 99, &mut gone).is_none() && gone.is_none());
    // A waypoint no route reaches fails, and the inspection says why with
    // the same waypoint (without it, 3 has a route: to its tier head).
    assert!(net.nodes[3].next_hop_via(now, 10, &mut Some(99)).is_none());
    assert_eq!(
        net.nodes[3].no_route_cause(now, 10, Some(99), Some(8)),
        Some(crate::NoRouteCause::DestinationHeadUnreachable)
    );
    assert_eq!(net.nodes[3].no_route_cause(now, 10, None, Some(8)), None);
}
