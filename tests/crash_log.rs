//! Crash-safe logs: `sbw run` paced at 1 kHz, logging MCAP
//! with a 100 ms flush interval, killed with SIGKILL once the file has
//! grown through several flushes; the cut-off file is refused by the
//! reader as truncated, `sbw log recover` turns it into a complete file,
//! and that file reads back with the crate's reader with every channel
//! and one message per period up to within a flush interval of the kill.
//! (`tests/python/test_crash_log.py` does the same kill and reads both
//! files with the Python `mcap` package.)

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use sbw::can::log::read::{self, ReadError};
use sbw::can::log::recover::{recover_from, End, Failure};

const FLUSH_MS: u64 = 100;

const SIGNALS: [&str; 5] = [
    "/measurement",
    "/command",
    "/controller",
    "/excitation",
    "/plant",
];

fn dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("crash_log");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn size(p: &Path) -> u64 {
    std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)
}

/// Start `sbw run --realtime` logging to `out`, SIGKILL it once the file
/// has grown `growths` times after its first bytes; the time from the
/// first bytes to the kill, and each size seen with when it was seen
/// (since the first bytes).
fn run_and_kill(out: &Path, growths: usize) -> (Duration, Vec<(Duration, u64)>) {
    let _ = std::fs::remove_file(out);
    let mut child = Command::new(env!("CARGO_BIN_EXE_sbw"))
        .args([
            "run",
            "--bus",
            "virtual",
            "--realtime",
            "--duration",
            "120",
            "--flush-interval-ms",
            &FLUSH_MS.to_string(),
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("start sbw run");
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut sizes = Vec::new();
    let mut appeared = None;
    while sizes.len() <= growths {
        let s = size(out);
        if s > 0 && sizes.last().map(|l: &(Duration, u64)| l.1) != Some(s) {
            let t0 = *appeared.get_or_insert_with(Instant::now);
            sizes.push((t0.elapsed(), s));
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("the log did not grow {growths} times in 60 s: sizes {sizes:?}");
        }
        if let Ok(Some(status)) = child.try_wait() {
            panic!("sbw run ended before the kill: {status}");
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    // Into the next interval, so the kill does not land just after a
    // flush; then SIGKILL: no handler, no destructor, no summary.
    std::thread::sleep(Duration::from_millis(FLUSH_MS * 7 / 10));
    child.kill().unwrap();
    let ran = appeared.unwrap().elapsed();
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(9), "{status}");
    (ran, sizes)
}

fn number_before(text: &str, what: &str) -> u64 {
    text.split(what)
        .next()
        .and_then(|h| h.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no number before `{what}` in {text}"))
}

#[test]
fn a_killed_run_keeps_all_but_the_last_flush_interval() {
    let killed = dir().join("killed.mcap");
    let (ran, sizes) = run_and_kill(&killed, 10);
    let bytes = std::fs::read(&killed).unwrap();
    println!(
        "killed {:.3} s after the first bytes; sizes seen {sizes:?}; {} bytes on disk",
        ran.as_secs_f64(),
        bytes.len()
    );
    assert!(bytes.len() as u64 >= sizes.last().unwrap().1);

    // Unfinished: the reader refuses it.
    let e = read::read(&killed).unwrap_err();
    assert!(matches!(e, ReadError::Truncated { .. }), "{e}");

    // `sbw log recover` through the binary.
    let fixed = dir().join("killed.recovered.mcap");
    let _ = std::fs::remove_file(&fixed);
    let out = Command::new(env!("CARGO_BIN_EXE_sbw"))
        .args(["log", "recover", killed.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{text}\n{err}");
    println!("{text}");
    assert!(err.is_empty(), "{err}");
    assert!(
        text.contains(&format!("wrote {}", fixed.display())),
        "{text}"
    );
    let reported = number_before(&text, " messages from ");
    let dropped = number_before(&text, " trailing bytes dropped");

    // The recovered file: complete, every channel, one message per period.
    let log = read::read(&fixed).unwrap();
    let mut topics: Vec<&str> = log.topics.iter().map(|s| s.topic.as_str()).collect();
    topics.sort_unstable();
    assert_eq!(
        topics,
        [
            "/can/rx",
            "/can/tx",
            "/command",
            "/controller",
            "/excitation",
            "/latency",
            "/measurement",
            "/plant",
            "/supervisor"
        ]
    );
    let n: Vec<usize> = SIGNALS
        .iter()
        .map(|t| log.topic(t).unwrap().t.len())
        .collect();
    let (lo, hi) = (*n.iter().min().unwrap(), *n.iter().max().unwrap());
    // A flush falls between two records, possibly inside a period.
    assert!(hi - lo <= 1, "{n:?}");
    let t = &log.topic("/measurement").unwrap().t;
    for (k, tk) in t.iter().enumerate() {
        assert!((tk - k as f64 * 1e-3).abs() < 1e-9, "period {k} at {tk} s");
    }
    let frames: Vec<usize> = ["/can/rx", "/can/tx"]
        .iter()
        .map(|t| log.topic(t).unwrap().t.len())
        .collect();
    assert!(frames.iter().all(|&f| f + 1 >= lo), "{frames:?} for {lo}");
    let total: usize = log.topics.iter().map(|s| s.t.len()).sum();
    assert_eq!(total as u64, reported, "{text}");

    // Consistent with the time it ran: the periods are paced at 1 kHz from
    // about when the file appeared (the bring-up and the runtime's start
    // come between), and at most the last flush interval (plus the
    // logger's 2 ms poll and the flush itself) is lost.
    let logged = lo as f64 * 1e-3;
    let ran = ran.as_secs_f64();
    let behind = ran - logged;
    // How far the file lagged the wall clock at each growth seen: the
    // least lag is the start offset (a flush seen at once).
    let lags: Vec<f64> = sizes
        .iter()
        .skip(1)
        .map(|&(w, s)| {
            let cut = (s as usize).min(bytes.len());
            let (r, _) =
                recover_from(&bytes[..cut], cut as u64, std::io::Cursor::new(Vec::new())).unwrap();
            w.as_secs_f64() - r.messages_on("/measurement") as f64 * 1e-3
        })
        .collect();
    let offset = lags.iter().copied().fold(f64::INFINITY, f64::min);
    let lost = behind - offset;
    println!(
        "{lo} periods recovered ({logged:.3} s of log) of {ran:.3} s run: {:.0} ms behind the \
         wall clock, of which {:.0} ms start offset (the least lag at a flush seen) and \
         {:.0} ms lost at the kill; {dropped} trailing bytes dropped",
        behind * 1e3,
        offset * 1e3,
        lost * 1e3
    );
    assert!(logged <= ran + 0.02, "{logged} s logged in {ran} s");
    // Loose bounds for a loaded machine (a late period, a slow flush); a
    // log that lost a second, or a flush that never came, would fail.
    assert!(offset < 0.3, "start offset {offset:.3} s (lags {lags:?})");
    // Ten growths took about ten intervals (not the 1 s default, nor the
    // mcap writer's own 1 MiB chunks).
    assert!(
        ran < (sizes.len() as f64 - 1.0) * FLUSH_MS as f64 * 1e-3 + 0.6,
        "{ran:.3} s for {} growths",
        sizes.len() - 1
    );
    assert!(
        lost <= FLUSH_MS as f64 * 1e-3 + 0.1,
        "{lost:.3} s lost with a {FLUSH_MS} ms flush interval (lags {lags:?})"
    );
    assert!(lo >= 400, "{lo}");
    assert!(
        dropped < bytes.len() as u64 / 2,
        "{dropped} of {}",
        bytes.len()
    );

    // Cut the killed file anywhere: recovery keeps whole chunks only, never
    // fewer messages for a longer prefix, never more than the whole file.
    let mut last = 0;
    let mut ends = [0usize; 2];
    let step = (bytes.len() / 97).max(1);
    for cut in (0..=bytes.len()).step_by(step) {
        match recover_from(&bytes[..cut], cut as u64, std::io::Cursor::new(Vec::new())) {
            Ok((r, w)) => {
                let m = r.messages();
                assert!(m >= last && m <= reported, "{cut}: {m} after {last}");
                assert_eq!(r.dropped_bytes(), cut as u64 - r.kept_bytes);
                match r.end {
                    End::Clean => ends[0] += 1,
                    End::Truncated { .. } => ends[1] += 1,
                    ref other => panic!("{cut}: {other}"),
                }
                last = m;
                read::read_mcap_bytes(Path::new("cut.mcap"), &w.into_inner())
                    .unwrap_or_else(|e| panic!("{cut}: {e}"));
            }
            Err(Failure::Empty | Failure::NoHeader { .. }) if cut < 64 => {}
            Err(f) => panic!("{cut}: {f}"),
        }
    }
    println!(
        "cuts: {} at a record boundary, {} inside a record",
        ends[0], ends[1]
    );
    assert!(ends[1] > 50, "{ends:?}");

    // The same run to its end: the logger flushed every interval, and what
    // a flush costs on the logger thread.
    let whole = dir().join("whole.mcap");
    let out = Command::new(env!("CARGO_BIN_EXE_sbw"))
        .args([
            "run",
            "--realtime",
            "--duration",
            "3",
            "--flush-interval-ms",
            &FLUSH_MS.to_string(),
            "--out",
            whole.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{text}");
    let stats = text.lines().find(|l| l.contains(": log: ")).unwrap();
    println!("{stats}");
    let flushes = number_before(stats, " flushes (longest ");
    let ms = |what: &str| -> f64 {
        stats
            .split(what)
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no `{what}` in {stats}"))
    };
    let (longest, mean) = (ms("longest "), ms("mean "));
    // 3 s at one flush per 100 ms (the first one 100 ms in).
    assert!((20..=31).contains(&flushes), "{flushes} flushes: {stats}");
    assert!(stats.contains(" 0 dropped"), "{stats}");
    // Every signal record the logger counted is in the file (a paced run
    // may count a period or two fewer than 3000 when the first is late).
    let signals = number_before(stats, " signal records");
    let plant = read::read(&whole).unwrap().topic("/plant").unwrap().t.len() as u64;
    assert!(
        plant * 7 == signals && plant > 2900,
        "{plant} /plant messages: {stats}"
    );

    let json = format!(
        "{{\"flush_interval_ms\": {FLUSH_MS}, \"ran_s\": {ran:.4}, \"periods\": {lo}, \
         \"lost_ms\": {:.1}, \"start_offset_ms\": {:.1}, \"messages\": {reported}, \"file_bytes\": {}, \
         \"dropped_bytes\": {dropped}, \"cuts\": {}, \"flushes_in_3_s\": {flushes}, \
         \"flush_max_ms\": {longest}, \"flush_mean_ms\": {mean}}}\n",
        lost * 1e3,
        offset * 1e3,
        bytes.len(),
        ends[0] + ends[1]
    );
    let rel = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .unwrap()
        .join("reliability");
    std::fs::create_dir_all(&rel).unwrap();
    std::fs::write(rel.join("crash_log.json"), json).unwrap();
}

#[test]
fn flush_interval_arguments_are_checked() {
    for bad in ["0", "-5", "nan", "inf", "3600001"] {
        let out = Command::new(env!("CARGO_BIN_EXE_sbw"))
            .args(["run", "--duration", "0.01", "--flush-interval-ms", bad])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{bad}: {err}");
        assert!(
            err.starts_with("error: --flush-interval-ms must be a number of milliseconds"),
            "{bad}: {err}"
        );
    }
    let out = Command::new(env!("CARGO_BIN_EXE_sbw"))
        .args(["run", "--flush-interval-ms", "soon"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "a usage error");
}
