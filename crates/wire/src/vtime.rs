//! The mantissa/exponent time encoding of RFC 3626 section 18.3, used by the
//! Vtime field of every message header and the Htime field of HELLO.
//!
//! A byte `a << 4 | b` stands for `C * (1 + a/16) * 2^b` seconds with
//! `C = 1/16 s`, so the representable range is 0.0625 s to 3968 s.

/// The scaling constant C of RFC 3626 section 18.3, in seconds.
pub const VTIME_C_S: f64 = 1.0 / 16.0;

/// Seconds represented by an encoded Vtime/Htime byte.
pub fn decode_vtime(byte: u8) -> f64 {
    let a = f64::from(byte >> 4);
    let b = i32::from(byte & 0x0f);
    VTIME_C_S * (1.0 + a / 16.0) * 2f64.powi(b)
}

/// The byte that encodes `seconds`, rounded up to the next representable
/// value as section 18.3 prescribes. Values below C encode as C; values above
/// the largest representable time saturate at it.
pub fn encode_vtime(seconds: f64) -> u8 {
    let ratio = seconds / VTIME_C_S;
    if ratio.is_nan() || ratio <= 1.0 {
        return 0;
    }
    // b: the largest integer such that T/C >= 2^b.
    let mut b = ratio.log2().floor() as i32;
    if b > 15 {
        return 0xff;
    }
    // a: 16 * (T / (C * 2^b) - 1), rounded up.
    let mut a = (16.0 * (ratio / 2f64.powi(b) - 1.0)).ceil() as i32;
    if a >= 16 {
        b += 1;
        a = 0;
    }
    if b > 15 {
        return 0xff;
    }
    ((a as u8) << 4) | b as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc_default_intervals() {
        // NEIGHB_HOLD_TIME = 6 s: 6/C = 96 = 2^6 * 1.5, so b = 6, a = 8.
        assert_eq!(encode_vtime(6.0), 0x86);
        assert_eq!(decode_vtime(0x86), 6.0);
        // TOP_HOLD_TIME = 15 s: 240 = 2^7 * 1.875 -> b = 7, a = 14.
        assert_eq!(encode_vtime(15.0), 0xe7);
        assert_eq!(decode_vtime(0xe7), 15.0);
        // HELLO_INTERVAL = 2 s: 32 = 2^5 -> a = 0, b = 5.
        assert_eq!(encode_vtime(2.0), 0x05);
    }

    #[test]
    fn every_byte_round_trips() {
        for byte in 0..=255u8 {
            assert_eq!(encode_vtime(decode_vtime(byte)), byte, "byte {byte:#04x}");
        }
    }

    #[test]
    fn rounds_up_and_saturates() {
        // 5 s is not representable: 80 = 2^6 * 1.25 exactly, so it is; pick 5.01.
        let t = 5.01;
        assert!(decode_vtime(encode_vtime(t)) >= t);
        assert_eq!(encode_vtime(0.0), 0x00);
        assert_eq!(encode_vtime(-3.0), 0x00);
        assert_eq!(encode_vtime(1e9), 0xff);
        assert_eq!(decode_vtime(0xff), 3968.0);
    }

    proptest::proptest! {
        #[test]
        fn encoding_never_undershoots(t in 0.0625f64..3968.0) {
            let back = decode_vtime(encode_vtime(t));
            proptest::prop_assert!(back >= t - 1e-12);
            // One mantissa step is at most 1/16 of the value.
            proptest::prop_assert!(back <= t * (1.0 + 1.0 / 16.0) + 1e-12);
        }
    }
}
