//! ODrive CANSimple decoders on arbitrary (node, id, payload): never panic;
//! whatever decodes re-encodes and decodes to the same value.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sbw_can::codec::odrive::{
    EncoderEstimates, Heartbeat, NodeId, SetAxisState, SetControllerMode, SetInputTorque,
};

fuzz_target!(|input: (u8, u32, &[u8])| {
    let (node, id, data) = input;
    let Some(node) = NodeId::new(node) else {
        return;
    };
    macro_rules! round_trip {
        ($t:ty) => {
            if let Ok(v) = <$t>::decode(node, id, data) {
                let f = v.encode(node).expect("a decoded message re-encodes");
                let back = <$t>::decode_frame(node, &f).expect("re-decodes");
                // NaN payloads (f32 fields) compare unequal to themselves.
                assert!(back == v || format!("{back:?}") == format!("{v:?}"));
            }
        };
    }
    round_trip!(Heartbeat);
    round_trip!(SetAxisState);
    round_trip!(SetControllerMode);
    round_trip!(EncoderEstimates);
    round_trip!(SetInputTorque);
});
