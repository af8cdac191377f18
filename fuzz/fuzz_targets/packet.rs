//! Parses arbitrary bytes as an RFC 3626 packet (every message type binc
//! knows) and as a data packet. Parsing must never panic, and whatever
//! parses must re-emit to a packet of the declared length that parses and
//! re-emits to the same bytes (reserved fields are zeroed on emit, so the
//! first emit may differ from the input there).
#![no_main]

use binc_wire::{DataPacket, DataRepr, PacketRepr};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(repr) = PacketRepr::parse_bytes(data) {
        let len = usize::from(u16::from_be_bytes([data[0], data[1]]));
        let once = repr.to_bytes().unwrap();
        assert_eq!(once.len(), len);
        let twice = PacketRepr::parse_bytes(&once).unwrap().to_bytes().unwrap();
        assert_eq!(once, twice);
    }
    if let Ok(p) = DataPacket::new_checked(data) {
        let r = DataRepr::parse(&p);
        assert_eq!(r.to_bytes()[..24], data[..24]);
    }
});
