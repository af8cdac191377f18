//! The RFC 3626 message header (section 3.3.2) and the message bodies binc
//! knows.
//!
//! ```text
//!  0                   1                   2                   3
//!  0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1 2 3 4 5 6 7 8 9 0 1
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |  Message Type |     Vtime     |         Message Size          |
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |                      Originator Address                       |
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |  Time To Live |   Hop Count   |    Message Sequence Number    |
//! +-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+-+
//! |  body ...                                                     |
//! ```

use std::net::Ipv4Addr;

use crate::beacon::BeaconRepr;
use crate::binc::{BincHelloRepr, CHelloRepr, CiaRepr, ClusterStateRepr, CmnRepr, HtcRepr, TierHelloRepr, TierHtcRepr};
use crate::hello::HelloRepr;
use crate::tc::{HnaRepr, MidRepr, TcRepr};
use crate::{Result, WireError, msg_type};

mod field {
    use core::ops::Range;
    pub const TYPE: usize = 0;
    pub const VTIME: usize = 1;
    pub const SIZE: Range<usize> = 2..4;
    pub const ORIGINATOR: Range<usize> = 4..8;
    pub const TTL: usize = 8;
    pub const HOP_COUNT: usize = 9;
    pub const SEQUENCE: Range<usize> = 10..12;
    pub const HEADER_LEN: usize = 12;
}

/// Length of the message header in bytes.
pub const HEADER_LEN: usize = field::HEADER_LEN;

/// A zero-copy view of one message (header and body).
#[derive(Debug, Clone)]
pub struct Message<T: AsRef<[u8]>> {
    buffer: T,
}

impl<T: AsRef<[u8]>> Message<T> {
    /// Wraps a buffer without checking it.
    pub const fn new_unchecked(buffer: T) -> Self {
        Message { buffer }
    }

    /// Wraps a buffer and checks that every getter is safe.
    pub fn new_checked(buffer: T) -> Result<Self> {
        let m = Self::new_unchecked(buffer);
        m.check_len()?;
        Ok(m)
    }

    /// Checks that the header fits and Message Size is consistent.
    pub fn check_len(&self) -> Result<()> {
        let have = self.buffer.as_ref().len();
        if have < field::HEADER_LEN {
            return Err(WireError::Truncated { needed: field::HEADER_LEN, have });
        }
        let size = usize::from(self.message_size());
        if size < field::HEADER_LEN {
            return Err(WireError::LengthTooSmall { value: size, min: field::HEADER_LEN });
        }
        if size > have {
            return Err(WireError::Truncated { needed: size, have });
        }
        Ok(())
    }

    fn b(&self) -> &[u8] {
        self.buffer.as_ref()
    }

    /// Message Type.
    pub fn message_type(&self) -> u8 {
        self.b()[field::TYPE]
    }
    /// Vtime, encoded (see [`crate::decode_vtime`]).
    pub fn vtime(&self) -> u8 {
        self.b()[field::VTIME]
    }
    /// Message Size: header plus body, in bytes.
    pub fn message_size(&self) -> u16 {
        let b = &self.b()[field::SIZE];
        u16::from_be_bytes([b[0], b[1]])
    }
    /// Originator Address.
    pub fn originator(&self) -> Ipv4Addr {
        let b = &self.b()[field::ORIGINATOR];
        Ipv4Addr::new(b[0], b[1], b[2], b[3])
    }
    /// Time To Live.
    pub fn ttl(&self) -> u8 {
        self.b()[field::TTL]
    }
    /// Hop Count.
    pub fn hop_count(&self) -> u8 {
        self.b()[field::HOP_COUNT]
    }
    /// Message Sequence Number.
    pub fn sequence(&self) -> u16 {
        let b = &self.b()[field::SEQUENCE];
        u16::from_be_bytes([b[0], b[1]])
    }
    /// The whole message, header and body, up to Message Size.
    pub fn as_bytes(&self) -> &[u8] {
        &self.b()[..usize::from(self.message_size())]
    }

    /// The body after the header, up to Message Size.
    pub fn body(&self) -> &[u8] {
        &self.b()[field::HEADER_LEN..usize::from(self.message_size())]
    }
}

impl<'a> Message<&'a [u8]> {
    /// The body, borrowed for as long as the buffer (not only the view).
    pub fn body_in_buffer(&self) -> &'a [u8] {
        let buffer: &'a [u8] = self.buffer;
        &buffer[field::HEADER_LEN..usize::from(self.message_size())]
    }
}

