//! Constant-bit-rate data flows: how routing is shown to work. Each flow
//! sends packets from a random source to a random destination; every hop
//! asks its own protocol for the next hop.

use rand::RngExt;
use serde::Serialize;

use binc_proto::{SimDuration, SimTime};

use crate::config::Config;
use crate::rng::{Stream, node_stream};

/// One flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Flow {
    /// Source node.
    pub source: u32,
    /// Destination node.
    pub destination: u32,
    /// First packet.
    pub first: SimTime,
    /// Interval between packets.
    pub interval: SimDuration,
}

/// The flows of a run. Flow f draws its endpoints and phase from stream
/// (seed, f, traffic), so adding flows never changes the others.
pub fn flows(cfg: &Config) -> Vec<Flow> {
    let t = &cfg.traffic;
    let n = cfg.swarm.n;
    let interval = SimDuration::from_secs_f64(1.0 / t.rate_pps).max(SimDuration(1));
    (0..t.flows)
        .map(|f| {
            let mut rng = node_stream(cfg.seed, f, Stream::Traffic);
            let source = rng.random_range(0..n);
            let mut destination = rng.random_range(0..n - 1);
            if destination >= source {
                destination += 1;
            }
            let phase = SimDuration(rng.random_range(0..interval.0));
            Flow { source, destination, first: SimTime::ZERO + SimDuration::from_secs_f64(t.start_s) + phase, interval }
        })
        .collect()
}

/// The fixed sample of ordered node pairs on which route reachability is
/// measured: `output.reachability_pairs` pairs from stream (seed, 0,
/// reachability), the same for every protocol on the same seed.
pub fn reach_pairs(cfg: &Config) -> Vec<(u32, u32)> {
    let n = cfg.swarm.n;
    if n < 2 {
        return Vec::new();
    }
    let mut rng = node_stream(cfg.seed, 0, Stream::Reachability);
    (0..cfg.output.reachability_pairs)
        .map(|_| {
            let a = rng.random_range(0..n);
            let mut b = rng.random_range(0..n - 1);
            if b >= a {
                b += 1;
            }
            (a, b)
        })
        .collect()
}

/// The sequence number field of the `sent`-th data packet of a run (0
/// first). The 32-bit wire field wraps modulo 2^32 (serial-number
/// arithmetic, RFC 1982); the 64-bit counters of [`DataStats`] do not.
pub fn wire_sequence(sent: u64) -> u32 {
    u32::try_from(sent % (1 << 32)).expect("reduced modulo 2^32")
}

/// Counters of the data traffic.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct DataStats {
    /// Packets originated.
    pub sent: u64,
    /// Packets that reached their destination.
    pub delivered: u64,
    /// Packets originated while their endpoints were connected (in the
    /// graph of the radios on, as of the last sample).
    pub sent_connected: u64,
    /// Of those, packets delivered.
    pub delivered_connected: u64,
    /// Dropped: a node on the way had no route.
    pub dropped_no_route: u64,
    /// Dropped: TTL ran out.
    pub dropped_ttl: u64,
    /// Dropped: the next hop did not receive the frame after every retry.
    pub dropped_link: u64,
    /// Dropped: queued for a long radio that was switched off before the
    /// frame went on air.
    pub dropped_radio_off: u64,
    /// Dropped: a hop could not parse the packet (a broken frame; always 0
    /// unless the engine or a protocol is broken).
    pub dropped_malformed: u64,
    /// Dropped: the interface queue was full (`radio.mac = "csma"`).
    pub dropped_queue: u64,
    /// Unicast frames transmitted (first tries and retries).
    pub frames: u64,
    /// Data bytes transmitted (not protocol overhead).
    pub bytes: u64,
    /// Sum of hop counts of delivered packets.
    pub sum_hops: u64,
    /// Sum of delays of delivered packets, us.
    pub sum_delay_us: u64,
}

