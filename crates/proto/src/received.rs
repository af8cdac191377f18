//! Walking the messages of a received packet, the way every binc protocol
//! must (RFC 3626 section 3.4, steps 1-2): a packet or message that does not
//! parse ends the walk; messages with TTL 0, from the receiving node itself
//! or from an address that is no node are skipped.

use binc_wire::{MessageIter, MessageRepr, Packet, WireError, addr_to_node};

use crate::NodeId;

/// The messages of one received packet worth processing, with their
/// originator; yields one `Err` and stops at the first malformed part.
pub struct ReceivedMessages<'a> {
    me: NodeId,
    inner: Option<MessageIter<'a>>,
    failed: Option<WireError>,
}

/// Starts walking `bytes` as received by node `me`.
pub fn received_messages(me: NodeId, bytes: &[u8]) -> ReceivedMessages<'_> {
    match Packet::new_checked(bytes) {
        Ok(p) => ReceivedMessages { me, inner: Some(p.into_messages()), failed: None },
        Err(e) => ReceivedMessages { me, inner: None, failed: Some(e) },
    }
}

impl Iterator for ReceivedMessages<'_> {
    type Item = Result<(NodeId, MessageRepr), WireError>;

    fn next(&mut self) -> Option<Self::Item> {
        if let Some(e) = self.failed.take() {
            return Some(Err(e));
        }
        loop {
            let m = self.inner.as_mut()?.next()?;
            match m.and_then(|m| MessageRepr::parse(&m)) {
                Err(e) => {
                    self.inner = None;
                    return Some(Err(e));
                }
                Ok(m) => {
                    let Some(origin) = addr_to_node(m.originator) else { continue };
                    if m.ttl == 0 || origin == self.me {
                        continue;
                    }
                    return Some(Ok((origin, m)));
                }
            }
        }
    }
}
