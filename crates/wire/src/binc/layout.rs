//! The byte layout of a BINC body as one table: each field's byte range,
//! whether it is routing (R) or control (C) data, and its description in
//! docs/messages.md. The codecs read and write through these ranges, the
//! routing/control split of [`super::purpose_split`] sums them, and a test
//! renders them to the rows of docs/messages.md.

use core::ops::Range;
use std::net::Ipv4Addr;

use crate::{Result, WireError};

/// What a field carries, for overhead accounting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Purpose {
    /// Routing data (R): link sensing, clustering, topology.
    Routing,
    /// Control data (C): what the flight controller reads.
    Control,
}

/// One field: a byte range (from the start of the fixed part, or of an
/// entry), its purpose and its description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Field {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
    /// Routing or control data.
    pub purpose: Purpose,
    /// The description in docs/messages.md.
    pub doc: &'static str,
}

impl Field {
    /// A routing field.
    pub const fn r(range: Range<usize>, doc: &'static str) -> Field {
        Field { start: range.start, end: range.end, purpose: Purpose::Routing, doc }
    }

    /// A control field.
    pub const fn c(range: Range<usize>, doc: &'static str) -> Field {
        Field { start: range.start, end: range.end, purpose: Purpose::Control, doc }
    }

    /// Its size in bytes.
    pub const fn len(&self) -> usize {
        self.end - self.start
    }

    /// Its byte range.
    pub const fn range(&self) -> Range<usize> {
        self.start..self.end
    }
}

/// A body: a fixed part, then a list of equal-sized entries whose number
/// the fixed part states.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    /// The Message Type.
    pub msg_type: u8,
    /// Fields of the fixed part, in order.
    pub fixed: &'static [Field],
    /// Fields of one entry, in order.
    pub entry: &'static [Field],
    /// How docs/messages.md names the list: its count symbol and contents
    /// (read by the test that checks the docs).
    #[cfg_attr(not(test), allow(dead_code))]
    pub list: (&'static str, &'static str),
}

const fn end_of(fields: &[Field]) -> usize {
    if fields.is_empty() { 0 } else { fields[fields.len() - 1].end }
}

const fn tiles(fields: &[Field]) -> bool {
    let mut at = 0;
    let mut i = 0;
    while i < fields.len() {
        if fields[i].start != at || fields[i].end <= at {
            return false;
        }
        at = fields[i].end;
        i += 1;
    }
    true
}

const fn control_of(fields: &[Field]) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < fields.len() {
        if matches!(fields[i].purpose, Purpose::Control) {
            n += fields[i].len();
        }
        i += 1;
    }
    n
}

impl Layout {
    /// Length of the fixed part.
    pub const fn fixed_len(&self) -> usize {
        end_of(self.fixed)
    }

    /// Length of one entry.
    pub const fn entry_len(&self) -> usize {
        end_of(self.entry)
    }

    /// Whether the fields of the fixed part and of an entry each cover
    /// their bytes in order, without gaps or overlaps (checked at compile
    /// time for every layout).
    pub const fn is_contiguous(&self) -> bool {
        tiles(self.fixed) && tiles(self.entry) && !self.entry.is_empty()
    }

    /// Control bytes of the fixed part.
    pub const fn fixed_control(&self) -> usize {
        control_of(self.fixed)
    }

    /// Control bytes of one entry.
    pub const fn entry_control(&self) -> usize {
        control_of(self.entry)
    }

    /// Length of a body with `entries` entries.
    pub const fn body_len(&self, entries: usize) -> usize {
        self.fixed_len() + self.entry_len() * entries
    }

    fn bad(&self, len: usize) -> WireError {
        WireError::BadBody { msg_type: self.msg_type, len }
    }

    /// Checks that `body` holds the fixed part, and then exactly the number
    /// of entries `count` reads from the fixed part.
    pub fn check(&self, body: &[u8], count: impl Fn(&[u8]) -> usize) -> Result<()> {
        if body.len() < self.fixed_len() || body.len() != self.body_len(count(body)) {
            return Err(self.bad(body.len()));
        }
        Ok(())
    }