impl<T: AsRef<[u8]> + AsMut<[u8]>> Message<T> {
    fn bm(&mut self) -> &mut [u8] {
        self.buffer.as_mut()
    }
    /// Sets Message Type.
    pub fn set_message_type(&mut self, v: u8) {
        self.bm()[field::TYPE] = v;
    }
    /// Sets Vtime (encoded).
    pub fn set_vtime(&mut self, v: u8) {
        self.bm()[field::VTIME] = v;
    }
    /// Sets Message Size.
    pub fn set_message_size(&mut self, v: u16) {
        self.bm()[field::SIZE].copy_from_slice(&v.to_be_bytes());
    }
    /// Sets Originator Address.
    pub fn set_originator(&mut self, v: Ipv4Addr) {
        self.bm()[field::ORIGINATOR].copy_from_slice(&v.octets());
    }
    /// Sets Time To Live.
    pub fn set_ttl(&mut self, v: u8) {
        self.bm()[field::TTL] = v;
    }
    /// Sets Hop Count.
    pub fn set_hop_count(&mut self, v: u8) {
        self.bm()[field::HOP_COUNT] = v;
    }
    /// Sets Message Sequence Number.
    pub fn set_sequence(&mut self, v: u16) {
        self.bm()[field::SEQUENCE].copy_from_slice(&v.to_be_bytes());
    }
}

/// The body of a message, by type.
#[derive(Debug, Clone, PartialEq)]
pub enum MessageBody {
    /// RFC 3626 HELLO.
    Hello(HelloRepr),
    /// RFC 3626 TC.
    Tc(TcRepr),
    /// RFC 3626 MID.
    Mid(MidRepr),
    /// RFC 3626 HNA.
    Hna(HnaRepr),
    /// binc state beacon (type [`msg_type::BEACON`]).
    Beacon(BeaconRepr),
    /// BINC fused HELLO.
    BincHello(BincHelloRepr),
    /// BINC C-HELLO.
    CHello(CHelloRepr),
    /// BINC CMN.
    Cmn(CmnRepr),
    /// BINC HTC.
    Htc(HtcRepr),
    /// HOLSR cluster state.
    ClusterState(ClusterStateRepr),
    /// HOLSR cluster ID announcement.
    Cia(CiaRepr),
    /// BINC clustering of heads among themselves (more than two levels).
    TierHello(TierHelloRepr),
    /// BINC tier head's directory entry (more than two levels).
    TierHtc(TierHtcRepr),
    /// A type this crate does not decode; kept as bytes so that the default
    /// forwarding algorithm of RFC 3626 section 3.4 can still relay it.
    Unknown {
        /// Its Message Type (one this crate does not decode).
        msg_type: u8,
        /// The body bytes.
        bytes: Vec<u8>,
    },
}

impl MessageBody {
    /// The Message Type of this body: a message's type is its body's, so
    /// the two cannot disagree.
    pub fn msg_type(&self) -> u8 {
        match self {
            MessageBody::Hello(_) => msg_type::HELLO,
            MessageBody::Tc(_) => msg_type::TC,
            MessageBody::Mid(_) => msg_type::MID,
            MessageBody::Hna(_) => msg_type::HNA,
            MessageBody::Beacon(_) => msg_type::BEACON,
            MessageBody::BincHello(_) => msg_type::BINC_HELLO,
            MessageBody::CHello(_) => msg_type::C_HELLO,
            MessageBody::Cmn(_) => msg_type::CMN,
            MessageBody::Htc(_) => msg_type::HTC,
            MessageBody::ClusterState(_) => msg_type::CLUSTER_STATE,
            MessageBody::Cia(_) => msg_type::CIA,
            MessageBody::TierHello(_) => msg_type::TIER_HELLO,
            MessageBody::TierHtc(_) => msg_type::TIER_HTC,
            MessageBody::Unknown { msg_type, .. } => *msg_type,
        }
    }

    fn buffer_len(&self) -> usize {
        match self {
            MessageBody::Hello(h) => h.buffer_len(),
            MessageBody::Tc(t) => t.buffer_len(),
            MessageBody::Mid(m) => m.buffer_len(),
            MessageBody::Hna(h) => h.buffer_len(),
            MessageBody::Beacon(_) => BeaconRepr::BUFFER_LEN,
            MessageBody::BincHello(h) => h.buffer_len(),
            MessageBody::CHello(c) => c.buffer_len(),
            MessageBody::Cmn(c) => c.buffer_len(),
            MessageBody::Htc(h) => h.buffer_len(),
            MessageBody::ClusterState(c) => c.buffer_len(),
            MessageBody::Cia(c) => c.buffer_len(),
            MessageBody::TierHello(t) => t.buffer_len(),
            MessageBody::TierHtc(t) => t.buffer_len(),
            MessageBody::Unknown { bytes, .. } => bytes.len(),
        }
    }
}

/// A parsed message: header fields and decoded body. The Message Type is
/// the body's ([`MessageRepr::msg_type`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MessageRepr {
    /// Vtime, encoded.
    pub vtime: u8,
    /// Originator Address.
    pub originator: Ipv4Addr,
    /// Time To Live.
    pub ttl: u8,
    /// Hop Count.
    pub hop_count: u8,
    /// Message Sequence Number.
    pub sequence: u16,
    /// The decoded body.
    pub body: MessageBody,
}

