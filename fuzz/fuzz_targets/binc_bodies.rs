//! Parses arbitrary bytes as the body of every message type binc defines
//! (the first byte picks the type). Parsing must never panic, and a body
//! that parses must re-emit to bytes that parse to the same body.
#![no_main]

use binc_wire::{
    BeaconRepr, BincHelloRepr, CHelloRepr, CiaRepr, ClusterStateRepr, CmnRepr, HelloRepr, HnaRepr, HtcRepr, MidRepr,
    TcRepr, TierHelloRepr, TierHtcRepr,
};
use libfuzzer_sys::fuzz_target;

macro_rules! round_trip {
    ($t:ty, $body:expr) => {
        if let Ok(r) = <$t>::parse($body) {
            let mut once = Vec::new();
            let _ = r.emit(&mut once); // some emits return a Result, some cannot fail
            assert_eq!(<$t>::parse(&once).unwrap(), r);
        }
    };
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, body)) = data.split_first() else { return };
    match pick % 13 {
        0 => round_trip!(HelloRepr, body),
        1 => round_trip!(TcRepr, body),
        2 => round_trip!(MidRepr, body),
        3 => round_trip!(HnaRepr, body),
        4 => round_trip!(BeaconRepr, body),
        5 => round_trip!(BincHelloRepr, body),
        6 => round_trip!(CHelloRepr, body),
        7 => round_trip!(CmnRepr, body),
        8 => round_trip!(HtcRepr, body),
        9 => round_trip!(ClusterStateRepr, body),
        10 => round_trip!(TierHelloRepr, body),
        11 => round_trip!(TierHtcRepr, body),
        _ => round_trip!(CiaRepr, body),
    }
});
