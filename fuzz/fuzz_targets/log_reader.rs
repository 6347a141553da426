//! The log reader behind `sbw identify` on arbitrary bytes, as MCAP and as
//! CSV text: never panics; what it accepts has one time stamp per sample
//! in every series.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use sbw_can::log::read::{read_csv_str, read_mcap_bytes, LogData};

fn check(d: &LogData) {
    for s in &d.topics {
        assert_eq!(s.values.len(), s.fields.len(), "{}", s.topic);
        for col in &s.values {
            assert_eq!(col.len(), s.t.len(), "{}", s.topic);
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let p = Path::new("fuzz.mcap");
    if let Ok(d) = read_mcap_bytes(p, data) {
        check(&d);
    }
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(d) = read_csv_str(Path::new("fuzz.csv"), text) {
            check(&d);
        }
    }
});
