//! The RFC 3626 packet (section 3.3): a 4-byte header followed by messages.
//!
//! ```text
//!  0                   1                   2                   3
//!  0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |         Packet Length         |    Packet Sequence Number     |
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |  messages ...                                                 |
//! ```

use crate::message::{Message, MessageRepr};
use crate::{Result, WireError};

mod field {
    use core::ops::Range;
    pub const LENGTH: Range<usize> = 0..2;
    pub const SEQUENCE: Range<usize> = 2..4;
    pub const HEADER_LEN: usize = 4;
}

/// Length of the packet header in bytes.
pub const HEADER_LEN: usize = field::HEADER_LEN;

/// A zero-copy view of an OLSR packet.
#[derive(Debug, Clone)]
pub struct Packet<T: AsRef<[u8]>> {
    buffer: T,
}

impl<T: AsRef<[u8]>> Packet<T> {
    /// Wraps a buffer without checking it; getters may panic on short input.
    pub const fn new_unchecked(buffer: T) -> Self {
        Packet { buffer }
    }

    /// Wraps a buffer and checks that every getter is safe.
    pub fn new_checked(buffer: T) -> Result<Self> {
        let p = Self::new_unchecked(buffer);
        p.check_len()?;
        Ok(p)
    }

    /// Checks that the header fits and the declared length is consistent.
    /// Trailing bytes beyond the declared length are ignored.
    pub fn check_len(&self) -> Result<()> {
        let have = self.buffer.as_ref().len();
        if have < field::HEADER_LEN {
            return Err(WireError::Truncated { needed: field::HEADER_LEN, have });
        }
        let len = usize::from(self.packet_length());
        if len < field::HEADER_LEN {
            return Err(WireError::LengthTooSmall { value: len, min: field::HEADER_LEN });
        }
        if len > have {
            return Err(WireError::Truncated { needed: len, have });
        }
        Ok(())
    }

    /// Consumes the view and returns the buffer.
    pub fn into_inner(self) -> T {
        self.buffer
    }

    /// The Packet Length field: header plus messages, in bytes.
    pub fn packet_length(&self) -> u16 {
        let b = &self.buffer.as_ref()[field::LENGTH];
        u16::from_be_bytes([b[0], b[1]])
    }

    /// The Packet Sequence Number field.
    pub fn packet_sequence(&self) -> u16 {
        let b = &self.buffer.as_ref()[field::SEQUENCE];
        u16::from_be_bytes([b[0], b[1]])
    }

    /// The bytes of all messages in the packet.
    pub fn messages_bytes(&self) -> &[u8] {
        &self.buffer.as_ref()[field::HEADER_LEN..usize::from(self.packet_length())]
    }

    /// Iterates over the messages, each checked as it is reached.
    pub fn messages(&self) -> MessageIter<'_> {
        MessageIter { rest: self.messages_bytes() }
    }
}

impl<T: AsRef<[u8]> + AsMut<[u8]>> Packet<T> {
    /// Sets the Packet Length field.
    pub fn set_packet_length(&mut self, value: u16) {
        self.buffer.as_mut()[field::LENGTH].copy_from_slice(&value.to_be_bytes());
    }

    /// Sets the Packet Sequence Number field.
    pub fn set_packet_sequence(&mut self, value: u16) {
        self.buffer.as_mut()[field::SEQUENCE].copy_from_slice(&value.to_be_bytes());
    }
}

impl<'a> Packet<&'a [u8]> {
    /// Iterates over the messages for as long as the underlying bytes live.
    pub fn into_messages(self) -> MessageIter<'a> {
        let len = usize::from(self.packet_length());
        MessageIter { rest: &self.buffer[field::HEADER_LEN..len] }
    }
}

/// Iterator over the messages of a packet. After the first malformed message
/// it yields that error once and stops.
#[derive(Debug, Clone)]
pub struct MessageIter<'a> {
    rest: &'a [u8],
}

impl<'a> Iterator for MessageIter<'a> {
    type Item = Result<Message<&'a [u8]>>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() {
            return None;
        }
        match Message::new_checked(self.rest) {
            Ok(m) => {
                let size = usize::from(m.message_size());
                let (this, rest) = self.rest.split_at(size);
                self.rest = rest;
                Some(Ok(Message::new_unchecked(this)))
            }
            Err(e) => {
                self.rest = &[];
                Some(Err(e))
            }
        }
    }
}

