//! binc's application data packet: the payload of the constant-bit-rate
//! flows that show routing works. Not an OLSR packet; it travels as its own
//! UDP datagram (port 5001 in pcap files) and is never counted as overhead.
//!
//! ```text
//!  0                   1                   2                   3
//!  0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |                        Source Address                         |
//! |                      Destination Address                      |
//! |            Flow Id            |  Time To Live |   Hop Count   |
//! |                        Sequence Number                        |
//! |               Origination Time (us, 64 bits) ...              |
//! |                           ... time                            |
//! |  [Waypoint Address, when bit 63 of the time is set]            |
//! |  payload ...                                                  |
//! ```
//!
//! Bit 63 of the origination time (simulated time never reaches 2^63 us)
//! says that a 4-byte waypoint follows the header: a node the packet must
//! reach first, set and cleared by the routing protocol (BINC with more
//! than two levels). Without it the header is the 24 bytes above.

use std::net::Ipv4Addr;

use crate::{Result, WireError};

mod field {
    use core::ops::Range;
    pub const SOURCE: Range<usize> = 0..4;
    pub const DESTINATION: Range<usize> = 4..8;
    pub const FLOW: Range<usize> = 8..10;
    pub const TTL: usize = 10;
    pub const HOP_COUNT: usize = 11;
    pub const SEQUENCE: Range<usize> = 12..16;
    pub const ORIGIN_TIME: Range<usize> = 16..24;
    pub const HEADER_LEN: usize = 24;
    pub const WAYPOINT: Range<usize> = 24..28;
    /// Bit 63 of the origination time: a waypoint follows the header.
    pub const WAYPOINT_FLAG: u64 = 1 << 63;
}

/// Length of the data header in bytes.
pub const DATA_HEADER_LEN: usize = field::HEADER_LEN;

/// A zero-copy view of a data packet.
#[derive(Debug, Clone)]
pub struct DataPacket<T: AsRef<[u8]>> {
    buffer: T,
}

fn ip(b: &[u8]) -> Ipv4Addr {
    Ipv4Addr::new(b[0], b[1], b[2], b[3])
}

impl<T: AsRef<[u8]>> DataPacket<T> {
    /// Wraps a buffer and checks that the header (with its waypoint, if
    /// it says it has one) fits.
    pub fn new_checked(buffer: T) -> Result<Self> {
        let have = buffer.as_ref().len();
        if have < field::HEADER_LEN {
            return Err(WireError::Truncated { needed: field::HEADER_LEN, have });
        }
        let p = DataPacket { buffer };
        if have < p.header_len() {
            return Err(WireError::Truncated { needed: p.header_len(), have });
        }
        Ok(p)
    }

    fn raw_time(&self) -> u64 {
        let mut a = [0u8; 8];
        a.copy_from_slice(&self.b()[field::ORIGIN_TIME]);
        u64::from_be_bytes(a)
    }

    /// The header's length: 24 bytes, 28 with a waypoint.
    pub fn header_len(&self) -> usize {
        if self.raw_time() & field::WAYPOINT_FLAG != 0 { field::WAYPOINT.end } else { field::HEADER_LEN }
    }

    /// The waypoint, if the packet carries one.
    pub fn waypoint(&self) -> Option<Ipv4Addr> {
        (self.header_len() == field::WAYPOINT.end).then(|| ip(&self.b()[field::WAYPOINT]))
    }

    fn b(&self) -> &[u8] {
        self.buffer.as_ref()
    }
    /// Source Address.
    pub fn source(&self) -> Ipv4Addr {
        ip(&self.b()[field::SOURCE])
    }
    /// Destination Address.
    pub fn destination(&self) -> Ipv4Addr {
        ip(&self.b()[field::DESTINATION])
    }
    /// Flow Id.
    pub fn flow(&self) -> u16 {
        let b = &self.b()[field::FLOW];
        u16::from_be_bytes([b[0], b[1]])
    }
    /// Time To Live.
    pub fn ttl(&self) -> u8 {
        self.b()[field::TTL]
    }
    /// Hop Count.
    pub fn hop_count(&self) -> u8 {
        self.b()[field::HOP_COUNT]
    }
    /// Sequence Number.
    pub fn sequence(&self) -> u32 {
        let b = &self.b()[field::SEQUENCE];
        u32::from_be_bytes([b[0], b[1], b[2], b[3]])
    }
    /// Origination time, microseconds of simulated time.
    pub fn origin_time_us(&self) -> u64 {
        self.raw_time() & !field::WAYPOINT_FLAG
    }
    /// Payload length.
    pub fn payload_len(&self) -> usize {
        self.b().len() - self.header_len()
    }
}

impl<T: AsRef<[u8]> + AsMut<[u8]>> DataPacket<T> {
    /// Sets Time To Live.
    pub fn set_ttl(&mut self, v: u8) {
        self.buffer.as_mut()[field::TTL] = v;
    }
    /// Sets Hop Count.
    pub fn set_hop_count(&mut self, v: u8) {
        self.buffer.as_mut()[field::HOP_COUNT] = v;
    }
}

