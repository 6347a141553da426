//! candump -L round trips (proptest) and the parser against lines as
//! can-utils writes them.

use std::time::Duration;

use proptest::prelude::*;
use sbw_can::embedded_can::{ExtendedId, StandardId};
use sbw_can::log::candump::{self, format_line, parse_line, Direction, Payload};
use sbw_can::{CanFrame, EmbeddedFrame as _};

fn frame() -> impl Strategy<Value = CanFrame> {
    let data = proptest::collection::vec(any::<u8>(), 0..=8);
    prop_oneof![
        (0u16..=0x7FF, data.clone()).prop_map(|(id, d)| CanFrame::standard(id, &d).unwrap()),
        (0u32..=0x1FFF_FFFF, data).prop_map(|(id, d)| CanFrame::extended(id, &d).unwrap()),
        (0u16..=0x7FF, 0usize..=8).prop_map(|(id, n)| CanFrame::new_remote(
            StandardId::new(id).unwrap(),
            n
        )
        .unwrap()),
        (0u32..=0x1FFF_FFFF, 0usize..=8).prop_map(|(id, n)| CanFrame::new_remote(
            ExtendedId::new(id).unwrap(),
            n
        )
        .unwrap()),
    ]
}

fn direction() -> impl Strategy<Value = Option<Direction>> {
    prop_oneof![
        Just(None),
        Just(Some(Direction::Rx)),
        Just(Some(Direction::Tx))
    ]
}

proptest! {
    #[test]
    fn line_round_trip(
        f in frame(),
        secs in 0u64..=9_999_999_999,
        micros in 0u32..1_000_000,
        dir in direction(),
        iface in "[a-z]{1,6}[0-9]{0,2}",
    ) {
        let t = Duration::new(secs, micros * 1000);
        let line = format_line(t, &iface, &f, dir);
        let e = parse_line(&line).unwrap().unwrap();
        prop_assert_eq!(e.time, t);
        prop_assert_eq!(&e.iface, &iface);
        prop_assert_eq!(e.payload, Payload::Frame(f));
        prop_assert_eq!(e.direction, dir);
        // Writing what was parsed gives the same text.
        prop_assert_eq!(format_line(e.time, &e.iface, e.frame().unwrap(), e.direction), line);
    }

    #[test]
    fn file_round_trip(frames in proptest::collection::vec((frame(), direction()), 0..50)) {
        let mut w = candump::CandumpWriter::new(Vec::new(), "can0").unwrap();
        for (k, (f, d)) in frames.iter().enumerate() {
            w.write(Duration::from_micros(k as u64 * 1000 + 7), f, *d).unwrap();
        }
        let text = String::from_utf8(w.finish().unwrap()).unwrap();
        let back = candump::parse_str(&text).unwrap();
        prop_assert_eq!(back.len(), frames.len());
        for ((f, d), e) in frames.iter().zip(&back) {
            prop_assert_eq!(e.frame(), Some(f));
            prop_assert_eq!(e.direction, *d);
        }
    }

    /// Whatever the input, the parser returns an entry or an error, never a
    /// panic.
    #[test]
    fn arbitrary_lines_never_panic(s in "\\PC{0,60}") {
        let _ = parse_line(&s);
    }

    #[test]
    fn mangled_frames_are_errors_with_the_right_line(
        f in frame(),
        // No `R`/`r`: appended to an empty data field (`3CC#`) it makes a
        // valid remote frame (`3CC#R`), which proptest found.
        junk in "[g-qs-zG-QS-Z!$%]{1,3}",
        before in 0usize..5,
    ) {
        let good = format_line(Duration::from_secs(1), "can0", &f, None);
        let bad = format!("{good}{junk}");
        let mut text = String::new();
        for _ in 0..before {
            text.push_str(&good);
            text.push('\n');
        }
        text.push_str(&bad);
        text.push('\n');
        let e = candump::parse_str(&text).unwrap_err();
        prop_assert_eq!(e.line, before + 1);
    }
}

#[test]
fn lines_as_can_utils_writes_them() {
    // candump -L output for SENSO-Wheel, ODrive and torque-sensor traffic.
    let text = "\
(1700000000.123456) can0 211#0011223344556677
(1700000000.123500) can0 201#E803000000000000
(1700000000.124000) can0 069#R8
(1700000000.124001) can0 0F0#4B0134
(1700000000.200000) can0 12345678#DEADBEEF
(1700000000.300000) can0 20000080#0000000000000000
";
    let e = candump::parse_str(text).unwrap();
    assert_eq!(e.len(), 6);
    assert_eq!(e[0].time, Duration::new(1_700_000_000, 123_456_000));
    assert_eq!(
        e[0].frame().unwrap().data(),
        &[0, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77]
    );
    let rtr = e[2].frame().unwrap();
    assert!(rtr.is_remote_frame() && rtr.dlc() == 8 && rtr.raw_id() == 0x069);
    assert_eq!(e[3].frame().unwrap().dlc(), 3);
    assert!(e[4].frame().unwrap().is_extended());
    assert!(matches!(
        e[5].payload,
        Payload::ErrorFrame {
            class: 0x80,
            len: 8,
            ..
        }
    ));
}

#[test]
fn error_messages_say_what_and_where() {
    let cases = [
        (
            "(1.0) can0 211#001122334455667788",
            "line 1: 9 data bytes: a classic CAN frame carries at most 8",
        ),
        (
            "(1.0) can0 211##0011",
            "line 1: CAN FD frame (`##`) not supported: classic CAN only",
        ),
        (
            "(1.0) can0 2111#00",
            "line 1: CAN id `2111` must be 3 hex digits (standard) or 8 (extended)",
        ),
        (
            "can0 211#00",
            "line 1: expected a timestamp `(seconds.fraction)` at the start, found `can0`",
        ),
    ];
    for (line, msg) in cases {
        assert_eq!(candump::parse_str(line).unwrap_err().to_string(), msg);
    }
}
