//! The RFC 3626 timing and limits shared by flat OLSR, BINC and its
//! baselines, defined once with their defaults (section 18 and Table I).

use binc_wire::willingness;

use super::state::{HelloTiming, Hysteresis};
use crate::{Channel, SimDuration};

/// OLSR timing of one node. Both [`crate::OlsrParams`] and
/// [`crate::BincParams`] embed it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OlsrTiming {
    /// HELLO_INTERVAL (T_HELLO of Table I). Default 2 s.
    pub hello_interval: SimDuration,
    /// TC_INTERVAL (T_TC of Table I). Default 5 s.
    pub tc_interval: SimDuration,
    /// NEIGHB_HOLD_TIME: Vtime of HELLO-like messages. Default 3 x
    /// HELLO_INTERVAL = 6 s.
    pub neighb_hold: SimDuration,
    /// TOP_HOLD_TIME: Vtime of TC-like messages. Default 3 x TC_INTERVAL =
    /// 15 s.
    pub top_hold: SimDuration,
    /// DUP_HOLD_TIME. Default 30 s.
    pub dup_hold: SimDuration,
    /// MAXJITTER (section 3.5): every periodic message comes up to this
    /// much early and a forwarded message waits up to this much. One value
    /// for every message kind. Default HELLO_INTERVAL / 4 = 0.5 s.
    pub max_jitter: SimDuration,
    /// This node's willingness (section 18.8). Default WILL_DEFAULT (3).
    pub willingness: u8,
    /// Largest packet, bytes (an IPv4/UDP MTU of 1500 minus 28). Default
    /// 1472.
    pub max_packet_bytes: usize,
    /// Link hysteresis (section 14) of the short (0) and long (1)
    /// interface; `None`: none. Default none on both.
    pub hysteresis: [Option<Hysteresis>; 2],
}

impl OlsrTiming {
    /// What processing a HELLO-like message on `channel` needs, the
    /// sender's HELLO interval being `interval`.
    pub fn hello_timing(&self, channel: Channel, interval: SimDuration) -> HelloTiming {
        HelloTiming { neighb_hold: self.neighb_hold, interval, hysteresis: self.hysteresis[channel.index()] }
    }
}

impl Default for OlsrTiming {
    fn default() -> Self {
        let s = SimDuration::from_secs_f64;
        OlsrTiming {
            hello_interval: s(2.0),
            tc_interval: s(5.0),
            neighb_hold: s(6.0),
            top_hold: s(15.0),
            dup_hold: s(30.0),
            max_jitter: s(0.5),
            willingness: willingness::DEFAULT,
            max_packet_bytes: 1472,
            hysteresis: [None; 2],
        }
    }
}