/// The data section of summary.json.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DataSummary {
    /// Flows configured.
    pub flows: u32,
    /// Packets originated.
    pub sent: u64,
    /// Packets delivered.
    pub delivered: u64,
    /// delivered / sent (null if nothing was sent).
    pub delivery_ratio: Option<f64>,
    /// Packets originated while their endpoints were connected.
    pub sent_connected: u64,
    /// Of those, packets delivered.
    pub delivered_connected: u64,
    /// delivered_connected / sent_connected (null if none).
    pub connected_delivery_ratio: Option<f64>,
    /// Mean hops of delivered packets (null if none).
    pub mean_hops: Option<f64>,
    /// Mean end-to-end delay of delivered packets, s (null if none).
    pub mean_delay_s: Option<f64>,
    /// Dropped for want of a route.
    pub dropped_no_route: u64,
    /// Dropped when the TTL ran out.
    pub dropped_ttl: u64,
    /// Dropped after every link-layer retry failed.
    pub dropped_link: u64,
    /// Dropped in the queue of a long radio that was switched off.
    pub dropped_radio_off: u64,
    /// Dropped because a hop could not parse the packet.
    pub dropped_malformed: u64,
    /// Dropped at a full interface queue.
    pub dropped_queue: u64,
    /// Still in flight at the end: sent minus delivered minus every drop.
    pub in_flight: u64,
}

impl DataStats {
    /// The summary of these counters.
    pub fn summary(&self, flows: u32) -> DataSummary {
        let ratio = |a: u64, b: u64| (b > 0).then(|| a as f64 / b as f64);
        DataSummary {
            flows,
            sent: self.sent,
            delivered: self.delivered,
            delivery_ratio: ratio(self.delivered, self.sent),
            sent_connected: self.sent_connected,
            delivered_connected: self.delivered_connected,
            connected_delivery_ratio: ratio(self.delivered_connected, self.sent_connected),
            mean_hops: ratio(self.sum_hops, self.delivered),
            mean_delay_s: ratio(self.sum_delay_us, self.delivered).map(|us| us / 1e6),
            dropped_no_route: self.dropped_no_route,
            dropped_ttl: self.dropped_ttl,
            dropped_link: self.dropped_link,
            dropped_radio_off: self.dropped_radio_off,
            dropped_malformed: self.dropped_malformed,
            dropped_queue: self.dropped_queue,
            in_flight: self.sent - self.delivered - self.dropped(),
        }
    }

    /// Packets dropped, all causes together.
    pub fn dropped(&self) -> u64 {
        self.dropped_no_route
            + self.dropped_ttl
            + self.dropped_link
            + self.dropped_radio_off
            + self.dropped_malformed
            + self.dropped_queue
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ScenarioKind;

    #[test]
    fn sequence_numbers_wrap_at_32_bits() {
        assert_eq!(wire_sequence(0), 0);
        assert_eq!(wire_sequence(u64::from(u32::MAX)), u32::MAX);
        assert_eq!(wire_sequence(u64::from(u32::MAX) + 1), 0);
        assert_eq!(wire_sequence(5 << 32 | 7), 7);
    }

    #[test]
    fn in_flight_is_what_no_cause_accounts_for() {
        let d = DataStats {
            sent: 100,
            delivered: 50,
            dropped_no_route: 1,
            dropped_ttl: 2,
            dropped_link: 3,
            dropped_radio_off: 4,
            dropped_malformed: 5,
            ..DataStats::default()
        };
        let s = d.summary(1);
        assert_eq!(d.dropped(), 15);
        assert_eq!(s.in_flight, 35);
        assert_eq!((s.dropped_radio_off, s.dropped_malformed), (4, 5));
    }

    #[test]
    fn flows_are_distinct_pairs_and_stable() {
        let mut cfg = Config::builtin(ScenarioKind::Straight);
        cfg.swarm.n = 5;
        cfg.traffic.flows = 50;
        cfg.traffic.rate_pps = 4.0;
        let f = flows(&cfg);
        assert!(f.iter().all(|f| f.source != f.destination && f.source < 5 && f.destination < 5));
        assert!(f.iter().all(|f| f.first >= SimTime(30_000_000) && f.first < SimTime(30_250_000)));
        assert_eq!(f[0].interval, SimDuration(250_000));
        cfg.traffic.flows = 10;
        assert_eq!(flows(&cfg)[..], f[..10]);
    }
}