impl MessageRepr {
    /// Parses a checked message view.
    pub fn parse<T: AsRef<[u8]>>(m: &Message<T>) -> Result<MessageRepr> {
        let t = m.message_type();
        let body = match t {
            msg_type::HELLO => MessageBody::Hello(HelloRepr::parse(m.body())?),
            msg_type::TC => MessageBody::Tc(TcRepr::parse(m.body())?),
            msg_type::MID => MessageBody::Mid(MidRepr::parse(m.body())?),
            msg_type::HNA => MessageBody::Hna(HnaRepr::parse(m.body())?),
            msg_type::BEACON => MessageBody::Beacon(BeaconRepr::parse(m.body())?),
            msg_type::BINC_HELLO => MessageBody::BincHello(BincHelloRepr::parse(m.body())?),
            msg_type::C_HELLO => MessageBody::CHello(CHelloRepr::parse(m.body())?),
            msg_type::CMN => MessageBody::Cmn(CmnRepr::parse(m.body())?),
            msg_type::HTC => MessageBody::Htc(HtcRepr::parse(m.body())?),
            msg_type::CLUSTER_STATE => MessageBody::ClusterState(ClusterStateRepr::parse(m.body())?),
            msg_type::CIA => MessageBody::Cia(CiaRepr::parse(m.body())?),
            msg_type::TIER_HELLO => MessageBody::TierHello(TierHelloRepr::parse(m.body())?),
            msg_type::TIER_HTC => MessageBody::TierHtc(TierHtcRepr::parse(m.body())?),
            _ => MessageBody::Unknown { msg_type: t, bytes: m.body().to_vec() },
        };
        Ok(MessageRepr {
            vtime: m.vtime(),
            originator: m.originator(),
            ttl: m.ttl(),
            hop_count: m.hop_count(),
            sequence: m.sequence(),
            body,
        })
    }

    /// Message Type, from the body.
    pub fn msg_type(&self) -> u8 {
        self.body.msg_type()
    }

    /// Encoded length in bytes, header included.
    pub fn buffer_len(&self) -> usize {
        field::HEADER_LEN + self.body.buffer_len()
    }

    /// Appends the encoded message to `out`.
    pub fn emit(&self, out: &mut Vec<u8>) -> Result<()> {
        let size = u16::try_from(self.buffer_len()).map_err(|_| WireError::Overflow("message size"))?;
        let start = out.len();
        out.resize(start + field::HEADER_LEN, 0);
        {
            let mut m = Message::new_unchecked(&mut out[start..]);
            m.set_message_type(self.msg_type());
            m.set_vtime(self.vtime);
            m.set_message_size(size);
            m.set_originator(self.originator);
            m.set_ttl(self.ttl);
            m.set_hop_count(self.hop_count);
            m.set_sequence(self.sequence);
        }
        match &self.body {
            MessageBody::Hello(h) => h.emit(out)?,
            MessageBody::Tc(t) => t.emit(out),
            MessageBody::Mid(m) => m.emit(out),
            MessageBody::Hna(h) => h.emit(out),
            MessageBody::Beacon(b) => b.emit(out),
            MessageBody::BincHello(h) => h.emit(out)?,
            MessageBody::CHello(c) => c.emit(out)?,
            MessageBody::Cmn(c) => c.emit(out)?,
            MessageBody::Htc(h) => h.emit(out)?,
            MessageBody::ClusterState(c) => c.emit(out)?,
            MessageBody::Cia(c) => c.emit(out)?,
            MessageBody::TierHello(t) => t.emit(out)?,
            MessageBody::TierHtc(t) => t.emit(out)?,
            MessageBody::Unknown { bytes, .. } => out.extend_from_slice(bytes),
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_getters_read_rfc_layout() {
        let bytes = [
            0xc8, 0xe7, 0x00, 0x10, // type 200 (private), vtime 15 s, size 16
            0xc0, 0xa8, 0x01, 0x02, // 192.168.1.2
            0xff, 0x03, 0xab, 0xcd, // ttl 255, hops 3, seq 0xabcd
            0x00, 0x05, 0x00, 0x00, // body: ANSN 5, reserved
        ];
        let m = Message::new_checked(&bytes[..]).unwrap();
        assert_eq!(m.message_type(), 200);
        assert_eq!(m.vtime(), 0xe7);
        assert_eq!(m.message_size(), 16);
        assert_eq!(m.originator(), Ipv4Addr::new(192, 168, 1, 2));
        assert_eq!(m.ttl(), 255);
        assert_eq!(m.hop_count(), 3);
        assert_eq!(m.sequence(), 0xabcd);
        assert_eq!(m.body(), &[0, 5, 0, 0]);
        // An undecoded type survives parse and emit byte for byte.
        let repr = MessageRepr::parse(&m).unwrap();
        assert_eq!(repr.body, MessageBody::Unknown { msg_type: 200, bytes: vec![0, 5, 0, 0] });
        let mut out = Vec::new();
        repr.emit(&mut out).unwrap();
        assert_eq!(out, bytes);
    }

    #[test]
    fn size_smaller_than_header_is_rejected() {
        let mut bytes = [0u8; 12];
        bytes[3] = 11;
        assert_eq!(Message::new_checked(&bytes[..]).unwrap_err(), WireError::LengthTooSmall { value: 11, min: 12 });
    }
}
