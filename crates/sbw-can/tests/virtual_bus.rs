//! The virtual bus: delivery between nodes, each fault kind, determinism.
#![cfg(feature = "std")]

use std::time::Duration;

use sbw_can::bus::{BusError, CanBus, Faults, Filter, VirtualBus, VirtualNode};
use sbw_can::clock::{Clock, SimClock};
use sbw_can::codec::torque_sensor::{TorqueSample, TorqueSensorConfig, TorqueSensorReceiver};
use sbw_can::e2e::E2eStatus;
use sbw_can::CanFrame;

const MS: Duration = Duration::from_millis(1);

fn frame(id: u16, k: u32) -> CanFrame {
    CanFrame::standard(id, &k.to_le_bytes()).unwrap()
}

fn drain(n: &mut VirtualNode) -> Vec<CanFrame> {
    let mut out = Vec::new();
    while let Some(f) = n.try_receive().unwrap() {
        out.push(f);
    }
    out
}

fn bus3() -> (VirtualBus, VirtualNode, VirtualNode, VirtualNode) {
    let bus = VirtualBus::new(SimClock::new(), 1);
    let a = bus.add_node("a");
    let b = bus.add_node("b");
    let c = bus.add_node("c");
    (bus, a, b, c)
}

#[test]
fn every_other_node_receives_in_order_and_the_sender_does_not() {
    let (bus, mut a, mut b, mut c) = bus3();
    for k in 0..10 {
        a.send(&frame(0x100, k)).unwrap();
    }
    c.send(&frame(0x200, 99)).unwrap();
    let want: Vec<_> = (0..10).map(|k| frame(0x100, k)).collect();
    let got_b = drain(&mut b);
    assert_eq!(&got_b[..10], &want[..]);
    assert_eq!(got_b[10], frame(0x200, 99));
    assert_eq!(drain(&mut c), want);
    assert_eq!(drain(&mut a), vec![frame(0x200, 99)]);
    assert_eq!(bus.stats(a.index()).sent, 10);
    assert_eq!(bus.stats(b.index()).received, 11);
}

#[test]
fn acceptance_filters_select_frames_per_receiver() {
    let (_bus, mut a, mut b, mut c) = bus3();
    b.set_filters(&[Filter::standard(0x210, 0x7FE)]).unwrap();
    c.set_filters(&[]).unwrap();
    for id in [0x200, 0x201, 0x210, 0x211, 0x212] {
        a.send(&frame(id, 0)).unwrap();
    }
    a.send(&CanFrame::extended(0x210, &[]).unwrap()).unwrap();
    let ids: Vec<u32> = drain(&mut b).iter().map(|f| f.raw_id()).collect();
    assert_eq!(ids, vec![0x210, 0x211]);
    assert!(
        drain(&mut c).is_empty(),
        "an empty filter list receives nothing"
    );
    c.set_filters(&[Filter::ACCEPT_ALL]).unwrap();
    a.send(&frame(0x7FF, 0)).unwrap();
    assert_eq!(drain(&mut c).len(), 1);
}

#[test]
fn drop_probability_loses_that_fraction() {
    let (bus, mut a, mut b, _c) = bus3();
    bus.set_faults(
        a.index(),
        Faults {
            drop_probability: 0.3,
            ..Faults::NONE
        },
    );
    let n = 10_000;
    bus.set_rx_capacity(b.index(), 20_000);
    for k in 0..n {
        a.send(&frame(0x100, k)).unwrap();
    }
    let got = drain(&mut b);
    let dropped = bus.stats(a.index()).dropped;
    assert_eq!(got.len() as u64 + dropped, u64::from(n));
    // Binomial(10000, 0.3): sd ≈ 46; allow 5 sd.
    assert!((2770..=3230).contains(&dropped), "dropped {dropped}");
    // The survivors are intact and in order.
    let k: Vec<u32> = got
        .iter()
        .map(|f| u32::from_le_bytes(f.data().try_into().unwrap()))
        .collect();
    assert!(k.windows(2).all(|w| w[0] < w[1]));

    bus.set_faults(
        a.index(),
        Faults {
            drop_probability: 1.0,
            ..Faults::NONE
        },
    );
    a.send(&frame(0x100, 0)).unwrap();
    assert!(drain(&mut b).is_empty());
}

