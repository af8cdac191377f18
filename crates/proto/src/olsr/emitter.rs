//! What every OLSR-style node of binc does the same way, whatever its
//! message set: message headers with one sequence counter (RFC 3626
//! section 3.3.2), periodic emission with the jitter of section 3.5, the
//! buffer of pending forwards, and packing messages into packets (section
//! 3.3) of at most the MTU.

use binc_wire::{MessageBody, MessageRepr, PACKET_HEADER_LEN, PacketRepr, encode_vtime, node_to_addr};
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
    forward_queue: [Vec<MessageRepr>; 2],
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

    /// Queues a received message for forwarding on `channel` after a
    /// jitter, with its TTL decremented and its hop count incremented
    /// (section 3.4.1, step 4).
    pub fn forward(&mut self, now: SimTime, channel: Channel, m: &MessageRepr) {
        let mut copy = m.clone();
        copy.ttl -= 1;
        copy.hop_count = copy.hop_count.saturating_add(1);
        if self.forward_queue.iter().all(Vec::is_empty) {
            self.forward_at = now + SimDuration(self.rng.random_range(0..=self.max_jitter.0));
        }
        self.forward_queue[channel.index()].push(copy);
    }

    /// When pending forwards are due.
    pub fn forward_at(&self) -> SimTime {
        self.forward_at
    }

    /// Sends `own[c]` on each channel c, with the pending forwards if they
    /// are due or if something goes out on their channel anyway.
    pub fn flush(&mut self, now: SimTime, mut own: [Vec<MessageRepr>; 2], out: &mut Vec<Outgoing>) {
        let due = now >= self.forward_at;
        for ch in Channel::ALL {
            let c = ch.index();
            if due || !own[c].is_empty() {
                own[c].append(&mut self.forward_queue[c]);
            }
        }
        if self.forward_queue.iter().all(Vec::is_empty) {
            self.forward_at = SimTime::NEVER;
        }
        for ch in Channel::ALL {
            let messages = std::mem::take(&mut own[ch.index()]);
            self.packets(ch, messages, out);
        }
    }

    /// Packs messages into packets of at most `max_packet_bytes`.
    fn packets(&mut self, ch: Channel, messages: Vec<MessageRepr>, out: &mut Vec<Outgoing>) {
        let mut current: Vec<MessageRepr> = Vec::new();
        let mut size = PACKET_HEADER_LEN;
        for m in messages {
            let len = m.buffer_len();
            if !current.is_empty() && size + len > self.max_packet_bytes {
                self.emit_packet(ch, std::mem::take(&mut current), out);
                size = PACKET_HEADER_LEN;
            }
            size += len;
            current.push(m);
        }
        if !current.is_empty() {
            self.emit_packet(ch, current, out);
        }
    }

    fn emit_packet(&mut self, ch: Channel, messages: Vec<MessageRepr>, out: &mut Vec<Outgoing>) {
        let seq = &mut self.packet_seq[ch.index()];
        *seq = seq.wrapping_add(1);
        let bytes = PacketRepr { sequence: *seq, messages }.to_bytes().expect("packets fit 64 KiB");
        out.push(Outgoing { channel: ch, bytes });
    }
}
