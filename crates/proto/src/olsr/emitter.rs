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
    /// Received messages to relay, per channel, as their bytes (TTL and hop
    /// count already patched).
    forward_queue: [Vec<Vec<u8>>; 2],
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
        let mut bytes = Vec::with_capacity(m.buffer_len());
        m.emit(&mut bytes).expect("a parsed message re-encodes");
        self.queue_forward(now, channel, bytes);
    }

    /// [`Emitter::forward`] for a message as it was received: its bytes are
    /// copied, not decoded and encoded again.
    pub fn forward_raw(&mut self, now: SimTime, channel: Channel, message: &[u8]) {
        self.queue_forward(now, channel, message.to_vec());
    }

    /// Patches TTL and hop count of a message's own copy and queues it.
    fn queue_forward(&mut self, now: SimTime, channel: Channel, mut copy: Vec<u8>) {
        {
            let mut m = Message::new_unchecked(&mut copy[..]);
            m.set_ttl(m.ttl() - 1);
            m.set_hop_count(m.hop_count().saturating_add(1));
        }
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
    pub fn flush(&mut self, now: SimTime, own: [Vec<MessageRepr>; 2], out: &mut Vec<Outgoing>) {
        let due = now >= self.forward_at;
        for (ch, own) in Channel::ALL.into_iter().zip(own) {
            let c = ch.index();
            let forwards = if due || !own.is_empty() { std::mem::take(&mut self.forward_queue[c]) } else { Vec::new() };
            self.packets(ch, &own, &forwards, out);
        }
        if self.forward_queue.iter().all(Vec::is_empty) {
            self.forward_at = SimTime::NEVER;
        }
    }

    /// Packs the node's own messages, then the forwards, into packets of at
    /// most `max_packet_bytes` (section 3.3).
    fn packets(&mut self, ch: Channel, own: &[MessageRepr], forwards: &[Vec<u8>], out: &mut Vec<Outgoing>) {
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
        for f in forwards {
            add(self, f.len(), &|b| b.extend_from_slice(f));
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
