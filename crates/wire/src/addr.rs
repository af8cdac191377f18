//! Node identifiers and their IPv4 main addresses.
//!
//! Node `i` has the main address `10.0.0.0 + i + 1`, so node 0 is `10.0.0.1`
//! and up to 2^24 - 2 nodes fit in 10.0.0.0/8.

use std::net::Ipv4Addr;

/// Index of a UAV in the swarm, `0..N`.
pub type NodeId = u32;

const BASE: u32 = 0x0a00_0000;
/// Node ids below this have a main address (ids are `0..MAX_NODES`).
pub const MAX_NODES: u32 = (1 << 24) - 2;

/// The IPv4 main address of a node.
///
/// # Panics
/// If `id` is beyond the 10.0.0.0/8 range (more than 2^24 - 2 nodes).
pub fn node_to_addr(id: NodeId) -> Ipv4Addr {
    checked_node_to_addr(id).unwrap_or_else(|| panic!("node id {id} does not fit in 10.0.0.0/8"))
}

/// The IPv4 main address of a node, if its id fits 10.0.0.0/8.
pub(crate) fn checked_node_to_addr(id: NodeId) -> Option<Ipv4Addr> {
    (id < MAX_NODES).then(|| Ipv4Addr::from(BASE + id + 1))
}

/// Node ids that have a second-interface address: 100.64.0.0/10 (RFC 6598)
/// holds 2^22 - 2 of them.
pub const MAX_SECOND_IFACE_NODES: u32 = (1 << 22) - 2;

const SECOND_BASE: u32 = 0x6440_0000;

/// The address of node `id`'s second OLSR interface (its long radio, when
/// flat OLSR runs on both radios): `100.64.0.0 + id + 1`, in the shared
/// address space of RFC 6598, so that it can never be a main address.
///
/// # Panics
/// If `id` is not below [`MAX_SECOND_IFACE_NODES`].
pub fn second_iface_addr(id: NodeId) -> Ipv4Addr {
    assert!(id < MAX_SECOND_IFACE_NODES, "node id {id} has no address in 100.64.0.0/10");
    Ipv4Addr::from(SECOND_BASE + id + 1)
}

/// The node whose main address this is, if it is one.
pub fn addr_to_node(addr: Ipv4Addr) -> Option<NodeId> {
    let a = u32::from(addr);
    if a > BASE && a <= BASE + MAX_NODES { Some(a - BASE - 1) } else { None }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_layout() {
        assert_eq!(node_to_addr(0), Ipv4Addr::new(10, 0, 0, 1));
        assert_eq!(node_to_addr(255), Ipv4Addr::new(10, 0, 1, 0));
        for id in [0, 1, 254, 255, 65_535, 99_999, MAX_NODES - 1] {
            assert_eq!(addr_to_node(node_to_addr(id)), Some(id));
        }
        assert_eq!(addr_to_node(Ipv4Addr::new(10, 0, 0, 0)), None);
        assert_eq!(addr_to_node(Ipv4Addr::new(192, 168, 0, 1)), None);
        assert_eq!(second_iface_addr(0), Ipv4Addr::new(100, 64, 0, 1));
        assert_eq!(second_iface_addr(MAX_SECOND_IFACE_NODES - 1), Ipv4Addr::new(100, 127, 255, 254));
        assert_eq!(addr_to_node(second_iface_addr(7)), None, "never a main address");
    }
}
