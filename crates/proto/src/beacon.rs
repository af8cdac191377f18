//! The state beacon: every `interval` (minus RFC 3626 section 3.5 jitter) a
//! node broadcasts its id, position, velocity and a sequence number on the
//! short channel, in one RFC 3626 packet holding one BEACON message.

use binc_wire::{MessageBody, MessageRepr, Packet, PacketRepr};
use rand::RngExt;
use rand_pcg::Pcg64Mcg;

use crate::motion::{BeaconOutcome, beacon_message};
use crate::{
    Channel, Kinematics, NeighbourTable, NodeId, Outgoing, Protocol, ProtocolStats, Received, SimDuration, SimTime,
};

/// Timing of the state beacon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeaconParams {
    /// Emission interval (T_HELLO of Table I). Default 2 s.
    pub interval: SimDuration,
    /// Largest jitter subtracted from each interval (RFC 3626 section 3.5
    /// MAXJITTER). Default interval / 4 = 0.5 s.
    pub max_jitter: SimDuration,
    /// Validity time written into each message's Vtime; receivers drop a
    /// report this long after hearing it. Default 3 x interval = 6 s
    /// (NEIGHB_HOLD_TIME of RFC 3626 section 18.3).
    pub hold: SimDuration,
}

impl Default for BeaconParams {
    fn default() -> Self {
        BeaconParams {
            interval: SimDuration::from_secs_f64(2.0),
            max_jitter: SimDuration::from_secs_f64(0.5),
            hold: SimDuration::from_secs_f64(6.0),
        }
    }
}

/// State beacon protocol instance of one node.
#[derive(Debug, Clone)]
pub struct BeaconProtocol {
    id: NodeId,
    params: BeaconParams,
    rng: Pcg64Mcg,
    next_emit: SimTime,
    message_seq: u16,
    packet_seq: u16,
    table: NeighbourTable,
    stats: ProtocolStats,
}

impl BeaconProtocol {
    /// A new instance. `rng` is this node's own stream; the first beacon goes
    /// out at a uniformly random time in `[0, interval)` so that nodes do not
    /// start in lockstep.
    pub fn new(id: NodeId, params: BeaconParams, mut rng: Pcg64Mcg) -> Self {
        let first = rng.random_range(0..params.interval.0.max(1));
        BeaconProtocol {
            id,
            params,
            rng,
            next_emit: SimTime(first),
            message_seq: 0,
            packet_seq: 0,
            table: NeighbourTable::new(),
            stats: ProtocolStats::default(),
        }
    }

    fn beacon_packet(&mut self, own: &Kinematics) -> Vec<u8> {
        self.message_seq = self.message_seq.wrapping_add(1);
        self.packet_seq = self.packet_seq.wrapping_add(1);
        let repr = PacketRepr {
            sequence: self.packet_seq,
            messages: vec![beacon_message(self.id, self.message_seq, self.params.hold, own)],
        };
        repr.to_bytes().expect("a beacon packet always fits")
    }

    fn jittered_interval(&mut self) -> SimDuration {
        let j = self.rng.random_range(0..=self.params.max_jitter.0);
        self.params.interval - SimDuration(j)
    }
}

impl Protocol for BeaconProtocol {
    fn on_timer(&mut self, now: SimTime, own: &Kinematics, out: &mut Vec<Outgoing>) {
        if now < self.next_emit {
            return;
        }
        self.table.expire(now);
        out.push(Outgoing { channel: Channel::Short, bytes: self.beacon_packet(own) });
        self.next_emit = now + self.jittered_interval();
    }

    fn on_receive(&mut self, now: SimTime, rx: Received<'_>, _own: &Kinematics, _out: &mut Vec<Outgoing>) {
        let Ok(packet) = Packet::new_checked(rx.bytes) else {
            self.stats.rx_malformed += 1;
            return;
        };
        for m in packet.messages() {
            match m.and_then(|m| MessageRepr::parse(&m)) {
                Ok(m) => {
                    if let MessageBody::Beacon(b) = &m.body
                        && self.table.accept_beacon(now, self.id, &m, b) == BeaconOutcome::Stale
                    {
                        self.stats.rx_stale += 1;
                    }
                }
                Err(_) => {
                    self.stats.rx_malformed += 1;
                    return;
                }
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
    use glam::DVec2;
    use rand::SeedableRng;

    fn node(id: NodeId) -> BeaconProtocol {
        BeaconProtocol::new(id, BeaconParams::default(), Pcg64Mcg::seed_from_u64(u64::from(id)))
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
        assert_eq!(b.neighbours().valid_at(t0 + SimDuration::from_secs_f64(5.99)).count(), 1);
        assert_eq!(b.neighbours().valid_at(t0 + SimDuration::from_secs_f64(6.0)).count(), 0);
        // Garbage is counted, not trusted.
        b.on_receive(t0, Received { channel: Channel::Short, source: 9, bytes: &[0, 3, 1] }, &kin(0.0, 0.0), &mut out);
        assert_eq!(b.stats().rx_malformed, 1);
        // A node ignores its own beacon.
        a.on_receive(t0, Received { channel: Channel::Short, source: 1, bytes: &pkt.bytes }, &kin(0.0, 0.0), &mut out);
        assert!(a.neighbours().is_empty());
    }
}