    /// The bytes of entry `i` of a checked body.
    pub fn entry_bytes<'a>(&self, body: &'a [u8], i: usize) -> &'a [u8] {
        &body[self.body_len(i)..self.body_len(i + 1)]
    }

    /// Appends a body of `entries` entries: zeroes (the reserved bytes)
    /// that `write` then fills. If `write` fails, `out` is left as it was.
    pub fn emit(&self, out: &mut Vec<u8>, entries: usize, write: impl FnOnce(&mut [u8]) -> Result<()>) -> Result<()> {
        let start = out.len();
        out.resize(start + self.body_len(entries), 0);
        let r = write(&mut out[start..]);
        if r.is_err() {
            out.truncate(start);
        }
        r
    }

    /// The entry `i` of a body being written.
    pub fn entry_mut<'a>(&self, body: &'a mut [u8], i: usize) -> &'a mut [u8] {
        &mut body[self.body_len(i)..self.body_len(i + 1)]
    }
}

/// Reads a 1-byte field.
pub(crate) fn get_u8(b: &[u8], f: Field) -> u8 {
    b[f.start]
}

/// Reads a 2-byte big-endian field.
pub(crate) fn get_u16(b: &[u8], f: Field) -> u16 {
    u16::from_be_bytes([b[f.start], b[f.start + 1]])
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// Reads a 4-byte binary32 field.
pub(crate) fn get_f32(b: &[u8], f: Field) -> f32 {
    f32_at(b, f.start)
}

/// Reads an 8-byte pair of binary32 (x, y).
pub(crate) fn get_vec2(b: &[u8], f: Field) -> [f32; 2] {
    [f32_at(b, f.start), f32_at(b, f.start + 4)]
}

/// Reads a 4-byte address field.
pub(crate) fn get_addr(b: &[u8], f: Field) -> Ipv4Addr {
    Ipv4Addr::new(b[f.start], b[f.start + 1], b[f.start + 2], b[f.start + 3])
}

/// Writes a 1-byte field.
pub(crate) fn put_u8(b: &mut [u8], f: Field, v: u8) {
    b[f.start] = v;
}

/// Writes a 2-byte big-endian field.
pub(crate) fn put_u16(b: &mut [u8], f: Field, v: u16) {
    b[f.range()].copy_from_slice(&v.to_be_bytes());
}

/// Writes a 4-byte binary32 field.
pub(crate) fn put_f32(b: &mut [u8], f: Field, v: f32) {
    b[f.range()].copy_from_slice(&v.to_be_bytes());
}

/// Writes an 8-byte pair of binary32 (x, y).
pub(crate) fn put_vec2(b: &mut [u8], f: Field, v: [f32; 2]) {
    b[f.start..f.start + 4].copy_from_slice(&v[0].to_be_bytes());
    b[f.start + 4..f.end].copy_from_slice(&v[1].to_be_bytes());
}

/// Writes a 4-byte address field.
pub(crate) fn put_addr(b: &mut [u8], f: Field, v: Ipv4Addr) {
    b[f.range()].copy_from_slice(&v.octets());
}

/// A count field that must fit 16 bits.
pub(crate) fn count16(n: usize, what: &'static str) -> Result<u16> {
    u16::try_from(n).map_err(|_| WireError::Overflow(what))
}

/// Collects decoded entries, allocating once (the count is bounded by the
/// checked body length).
pub(crate) fn collect_all<T>(entries: impl ExactSizeIterator<Item = Result<T>>) -> Result<Vec<T>> {
    let mut v = Vec::with_capacity(entries.len());
    for e in entries {
        v.push(e?);
    }
    Ok(v)
}

/// Defines a zero-copy view `$name<T>` of a body laid out as `$layout`,
/// whose entry count `$count` reads from the fixed part: the struct, and
/// `new_unchecked`, `new_checked`, `check_len`, `into_inner` (the same for
/// every body; the getters are each body's own).
macro_rules! body_view {
    ($(#[$doc:meta])* $name:ident, $layout:expr, $count:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone)]
        pub struct $name<T: AsRef<[u8]>> {
            buffer: T,
        }

        impl<T: AsRef<[u8]>> $name<T> {
            /// Wraps a buffer without checking it; getters may panic on
            /// short input.
            pub const fn new_unchecked(buffer: T) -> Self {
                $name { buffer }
            }

            /// Wraps a buffer and checks that every getter is safe.
            pub fn new_checked(buffer: T) -> $crate::Result<Self> {
                let v = Self::new_unchecked(buffer);
                v.check_len()?;
                Ok(v)
            }

            /// Checks that the body is the fixed part and exactly the
            /// entries it counts.
            pub fn check_len(&self) -> $crate::Result<()> {
                $layout.check(self.b(), $count)
            }

            /// Consumes the view and returns the buffer.
            pub fn into_inner(self) -> T {
                self.buffer
            }

            fn b(&self) -> &[u8] {
                self.buffer.as_ref()
            }
        }
    };
}
pub(crate) use body_view;
