//! Byte-exact wire formats for binc.
//!
//! Every message a simulated UAV sends is encoded here into the bytes a real
//! radio would carry. The layout follows smoltcp: a zero-copy view
//! (`Packet<T>`, `Message<T>`) over a byte buffer with a private `field`
//! module of byte ranges and `new_checked`, plus a high-level `*Repr` with
//! `parse` and `emit`. Protocol logic works on the `Repr`s only. After
//! `new_checked` succeeds no getter can panic, so parsing arbitrary bytes
//! returns a [`WireError`] instead of panicking.
//!
//! All binc traffic travels inside RFC 3626 (OLSR) packets: the packet header
//! of section 3.3 and the message header of section 3.3.2. Message types in
//! the RFC's private range (128-255) carry binc's own messages.

mod addr;
mod addrs;
mod beacon;
mod binc;
mod data;
mod error;
mod hello;
pub mod ip;
mod message;
mod packet;
mod tc;
mod vtime;

pub use addr::{MAX_NODES, MAX_SECOND_IFACE_NODES, NodeId, addr_to_node, node_to_addr, second_iface_addr};
pub use beacon::BeaconRepr;
pub use binc::{
    BincHello, BincHelloRepr, CHello, CHelloRepr, Cia, CiaMember, CiaRepr, ClusterState, ClusterStateEntry,
    ClusterStateRepr, Cmn, CmnRepr, FollowTag, GroupEntry, HelloEntry, Htc, HtcRepr, MemberEntry, StateBits, TierEntry,
    TierHello, TierHelloRepr, TierHtc, TierHtcRepr, purpose_split,
};
pub use data::{DATA_HEADER_LEN, DataPacket, DataRepr};
pub use error::WireError;
pub use hello::{HelloRepr, LinkBlock, LinkCode, LinkType, NeighborType, willingness};
pub use message::{HEADER_LEN as MESSAGE_HEADER_LEN, Message, MessageBody, MessageRepr};
pub use packet::{HEADER_LEN as PACKET_HEADER_LEN, MessageIter, Packet, PacketRepr};
pub use tc::{HnaRepr, MidRepr, Tc, TcRepr};
pub use vtime::{VTIME_C_S, decode_vtime, encode_vtime};

/// Result type of this crate.
pub type Result<T> = core::result::Result<T, WireError>;

/// Message type numbers (RFC 3626 section 18.4 for the standard ones; the
/// private range 128-255 for binc's own messages).
pub mod msg_type {
    /// RFC 3626 HELLO.
    pub const HELLO: u8 = 1;
    /// RFC 3626 TC.
    pub const TC: u8 = 2;
    /// RFC 3626 MID.
    pub const MID: u8 = 3;
    /// RFC 3626 HNA.
    pub const HNA: u8 = 4;
    /// binc state beacon: position and velocity of the originator.
    pub const BEACON: u8 = 128;
    /// BINC fused HELLO (short channel). 130 is skipped: Wireshark reads it
    /// as olsrd's name service.
    pub const BINC_HELLO: u8 = 129;
    /// BINC C-HELLO between heads (long channel).
    pub const C_HELLO: u8 = 131;
    /// BINC cluster member notification (short channel).
    pub const CMN: u8 = 132;
    /// BINC hierarchical TC between heads (long channel).
    pub const HTC: u8 = 133;
    /// HOLSR baseline: clustering state beside a plain HELLO.
    pub const CLUSTER_STATE: u8 = 134;
    /// HOLSR baseline: cluster ID announcement.
    pub const CIA: u8 = 135;
    /// BINC with more than two levels: heads clustering among themselves
    /// (long channel).
    pub const TIER_HELLO: u8 = 136;
    /// BINC with more than two levels: a tier head's directory entry (long
    /// channel).
    pub const TIER_HTC: u8 = 137;

    /// A short stable name for a message type, used as a key in outputs.
    pub fn name(t: u8) -> &'static str {
        match t {
            HELLO => "HELLO",
            TC => "TC",
            MID => "MID",
            HNA => "HNA",
            BEACON => "BEACON",
            BINC_HELLO => "BINC_HELLO",
            C_HELLO => "C_HELLO",
            CMN => "CMN",
            HTC => "HTC",
            CLUSTER_STATE => "CLUSTER_STATE",
            CIA => "CIA",
            TIER_HELLO => "TIER_HELLO",
            TIER_HTC => "TIER_HTC",
            0..=127 => "OTHER_STANDARD",
            _ => "OTHER_PRIVATE",
        }
    }
}
