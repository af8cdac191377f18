//! What every OLSR-style node of binc does the same way, whatever its
//! message set: message headers with one sequence counter (RFC 3626
//! section 3.3.2), periodic emission with the jitter of section 3.5, the
//! buffer of pending forwards, and packing messages into packets (section
//! 3.3) of at most the MTU.

use binc_wire::{Message, MessageBody, MessageRepr, PACKET_HEADER_LEN, Packet, encode_vtime, node_to_addr};
use rand::RngExt;
use rand_pcg::Pcg64Mcg;

use crate::{Channel, NodeId, Outgoing, SimDuration, SimTime};

/// Time To Live values and hop limits of the messages binc originates.
pub mod ttl {
    /// A message for the transmitter's neighbours only (HELLO, C-HELLO,
    /// BEACON, CLUSTER_STATE): never forwarded.
    pub const ONE_HOP: u8 = 1;
    /// A head's CMN or CIA: it reaches the members two hops away, the
    /// largest cluster radius (Section IV-B-2).
    pub const CLUSTER: u8 = 2;
    /// A flooded message (TC, HTC): as far as the MPRs carry it.
    pub const NETWORK: u8 = 255;
    /// Members are at most this many hops from their head.
    pub const MAX_CLUSTER_HOPS: u8 = 2;
}

/// The emitting half of an OLSR-style node.
#[derive(Debug, Clone)]
pub struct Emitter {
    id: NodeId,
    rng: Pcg64Mcg,
    max_jitter: SimDuration,
    max_packet_bytes: usize,
    message_seq: u16,
    packet_seq: [u16; 2],
    forward_at: SimTime,
    /// Received messages to relay, per channel, one after another as their
    /// bytes (TTL and hop count already patched; each message's header
    /// gives its size). One buffer a channel, reused, so that a forward
    /// costs no allocation.
    forward_queue: [Vec<u8>; 2],
}

impl Emitter {
    /// The emitter of node `id`, drawing jitter from the node's own stream.
    pub fn new(id: NodeId, rng: Pcg64Mcg, max_jitter: SimDuration, max_packet_bytes: usize) -> Emitter {
        Emitter {
            id,
            rng,
            max_jitter,
            max_packet_bytes,
            message_seq: 0,
            packet_seq: [0; 2],
            forward_at: SimTime::NEVER,
            forward_queue: [Vec::new(), Vec::new()],
        }
    }

    /// The node whose messages this emitter originates.
    pub fn id(&self) -> NodeId {
        self.id
    }

    /// A uniformly random start within `interval`.
    pub fn first(&mut self, interval: SimDuration) -> SimTime {
        SimTime(self.rng.random_range(0..interval.0.max(1)))
    }

    /// The next emission time: `interval` minus a jitter in [0, MAXJITTER]
    /// (section 3.5; MAXJITTER is one value for every message kind).
    pub fn next_after(&mut self, now: SimTime, interval: SimDuration) -> SimTime {
        let j = SimDuration(self.rng.random_range(0..=self.max_jitter.0.min(interval.0)));
        now + (interval - j)
    }

    /// A fresh message sequence number (one counter for every message the
    /// node originates).
    fn next_seq(&mut self) -> u16 {
        self.message_seq = self.message_seq.wrapping_add(1);
        self.message_seq
    }

    /// A message originated by this node: the header of section 3.3.2
    /// (hop count 0, the next sequence number) around `body`, valid for
    /// `vtime`.
    pub fn message(&mut self, ttl: u8, vtime: SimDuration, body: MessageBody) -> MessageRepr {
        MessageRepr {
            vtime: encode_vtime(vtime.as_secs_f64()),
            originator: node_to_addr(self.id),
            ttl,
            hop_count: 0,
            sequence: self.next_seq(),
            body,
        }
    }

    /// Queues a received message, as it was received, for forwarding on
    /// `channel` after a jitter: its bytes are copied with TTL decremented
    /// and hop count incremented (section 3.4.1, step 4), not decoded and
    /// encoded again.
    pub fn forward_raw(&mut self, now: SimTime, channel: Channel, message: &[u8]) {
        if self.forward_queue.iter().all(Vec::is_empty) {
            self.forward_at = now + SimDuration(self.rng.random_range(0..=self.max_jitter.0));
        }
        let queue = &mut self.forward_queue[channel.index()];
        let start = queue.len();
        queue.extend_from_slice(message);
        let mut m = Message::new_unchecked(&mut queue[start..]);
        m.set_ttl(m.ttl() - 1);
        m.set_hop_count(m.hop_count().saturating_add(1));
    }

    /// When pending forwards are due.
    pub fn forward_at(&self) -> SimTime {
        self.forward_at
    }

    /// Sends `own[c]` on each channel c, with the pending forwards if they
    /// are due or if something goes out on their channel anyway.
    pub fn flush(&mut self, now: SimTime, own: [Vec<MessageRepr>; 2], out: &mut Vec<Outgoing>) {
        let due = now >= self.forward_at;
        for (ch, own) in Channel::ALL.into_iter().zip(own) {
            let c = ch.index();
            let forwards = if due || !own.is_empty() { std::mem::take(&mut self.forward_queue[c]) } else { Vec::new() };
            self.packets(ch, &own, &forwards, out);
            if self.forward_queue[c].is_empty() {
                // Keep the buffer's allocation for the next forwards.
                self.forward_queue[c] = forwards;
                self.forward_queue[c].clear();
            }
        }
        if self.forward_queue.iter().all(Vec::is_empty) {
            self.forward_at = SimTime::NEVER;
        }
    }

