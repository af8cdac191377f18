//! Lists of IPv4 addresses, the building block of HELLO, TC, MID and HNA
//! bodies.

use std::net::Ipv4Addr;

/// Reads consecutive 4-byte addresses; `bytes.len()` must be a multiple of 4.
pub(crate) fn parse_addrs(bytes: &[u8]) -> Option<Vec<Ipv4Addr>> {
    if bytes.len() % 4 != 0 {
        return None;
    }
    Some(bytes.chunks_exact(4).map(|c| Ipv4Addr::new(c[0], c[1], c[2], c[3])).collect())
}

/// Appends the addresses.
pub(crate) fn emit_addrs(addrs: &[Ipv4Addr], out: &mut Vec<u8>) {
    for a in addrs {
        out.extend_from_slice(&a.octets());
    }
}