/// Decoded data packet header (the payload is zeros of `payload_len`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DataRepr {
    /// Source node address.
    pub source: Ipv4Addr,
    /// Destination node address.
    pub destination: Ipv4Addr,
    /// Flow id.
    pub flow: u16,
    /// Remaining hops.
    pub ttl: u8,
    /// Hops travelled.
    pub hop_count: u8,
    /// Sequence number within the flow.
    pub sequence: u32,
    /// Origination time, us.
    pub origin_time_us: u64,
    /// Payload bytes.
    pub payload_len: usize,
    /// A node the packet must reach first, if any.
    pub via: Option<Ipv4Addr>,
}

impl DataRepr {
    /// Parses a checked view.
    pub fn parse<T: AsRef<[u8]>>(p: &DataPacket<T>) -> DataRepr {
        DataRepr {
            source: p.source(),
            destination: p.destination(),
            flow: p.flow(),
            ttl: p.ttl(),
            hop_count: p.hop_count(),
            sequence: p.sequence(),
            origin_time_us: p.origin_time_us(),
            payload_len: p.payload_len(),
            via: p.waypoint(),
        }
    }

    /// The encoded packet, payload zero-filled. An origination time with
    /// bit 63 set cannot be encoded; it is cleared.
    pub fn to_bytes(&self) -> Vec<u8> {
        let header = if self.via.is_some() { field::WAYPOINT.end } else { field::HEADER_LEN };
        let mut v = Vec::with_capacity(header + self.payload_len);
        v.extend_from_slice(&self.source.octets());
        v.extend_from_slice(&self.destination.octets());
        v.extend_from_slice(&self.flow.to_be_bytes());
        v.push(self.ttl);
        v.push(self.hop_count);
        v.extend_from_slice(&self.sequence.to_be_bytes());
        let flag = if self.via.is_some() { field::WAYPOINT_FLAG } else { 0 };
        v.extend_from_slice(&((self.origin_time_us & !field::WAYPOINT_FLAG) | flag).to_be_bytes());
        if let Some(w) = self.via {
            v.extend_from_slice(&w.octets());
        }
        v.resize(header + self.payload_len, 0);
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixture() {
        let bytes = [
            10, 0, 0, 1, 10, 0, 0, 2, // source, destination
            0x00, 0x07, 64, 0, // flow 7, ttl 64, hops 0
            0, 0, 1, 0, // seq 256
            0, 0, 0, 0, 0, 0x0f, 0x42, 0x40, // 1 s
            0xaa, 0xbb, // payload
        ];
        let p = DataPacket::new_checked(&bytes[..]).unwrap();
        let r = DataRepr::parse(&p);
        assert_eq!(r.source, Ipv4Addr::new(10, 0, 0, 1));
        assert_eq!(r.destination, Ipv4Addr::new(10, 0, 0, 2));
        assert_eq!((r.flow, r.ttl, r.hop_count, r.sequence), (7, 64, 0, 256));
        assert_eq!(r.origin_time_us, 1_000_000);
        assert_eq!(r.payload_len, 2);
        let mut again = r.to_bytes();
        assert_eq!(again[..24], bytes[..24]);
        let mut v = DataPacket::new_checked(&mut again[..]).unwrap();
        v.set_ttl(63);
        v.set_hop_count(1);
        assert_eq!((v.ttl(), v.hop_count()), (63, 1));
        assert!(DataPacket::new_checked(&bytes[..23]).is_err());
        assert_eq!(r.via, None);
    }

    #[test]
    fn a_waypoint_follows_the_header_when_bit_63_of_the_time_says_so() {
        let r = DataRepr {
            source: Ipv4Addr::new(10, 0, 0, 1),
            destination: Ipv4Addr::new(10, 0, 0, 2),
            flow: 7,
            ttl: 64,
            hop_count: 3,
            sequence: 256,
            origin_time_us: 1_000_000,
            payload_len: 2,
            via: Some(Ipv4Addr::new(10, 0, 0, 9)),
        };
        let b = r.to_bytes();
        assert_eq!(b.len(), 28 + 2);
        assert_eq!(b[16..24], [0x80, 0, 0, 0, 0, 0x0f, 0x42, 0x40], "bit 63 set over 1 s");
        assert_eq!(b[24..28], [10, 0, 0, 9]);
        let p = DataPacket::new_checked(&b[..]).unwrap();
        assert_eq!((p.header_len(), p.payload_len(), p.origin_time_us()), (28, 2, 1_000_000));
        assert_eq!(DataRepr::parse(&p), r);
        assert!(DataPacket::new_checked(&b[..27]).is_err(), "the flag promises a waypoint");
        let plain = DataRepr { via: None, ..r }.to_bytes();
        assert_eq!((plain.len(), plain[16]), (26, 0));
    }
}
