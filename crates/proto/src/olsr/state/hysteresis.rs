//! Link hysteresis (RFC 3626 section 14): a link is used only once enough
//! consecutive HELLOs show it reliable, and dropped after a few are
//! missed. L_link_quality follows the stability rule on every HELLO
//! received and the instability rule on every HELLO missed; above
//! HYST_THRESHOLD_HIGH the link is established (L_link_pending false),
//! below HYST_THRESHOLD_LOW it is pending and reported lost until
//! L_LOST_LINK_time.
//!
//! A HELLO counts as missed once its neighbour's HELLO interval (the Htime
//! of the last HELLO heard) has passed without one: a HELLO is sent at most
//! one interval after the previous one (jitter only makes it early). Misses
//! are applied lazily: the state at any time is computed from the last
//! HELLO, exactly as timers firing at each expected HELLO would leave it,
//! so the link's usability changes at a time known in advance (the caches
//! of MPRs and routes expire then).

use super::before;
use crate::{SimDuration, SimTime};

/// HYST_THRESHOLD_HIGH, HYST_THRESHOLD_LOW and HYST_SCALING (RFC 3626
/// section 18.6: 0.8, 0.3 and 0.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hysteresis {
    /// HYST_THRESHOLD_HIGH: above it a link is established. Default 0.8.
    pub high: f64,
    /// HYST_THRESHOLD_LOW: below it a link is pending. Default 0.3.
    pub low: f64,
    /// HYST_SCALING: weight of the latest HELLO, received or missed.
    /// Default 0.5.
    pub scaling: f64,
}

impl Default for Hysteresis {
    fn default() -> Self {
        Hysteresis { high: 0.8, low: 0.3, scaling: 0.5 }
    }
}

impl Hysteresis {
    /// HELLOs in a row that take a new link (quality 0) past
    /// HYST_THRESHOLD_HIGH: 3 with RFC 3626's values, 6 with HYST_SCALING
    /// 0.25. Bounded at 1,000 for a scaling too small to get there.
    pub fn hellos_to_establish(&self) -> u32 {
        let mut q = 0.0;
        for k in 1..=1000 {
            q = (1.0 - self.scaling) * q + self.scaling;
            if q > self.high {
                return k;
            }
        }
        1000
    }
}

/// The hysteresis state of one link tuple: L_link_quality,
/// L_link_pending and L_LOST_LINK_time as the last HELLO left them, and
/// what the misses after it will do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkQuality {
    /// L_link_quality just after the last HELLO.
    quality: f64,
    /// L_link_pending just after the last HELLO.
    pending: bool,
    /// L_LOST_LINK_time just after the last HELLO.
    lost_until: SimTime,
    /// When the last HELLO came.
    last: SimTime,
    /// The HELLO interval expected after it (its Htime), at least 1 us.
    interval: SimDuration,
    /// Misses after which the quality is below HYST_THRESHOLD_LOW
    /// (`u64::MAX`: never).
    misses_to_low: u64,
    /// NEIGHB_HOLD_TIME.
    hold: SimDuration,
}

impl LinkQuality {
    /// A new link tuple (section 14.1): quality 0, pending, not lost.
    pub fn new(now: SimTime, hold: SimDuration) -> LinkQuality {
        LinkQuality {
            quality: 0.0,
            pending: true,
            lost_until: before(now),
            last: now,
            interval: SimDuration(1),
            misses_to_low: u64::MAX,
            hold,
        }
    }

    /// L_link_quality just after the last HELLO.
    pub fn quality(&self) -> f64 {
        self.quality
    }

    /// L_link_quality at `now`: the value after the last HELLO, with the
    /// instability rule applied once per HELLO missed since.
    pub fn quality_at(&self, now: SimTime, h: &Hysteresis) -> f64 {
        let misses = i32::try_from(self.missed(now)).unwrap_or(i32::MAX);
        self.quality * (1.0 - h.scaling).powi(misses)
    }

    /// HELLOs missed by `now`: the k-th after the last one is missed once
    /// `now` is past `last + k * interval`.
    fn missed(&self, now: SimTime) -> u64 {
        now.0.saturating_sub(self.last.0).saturating_sub(1) / self.interval.0
    }

    /// L_link_pending at `now`.
    pub fn pending(&self, now: SimTime) -> bool {
        self.pending || self.missed(now) >= self.misses_to_low
    }

    /// The first time the link is pending if no HELLO comes
    /// (`SimTime::ZERO` if it is pending already, `SimTime::NEVER` if it
    /// never will be).
    pub fn pending_from(&self) -> SimTime {
        if self.pending {
            SimTime::ZERO
        } else if self.misses_to_low == u64::MAX {
            SimTime::NEVER
        } else {
            SimTime(self.last.0 + self.misses_to_low * self.interval.0 + 1)
        }
    }

    /// L_LOST_LINK_time at `now`, for a tuple whose L_time is `l_time`:
    /// every miss that leaves the quality below HYST_THRESHOLD_LOW sets it
    /// to min(L_time, time of the miss + NEIGHB_HOLD_TIME).
    pub fn lost_until(&self, now: SimTime, l_time: SimTime) -> SimTime {
        let m = self.missed(now);
        if m >= self.misses_to_low {
            l_time.min(SimTime(self.last.0 + m * self.interval.0) + self.hold)
        } else {
            self.lost_until
        }
    }