#[test]
fn burst_loses_exactly_the_next_n_matching_frames() {
    let (bus, mut a, mut b, _c) = bus3();
    // Only the feedback frame is affected; the status frame passes.
    bus.set_faults(
        a.index(),
        Faults {
            only: Some(Filter::exact(0x211)),
            ..Faults::NONE
        },
    );
    bus.drop_next(a.index(), 3);
    for k in 0..6 {
        a.send(&frame(0x211, k)).unwrap();
        a.send(&frame(0x210, k)).unwrap();
    }
    let got = drain(&mut b);
    let fb: Vec<_> = got
        .iter()
        .filter(|f| f.raw_id() == 0x211)
        .copied()
        .collect();
    let st: Vec<_> = got
        .iter()
        .filter(|f| f.raw_id() == 0x210)
        .copied()
        .collect();
    assert_eq!(fb, (3..6).map(|k| frame(0x211, k)).collect::<Vec<_>>());
    assert_eq!(st.len(), 6);
    assert_eq!(bus.stats(a.index()).dropped, 3);
}

#[test]
fn corruption_changes_exactly_one_byte_and_e2e_sees_it() {
    let (bus, mut a, mut b, _c) = bus3();
    let cfg = TorqueSensorConfig::DEFAULT;
    let mut rx = TorqueSensorReceiver::new(cfg).unwrap();
    bus.corrupt_next(a.index(), 1);
    let sent: Vec<_> = (0..3)
        .map(|k| TorqueSample::new(0.5).encode(&cfg, k).unwrap())
        .collect();
    for f in &sent {
        a.send(f).unwrap();
    }
    let got = drain(&mut b);
    assert_eq!(got.len(), 3);
    let diff = |x: &CanFrame, y: &CanFrame| {
        x.data()
            .iter()
            .zip(y.data())
            .filter(|(p, q)| p != q)
            .count()
    };
    assert_eq!(diff(&got[0], &sent[0]), 1, "exactly one byte corrupted");
    assert_eq!(got[0].raw_id(), sent[0].raw_id());
    assert_eq!(diff(&got[1], &sent[1]), 0);
    assert_eq!(rx.receive(Some(&got[0])).status, E2eStatus::Error);
    assert_eq!(rx.receive(Some(&got[1])).status, E2eStatus::Ok);
    assert_eq!(bus.stats(a.index()).corrupted, 1);

    // With probability 1 every frame with data is corrupted.
    bus.set_faults(
        a.index(),
        Faults {
            corrupt_probability: 1.0,
            ..Faults::NONE
        },
    );
    for k in 0..200 {
        let f = frame(0x300, k);
        a.send(&f).unwrap();
        assert_eq!(diff(&b.try_receive().unwrap().unwrap(), &f), 1);
    }
    // A frame without data cannot be corrupted and passes as is.
    let empty = CanFrame::standard(0x300, &[]).unwrap();
    a.send(&empty).unwrap();
    assert_eq!(b.try_receive().unwrap(), Some(empty));
}

#[test]
fn duplicates_arrive_twice_and_e2e_calls_them_repeated() {
    let (bus, mut a, mut b, mut c) = bus3();
    let cfg = TorqueSensorConfig::DEFAULT;
    let mut rx = TorqueSensorReceiver::new(cfg).unwrap();
    bus.duplicate_next(a.index(), 1);
    a.send(&TorqueSample::new(1.0).encode(&cfg, 0).unwrap())
        .unwrap();
    a.send(&TorqueSample::new(1.0).encode(&cfg, 1).unwrap())
        .unwrap();
    let got = drain(&mut b);
    assert_eq!(got.len(), 3);
    assert_eq!(got[0], got[1]);
    let statuses: Vec<_> = got.iter().map(|f| rx.receive(Some(f)).status).collect();
    assert_eq!(
        statuses,
        vec![E2eStatus::Ok, E2eStatus::Repeated, E2eStatus::Ok]
    );
    assert_eq!(drain(&mut c).len(), 3, "every receiver sees the duplicate");
}

#[test]
fn delay_holds_frames_until_due_and_lets_others_overtake() {
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), 3);
    let mut a = bus.add_node("a");
    let mut b = bus.add_node("b");
    bus.set_faults(
        a.index(),
        Faults {
            only: Some(Filter::exact(0x211)),
            delay: 3 * MS,
            ..Faults::NONE
        },
    );
    a.send(&frame(0x211, 1)).unwrap(); // due at 3 ms
    clock.advance(MS);
    a.send(&frame(0x210, 2)).unwrap(); // due at 1 ms
    assert_eq!(drain(&mut b), vec![frame(0x210, 2)]);
    clock.advance(MS); // 2 ms
    assert!(drain(&mut b).is_empty());
    clock.advance(MS); // 3 ms
    assert_eq!(drain(&mut b), vec![frame(0x211, 1)]);
}

