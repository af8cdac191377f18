//! The IPv4 (RFC 791) and UDP (RFC 768) headers that carry a binc frame in a
//! packet capture: a 20-byte IPv4 header without options followed by the
//! 8-byte UDP header.
//!
//! ```text
//!  0                   1                   2                   3
//!  0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |Version|  IHL  |    DSCP/ECN   |          Total Length         |
//! |         Identification        |Flags|     Fragment Offset     |
//! |  Time to Live |    Protocol   |        Header Checksum        |
//! |                        Source Address                         |
//! |                      Destination Address                      |
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |          Source Port          |        Destination Port       |
//! |             Length            |            Checksum           |
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! ```
//!
//! Identification is 0 and Don't Fragment is set (a frame is never
//! fragmented). The UDP checksum is 0, "not computed", which RFC 768
//! allows over IPv4.

use std::net::Ipv4Addr;

use crate::{Result, WireError};

mod field {
    use core::ops::Range;
    pub const VER_IHL: usize = 0;
    pub const DSCP_ECN: usize = 1;
    pub const TOTAL_LEN: Range<usize> = 2..4;
    pub const IDENT: Range<usize> = 4..6;
    pub const FLAGS_FRAG: Range<usize> = 6..8;
    pub const TTL: usize = 8;
    pub const PROTOCOL: usize = 9;
    pub const CHECKSUM: Range<usize> = 10..12;
    pub const SRC_ADDR: Range<usize> = 12..16;
    pub const DST_ADDR: Range<usize> = 16..20;
    pub const IPV4_LEN: usize = 20;
    pub const SRC_PORT: Range<usize> = 20..22;
    pub const DST_PORT: Range<usize> = 22..24;
    pub const UDP_LEN: Range<usize> = 24..26;
    pub const UDP_CHECKSUM: Range<usize> = 26..28;
    pub const HEADER_LEN: usize = 28;
}

/// Length of the IPv4 header (no options) and the UDP header together.
pub const HEADER_LEN: usize = field::HEADER_LEN;

/// IP protocol number of UDP.
const PROTO_UDP: u8 = 17;
/// Flags field with Don't Fragment set, fragment offset 0.
const DONT_FRAGMENT: u16 = 0x4000;

/// The IPv4 and UDP headers of one datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ipv4UdpRepr {
    /// Source address.
    pub src: Ipv4Addr,
    /// Destination address.
    pub dst: Ipv4Addr,
    /// UDP source port.
    pub src_port: u16,
    /// UDP destination port.
    pub dst_port: u16,
    /// Bytes after the UDP header.
    pub payload_len: usize,
    /// IPv4 time to live.
    pub ttl: u8,
}

/// The Internet checksum (RFC 1071) of `bytes`: the one's complement of the
/// one's complement sum of its 16-bit big-endian words (an odd last byte
/// padded with zero).
pub fn internet_checksum(bytes: &[u8]) -> u16 {
    let mut sum: u32 = bytes
        .chunks(2)
        .map(|w| u32::from(u16::from_be_bytes([w[0], w.get(1).copied().unwrap_or(0)])))
        .fold(0u32, |a, w| {
            let s = a + w;
            (s & 0xffff) + (s >> 16)
        });
    while sum > 0xffff {
        sum = (sum & 0xffff) + (sum >> 16);
    }
    !(sum as u16)
}

impl Ipv4UdpRepr {
    /// The whole datagram's length: headers and payload.
    pub fn total_len(&self) -> usize {
        HEADER_LEN + self.payload_len
    }

    /// Writes both headers, IPv4 checksum included, into the first
    /// [`HEADER_LEN`] bytes of `buf`. Fails if `buf` is shorter or the
    /// datagram would not fit the 16-bit Total Length.
    pub fn emit(&self, buf: &mut [u8]) -> Result<()> {
        if buf.len() < HEADER_LEN {
            return Err(WireError::Truncated { needed: HEADER_LEN, have: buf.len() });
        }
        let total = u16::try_from(self.total_len()).map_err(|_| WireError::Overflow("IPv4 total length"))?;
        let udp_len = total - field::IPV4_LEN as u16;
        buf[field::VER_IHL] = 0x45; // version 4, 5 words
        buf[field::DSCP_ECN] = 0;
        buf[field::TOTAL_LEN].copy_from_slice(&total.to_be_bytes());
        buf[field::IDENT].copy_from_slice(&0u16.to_be_bytes());
        buf[field::FLAGS_FRAG].copy_from_slice(&DONT_FRAGMENT.to_be_bytes());
        buf[field::TTL] = self.ttl;
        buf[field::PROTOCOL] = PROTO_UDP;
        buf[field::CHECKSUM].copy_from_slice(&[0, 0]);
        buf[field::SRC_ADDR].copy_from_slice(&self.src.octets());
        buf[field::DST_ADDR].copy_from_slice(&self.dst.octets());
        let checksum = internet_checksum(&buf[..field::IPV4_LEN]);
        buf[field::CHECKSUM].copy_from_slice(&checksum.to_be_bytes());
        buf[field::SRC_PORT].copy_from_slice(&self.src_port.to_be_bytes());
        buf[field::DST_PORT].copy_from_slice(&self.dst_port.to_be_bytes());
        buf[field::UDP_LEN].copy_from_slice(&udp_len.to_be_bytes());
        buf[field::UDP_CHECKSUM].copy_from_slice(&[0, 0]);
        Ok(())
    }

    /// Clears `out` and writes the headers followed by `payload` into it
    /// (`payload_len` must be `payload.len()`).
    pub fn emit_datagram(&self, payload: &[u8], out: &mut Vec<u8>) -> Result<()> {
        debug_assert_eq!(self.payload_len, payload.len(), "payload_len disagrees with the payload");
        out.clear();
        out.resize(HEADER_LEN, 0);
        self.emit(out)?;
        out.extend_from_slice(payload);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An OLSR broadcast from 10.0.0.1 with a 4-byte payload.
    const OLSR_FIXTURE: [u8; 28] = [
        0x45, 0x00, 0x00, 0x20, // version/IHL, DSCP, total length 32
        0x00, 0x00, 0x40, 0x00, // identification 0, DF
        0x01, 0x11, 0x6f, 0xcd, // TTL 1, UDP, header checksum (!0x9032)
        10, 0, 0, 1, // source
        255, 255, 255, 255, // destination
        0x02, 0xba, 0x02, 0xba, // ports 698 -> 698
        0x00, 0x0c, 0x00, 0x00, // UDP length 12, no checksum
    ];

    fn olsr() -> Ipv4UdpRepr {
        Ipv4UdpRepr {
            src: Ipv4Addr::new(10, 0, 0, 1),
            dst: Ipv4Addr::BROADCAST,
            src_port: 698,
            dst_port: 698,
            payload_len: 4,
            ttl: 1,
        }
    }

    #[test]
    fn emits_the_fixture() {
        let mut buf = [0xaa; HEADER_LEN];
        olsr().emit(&mut buf).unwrap();
        assert_eq!(buf, OLSR_FIXTURE);
    }

    #[test]
    fn header_checksum_verifies_and_detects_a_change() {
        let repr = Ipv4UdpRepr {
            src: Ipv4Addr::new(10, 0, 3, 7),
            dst: Ipv4Addr::new(10, 0, 0, 200),
            src_port: 5001,
            dst_port: 5001,
            payload_len: 1201,
            ttl: 64,
        };
        let mut out = Vec::new();
        repr.emit_datagram(&[7; 1201], &mut out).unwrap();
        assert_eq!(out.len(), HEADER_LEN + 1201);
        // A valid header sums to 0xffff, so its checksum over itself is 0.
        assert_eq!(internet_checksum(&out[..20]), 0);
        out[8] = 63;
        assert_ne!(internet_checksum(&out[..20]), 0);
        assert_eq!(&out[24..26], &(8u16 + 1201).to_be_bytes());
    }

    #[test]
    fn checksum_of_rfc_1071_example() {
        // RFC 1071 section 3: the words 0001 f203 f4f5 f6f7 sum to ddf2
        // (one's complement), so the checksum is its complement.
        assert_eq!(internet_checksum(&[0x00, 0x01, 0xf2, 0x03, 0xf4, 0xf5, 0xf6, 0xf7]), !0xddf2);
        assert_eq!(internet_checksum(&[0xff]), !0xff00);
    }

    #[test]
    fn refuses_short_buffers_and_oversized_datagrams() {
        let mut short = [0u8; HEADER_LEN - 1];
        assert!(matches!(olsr().emit(&mut short), Err(WireError::Truncated { needed: 28, have: 27 })));
        let mut buf = [0u8; HEADER_LEN];
        let big = Ipv4UdpRepr { payload_len: 65_535 - HEADER_LEN + 1, ..olsr() };
        assert!(matches!(big.emit(&mut buf), Err(WireError::Overflow(_))));
        let max = Ipv4UdpRepr { payload_len: 65_535 - HEADER_LEN, ..olsr() };
        assert!(max.emit(&mut buf).is_ok());
    }
}
