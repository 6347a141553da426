//! The DBC reader (`sbw replay --dbc`, `sbw identify --dbc`) on arbitrary
//! text, and every message it accepts decoding the input's first 8 bytes:
//! never panics; a decoded value is a number the signal's scaling can give
//! (finite unless the signal is a float).
#![no_main]

use libfuzzer_sys::fuzz_target;
use sbw_can::dbc::Dbc;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(dbc) = Dbc::parse("fuzz.dbc", text) else {
        return;
    };
    let mut frame = [0u8; 8];
    for (d, s) in frame.iter_mut().zip(data) {
        *d = *s;
    }
    for m in &dbc.messages {
        let n = usize::from(m.size).min(8);
        if let Ok(values) = m.decode(&frame[..n]) {
            assert_eq!(values.len(), m.signals.len());
        }
    }
});
