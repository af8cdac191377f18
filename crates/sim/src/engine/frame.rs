//! What an interface queues and puts on air: a frame and its kind, shared
//! by the medium ([`super::medium`]), the DCF ([`super::mac`]) and the data
//! flows ([`super::traffic`]).

/// What a frame carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameKind {
    /// An RFC 3626 packet, broadcast: protocol overhead.
    Protocol,
    /// A data packet, unicast to one next hop.
    Data,
    /// A MAC acknowledgement (`radio.mac = "csma"`): occupies the medium,
    /// carries no packet, is not captured.
    Ack,
}

/// A frame waiting for, or on, an interface.
#[derive(Debug, Clone)]
pub(super) struct Frame {
    pub kind: FrameKind,
    pub bytes: Vec<u8>,
    /// The next hop of a unicast frame.
    pub target: Option<u32>,
    /// Link-layer retries left (unicast, `radio.mac = "none"`).
    pub retries_left: u8,
    /// The MAC sequence number (unicast, `radio.mac = "csma"`; 0 until the
    /// first try).
    pub mac_seq: u16,
    /// The next hop has received this frame on some try (`csma`; only the
    /// ACK can have been lost since).
    pub taken: bool,
}

impl Frame {
    /// A frame not yet sent (no MAC sequence number, not taken).
    pub fn new(kind: FrameKind, bytes: Vec<u8>, target: Option<u32>, retries_left: u8) -> Frame {
        Frame { kind, bytes, target, retries_left, mac_seq: 0, taken: false }
    }
}