/// A parsed OLSR packet.
#[derive(Debug, Clone, PartialEq)]
pub struct PacketRepr {
    /// Packet Sequence Number (per interface, RFC 3626 section 3.3).
    pub sequence: u16,
    /// The messages, in order.
    pub messages: Vec<MessageRepr>,
}

impl PacketRepr {
    /// Parses a whole packet; fails on the first malformed message.
    pub fn parse<T: AsRef<[u8]>>(packet: &Packet<T>) -> Result<PacketRepr> {
        let messages = packet.messages().map(|m| m.and_then(|m| MessageRepr::parse(&m))).collect::<Result<Vec<_>>>()?;
        Ok(PacketRepr { sequence: packet.packet_sequence(), messages })
    }

    /// Parses raw bytes.
    pub fn parse_bytes(bytes: &[u8]) -> Result<PacketRepr> {
        Self::parse(&Packet::new_checked(bytes)?)
    }

    /// Encoded length in bytes.
    pub fn buffer_len(&self) -> usize {
        field::HEADER_LEN + self.messages.iter().map(MessageRepr::buffer_len).sum::<usize>()
    }

    /// Appends the encoded packet to `out`.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let len = self.buffer_len();
        let len16 = u16::try_from(len).map_err(|_| WireError::Overflow("packet length"))?;
        let start = out.len();
        out.resize(start + field::HEADER_LEN, 0);
        {
            let mut p = Packet::new_unchecked(&mut out[start..]);
            p.set_packet_length(len16);
            p.set_packet_sequence(self.sequence);
        }
        for m in &self.messages {
            m.emit(out)?;
        }
        debug_assert_eq!(out.len() - start, len);
        Ok(())
    }

    /// The encoded packet as a new buffer.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut v = Vec::with_capacity(self.buffer_len());
        self.emit(&mut v)?;
        Ok(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BeaconRepr, MessageBody};
    use std::net::Ipv4Addr;

    /// A packet with one beacon from 10.0.0.3, built by hand from the
    /// RFC 3626 section 3.3 layout and the beacon layout of docs/messages.md.
    const BEACON_PACKET: [u8; 32] = [
        0x00, 0x20, 0x00, 0x07, // packet length 32, packet seq 7
        0x80, 0x86, 0x00, 0x1c, // type 128, vtime 6 s, size 28
        0x0a, 0x00, 0x00, 0x03, // originator 10.0.0.3
        0x01, 0x00, 0x01, 0x02, // ttl 1, hop count 0, msg seq 258
        0x44, 0x7a, 0x00, 0x00, // x = 1000.0
        0xc3, 0x48, 0x00, 0x00, // y = -200.0
        0x41, 0xa0, 0x00, 0x00, // vx = 20.0
        0x3f, 0x00, 0x00, 0x00, // vy = 0.5
    ];

    fn beacon_repr() -> PacketRepr {
        PacketRepr {
            sequence: 7,
            messages: vec![MessageRepr {
                vtime: 0x86,
                originator: Ipv4Addr::new(10, 0, 0, 3),
                ttl: 1,
                hop_count: 0,
                sequence: 258,
                body: MessageBody::Beacon(BeaconRepr { position: [1000.0, -200.0], velocity: [20.0, 0.5] }),
            }],
        }
    }

    #[test]
    fn parse_fixture() {
        let p = Packet::new_checked(&BEACON_PACKET[..]).unwrap();
        assert_eq!(p.packet_length(), 32);
        assert_eq!(p.packet_sequence(), 7);
        assert_eq!(PacketRepr::parse(&p).unwrap(), beacon_repr());
    }

    #[test]
    fn emit_fixture() {
        assert_eq!(beacon_repr().to_bytes().unwrap(), BEACON_PACKET);
        assert_eq!(beacon_repr().buffer_len(), 32);
    }

    #[test]
    fn rejects_bad_lengths() {
        assert!(matches!(Packet::new_checked(&BEACON_PACKET[..3]), Err(WireError::Truncated { needed: 4, have: 3 })));
        assert!(matches!(
            Packet::new_checked(&BEACON_PACKET[..31]),
            Err(WireError::Truncated { needed: 32, have: 31 })
        ));
        let mut short = BEACON_PACKET;
        short[1] = 2;
        assert!(matches!(Packet::new_checked(&short[..]), Err(WireError::LengthTooSmall { value: 2, min: 4 })));
        // A message size running past the packet end is an error, not a panic.
        let mut bad = BEACON_PACKET;
        bad[7] = 0x30;
        assert!(PacketRepr::parse_bytes(&bad).is_err());
    }

    #[test]
    fn trailing_bytes_are_ignored() {
        let mut v = BEACON_PACKET.to_vec();
        v.extend_from_slice(&[0xde, 0xad]);
        assert_eq!(PacketRepr::parse_bytes(&v).unwrap(), beacon_repr());
    }

    /// A HELLO (2 blocks), a TC and an unknown private message in one
    /// packet, laid out by hand from RFC 3626 sections 3.3, 6.1 and 9.1.
    const MIXED_PACKET: [u8; 68] = [
        0x00, 0x44, 0x00, 0x01, // packet length 68, seq 1
        0x01, 0x86, 0x00, 0x20, // HELLO, vtime 6 s, size 32
        0x0a, 0x00, 0x00, 0x01, // originator 10.0.0.1
        0x01, 0x00, 0x00, 0x05, // ttl 1, hops 0, seq 5
        0x00, 0x00, 0x05, 0x03, // reserved, htime 2 s, willingness 3
        0x0a, 0x00, 0x00, 0x08, // MPR_NEIGH|SYM_LINK, size 8
        0x0a, 0x00, 0x00, 0x02, //   10.0.0.2
        0x01, 0x00, 0x00, 0x08, // NOT_NEIGH|ASYM_LINK, size 8
        0x0a, 0x00, 0x00, 0x03, //   10.0.0.3
        0x02, 0xe7, 0x00, 0x14, // TC, vtime 15 s, size 20
        0x0a, 0x00, 0x00, 0x01, // originator 10.0.0.1
        0xff, 0x00, 0x00, 0x06, // ttl 255, hops 0, seq 6
        0x00, 0x07, 0x00, 0x00, // ANSN 7, reserved
        0x0a, 0x00, 0x00, 0x02, //   advertised 10.0.0.2
        0xc8, 0x86, 0x00, 0x0c, // type 200 (private), size 12: header only
        0x0a, 0x00, 0x00, 0x01, //
        0x40, 0x02, 0x00, 0x07, // ttl 64, hops 2, seq 7
    ];

    #[test]
    fn mixed_packet_fixture() {
        use crate::{HelloRepr, LinkBlock, LinkCode, LinkType, NeighborType, TcRepr};
        let r = PacketRepr::parse_bytes(&MIXED_PACKET).unwrap();
        assert_eq!(r.messages.len(), 3);
        let a = |x| Ipv4Addr::new(10, 0, 0, x);
        assert_eq!(
            r.messages[0].body,
            MessageBody::Hello(HelloRepr {
                htime: 0x05,
                willingness: 3,
                blocks: vec![
                    LinkBlock { code: LinkCode::new(LinkType::Sym, NeighborType::MprNeigh), addrs: vec![a(2)] },
                    LinkBlock { code: LinkCode::new(LinkType::Asym, NeighborType::NotNeigh), addrs: vec![a(3)] },
                ],
            })
        );
        assert_eq!(r.messages[1].body, MessageBody::Tc(TcRepr { ansn: 7, advertised: vec![a(2)] }));
        assert_eq!((r.messages[1].ttl, r.messages[1].sequence), (255, 6));
        assert_eq!(r.messages[2].body, MessageBody::Unknown { msg_type: 200, bytes: vec![] });
        assert_eq!((r.messages[2].ttl, r.messages[2].hop_count), (64, 2));
        assert_eq!(r.to_bytes().unwrap(), MIXED_PACKET);
    }

    proptest::proptest! {
        #[test]
        fn parsing_random_bytes_never_panics(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..200)) {
            let _ = PacketRepr::parse_bytes(&bytes);
        }

        #[test]
        fn mutated_mixed_packets_parse_or_fail_cleanly(pos in 0usize..68, val in proptest::num::u8::ANY) {
            let mut b = MIXED_PACKET;
            b[pos] = val;
            if let Ok(repr) = PacketRepr::parse_bytes(&b) {
                let once = repr.to_bytes().unwrap();
                let twice = PacketRepr::parse_bytes(&once).unwrap().to_bytes().unwrap();
                proptest::prop_assert_eq!(once, twice);
            }
        }

        #[test]
        fn parsing_mutated_fixture_never_panics(pos in 0usize..32, val in proptest::num::u8::ANY) {
            let mut b = BEACON_PACKET;
            b[pos] = val;
            if let Ok(repr) = PacketRepr::parse_bytes(&b) {
                // Parsing is lossless: whatever parses re-emits to the same bytes.
                let len = usize::from(u16::from_be_bytes([b[0], b[1]]));
                proptest::prop_assert_eq!(repr.to_bytes().unwrap(), b[..len].to_vec());
            }
        }
    }
}
