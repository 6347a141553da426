//! The SPSC ring across two threads, and the logger thread draining it into
//! MCAP and candump files that are read back.

use std::time::Duration;

use sbw_can::log::candump::{self, Direction};
use sbw_can::log::ring;
use sbw_can::log::thread::{Logger, LoggerConfig, FRAME_CHANNELS};
use sbw_can::log::Channel;
use sbw_can::CanFrame;

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sbw-ring-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A record big enough that a torn read would show as a mismatch between
/// its words.
#[derive(Clone, Copy)]
struct Rec {
    seq: u64,
    check: [u64; 7],
}

impl Rec {
    fn new(seq: u64) -> Self {
        Rec {
            seq,
            check: [seq.wrapping_mul(0x9E37_79B9_7F4A_7C15); 7],
        }
    }
}

#[test]
fn two_threads_see_every_record_once_in_order_or_counted_as_dropped() {
    const N: u64 = 2_000_000;
    let (mut tx, mut rx) = ring::channel::<Rec>(1024);
    let producer = std::thread::spawn(move || {
        let mut pushed = 0u64;
        for seq in 0..N {
            if tx.push(Rec::new(seq)) {
                pushed += 1;
            }
        }
        (pushed, tx.dropped())
    });
    let mut last: Option<u64> = None;
    let mut received = 0u64;
    loop {
        match rx.pop() {
            Some(r) => {
                assert_eq!(r.check, Rec::new(r.seq).check, "torn record {}", r.seq);
                if let Some(l) = last {
                    assert!(r.seq > l, "{} after {l}", r.seq);
                }
                last = Some(r.seq);
                received += 1;
            }
            None if !rx.producer_alive() && rx.is_empty() => break,
            None => std::hint::spin_loop(),
        }
    }
    let (pushed, dropped) = producer.join().unwrap();
    assert_eq!(received, pushed);
    assert_eq!(pushed + dropped, N);
    assert_eq!(rx.dropped(), dropped);
}

#[test]
fn a_stalled_consumer_costs_records_never_the_producer() {
    let (mut tx, mut rx) = ring::channel::<u32>(100);
    let accepted = (0..1000).filter(|&i| tx.push(i)).count();
    assert_eq!(accepted, 100);
    assert_eq!(tx.dropped(), 900);
    // The oldest are kept (the newest are the ones lost).
    assert_eq!(rx.pop(), Some(0));
    assert_eq!(rx.len(), 99);
}

const SIGNALS: [Channel; 2] = [
    Channel::new("/measurement", &["theta_mot", "m_tb"]),
    Channel::new("/command", &["m_mot"]),
];

#[test]
fn logger_writes_frames_and_signals_to_mcap_and_candump() {
    let d = dir();
    let mcap_path = d.join("run.mcap");
    let dump_path = d.join("run.log");
    let origin = std::time::UNIX_EPOCH + Duration::from_secs(1_700_000_000);
    let config = LoggerConfig::new(&SIGNALS)
        .mcap(&mcap_path)
        .candump(&dump_path, "vcan0")
        .wall_clock_origin(origin)
        .metadata("controller", "torque");
    let (mut tx, logger) = Logger::spawn(config).unwrap();
    const N: u32 = 500;
    for k in 0..N {
        let t = Duration::from_millis(u64::from(k));
        let fb = CanFrame::standard(0x211, &k.to_le_bytes()).unwrap();
        let cmd = CanFrame::extended(0x1234_5678, &[k as u8]).unwrap();
        assert!(tx.rx(t, &fb));
        assert!(tx.tx(t, &cmd));
        assert!(tx.signal(t, 0, &[f64::from(k) * 1e-3, -f64::from(k)]));
        assert!(tx.signal(t, 1, &[0.5]));
    }
    // Wrong width and unknown channel are refused and counted, not logged.
    assert!(!tx.signal(Duration::ZERO, 1, &[1.0, 2.0]));
    assert!(!tx.signal(Duration::ZERO, 7, &[1.0]));
    assert_eq!(tx.rejected(), 2);
    let stats = logger.finish().unwrap();
    assert_eq!(
        (
            stats.rx_frames,
            stats.tx_frames,
            stats.signals,
            stats.dropped
        ),
        (500, 500, 1000, 0)
    );

    let bytes = std::fs::read(&mcap_path).unwrap();
    let mut counts = std::collections::BTreeMap::<String, u32>::new();
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&msg.data).unwrap();
        let k = (msg.log_time / 1_000_000) as u32;
        assert_eq!(msg.log_time, u64::from(k) * 1_000_000);
        let topic = msg.channel.topic.clone();
        match topic.as_str() {
            "/can/rx" => {
                assert_eq!(v["id"].as_f64(), Some(529.0));
                assert_eq!(v["extended"].as_f64(), Some(0.0));
                assert_eq!(v["dlc"].as_f64(), Some(4.0));
                let b: Vec<u8> = (0..4)
                    .map(|i| v[format!("b{i}")].as_f64().unwrap() as u8)
                    .collect();
                assert_eq!(b, k.to_le_bytes());
                assert_eq!(v["b4"].as_f64(), Some(0.0));
            }
            "/can/tx" => {
                assert_eq!(v["id"].as_f64(), Some(f64::from(0x1234_5678u32)));
                assert_eq!(v["extended"].as_f64(), Some(1.0));
                assert_eq!(v["b0"].as_f64(), Some(f64::from(k as u8)));
            }
            "/measurement" => {
                assert_eq!(v["theta_mot"].as_f64(), Some(f64::from(k) * 1e-3));
                assert_eq!(v["m_tb"].as_f64(), Some(-f64::from(k)));
            }
            "/command" => assert_eq!(v["m_mot"].as_f64(), Some(0.5)),
            other => panic!("unexpected topic {other}"),
        }
        *counts.entry(topic).or_default() += 1;
    }
    for ch in FRAME_CHANNELS.iter().chain(&SIGNALS) {
        assert_eq!(counts.get(ch.topic), Some(&N), "{}", ch.topic);
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.stats.unwrap().message_count, 4 * u64::from(N));

    let text = std::fs::read_to_string(&dump_path).unwrap();
    let entries = candump::parse_str(&text).unwrap();
    assert_eq!(entries.len(), 1000);
    assert!(
        text.starts_with("(1700000000.000000) vcan0 211#00000000 R\n"),
        "{}",
        &text[..80]
    );
    let last = &entries[999];
    assert_eq!(last.time, Duration::new(1_700_000_000, 499_000_000));
    assert_eq!(last.direction, Some(Direction::Tx));
    assert_eq!(last.frame().unwrap().raw_id(), 0x1234_5678);
}

