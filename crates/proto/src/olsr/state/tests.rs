//! Tests of the repositories against straightforward reference procedures.

use super::*;

/// Section 9.5 steps 2-4 as the topology set used to do them: one
/// ordered map of (last, dest) -> (seq, time).
fn reference_tc(
    map: &mut BTreeMap<(NodeId, NodeId), (u16, SimTime)>,
    now: SimTime,
    origin: NodeId,
    ansn: u16,
    advertised: &[NodeId],
    validity: SimDuration,
) -> bool {
    let mine = (origin, NodeId::MIN)..=(origin, NodeId::MAX);
    if map.range(mine.clone()).any(|(_, t)| t.1 >= now && seq_newer(t.0, ansn)) {
        return false;
    }
    let stale: Vec<_> = map.range(mine).filter(|(_, t)| seq_newer(ansn, t.0)).map(|(k, _)| *k).collect();
    let mut changed = !stale.is_empty();
    for k in stale {
        map.remove(&k);
    }
    for &d in advertised {
        changed |= map.insert((origin, d), (ansn, now + validity)).is_none_or(|t| t.1 < now || now + validity < t.1);
    }
    changed
}

#[test]
fn a_packed_duplicate_tuple_keeps_every_field() {
    for (retransmitted, ifaces, time) in [(false, 0, 0), (true, 3, (1 << 60) - 1), (true, 1, 30_000_000), (false, 2, 7)]
    {
        let t = DuplicateTuple { retransmitted, ifaces, time: SimTime(time) };
        assert_eq!(Packed::new(t).get(), t);
    }
    assert_ne!(dup_key(1, 2), dup_key(2, 1));
    assert_eq!(dup_key(u32::MAX, u16::MAX) >> 16, u64::from(u32::MAX));
}

proptest::proptest! {
    #[test]
    fn tc_processing_is_the_reference(
        tcs in proptest::collection::vec(
            (0u32..6, 0u16..6, proptest::collection::btree_set(0u32..10, 0..5), 1u64..8, 0u64..4),
            0..80,
        ),
    ) {
        let mut set = TopologySet::default();
        let mut map = BTreeMap::new();
        let mut now = SimTime::ZERO;
        for (origin, ansn, adv, v, dt) in tcs {
            now += SimDuration(dt * 1_000_000);
            let adv: Vec<NodeId> = adv.into_iter().collect();
            let validity = SimDuration(v * 1_000_000);
            let a = set.process_tc(now, origin, ansn, adv.iter().copied(), validity);
            let b = reference_tc(&mut map, now, origin, ansn, &adv, validity);
            proptest::prop_assert_eq!(a, b);
            let mut got: Vec<_> = set.edges(now).collect();
            got.sort();
            let want: Vec<_> = map.iter().filter(|(_, t)| t.1 >= now).map(|(k, t)| (*k, t.1)).collect();
            proptest::prop_assert_eq!(got, want);
            proptest::prop_assert_eq!(set.len(), map.len());
        }
    }
}

proptest::proptest! {
    /// The MPR set kept between HELLOs is always the one a fresh
    /// selection would give, whatever HELLOs came in and whatever
    /// expired.
    #[test]
    fn kept_mprs_are_fresh_mprs(
        hellos in proptest::collection::vec(
            (1u32..8, proptest::collection::vec((0u32..12, 0u8..16), 0..6), 1u64..10, 0u64..3, proptest::bool::weighted(0.2)),
            0..60,
        ),
    ) {
        let mut nb = Neighbourhood::default();
        let mut now = SimTime::ZERO;
        for (from, entries, v, dt, purge) in hellos {
            now += SimDuration(dt * 1_000_000);
            let entries: Vec<(NodeId, LinkCode)> =
                entries.into_iter().map(|(n, c)| (n, LinkCode(c))).filter(|(_, c)| c.is_valid()).collect();
            let hold = SimDuration(6_000_000);
            nb.process_hello(0, now, from, SimDuration(v * 1_000_000), hold, 3, &entries);
            if purge {
                nb.purge(now, SimDuration(0));
            }
            nb.hello_entries(0, now, true);
            proptest::prop_assert_eq!(&nb.mprs, &nb.compute_mprs(0, now, true));
        }
    }
}
