//! The MDF4 reader behind `sbw identify` and `sbw replay` (signals and CAN
//! bus logging) on arbitrary bytes: never panics, never allocates more
//! than the file can hold; what it accepts has one time stamp per sample
//! in every series and classic CAN frames (at most 8 data bytes, ids in
//! range) in time order.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use sbw_can::log::mdf4::read_mdf4_with_frames;
use sbw_can::EmbeddedFrame as _;

fuzz_target!(|data: &[u8]| {
    if let Ok((log, frames)) = read_mdf4_with_frames(Path::new("fuzz.mf4"), data) {
        for s in &log.topics {
            assert_eq!(s.values.len(), s.fields.len(), "{}", s.topic);
            for col in &s.values {
                assert_eq!(col.len(), s.t.len(), "{}", s.topic);
            }
        }
        for w in frames.windows(2) {
            assert!(w[0].entry.time <= w[1].entry.time, "frames out of order");
        }
        for f in &frames {
            if let Some(c) = f.entry.frame() {
                assert!(c.dlc() <= 8);
                assert!(c.raw_id() <= if c.is_extended() { 0x1FFF_FFFF } else { 0x7FF });
            }
        }
    }
});
