//! SocketCAN on a real `vcan0` (`--features vcan_tests`; set it up with
//! `scripts/vcan.sh`). Two sockets on one interface act as two nodes.
#![cfg(all(feature = "vcan_tests", target_os = "linux"))]

use std::time::{Duration, Instant};

use sbw_can::bus::{BusError, CanBus, Filter, SocketCanBus};
use sbw_can::codec::sensowheel::{Command, Feedback, FEEDBACK_ID};
use sbw_can::CanFrame;

const IFACE: &str = "vcan0";

fn open() -> SocketCanBus {
    SocketCanBus::open(IFACE).unwrap_or_else(|e| panic!("{IFACE}: {e} (run scripts/vcan.sh first)"))
}

/// Drop whatever earlier tests left on a socket.
fn flush(bus: &mut SocketCanBus) {
    while let Ok(Some(_)) = bus.try_receive() {}
}

#[test]
fn frames_cross_between_sockets_but_not_back() {
    let mut host = open();
    let mut wheel = open();
    let cmd = Command {
        torque: 0.5,
        ..Command::ZERO
    }
    .encode()
    .unwrap();
    host.send(&cmd).unwrap();
    let got = wheel.receive(Duration::from_millis(100)).unwrap();
    assert_eq!(Command::decode_frame(&got).unwrap().torque, 0.5);
    assert_eq!(host.try_receive().unwrap(), None, "no echo to the sender");
}

#[test]
fn filters_and_timeouts() {
    let mut host = open();
    let mut wheel = open();
    host.set_filters(&[Filter::exact(FEEDBACK_ID)]).unwrap();
    flush(&mut host);
    wheel
        .send(&CanFrame::standard(0x210, &[0; 8]).unwrap())
        .unwrap();
    let fb = Feedback {
        position: 0.1,
        rate: 0.0,
        torque: -1.0,
    };
    wheel.send(&fb.encode().unwrap()).unwrap();
    let got = host.receive(Duration::from_millis(100)).unwrap();
    assert_eq!(got.raw_id(), u32::from(FEEDBACK_ID));

    let t0 = Instant::now();
    assert_eq!(
        host.receive(Duration::from_millis(20)),
        Err(BusError::Timeout)
    );
    assert!(t0.elapsed() >= Duration::from_millis(15));

    host.set_filters(&[]).unwrap();
    wheel.send(&fb.encode().unwrap()).unwrap();
    assert_eq!(
        host.receive(Duration::from_millis(20)),
        Err(BusError::Timeout)
    );
}