    /// Packs the node's own messages, then the forwards, into packets of at
    /// most `max_packet_bytes` (section 3.3).
    fn packets(&mut self, ch: Channel, own: &[MessageRepr], forwards: &[u8], out: &mut Vec<Outgoing>) {
        let mut bytes: Vec<u8> = Vec::new();
        let mut count = 0;
        let mut add = |e: &mut Emitter, len: usize, write: &dyn Fn(&mut Vec<u8>)| {
            if count > 0 && bytes.len() + len > e.max_packet_bytes {
                e.finish_packet(ch, std::mem::take(&mut bytes), out);
                count = 0;
            }
            if count == 0 {
                bytes.resize(PACKET_HEADER_LEN, 0);
            }
            write(&mut bytes);
            count += 1;
        };
        for m in own {
            add(self, m.buffer_len(), &|b| m.emit(b).expect("own messages encode"));
        }
        let mut rest = forwards;
        while !rest.is_empty() {
            // Queued by this emitter from checked messages: the size is right.
            let size = usize::from(Message::new_unchecked(rest).message_size());
            let (f, tail) = rest.split_at(size);
            add(self, f.len(), &|b| b.extend_from_slice(f));
            rest = tail;
        }
        if count > 0 {
            self.finish_packet(ch, bytes, out);
        }
    }

    /// Writes the packet header (section 3.3) in front of the messages.
    fn finish_packet(&mut self, ch: Channel, mut bytes: Vec<u8>, out: &mut Vec<Outgoing>) {
        let seq = &mut self.packet_seq[ch.index()];
        *seq = seq.wrapping_add(1);
        let len = u16::try_from(bytes.len()).expect("packets fit 64 KiB");
        let mut p = Packet::new_unchecked(&mut bytes[..]);
        p.set_packet_length(len);
        p.set_packet_sequence(*seq);
        out.push(Outgoing { channel: ch, bytes });
    }
}

#[cfg(test)]
mod tests {
    use binc_wire::{MessageBody, MessageRepr, Packet, node_to_addr};
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    use super::Emitter;
    use crate::{Channel, Outgoing, SimDuration, SimTime};

    /// A received message of `len` body bytes from node `origin`, as bytes.
    fn received(origin: u32, seq: u16, len: usize) -> Vec<u8> {
        let m = MessageRepr {
            vtime: 0x86,
            originator: node_to_addr(origin),
            ttl: 10,
            hop_count: 3,
            sequence: seq,
            body: MessageBody::Unknown { msg_type: 200, bytes: vec![seq as u8; len] },
        };
        let mut b = Vec::new();
        m.emit(&mut b).unwrap();
        b
    }

    /// The messages of each packet in `out`, parsed.
    fn messages(out: &[Outgoing]) -> Vec<Vec<MessageRepr>> {
        out.iter()
            .map(|o| {
                let p = Packet::new_checked(&o.bytes[..]).unwrap();
                assert_eq!(usize::from(p.packet_length()), o.bytes.len());
                p.messages().map(|m| MessageRepr::parse(&m.unwrap()).unwrap()).collect()
            })
            .collect()
    }

    #[test]
    fn forwards_leave_patched_in_order_and_split_at_the_mtu() {
        let mut e = Emitter::new(7, Pcg64Mcg::seed_from_u64(1), SimDuration::from_secs_f64(0.5), 200);
        let t0 = SimTime(1_000_000);
        // 5 messages of 12 + 60 bytes: two fit a 200-byte packet.
        for seq in 1..=5 {
            e.forward_raw(t0, Channel::Short, &received(seq.into(), seq, 60));
        }
        let at = e.forward_at();
        assert!(at >= t0 && at <= t0 + SimDuration::from_secs_f64(0.5));
        // A later forward does not draw the time again.
        e.forward_raw(t0 + SimDuration(10), Channel::Long, &received(9, 9, 4));
        assert_eq!(e.forward_at(), at);

        let mut out = Vec::new();
        e.flush(at, [Vec::new(), Vec::new()], &mut out);
        assert!(out.iter().all(|o| o.bytes.len() <= 200));
        let short: Vec<Vec<MessageRepr>> = messages(&out[..3]);
        assert!(out[..3].iter().all(|o| o.channel == Channel::Short) && out[3].channel == Channel::Long);
        assert_eq!(short.iter().map(Vec::len).collect::<Vec<_>>(), [2, 2, 1]);
        let all: Vec<&MessageRepr> = short.iter().flatten().collect();
        assert_eq!(all.iter().map(|m| m.sequence).collect::<Vec<_>>(), [1, 2, 3, 4, 5]);
        assert!(all.iter().all(|m| m.ttl == 9 && m.hop_count == 4));
        let long = messages(&out[3..]);
        assert_eq!((long[0][0].sequence, long[0][0].ttl, long[0][0].hop_count), (9, 9, 4));
        assert_eq!(e.forward_at(), SimTime::NEVER);

        // The queues are empty again: the next forward draws a new time and
        // goes out alone.
        e.forward_raw(at, Channel::Short, &received(11, 11, 8));
        assert_ne!(e.forward_at(), SimTime::NEVER);
        let mut out = Vec::new();
        e.flush(e.forward_at(), [Vec::new(), Vec::new()], &mut out);
        assert_eq!(messages(&out).iter().flatten().map(|m| m.sequence).collect::<Vec<_>>(), [11]);
    }
}
