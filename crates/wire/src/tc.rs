//! The RFC 3626 TC body (section 9.1).
//!
//! ```text
//!  0                   1                   2                   3
//!  0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |              ANSN             |           Reserved            |
//! |               Advertised Neighbor Main Address                |
//! |                              ...                              |
//! ```

use std::net::Ipv4Addr;

use crate::addrs::{emit_addrs, parse_addrs};
use crate::{Result, WireError, msg_type};

mod field {
    use core::ops::Range;
    pub const ANSN: Range<usize> = 0..2;
    pub const HEADER_LEN: usize = 4;
}

/// A zero-copy view of a TC body: what a receiver reads of a TC without
/// copying its address list.
#[derive(Debug, Clone, Copy)]
pub struct Tc<T: AsRef<[u8]>> {
    buffer: T,
}

impl<T: AsRef<[u8]>> Tc<T> {
    /// Wraps a body and checks it: the header and whole addresses, as
    /// [`TcRepr::parse`] requires.
    pub fn new_checked(buffer: T) -> Result<Self> {
        let len = buffer.as_ref().len();
        if len < field::HEADER_LEN || (len - field::HEADER_LEN) % 4 != 0 {
            return Err(WireError::BadBody { msg_type: msg_type::TC, len });
        }
        Ok(Tc { buffer })
    }

    /// Advertised Neighbor Sequence Number.
    pub fn ansn(&self) -> u16 {
        let b = &self.buffer.as_ref()[field::ANSN];
        u16::from_be_bytes([b[0], b[1]])
    }

    /// The advertised neighbour main addresses, in order.
    pub fn advertised(&self) -> impl ExactSizeIterator<Item = Ipv4Addr> + '_ {
        self.buffer.as_ref()[field::HEADER_LEN..].chunks_exact(4).map(|c| Ipv4Addr::new(c[0], c[1], c[2], c[3]))
    }
}

/// Decoded TC body.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TcRepr {
    /// Advertised Neighbor Sequence Number.
    pub ansn: u16,
    /// Advertised neighbour main addresses (the MPR selectors).
    pub advertised: Vec<Ipv4Addr>,
}

impl TcRepr {
    /// Parses a TC body.
    pub fn parse(body: &[u8]) -> Result<TcRepr> {
        let tc = Tc::new_checked(body)?;
        Ok(TcRepr { ansn: tc.ansn(), advertised: tc.advertised().collect() })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        field::HEADER_LEN + 4 * self.advertised.len()
    }

    /// Appends the encoded body.
    pub fn emit(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.ansn.to_be_bytes());
        out.extend_from_slice(&[0, 0]);
        emit_addrs(&self.advertised, out);
    }
}

/// Decoded MID body (section 5.1): the originator's interface addresses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MidRepr {
    /// OLSR interface addresses other than the main address.
    pub interfaces: Vec<Ipv4Addr>,
}

impl MidRepr {
    /// Parses a MID body.
    pub fn parse(body: &[u8]) -> Result<MidRepr> {
        let interfaces = parse_addrs(body).ok_or(WireError::BadBody { msg_type: msg_type::MID, len: body.len() })?;
        Ok(MidRepr { interfaces })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        4 * self.interfaces.len()
    }

    /// Appends the encoded body.
    pub fn emit(&self, out: &mut Vec<u8>) {
        emit_addrs(&self.interfaces, out);
    }
}

/// Decoded HNA body (section 12.1): (network, netmask) pairs of attached
/// non-OLSR networks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HnaRepr {
    /// Network address and netmask pairs.
    pub networks: Vec<(Ipv4Addr, Ipv4Addr)>,
}

impl HnaRepr {
    /// Parses an HNA body; its length must be a multiple of 8.
    pub fn parse(body: &[u8]) -> Result<HnaRepr> {
        let bad = WireError::BadBody { msg_type: msg_type::HNA, len: body.len() };
        if body.len() % 8 != 0 {
            return Err(bad);
        }
        let a = parse_addrs(body).ok_or(bad)?;
        Ok(HnaRepr { networks: a.chunks_exact(2).map(|p| (p[0], p[1])).collect() })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        8 * self.networks.len()
    }

    /// Appends the encoded body.
    pub fn emit(&self, out: &mut Vec<u8>) {
        for (net, mask) in &self.networks {
            out.extend_from_slice(&net.octets());
            out.extend_from_slice(&mask.octets());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tc_fixture() {
        let body = [0x01, 0x02, 0x00, 0x00, 10, 0, 0, 7, 10, 0, 1, 1];
        let r = TcRepr::parse(&body).unwrap();
        assert_eq!(
            r,
            TcRepr { ansn: 0x0102, advertised: vec![Ipv4Addr::new(10, 0, 0, 7), Ipv4Addr::new(10, 0, 1, 1)] }
        );
        let mut out = Vec::new();
        r.emit(&mut out);
        assert_eq!(out, body);
        assert_eq!(r.buffer_len(), 12);
        // Empty TC (a node whose MPR selector set emptied, section 9.3).
        assert!(TcRepr::parse(&[0, 9, 0, 0]).unwrap().advertised.is_empty());
        assert!(TcRepr::parse(&body[..3]).is_err());
        assert!(TcRepr::parse(&body[..10]).is_err());
    }

    #[test]
    fn mid_and_hna_fixtures() {
        let mid = [192, 168, 1, 1, 172, 16, 0, 1];
        let r = MidRepr::parse(&mid).unwrap();
        assert_eq!(r.interfaces, vec![Ipv4Addr::new(192, 168, 1, 1), Ipv4Addr::new(172, 16, 0, 1)]);
        let mut out = Vec::new();
        r.emit(&mut out);
        assert_eq!(out, mid);
        assert!(MidRepr::parse(&mid[..5]).is_err());

        let hna = [192, 168, 10, 0, 255, 255, 255, 0];
        let r = HnaRepr::parse(&hna).unwrap();
        assert_eq!(r.networks, vec![(Ipv4Addr::new(192, 168, 10, 0), Ipv4Addr::new(255, 255, 255, 0))]);
        let mut out = Vec::new();
        r.emit(&mut out);
        assert_eq!(out, hna);
        assert_eq!(r.buffer_len(), 8);
        assert!(HnaRepr::parse(&hna[..4]).is_err());
    }
}