    /// A HELLO arrives at `now`, announcing `interval` as the sender's
    /// HELLO interval; `l_time` is the tuple's L_time before and after the
    /// HELLO's link sensing. The misses since the last HELLO apply first
    /// (instability rule, then the thresholds, once per miss), then the
    /// HELLO (stability rule, then the thresholds).
    pub fn on_hello(&mut self, now: SimTime, interval: SimDuration, h: &Hysteresis, l_time: [SimTime; 2]) {
        let m = self.missed(now);
        if m > 0 {
            self.lost_until = self.lost_until(now, l_time[0]);
            self.pending = self.pending(now);
            self.quality *= (1.0 - h.scaling).powi(i32::try_from(m).unwrap_or(i32::MAX));
        }
        self.quality = (1.0 - h.scaling) * self.quality + h.scaling;
        if self.quality > h.high {
            self.pending = false;
            self.lost_until = before(now);
        } else if self.quality < h.low {
            self.pending = true;
            self.lost_until = l_time[1].min(now + self.hold);
        }
        self.last = now;
        self.interval = SimDuration(interval.0.max(1));
        self.misses_to_low = misses_to_low(self.quality, h);
    }
}

/// The fewest misses after which `quality` is below HYST_THRESHOLD_LOW
/// (`u64::MAX` if misses never take it there).
fn misses_to_low(quality: f64, h: &Hysteresis) -> u64 {
    let mut q = quality;
    for k in 1..=64 {
        q *= 1.0 - h.scaling;
        if q < h.low {
            return k;
        }
    }
    u64::MAX
}

#[cfg(test)]
mod tests {
    use super::*;

    const HOLD: SimDuration = SimDuration(6_000_000);
    const T: SimDuration = SimDuration(2_000_000);

    fn at(s: f64) -> SimTime {
        SimTime((s * 1e6) as u64)
    }

    #[test]
    fn hellos_to_establish_a_new_link() {
        assert_eq!(Hysteresis::default().hellos_to_establish(), 3, "0.5, 0.75, 0.875 > 0.8");
        assert_eq!(Hysteresis { scaling: 0.25, ..Hysteresis::default() }.hellos_to_establish(), 6);
        assert_eq!(Hysteresis { scaling: 0.9, ..Hysteresis::default() }.hellos_to_establish(), 1);
    }

    #[test]
    fn three_hellos_establish_a_new_link_and_two_misses_lose_it() {
        let h = Hysteresis::default();
        let mut q = LinkQuality::new(at(0.0), HOLD);
        assert!(q.pending(at(0.0)));
        // 0.5, 0.75, 0.875: established at the third HELLO (> 0.8).
        for (k, t) in [0.0, 2.0, 4.0].into_iter().enumerate() {
            q.on_hello(at(t), T, &h, [at(100.0); 2]);
            assert_eq!(q.pending(at(t)), k < 2, "after HELLO {k}");
        }
        assert_eq!(q.quality(), 0.875);
        // The quality now, with the misses since the last HELLO applied.
        assert_eq!(q.quality_at(at(6.0), &h), 0.875);
        assert_eq!(q.quality_at(SimTime(at(6.0).0 + 1), &h), 0.4375);
        assert_eq!(q.quality_at(at(10.5), &h), 0.875 / 8.0);
        // 0.4375 after one miss, 0.21875 after two (< 0.3): pending just
        // after the second expected HELLO is overdue.
        assert_eq!(q.pending_from(), SimTime(at(8.0).0 + 1));
        assert!(!q.pending(at(8.0)));
        assert!(q.pending(SimTime(at(8.0).0 + 1)));
        // Lost until the second miss plus NEIGHB_HOLD_TIME, moved by every
        // later miss, but never past L_time.
        assert_eq!(q.lost_until(at(8.5), at(100.0)), at(14.0));
        assert_eq!(q.lost_until(at(10.5), at(100.0)), at(16.0));
        assert_eq!(q.lost_until(at(10.5), at(12.0)), at(12.0));
    }

    #[test]
    fn lazy_misses_equal_misses_applied_one_by_one() {
        let h = Hysteresis { high: 0.7, low: 0.4, scaling: 0.3 };
        // A HELLO after three misses leaves what three instability steps,
        // each with its threshold check, then one stability step give.
        let mut q = LinkQuality::new(at(0.0), HOLD);
        for t in [0.0, 2.0, 4.0, 6.0, 8.0] {
            q.on_hello(at(t), T, &h, [at(100.0); 2]);
        }
        let mut by_hand = q.quality();
        let mut pending = q.pending(at(8.0));
        for _ in 0..3 {
            by_hand *= 0.7;
            pending |= by_hand < 0.4;
        }
        by_hand = 0.7 * by_hand + 0.3;
        pending = if by_hand > 0.7 { false } else { pending || by_hand < 0.4 };
        q.on_hello(at(16.0), T, &h, [at(100.0); 2]);
        assert_eq!(q.quality(), by_hand);
        assert_eq!(q.pending(at(16.0)), pending);
    }
}
