//! The RFC 3626 HELLO body (section 6.1).
//!
//! ```text
//!  0                   1                   2                   3
//!  0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |          Reserved             |     Htime     |  Willingness  |
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |   Link Code   |   Reserved    |       Link Message Size       |
//! |                  Neighbor Interface Address                   |
//! |                              ...                              |
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |   Link Code   |   Reserved    |       Link Message Size       |
//! |                              ...                              |
//! ```
//! The Link Message Size counts the 4-byte block header and its addresses.

use std::net::Ipv4Addr;

use crate::addrs::{emit_addrs, parse_addrs};
use crate::{Result, WireError, msg_type};

mod field {
    use core::ops::Range;
    pub const RESERVED: Range<usize> = 0..2;
    pub const HTIME: usize = 2;
    pub const WILLINGNESS: usize = 3;
    pub const HEADER_LEN: usize = 4;
    pub const BLOCK_CODE: usize = 0;
    pub const BLOCK_SIZE: Range<usize> = 2..4;
    pub const BLOCK_HEADER_LEN: usize = 4;
}

/// Link Type of a link code (RFC 3626 section 6.1.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LinkType {
    /// UNSPEC_LINK (0).
    Unspec,
    /// ASYM_LINK (1).
    Asym,
    /// SYM_LINK (2).
    Sym,
    /// LOST_LINK (3).
    Lost,
}

/// Neighbor Type of a link code (RFC 3626 section 6.1.1). The value 3 is
/// not defined; it is kept so that such codes survive parse and emit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum NeighborType {
    /// NOT_NEIGH (0).
    NotNeigh,
    /// SYM_NEIGH (1).
    SymNeigh,
    /// MPR_NEIGH (2).
    MprNeigh,
    /// Undefined value 3.
    Reserved,
}

/// A link code byte: bits 0-1 link type, bits 2-3 neighbor type. Codes with
/// any of bits 4-7 set are invalid and must be ignored by receivers
/// (section 6.1.1); [`LinkCode::is_valid`] tells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LinkCode(pub u8);

impl LinkCode {
    /// The code for a (link type, neighbor type) pair.
    pub fn new(link: LinkType, neighbor: NeighborType) -> LinkCode {
        let l = match link {
            LinkType::Unspec => 0,
            LinkType::Asym => 1,
            LinkType::Sym => 2,
            LinkType::Lost => 3,
        };
        let n = match neighbor {
            NeighborType::NotNeigh => 0,
            NeighborType::SymNeigh => 1,
            NeighborType::MprNeigh => 2,
            NeighborType::Reserved => 3,
        };
        LinkCode((n << 2) | l)
    }

    /// The link type.
    pub fn link_type(self) -> LinkType {
        match self.0 & 0b11 {
            0 => LinkType::Unspec,
            1 => LinkType::Asym,
            2 => LinkType::Sym,
            _ => LinkType::Lost,
        }
    }

    /// The neighbor type.
    pub fn neighbor_type(self) -> NeighborType {
        match (self.0 >> 2) & 0b11 {
            0 => NeighborType::NotNeigh,
            1 => NeighborType::SymNeigh,
            2 => NeighborType::MprNeigh,
            _ => NeighborType::Reserved,
        }
    }

    /// Whether receivers may use the code: bits 4-7 clear, and not the
    /// forbidden combination SYM_LINK with NOT_NEIGH (section 6.1.1).
    pub fn is_valid(self) -> bool {
        self.0 & 0xf0 == 0 && !(self.link_type() == LinkType::Sym && self.neighbor_type() == NeighborType::NotNeigh)
    }
}

/// One link message block: a link code and the neighbour interface
/// addresses it applies to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LinkBlock {
    /// The link code.
    pub code: LinkCode,
    /// Neighbour interface addresses.
    pub addrs: Vec<Ipv4Addr>,
}

/// Decoded HELLO body.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HelloRepr {
    /// HELLO emission interval, encoded as Vtime (section 18.3).
    pub htime: u8,
    /// Willingness to carry traffic (section 18.8).
    pub willingness: u8,
    /// The link message blocks.
    pub blocks: Vec<LinkBlock>,
}

/// Willingness values of RFC 3626 section 18.8.
pub mod willingness {
    /// WILL_NEVER.
    pub const NEVER: u8 = 0;
    /// WILL_LOW.
    pub const LOW: u8 = 1;
    /// WILL_DEFAULT.
    pub const DEFAULT: u8 = 3;
    /// WILL_HIGH.
    pub const HIGH: u8 = 6;
    /// WILL_ALWAYS.
    pub const ALWAYS: u8 = 7;
}

fn bad(len: usize) -> WireError {
    WireError::BadBody { msg_type: msg_type::HELLO, len }
}

