//! The state beacon: every `interval` (minus RFC 3626 section 3.5 jitter) a
//! node broadcasts its id, position, velocity and a sequence number on the
//! short channel, in one RFC 3626 packet holding one BEACON message.

use rand_pcg::Pcg64Mcg;

use crate::motion::{BeaconOutcome, beacon_body};
use crate::olsr::{Emitter, OlsrTiming, ttl};
use crate::{Kinematics, NeighbourTable, NodeId, Outgoing, Protocol, ProtocolStats, Received, SimTime};
use binc_wire::MessageBody;

/// State beacon protocol instance of one node. It uses three values of
/// [`OlsrTiming`]: HELLO_INTERVAL as its period (T_HELLO of Table I),
/// MAXJITTER, and NEIGHB_HOLD_TIME as the Vtime of its messages.
#[derive(Debug, Clone)]
pub struct BeaconProtocol {
    timing: OlsrTiming,
    emitter: Emitter,
    next_emit: SimTime,
    table: NeighbourTable,
    stats: ProtocolStats,
}

impl BeaconProtocol {
    /// A new instance. `rng` is this node's own stream; the first beacon goes
    /// out at a uniformly random time in `[0, interval)` so that nodes do not
    /// start in lockstep.
    pub fn new(id: NodeId, timing: OlsrTiming, rng: Pcg64Mcg) -> Self {
        let mut emitter = Emitter::new(id, rng, timing.max_jitter, timing.max_packet_bytes);
        let next_emit = emitter.first(timing.hello_interval);
        BeaconProtocol { timing, emitter, next_emit, table: NeighbourTable::new(), stats: ProtocolStats::default() }
    }
}

impl Protocol for BeaconProtocol {
    fn on_timer(&mut self, now: SimTime, own: &Kinematics, out: &mut Vec<Outgoing>) {
        if now < self.next_emit {
            return;
        }
        self.table.expire(now);
        let beacon = self.emitter.message(ttl::ONE_HOP, self.timing.neighb_hold, beacon_body(own));
        self.emitter.flush(now, [vec![beacon], Vec::new()], out);
        self.next_emit = self.emitter.next_after(now, self.timing.hello_interval);
    }

    fn on_receive(&mut self, now: SimTime, rx: Received<'_>, _own: &Kinematics, _out: &mut Vec<Outgoing>) {
        for m in crate::received_messages(self.emitter.id(), rx.bytes) {
            let Ok((_, m)) = m else {
                self.stats.rx_malformed += 1;
                return;
            };
            if let MessageBody::Beacon(b) = &m.body
                && self.table.accept_beacon(now, self.emitter.id(), &m, b) == BeaconOutcome::Stale
            {
                self.stats.rx_stale += 1;
            }
        }
    }

    fn poll_at(&self) -> SimTime {
        self.next_emit
    }

    fn neighbours(&self) -> &NeighbourTable {
        &self.table
    }

    fn stats(&self) -> ProtocolStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Channel, SimDuration};
    use glam::DVec2;
    use rand::SeedableRng;

    fn node(id: NodeId) -> BeaconProtocol {
        BeaconProtocol::new(id, OlsrTiming::default(), Pcg64Mcg::seed_from_u64(u64::from(id)))
    }

    fn kin(x: f64, vx: f64) -> Kinematics {
        Kinematics { position: DVec2::new(x, 0.0), velocity: DVec2::new(vx, 0.0), hazard: None }
    }

    #[test]
    fn emits_on_schedule_with_jitter() {
        let mut a = node(1);
        let mut out = Vec::new();
        let first = a.poll_at();
        assert!(first.0 < 2_000_000);
        a.on_timer(first, &kin(0.0, 0.0), &mut out);
        assert_eq!(out.len(), 1);
        let gap = a.poll_at().0 - first.0;
        assert!((1_500_000..=2_000_000).contains(&gap), "gap {gap}");
        // Woken early, it sends nothing.
        a.on_timer(SimTime(first.0 + 1), &kin(0.0, 0.0), &mut out);
        assert_eq!(out.len(), 1);
    }

    #[test]
    fn receiver_learns_extrapolates_and_forgets() {
        let mut a = node(1);
        let mut b = node(2);
        let mut out = Vec::new();
        let t0 = a.poll_at();
        a.on_timer(t0, &kin(100.0, 10.0), &mut out);
        let pkt = out.pop().unwrap();
        assert_eq!(pkt.channel, Channel::Short);
        assert_eq!(pkt.bytes.len(), 4 + 12 + 16);
        b.on_receive(t0, Received { channel: Channel::Short, source: 1, bytes: &pkt.bytes }, &kin(0.0, 0.0), &mut out);
        let r = *b.neighbours().get(1).unwrap();
        assert_eq!(r.position_at(t0 + SimDuration::from_secs_f64(1.5)), DVec2::new(115.0, 0.0));
        // A replay of the same message is stale.
        b.on_receive(t0, Received { channel: Channel::Short, source: 1, bytes: &pkt.bytes }, &kin(0.0, 0.0), &mut out);
        assert_eq!(b.stats().rx_stale, 1);
        // Valid for the 6 s hold time, then gone.
        assert_eq!(b.neighbours().valid_at(t0 + SimDuration::from_secs_f64(6.0)).count(), 1);
        assert_eq!(b.neighbours().valid_at(t0 + SimDuration(6_000_001)).count(), 0);
        // Garbage is counted, not trusted.
        b.on_receive(t0, Received { channel: Channel::Short, source: 9, bytes: &[0, 3, 1] }, &kin(0.0, 0.0), &mut out);
        assert_eq!(b.stats().rx_malformed, 1);
        // A node ignores its own beacon.
        a.on_receive(t0, Received { channel: Channel::Short, source: 1, bytes: &pkt.bytes }, &kin(0.0, 0.0), &mut out);
        assert!(a.neighbours().is_empty());
    }
}
