//! The routing/control byte split of every message type, for overhead
//! accounting, computed from the layouts' R/C-tagged fields.

use super::layout::Layout;
use super::{chello, cmn, hello, holsr, htc, tier, tier_htc};
use crate::{MESSAGE_HEADER_LEN, msg_type};

/// Every BINC body layout, with the heading that starts its section in
/// docs/messages.md.
const LAYOUTS: [(&str, Layout); 8] = [
    ("### BINC HELLO (type 129)", hello::field::LAYOUT),
    ("### C-HELLO (type 131)", chello::field::LAYOUT),
    ("### CMN, cluster member notification (type 132)", cmn::field::LAYOUT),
    ("### HTC, hierarchical TC (type 133)", htc::field::LAYOUT),
    ("### CLUSTER_STATE (type 134)", holsr::state_field::LAYOUT),
    ("### CIA, cluster ID announcement (type 135)", holsr::cia_field::LAYOUT),
    ("### TIER_HELLO (type 136)", tier::field::LAYOUT),
    ("### TIER_HTC (type 137)", tier_htc::field::LAYOUT),
];

fn layout_of(t: u8) -> Option<&'static Layout> {
    LAYOUTS.iter().map(|(_, l)| l).find(|l| l.msg_type == t)
}

/// Splits a message of `msg_type` and total `size` (header included) into
/// (routing bytes, control bytes). A BINC body's control bytes are those of
/// its control-tagged fields (docs/messages.md), its header and every other
/// byte routing; a BEACON is control data as a whole; RFC 3626 messages
/// and unknown types are routing. The entry count is derived from the
/// size, so a size that is not a whole layout rounds down to whole entries.
pub fn purpose_split(msg_type: u8, size: usize) -> (usize, usize) {
    let body = size.saturating_sub(MESSAGE_HEADER_LEN);
    let control = match msg_type {
        msg_type::BEACON => size,
        t => layout_of(t).map_or(0, |l| {
            let entries = body.saturating_sub(l.fixed_len()) / l.entry_len();
            l.fixed_control() + l.entry_control() * entries
        }),
    }
    .min(size);
    (size - control, control)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::binc::layout::{Field, Purpose};

    fn tag(p: Purpose) -> &'static str {
        match p {
            Purpose::Routing => "R",
            Purpose::Control => "C",
        }
    }

    fn row(offset: impl std::fmt::Display, size: impl std::fmt::Display, doc: &str, purpose: &str) -> String {
        format!("| {offset} | {size} | {doc} | {purpose} |")
    }

    fn field_rows(fields: &[Field]) -> impl Iterator<Item = String> + '_ {
        fields.iter().map(|f| row(f.start, f.len(), f.doc, tag(f.purpose)))
    }

    /// The table rows of a layout as docs/messages.md shows them: the fixed
    /// part, a row for the list of entries, then the fields of one entry.
    fn rows(l: &Layout) -> Vec<String> {
        let (count, what) = l.list;
        let purpose = match l.entry_control() {
            0 => "R",
            c if c == l.entry_len() => "C",
            _ => "R, C",
        };
        let mut rows: Vec<String> = field_rows(l.fixed).collect();
        rows.push(row(l.fixed_len(), format!("{} {count}", l.entry_len()), &format!("{what} (below)"), purpose));
        rows.extend(field_rows(l.entry));
        rows
    }

    /// The sentence of docs/messages.md that states the control bytes.
    fn control_sentence(l: &Layout) -> String {
        let count = l.list.0;
        match (l.fixed_control(), l.entry_control()) {
            (0, 0) => "Control bytes: none (all routing).".to_string(),
            (f, 0) => format!("Control bytes: {f}."),
            (f, 1) => format!("Control bytes: {f} + {count}."),
            (f, e) => format!("Control bytes: {f} + {e} {count}."),
        }
    }

    /// The lines of the section of `doc` that starts with `heading`, up to
    /// the next heading.
    fn section<'a>(doc: &'a str, heading: &str) -> Vec<&'a str> {
        let mut lines = doc.lines().skip_while(|l| !l.starts_with(heading));
        assert!(lines.next().is_some(), "docs/messages.md has no section {heading:?}");
        lines.take_while(|l| !l.starts_with('#')).collect()
    }

    #[test]
    fn docs_tables_are_the_layouts() {
        let doc = include_str!("../../../../docs/messages.md");
        for (heading, l) in &LAYOUTS {
            let lines = section(doc, heading);
            let table: Vec<&str> = lines
                .iter()
                .copied()
                .filter(|l| l.starts_with("| ") && l[2..].starts_with(|c: char| c.is_ascii_digit()))
                .collect();
            let want = rows(l);
            assert_eq!(table, want, "docs/messages.md, {heading}: the rows must be exactly these");
            let sentence = control_sentence(l);
            assert!(lines.iter().any(|line| line.contains(&sentence)), "{heading}: docs must say {sentence:?}");
        }
    }

    #[test]
    fn split_sums_the_control_fields() {
        // BINC HELLO: level (1) + leader .. velocity (28); 8 per entry.
        assert_eq!(purpose_split(msg_type::BINC_HELLO, 12 + 44 + 16 * 3), (12 + 44 + 48 - 53, 53));
        assert_eq!(purpose_split(msg_type::C_HELLO, 12 + 40 + 28 * 2), (12 + 96 - 72, 72));
        assert_eq!(purpose_split(msg_type::CMN, 12 + 16 + 8 * 5), (12 + 56 - 13, 13));
        // A truncated size rounds down to whole entries; control never
        // exceeds the size.
        assert_eq!(purpose_split(msg_type::BINC_HELLO, 12 + 44 + 15), (12 + 59 - 29, 29));
        assert_eq!(purpose_split(msg_type::BINC_HELLO, 20), (0, 20));
        assert_eq!(purpose_split(msg_type::BEACON, 28), (0, 28));
        assert_eq!(purpose_split(msg_type::HELLO, 40), (40, 0));
        assert_eq!(purpose_split(200, 40), (40, 0));
    }
}
