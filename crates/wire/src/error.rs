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
    /// A value does not fit the field it must be written to.
    #[error("value does not fit its field: {0}")]
    Overflow(&'static str),
}