impl HelloRepr {
    /// Parses a HELLO body. Every block must fit the body exactly.
    pub fn parse(body: &[u8]) -> Result<HelloRepr> {
        if body.len() < field::HEADER_LEN {
            return Err(bad(body.len()));
        }
        let _reserved = &body[field::RESERVED];
        let mut rest = &body[field::HEADER_LEN..];
        let mut blocks = Vec::new();
        while !rest.is_empty() {
            if rest.len() < field::BLOCK_HEADER_LEN {
                return Err(bad(body.len()));
            }
            let size =
                usize::from(u16::from_be_bytes([rest[field::BLOCK_SIZE.start], rest[field::BLOCK_SIZE.start + 1]]));
            if size < field::BLOCK_HEADER_LEN || size > rest.len() {
                return Err(bad(body.len()));
            }
            let addrs = parse_addrs(&rest[field::BLOCK_HEADER_LEN..size]).ok_or_else(|| bad(body.len()))?;
            blocks.push(LinkBlock { code: LinkCode(rest[field::BLOCK_CODE]), addrs });
            rest = &rest[size..];
        }
        Ok(HelloRepr { htime: body[field::HTIME], willingness: body[field::WILLINGNESS], blocks })
    }

    /// Encoded body length.
    pub fn buffer_len(&self) -> usize {
        field::HEADER_LEN + self.blocks.iter().map(|b| field::BLOCK_HEADER_LEN + 4 * b.addrs.len()).sum::<usize>()
    }

    /// Appends the encoded body.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        out.extend_from_slice(&[0, 0, self.htime, self.willingness]);
        for b in &self.blocks {
            let size = u16::try_from(field::BLOCK_HEADER_LEN + 4 * b.addrs.len())
                .map_err(|_| WireError::Overflow("link message size"))?;
            out.extend_from_slice(&[b.code.0, 0]);
            out.extend_from_slice(&size.to_be_bytes());
            emit_addrs(&b.addrs, out);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Htime 2 s, willingness DEFAULT; a SYM_LINK/MPR_NEIGH block with two
    /// addresses and an ASYM_LINK/NOT_NEIGH block with one (section 6.1).
    const BODY: [u8; 28] = [
        0x00, 0x00, 0x05, 0x03, // reserved, htime 2 s, will 3
        0x0a, 0x00, 0x00, 0x0c, // code 0b1010: MPR_NEIGH | SYM_LINK, size 12
        10, 0, 0, 2, //
        10, 0, 0, 3, //
        0x01, 0x00, 0x00, 0x08, // code 0b0001: NOT_NEIGH | ASYM_LINK, size 8
        10, 0, 0, 9, //
        0x06, 0x00, 0x00, 0x04, // code 0b0110: SYM_NEIGH | SYM_LINK, empty block
    ];

    fn repr() -> HelloRepr {
        HelloRepr {
            htime: 0x05,
            willingness: willingness::DEFAULT,
            blocks: vec![
                LinkBlock {
                    code: LinkCode::new(LinkType::Sym, NeighborType::MprNeigh),
                    addrs: vec![Ipv4Addr::new(10, 0, 0, 2), Ipv4Addr::new(10, 0, 0, 3)],
                },
                LinkBlock {
                    code: LinkCode::new(LinkType::Asym, NeighborType::NotNeigh),
                    addrs: vec![Ipv4Addr::new(10, 0, 0, 9)],
                },
                LinkBlock { code: LinkCode::new(LinkType::Sym, NeighborType::SymNeigh), addrs: vec![] },
            ],
        }
    }

    #[test]
    fn fixture_round_trips() {
        assert_eq!(HelloRepr::parse(&BODY).unwrap(), repr());
        let mut out = Vec::new();
        repr().emit(&mut out).unwrap();
        assert_eq!(out, BODY);
        assert_eq!(repr().buffer_len(), BODY.len());
    }

    #[test]
    fn link_codes() {
        let c = LinkCode(0x0a);
        assert_eq!((c.link_type(), c.neighbor_type()), (LinkType::Sym, NeighborType::MprNeigh));
        assert!(c.is_valid());
        assert!(!LinkCode::new(LinkType::Sym, NeighborType::NotNeigh).is_valid());
        assert!(!LinkCode(0x12).is_valid());
        assert_eq!(LinkCode::new(LinkType::Lost, NeighborType::SymNeigh), LinkCode(0x07));
    }

    #[test]
    fn malformed_blocks_are_errors() {
        // Block size larger than what remains.
        let mut b = BODY;
        b[7] = 0x40;
        assert!(HelloRepr::parse(&b).is_err());
        // Block size not header + 4k.
        let mut b = BODY;
        b[7] = 0x0b;
        assert!(HelloRepr::parse(&b).is_err());
        // Block size below its own header.
        let mut b = BODY;
        b[7] = 0x02;
        assert!(HelloRepr::parse(&b).is_err());
        assert!(HelloRepr::parse(&BODY[..3]).is_err());
        assert!(HelloRepr::parse(&BODY[..6]).is_err());
    }
}
