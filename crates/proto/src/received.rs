//! Walking the messages of a received packet, the way every binc protocol
//! must (RFC 3626 section 3.4, steps 1-2): a packet or message that does not
//! parse ends the walk; messages with TTL 0, from the receiving node itself
//! or from an address that is no node are skipped.

use binc_wire::{Message, MessageIter, MessageRepr, Packet, Tc, WireError, addr_to_node, msg_type};

use crate::NodeId;

/// The messages of one received packet worth processing, decoded, with
/// their originator; yields one `Err` and stops at the first malformed
/// part. The same walk as [`incoming_messages`], every body decoded.
pub struct ReceivedMessages<'a> {
    inner: IncomingMessages<'a>,
}

/// Starts walking `bytes` as received by node `me`.
pub fn received_messages(me: NodeId, bytes: &[u8]) -> ReceivedMessages<'_> {
    ReceivedMessages { inner: incoming_messages(me, bytes) }
}

impl Iterator for ReceivedMessages<'_> {
    type Item = Result<(NodeId, MessageRepr), WireError>;

    fn next(&mut self) -> Option<Self::Item> {
        Some(self.inner.next()?.and_then(|m| {
            let repr = match m.body {
                IncomingBody::Decoded(repr) => repr,
                // Checked already: decoding it cannot fail.
                IncomingBody::Tc(_) => MessageRepr::parse(&m.message)?,
            };
            Ok((m.origin, repr))
        }))
    }
}

/// A received message worth processing, read in place: its originator, its
/// bytes (header and body, for forwarding as they came) and its body.
pub struct Incoming<'a> {
    /// The originator.
    pub origin: NodeId,
    /// The message as received.
    pub message: Message<&'a [u8]>,
    /// Its body.
    pub body: IncomingBody<'a>,
}

/// The body of an [`Incoming`] message: a TC read in place (a flooded
/// message is mostly a duplicate, and a duplicate's addresses are never
/// read), anything else decoded.
pub enum IncomingBody<'a> {
    /// A TC, checked.
    Tc(Tc<&'a [u8]>),
    /// Any other type, decoded (undecoded types as bytes).
    Decoded(MessageRepr),
}

/// The same walk as [`received_messages`], with the same skipping and the
/// same errors, that leaves TCs in place.
pub fn incoming_messages(me: NodeId, bytes: &[u8]) -> IncomingMessages<'_> {
    match Packet::new_checked(bytes) {
        Ok(p) => IncomingMessages { me, inner: Some(p.into_messages()), failed: None },
        Err(e) => IncomingMessages { me, inner: None, failed: Some(e) },
    }
}

/// Iterator of [`incoming_messages`].
pub struct IncomingMessages<'a> {
    me: NodeId,
    inner: Option<MessageIter<'a>>,
    failed: Option<WireError>,
}

impl<'a> Iterator for IncomingMessages<'a> {
    type Item = Result<Incoming<'a>, WireError>;

    fn next(&mut self) -> Option<Self::Item> {
        if let Some(e) = self.failed.take() {
            return Some(Err(e));
        }
        loop {
            let m = self.inner.as_mut()?.next()?;
            let checked = m.and_then(|m| {
                let body = if m.message_type() == msg_type::TC {
                    IncomingBody::Tc(Tc::new_checked(m.body_in_buffer())?)
                } else {
                    IncomingBody::Decoded(MessageRepr::parse(&m)?)
                };
                Ok((m, body))
            });
            match checked {
                Err(e) => {
                    self.inner = None;
                    return Some(Err(e));
                }
                Ok((message, body)) => {
                    let Some(origin) = addr_to_node(message.originator()) else { continue };
                    if message.ttl() == 0 || origin == self.me {
                        continue;
                    }
                    return Some(Ok(Incoming { origin, message, body }));
                }
            }
        }
    }
}