#[test]
fn receive_waits_in_simulated_time_try_receive_does_not() {
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), 3);
    let mut a = bus.add_node("a");
    let mut b = bus.add_node("b");
    assert_eq!(b.try_receive(), Ok(None));
    assert_eq!(clock.now(), Duration::ZERO);
    assert_eq!(b.receive(2 * MS), Err(BusError::Timeout));
    assert_eq!(clock.now(), 2 * MS);
    bus.set_faults(
        a.index(),
        Faults {
            delay: 5 * MS,
            ..Faults::NONE
        },
    );
    a.send(&frame(0x1, 0)).unwrap(); // due at 7 ms
    assert_eq!(b.receive(3 * MS), Err(BusError::Timeout));
    assert_eq!(clock.now(), 5 * MS);
    assert_eq!(b.receive(10 * MS), Ok(frame(0x1, 0)));
    assert_eq!(clock.now(), 7 * MS, "the wait ends when the frame arrives");
}

#[test]
fn bus_off_fails_sends_and_receives_until_restart() {
    let (bus, mut a, mut b, mut c) = bus3();
    a.send(&frame(0x10, 0)).unwrap();
    bus.set_bus_off(b.index(), true);
    assert_eq!(b.send(&frame(0x20, 0)), Err(BusError::BusOff));
    assert_eq!(b.try_receive(), Err(BusError::BusOff));
    assert_eq!(b.receive(MS), Err(BusError::BusOff));
    a.send(&frame(0x10, 1)).unwrap(); // lost to b
    assert_eq!(drain(&mut c).len(), 2, "the rest of the bus works");
    bus.set_bus_off(b.index(), false);
    assert_eq!(b.try_receive(), Ok(None), "queue flushed by the bus-off");
    a.send(&frame(0x10, 2)).unwrap();
    assert_eq!(drain(&mut b), vec![frame(0x10, 2)]);
    b.send(&frame(0x20, 1)).unwrap();
    assert_eq!(drain(&mut a), vec![frame(0x20, 1)]);
}

#[test]
fn a_full_queue_reports_overrun_once_then_delivers_what_fit() {
    let (bus, mut a, mut b, _c) = bus3();
    bus.set_rx_capacity(b.index(), 2);
    for k in 0..5 {
        a.send(&frame(0x10, k)).unwrap();
    }
    assert_eq!(b.try_receive(), Err(BusError::Overrun));
    assert_eq!(drain(&mut b), vec![frame(0x10, 0), frame(0x10, 1)]);
    assert_eq!(bus.stats(b.index()).overflowed, 3);
}

/// One scripted run with every random fault on: what each node received.
fn scripted_run(seed: u64) -> (Vec<CanFrame>, Vec<CanFrame>, Duration) {
    let clock = SimClock::new();
    let bus = VirtualBus::new(clock.clone(), seed);
    let mut wheel = bus.add_node("wheel");
    let mut host = bus.add_node("host");
    let mut sensor = bus.add_node("sensor");
    let faults = Faults {
        only: None,
        drop_probability: 0.1,
        corrupt_probability: 0.1,
        duplicate_probability: 0.1,
        delay: Duration::from_micros(300),
    };
    bus.set_faults(wheel.index(), faults);
    bus.set_faults(sensor.index(), faults);
    sensor.set_filters(&[]).unwrap(); // it listens to nobody
    let cfg = TorqueSensorConfig::DEFAULT;
    let mut got = Vec::new();
    let mut at_wheel = Vec::new();
    for k in 0..1000u32 {
        wheel.send(&frame(0x211, k)).unwrap();
        sensor
            .send(
                &TorqueSample::new(f64::from(k) * 1e-3)
                    .encode(&cfg, (k % 15) as u8)
                    .unwrap(),
            )
            .unwrap();
        host.send(&frame(0x201, k)).unwrap();
        if let Ok(f) = host.receive(Duration::from_micros(500)) {
            got.push(f);
        }
        got.extend(drain(&mut host));
        at_wheel.extend(drain(&mut wheel));
        clock.advance(Duration::from_micros(200));
    }
    (got, at_wheel, clock.now())
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_another() {
    let a = scripted_run(2018);
    let b = scripted_run(2018);
    assert_eq!(a, b);
    assert!(a.0.len() > 1500, "most frames arrive: {}", a.0.len());
    let c = scripted_run(2019);
    assert_ne!(a.0, c.0);
}

#[test]
fn a_boxed_dyn_bus_works() {
    let bus = VirtualBus::new(SimClock::new(), 0);
    let mut a: Box<dyn CanBus> = Box::new(bus.add_node("a"));
    let mut b: Box<dyn CanBus> = Box::new(bus.add_node("b"));
    a.send(&frame(0x5, 5)).unwrap();
    assert_eq!(b.try_receive().unwrap(), Some(frame(0x5, 5)));
    let mut r = &mut b;
    assert_eq!(CanBus::try_receive(&mut r).unwrap(), None);
}
