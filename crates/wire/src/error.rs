use std::net::Ipv4Addr;

use thiserror::Error;

/// Why a byte buffer is not a valid binc/OLSR packet or message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum WireError {
    /// The buffer is shorter than the header or the length it declares.
    #[error("truncated: need {needed} bytes, have {have}")]
    Truncated { needed: usize, have: usize },
    /// A length field is smaller than the header it must include.
    #[error("length field {value} is smaller than the {min}-byte header")]
    LengthTooSmall { value: usize, min: usize },
    /// A message body has a size that its type does not allow.
    #[error("message type {msg_type}: body of {len} bytes is malformed")]
    BadBody { msg_type: u8, len: usize },
    /// An address field that must name a node (or be 0.0.0.0 where the
    /// field is optional) holds an address outside the nodes' range.
    #[error("message type {msg_type}: {addr} is not a node address")]
    NotANode { msg_type: u8, addr: Ipv4Addr },
    /// A value does not fit the field it must be written to.
    #[error("value does not fit its field: {0}")]
    Overflow(&'static str),
    /// A position, velocity, radius or force field holds NaN or an
    /// infinity (no UAV can report one; a corrupt or hostile message).
    #[error("message type {msg_type}: a binary32 field is not finite")]
    NotFinite { msg_type: u8 },
}

/// `Ok` when every value is finite, else [`WireError::NotFinite`].
pub(crate) fn all_finite(msg_type: u8, values: impl IntoIterator<Item = f32>) -> Result<(), WireError> {
    if values.into_iter().all(f32::is_finite) { Ok(()) } else { Err(WireError::NotFinite { msg_type }) }
}
