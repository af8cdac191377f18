//! 16-bit sequence number comparison with wrap-around (RFC 3626 section 19,
//! after RFC 1982).

/// True if `a` is more recent than `b`: `a` is ahead of `b` by less than
/// half the sequence space.
pub fn seq_newer(a: u16, b: u16) -> bool {
    a != b && a.wrapping_sub(b) < 0x8000
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps() {
        assert!(seq_newer(1, 0));
        assert!(!seq_newer(0, 1));
        assert!(!seq_newer(5, 5));
        assert!(seq_newer(0, 65_535));
        assert!(seq_newer(100, 65_000));
        assert!(!seq_newer(65_000, 100));
    }
}
