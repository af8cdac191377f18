//! The binc state beacon (message type 128): the originator's position and
//! velocity, used by flat protocols that carry no control data themselves.
//!
//! ```text
//!  0                   1                   2                   3
//!  0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |                 Position X (IEEE 754 binary32, m)             |
//! |                 Position Y (IEEE 754 binary32, m)             |
//! |                 Velocity X (IEEE 754 binary32, m/s)           |
//! |                 Velocity Y (IEEE 754 binary32, m/s)           |
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! ```
//! The originator id and the sequence number are those of the message header.

use crate::{Result, WireError, msg_type};

mod field {
    use core::ops::Range;
    pub const POS_X: Range<usize> = 0..4;
    pub const POS_Y: Range<usize> = 4..8;
    pub const VEL_X: Range<usize> = 8..12;
    pub const VEL_Y: Range<usize> = 12..16;
    pub const LEN: usize = 16;
}

/// Decoded state beacon body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeaconRepr {
    /// Position of the originator, m.
    pub position: [f32; 2],
    /// Velocity of the originator, m/s.
    pub velocity: [f32; 2],
}

fn f32_at(b: &[u8], r: core::ops::Range<usize>) -> f32 {
    let s = &b[r];
    f32::from_be_bytes([s[0], s[1], s[2], s[3]])
}

impl BeaconRepr {
    /// Encoded body length in bytes.
    pub const BUFFER_LEN: usize = field::LEN;

    /// Parses a beacon body; its length must be exactly 16 bytes.
    pub fn parse(body: &[u8]) -> Result<BeaconRepr> {
        if body.len() != field::LEN {
            return Err(WireError::BadBody { msg_type: msg_type::BEACON, len: body.len() });
        }
        let r = BeaconRepr {
            position: [f32_at(body, field::POS_X), f32_at(body, field::POS_Y)],
            velocity: [f32_at(body, field::VEL_X), f32_at(body, field::VEL_Y)],
        };
        crate::error::all_finite(msg_type::BEACON, r.position.into_iter().chain(r.velocity))?;
        Ok(r)
    }

    /// Appends the encoded body.
    pub fn emit(&self, out: &mut Vec<u8>) {
        for v in self.position.iter().chain(self.velocity.iter()) {
            out.extend_from_slice(&v.to_be_bytes());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrong_length_is_rejected() {
        assert!(BeaconRepr::parse(&[0u8; 15]).is_err());
        assert!(BeaconRepr::parse(&[0u8; 17]).is_err());
        let b = BeaconRepr::parse(&[0u8; 16]).unwrap();
        assert_eq!(b.position, [0.0, 0.0]);
    }

    #[test]
    fn non_finite_positions_are_refused() {
        let mut b = Vec::new();
        BeaconRepr { position: [1.0, f32::NAN], velocity: [0.0, 0.0] }.emit(&mut b);
        assert_eq!(BeaconRepr::parse(&b), Err(WireError::NotFinite { msg_type: msg_type::BEACON }));
    }
}
