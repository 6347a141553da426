//! SENSO-Wheel decoders on arbitrary (id, payload): never panic; whatever
//! decodes re-encodes and decodes to the same value.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sbw_can::codec::sensowheel::{Command, Control, Feedback, Status};

fuzz_target!(|input: (u32, &[u8])| {
    let (id, data) = input;
    if let Ok(v) = Status::decode(id, data) {
        let f = v.encode().expect("a decoded status re-encodes");
        assert_eq!(Status::decode_frame(&f), Ok(v));
    }
    if let Ok(v) = Feedback::decode(id, data) {
        let f = v.encode().expect("a decoded feedback re-encodes");
        assert_eq!(Feedback::decode_frame(&f), Ok(v));
    }
    if let Ok(v) = Command::decode(id, data) {
        let f = v.encode().expect("a decoded command re-encodes");
        assert_eq!(Command::decode_frame(&f), Ok(v));
    }
    if let Ok(v) = Control::decode(id, data) {
        // Decoding accepts the watchdog-off flag (to report it); encoding
        // it needs the explicit call.
        let f = v.encode_allowing_watchdog_off().expect("a decoded control re-encodes");
        assert_eq!(Control::decode_frame(&f), Ok(v));
    }
});
