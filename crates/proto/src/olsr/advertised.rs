//! The advertised neighbour set of a TC-like message (RFC 3626 section
//! 9.3): its content, its ANSN, and how long an empty set must still be
//! announced so that the others drop what was advertised before.

use crate::{SimDuration, SimTime};

/// What a node last advertised in one kind of topology message (TC, the
/// intra-cluster TC, HTC), with its Advertised Neighbor Sequence Number.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AdvertisedSet<T> {
    ansn: u16,
    content: T,
    empty_until: SimTime,
}

impl<T: PartialEq + Default> AdvertisedSet<T> {
    /// The ANSN of the current content.
    pub fn ansn(&self) -> u16 {
        self.ansn
    }

    /// The content last advertised.
    pub fn content(&self) -> &T {
        &self.content
    }

    /// Section 9.3: takes the current content; a change increments the
    /// ANSN, and a change to the empty set (`empty`) must still be
    /// announced for `top_hold`. Returns whether the content changed.
    pub fn update(&mut self, now: SimTime, current: T, empty: bool, top_hold: SimDuration) -> bool {
        if current == self.content {
            return false;
        }
        self.ansn = self.ansn.wrapping_add(1);
        if empty {
            self.empty_until = now + top_hold;
        }
        self.content = current;
        true
    }

    /// Whether a message must go out: the content is not empty, or it
    /// became empty less than TOP_HOLD_TIME ago.
    pub fn must_send(&self, now: SimTime, empty: bool) -> bool {
        !empty || now < self.empty_until
    }

    /// Withdraws everything at once (a head stepping down): a new ANSN
    /// over the empty content.
    pub fn withdraw(&mut self) {
        self.ansn = self.ansn.wrapping_add(1);
        self.content = T::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    #[test]
    fn ansn_counts_changes_and_an_empty_set_is_announced_for_the_hold_time() {
        let hold = SimDuration::from_secs_f64(15.0);
        let t = |s: f64| SimTime::ZERO + SimDuration::from_secs_f64(s);
        let mut a: AdvertisedSet<BTreeSet<u32>> = AdvertisedSet::default();
        // Nothing ever advertised: nothing to send.
        assert!(!a.must_send(t(0.0), true));
        assert!(a.update(t(1.0), BTreeSet::from([4, 7]), false, hold));
        assert_eq!(a.ansn(), 1);
        assert!(!a.update(t(2.0), BTreeSet::from([4, 7]), false, hold), "same content, same ANSN");
        assert_eq!(a.ansn(), 1);
        assert!(a.must_send(t(2.0), false));
        assert!(a.update(t(10.0), BTreeSet::new(), true, hold));
        assert_eq!(a.ansn(), 2);
        assert!(a.must_send(t(24.9), true), "empty but within TOP_HOLD_TIME");
        assert!(!a.must_send(t(25.0), true));
        a.withdraw();
        assert_eq!((a.ansn(), a.content().len()), (3, 0));
    }
}