#[test]
fn a_full_ring_is_reported_by_the_logger() {
    let d = dir();
    let path = d.join("small.mcap");
    let (mut tx, logger) =
        Logger::spawn(LoggerConfig::new(&SIGNALS).mcap(&path).capacity(8)).unwrap();
    // Far more than 8 records at once: the logger polls every 2 ms, so some
    // must be dropped; exactly how many depends on the scheduler, but the
    // books must balance.
    let mut accepted = 0u64;
    for k in 0..10_000u32 {
        if tx.signal(Duration::from_micros(u64::from(k)), 1, &[f64::from(k)]) {
            accepted += 1;
        }
    }
    let sender_dropped = tx.dropped();
    drop(tx);
    let stats = logger.finish().unwrap();
    assert!(stats.dropped > 0);
    assert_eq!(stats.dropped, sender_dropped);
    assert_eq!(stats.signals, accepted);
    assert_eq!(stats.signals + stats.dropped, 10_000);
    assert!(stats.high_water <= 8);
}

#[test]
fn logger_errors_name_the_file() {
    let bad = std::path::Path::new("/nonexistent-dir/run.mcap");
    let e = Logger::spawn(LoggerConfig::new(&SIGNALS).mcap(bad))
        .err()
        .unwrap();
    assert!(
        e.to_string().starts_with("/nonexistent-dir/run.mcap"),
        "{e}"
    );
    const WIDE: [Channel; 1] = [Channel::new(
        "/wide",
        &["a", "b", "c", "d", "e", "f", "g", "h", "i"],
    )];
    let e = Logger::spawn(LoggerConfig::new(&WIDE)).err().unwrap();
    assert!(e.to_string().contains("/wide"), "{e}");
}

/// While the logger runs, its file on disk holds every record older than a
/// flush interval (what a `kill -9` would leave): recoverable, with all of
/// them, before `finish` writes the summary; with flushing off, nothing
/// after the header is on disk until the end.
#[test]
fn the_logger_flushes_every_interval_while_running() {
    use sbw_can::log::recover::recover_from;
    let d = dir();
    for (name, every) in [
        ("flushed.mcap", Some(Duration::from_millis(20))),
        ("unflushed.mcap", None),
    ] {
        let path = d.join(name);
        let config = LoggerConfig::new(&SIGNALS)
            .mcap(&path)
            .flush_interval(every);
        let (mut tx, logger) = Logger::spawn(config).unwrap();
        for k in 0..300u32 {
            let t = Duration::from_millis(u64::from(k));
            assert!(tx.signal(t, 0, &[f64::from(k), 0.0]));
        }
        // A few intervals and logger polls; then one more record, so the
        // logger wakes with something to flush.
        std::thread::sleep(Duration::from_millis(150));
        assert!(tx.signal(Duration::from_millis(300), 0, &[0.0, 0.0]));
        std::thread::sleep(Duration::from_millis(150));
        let live = std::fs::read(&path).unwrap();
        let (r, _) = recover_from(
            live.as_slice(),
            live.len() as u64,
            std::io::Cursor::new(Vec::new()),
        )
        .unwrap();
        let want = if every.is_some() { 301 } else { 0 };
        assert_eq!(r.messages_on("/measurement"), want, "{name}: {r}");
        assert_eq!(r.dropped_bytes(), 0, "{name}: {r}");
        let stats = logger.finish().unwrap();
        assert_eq!(stats.flushes > 0, every.is_some(), "{name}: {stats}");
        let done = sbw_can::log::read::read(&path).unwrap();
        assert_eq!(done.topic("/measurement").unwrap().t.len(), 301, "{name}");
    }
}
