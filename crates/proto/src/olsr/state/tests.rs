//! Tests of the repositories against straightforward reference procedures.

use super::duplicates::{Packed, dup_key};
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

/// Section 3.4 done plainly: one ordered map of (origin, seq) -> tuple,
/// an expired tuple counting as absent, nothing ever dropped.
#[derive(Default)]
struct ReferenceDuplicates(BTreeMap<(NodeId, u16), DuplicateTuple>);

impl ReferenceDuplicates {
    fn live(&self, now: SimTime, o: NodeId, s: u16) -> Option<DuplicateTuple> {
        self.0.get(&(o, s)).copied().filter(|d| d.time >= now)
    }
    fn record_processed(&mut self, now: SimTime, o: NodeId, s: u16, hold: SimDuration) {
        if self.live(now, o, s).is_none() {
            self.0.insert((o, s), DuplicateTuple { retransmitted: false, ifaces: 0, time: now + hold });
        }
    }
    #[allow(clippy::too_many_arguments)]
    fn consider(&mut self, now: SimTime, o: NodeId, s: u16, bit: u8, sel: bool, ttl: u8, hold: SimDuration) -> bool {
        let d = self.live(now, o, s);
        if d.is_some_and(|d| d.retransmitted || d.ifaces & bit != 0) {
            return false;
        }
        let retransmitted = sel && ttl > 1;
        let ifaces = d.map_or(0, |d| d.ifaces) | bit;
        self.0.insert((o, s), DuplicateTuple { retransmitted, ifaces, time: now + hold });
        retransmitted
    }
}

proptest::proptest! {
    #[test]
    fn the_duplicate_set_is_the_reference(
        ops in proptest::collection::vec(
            (
                0u8..3,
                0u32..4,
                0u16..6,
                proptest::bool::ANY,
                proptest::bool::ANY,
                0u8..3,
                // Mostly short steps; now and then one of about a hold time
                // or more, which moves a window's base.
                proptest::prop_oneof![8 => 0u64..4_000_000, 1 => 3_000_000_000u64..5_000_000_000],
            ),
            0..120,
        ),
        hold_s in proptest::prop_oneof![1u64..8, 3900u64..3969],
    ) {
        let hold = SimDuration(hold_s * 1_000_000);
        let mut set = DuplicateSet::default();
        let mut reference = ReferenceDuplicates::default();
        let mut now = SimTime::ZERO;
        for (op, origin, seq, long, sel, ttl, dt) in ops {
            now += SimDuration(dt);
            let channel = if long { crate::Channel::Long } else { crate::Channel::Short };
            match op {
                0 => {
                    set.record_processed(now, origin, seq, hold);
                    reference.record_processed(now, origin, seq, hold);
                }
                1 => {
                    let a = set.consider(now, origin, seq, channel, sel, ttl, hold);
                    let b = reference.consider(now, origin, seq, 1 << channel.index(), sel, ttl, hold);
                    proptest::prop_assert_eq!(a, b);
                }
                _ => set.purge(now, hold),
            }
            for o in 0..4 {
                for s in 0..6 {
                    proptest::prop_assert_eq!(set.processed(now, o, s), reference.live(now, o, s).is_some());
                }
            }
        }
    }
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
        hysteresis in proptest::bool::ANY,
    ) {
        // With hysteresis, links also turn pending between HELLOs, when
        // HELLOs are overdue: the kept set must follow that too.
        let mut nb = Neighbourhood::default();
        let mut now = SimTime::ZERO;
        let timing = HelloTiming {
            neighb_hold: SimDuration(6_000_000),
            interval: SimDuration(1_000_000),
            hysteresis: hysteresis.then(Hysteresis::default),
        };
        for (from, entries, v, dt, purge) in hellos {
            now += SimDuration(dt * 1_000_000);
            let entries: Vec<(NodeId, LinkCode)> =
                entries.into_iter().map(|(n, c)| (n, LinkCode(c))).filter(|(_, c)| c.is_valid()).collect();
            nb.process_hello(0, now, from, SimDuration(v * 1_000_000), timing, 3, &entries);
            if purge {
                nb.purge(now, SimDuration(0));
            }
            nb.hello_entries(0, now, true);
            proptest::prop_assert_eq!(&nb.mprs, &nb.compute_mprs(0, now, true));
        }
    }
}

/// Node 0 hears HELLOs from node 1, which lists 0 as a symmetric
/// neighbour, every 2 s from t = 0 while `heard(k)` for the k-th; returns
/// whether 1 was a symmetric neighbour just before each HELLO time (and at
/// the end).
fn link_over_time(hysteresis: bool, hellos: u64, heard: impl Fn(u64) -> bool) -> Vec<bool> {
    let mut nb = Neighbourhood::default();
    let timing = HelloTiming {
        neighb_hold: SimDuration(6_000_000),
        interval: SimDuration(2_000_000),
        hysteresis: hysteresis.then(Hysteresis::default),
    };
    let code = LinkCode::new(LinkType::Sym, NeighborType::SymNeigh);
    let mut sym = Vec::new();
    for k in 0..hellos {
        let t = SimTime(k * 2_000_000);
        sym.push(nb.is_sym_neighbour(1, SimTime(t.0.saturating_sub(1))));
        if heard(k) {
            nb.process_hello(0, t, 1, SimDuration(6_000_000), timing, 3, &[(0, code)]);
        }
        sym.push(nb.is_sym_neighbour(1, t));
    }
    sym
}

#[test]
fn a_link_heard_one_hello_in_five_never_becomes_symmetric_with_hysteresis() {
    // L_link_quality peaks at about 0.52 after each HELLO heard, below
    // HYST_THRESHOLD_HIGH; without hysteresis the first HELLO is enough.
    assert!(link_over_time(true, 200, |k| k % 5 == 0).iter().all(|s| !s));
    assert!(link_over_time(false, 200, |k| k % 5 == 0)[1]);
}

#[test]
fn a_link_that_goes_silent_is_lost_after_the_misses_the_thresholds_give() {
    // Ten HELLOs heard take the quality to 1 - 0.5^10; then none. Each
    // miss halves it: 0.4995 after one, 0.2498 after two, below
    // HYST_THRESHOLD_LOW (0.3). So the link is symmetric until the second
    // missed HELLO is overdue (2 intervals after the last one heard, t = 22
    // s) and not after, although L_SYM_time (t = 24 s) has not passed.
    let mut q = 0.0f64;
    for _ in 0..10 {
        q = 0.5 * q + 0.5;
    }
    let misses = (1..).find(|k| q * 0.5f64.powi(*k) < 0.3).unwrap();
    assert_eq!(misses, 2);
    let sym = link_over_time(true, 13, |k| k < 10);
    // Entries 2k and 2k + 1: just before and at t = 2k s.
    assert!(sym[5], "established after three HELLOs");
    assert!(sym[2 * 11 + 1], "t = 22 s: the second miss is not yet overdue");
    assert!(!sym[2 * 12], "t = 24 s - 1 us: lost");
    let plain = link_over_time(false, 13, |k| k < 10);
    assert!(plain[2 * 12], "without hysteresis it lasts until L_SYM_time");
}
