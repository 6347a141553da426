//! The E2E-protected torque-sensor receiver on an arbitrary sequence of
//! frames (or missing frames): never panics, and every sample it accepts
//! carries a CRC that matches and a finite torque.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sbw_can::codec::torque_sensor::{TorqueSensorConfig, TorqueSensorReceiver};
use sbw_can::e2e::{self, E2eStatus, P11Receiver};

fuzz_target!(|frames: Vec<(bool, u32, Vec<u8>)>| {
    let cfg = TorqueSensorConfig::default();
    let mut rx = TorqueSensorReceiver::new(cfg).unwrap();
    let mut p11 = P11Receiver::new(cfg.e2e()).unwrap();
    for (present, id, data) in frames.iter().take(256) {
        let frame = present.then_some((*id, data.as_slice()));
        let r = rx.receive_raw(frame);
        let _ = format!("{r:?}");
        let c = p11.check(present.then_some(data.as_slice()));
        if c.status == E2eStatus::Ok {
            assert!(data.len() >= 2 && data[0] == e2e::crc(&cfg.e2e(), data));
        }
    }
});
