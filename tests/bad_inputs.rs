//! The bad-input catalogue: every kind of wrong argument,
//! parameter file, log file and CAN log a user can hand the `sbw` binary,
//! one row each — what is wrong, the message the user sees, the exit code.
//! Each row is asserted (exit code, a message that names the problem, no
//! panic or backtrace on any stream) and the table is written to
//! `target/reliability/bad_inputs.json` for `docs/reliability.md`.
//!
//! Exit codes: 1 for an error of the input, 2 for a usage error (clap) and
//! for an infeasible `sbw tune` request.

use std::path::{Path, PathBuf};
use std::process::Command;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("sbw-bad-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn file(name: &str, bytes: &[u8]) -> String {
    let p = dir().join(name);
    std::fs::write(&p, bytes).unwrap();
    p.to_str().unwrap().to_string()
}

fn run(args: &[String]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sbw"))
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("run sbw");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn start_toml() -> String {
    let (code, text, err) = run(&[
        "params".into(),
        "show".into(),
        "--preset".into(),
        "start".into(),
    ]);
    assert_eq!(code, 0, "{err}");
    text
}

/// A log of `sbw simulate` (passive test) to damage.
fn good_log() -> PathBuf {
    let p = dir().join("good.mcap");
    let (code, _, err) = run(&[
        "simulate".into(),
        "--controller".into(),
        "none".into(),
        "--excitation".into(),
        "noise".into(),
        "--duration".into(),
        "20".into(),
        "--out".into(),
        p.to_str().unwrap().into(),
    ]);
    assert_eq!(code, 0, "{err}");
    p
}

struct Row {
    area: &'static str,
    wrong: &'static str,
    args: Vec<String>,
    code: i32,
    /// A substring the message must contain (on stderr, or on stdout for
    /// reports such as `sbw replay`'s decode-error count).
    says: &'static str,
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

fn rows() -> Vec<Row> {
    let toml = start_toml();
    let with = |name: &str, from: &str, to: &str| {
        let t = toml.replacen(from, to, 1);
        assert_ne!(t, toml, "{name}: `{from}` not in the start preset's TOML");
        file(name, t.as_bytes())
    };
    let neg = with("neg.toml", "j_mot = 0.0045", "j_mot = -0.0045");
    let nan = with("nan.toml", "kp = 1.0", "kp = nan");
    let unknown = with("unknown.toml", "b_mot = 0.09", "b_mot = 0.09\nb_mtr = 1.0");
    let missing = with("missing.toml", "b_mot = 0.09\n", "");
    let unstable = with(
        "unstable.toml",
        "den = [1.0, 18.535396656179778",
        "den = [1.0, -18.535396656179778",
    );
    let garbage = file("garbage.toml", b"this is [not toml");
    // Torque gains unstable with one sample of command delay, whatever the
    // presets (K_p,M = 3 on the start plant; issue 16's preflight).
    let unrobust = {
        let mut p = sbw::core::params::Params::start();
        p.gains.torque.kp = 3.0;
        p.gains.torque.ki = 110.0;
        file("unrobust.toml", p.to_toml().as_bytes())
    };
    // `params show` prints the `[safety]` defaults: replace a line of it.
    let safety_key = with("safety_key.toml", "corner_hz = 60.0", "corner = 60.0");
    let safety_tau = with("safety_tau.toml", "tau = 0.01", "tau = 0.0");
    let log = good_log();
    let bytes = std::fs::read(&log).unwrap();
    let truncated = file("truncated.mcap", &bytes[..bytes.len() / 2]);
    let not_mcap = file("not.mcap", b"hello, this is text");
    let short = dir().join("short.mcap");
    let (c, _, e) = run(&s(&[
        "simulate",
        "--controller",
        "none",
        "--excitation",
        "noise",
        "--duration",
        "0.5",
        "--out",
        short.to_str().unwrap(),
    ]));
    assert_eq!(c, 0, "{e}");
    let fd = file("fd.log", b"(1.000000) can0 211##10011223344\n");
    let garbled = file(
        "garbled.log",
        b"(1.000000) can0 211#0011\nnot a candump line\n",
    );
    let short_frame = file("short.log", b"(1.000000) can0 211#001122\n");
    // For `sbw log recover`: an empty file, the first bytes of a log (cut
    // inside its Header record), and a log cut in half whose middle chunk
    // fails its CRC (its uncompressed CRC field changed).
    let empty = file("empty.mcap", b"");
    let header_cut = file("header-cut.mcap", &bytes[..12]);
    let mut chunks = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == 0x06 {
            chunks.push(at);
        }
        at += 9 + len;
    }
    let mut bad_crc = bytes[..bytes.len() / 2].to_vec();
    let victim = chunks[chunks.len() / 4];
    // Chunk body: start and end time, uncompressed size, then the CRC.
    bad_crc[victim + 9 + 24] ^= 0xFF;
    let bad_crc = file("bad-crc.mcap", &bad_crc);
    let oom = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("crates/sbw-can/tests/data/fuzz/log_reader-oom-4gib-metadata.mcap")
        .to_str()
        .unwrap()
        .to_string();
    let log = log.to_str().unwrap().to_string();
    let r = |area, wrong, args: Vec<String>, code, says| Row {
        area,
        wrong,
        args,
        code,
        says,
    };
    #[allow(unused_mut)] // extended with the `live` feature's rows
    let mut rows = vec![
        r(
            "CLI argument",
            "unknown preset",
            s(&["demo", "--preset", "nope"]),
            1,
            "unknown preset `nope`",
        ),
        r(
            "CLI argument",
            "both --params and --preset",
            s(&["analyze", "--params", &neg, "--preset", "start"]),
            1,
            "either --params or --preset",
        ),
        r(
            "CLI argument",
            "negative duration",
            s(&["demo", "--duration", "-1"]),
            1,
            "--duration",
        ),
        r(
            "CLI argument",
            "zero duration",
            s(&["simulate", "--duration", "0"]),
            1,
            "duration",
        ),
        r(
            "CLI argument",
            "unknown option",
            s(&["demo", "--frobnicate"]),
            2,
            "unexpected argument",
        ),
        r(
            "CLI argument",
            "unknown enum value",
            s(&["analyze", "--sweep", "nope"]),
            2,
            "possible values",
        ),
        r(
            "CLI argument",
            "log into a missing directory",
            s(&[
                "simulate",
                "--duration",
                "1",
                "--out",
                "/nonexistent-dir/x.mcap",
            ]),
            1,
            "/nonexistent-dir/x.mcap",
        ),
        r(
            "CLI argument",
            "unsupported log extension",
            s(&["simulate", "--duration", "1", "--out", "x.txt"]),
            1,
            "x.txt",
        ),
        r(
            "CLI argument",
            "tune: phase margin out of range",
            s(&["tune", "--controller", "torque", "--pm", "95"]),
            1,
            "`pm_deg` must lie in (0, 90)",
        ),
        r(
            "CLI argument",
            "tune: unreachable bandwidth",
            s(&["tune", "--controller", "torque", "--bandwidth", "200"]),
            2,
            "INFEASIBLE",
        ),
        r(
            "CLI argument",
            "run: bad bus name",
            s(&["run", "--bus", "can0"]),
            1,
            "expected `virtual` or `socketcan:IFACE`",
        ),
        r(
            "CLI argument",
            "run: ODrive node id beyond 63",
            s(&["run", "--motor", "odrive", "--node-id", "64"]),
            1,
            "--node-id 64",
        ),
        r(
            "CLI argument",
            "run: zero flush interval",
            s(&["run", "--flush-interval-ms", "0"]),
            1,
            "--flush-interval-ms must be a number of milliseconds in (0, 3600000]",
        ),
        r(
            "CLI argument",
            "run: non-finite flush interval",
            s(&["run", "--flush-interval-ms", "nan"]),
            1,
            "got NaN",
        ),
        r(
            "CLI argument",
            "run: negative flush interval",
            s(&["run", "--flush-interval-ms", "-100"]),
            1,
            "got -100",
        ),
        r(
            "network",
            "run: CAN interface that does not exist",
            s(&["run", "--bus", "socketcan:sbwnope0", "--duration", "1"]),
            1,
            "socketcan:sbwnope0: cannot open",
        ),
        r(
            "preflight",
            "run: torque gains unstable at one sample of command delay",
            s(&["run", "--params", &unrobust, "--controller", "torque", "--duration", "0.01"]),
            1,
            "refusing to enable the drive: the torque loop fails the preflight at 1 sample(s) of command delay",
        ),
        r(
            "preflight",
            "run: --latency-from a log without a measured latency",
            s(&["run", "--latency-from", &log]),
            1,
            "no measured latency (`latency_p99_ms`) in the log's metadata",
        ),
        r(
            "preflight",
            "run: more samples of delay than the analysis takes",
            s(&["run", "--delay-samples", "17"]),
            1,
            "more than 16 samples of delay",
        ),
        r(
            "preflight",
            "run: phase-margin threshold beyond 180°",
            s(&["run", "--min-pm", "200"]),
            1,
            "a phase-margin threshold outside [0, 180) degrees",
        ),
        r(
            "parameter file",
            "safety section: unknown key",
            s(&["run", "--params", &safety_key, "--duration", "0.01"]),
            1,
            "unknown field `corner`",
        ),
        r(
            "parameter file",
            "safety section: limit-cycle average shorter than a period",
            s(&["simulate", "--params", &safety_tau, "--duration", "0.1"]),
            1,
            "safety setting `limit_cycle.tau` must be finite and at least one period T_s [s]",
        ),
        r(
            "parameter file",
            "file does not exist",
            s(&["params", "check", "/nonexistent.toml"]),
            1,
            "/nonexistent.toml",
        ),
        r(
            "parameter file",
            "not TOML",
            s(&["params", "check", &garbage]),
            1,
            "garbage.toml",
        ),
        r(
            "parameter file",
            "negative inertia",
            s(&["params", "check", &neg]),
            1,
            "`j_mot` must be > 0",
        ),
        r(
            "parameter file",
            "non-finite gain",
            s(&["params", "check", &nan]),
            1,
            "kp",
        ),
        r(
            "parameter file",
            "unknown key",
            s(&["params", "check", &unknown]),
            1,
            "b_mtr",
        ),
        r(
            "parameter file",
            "missing key",
            s(&["params", "check", &missing]),
            1,
            "b_mot",
        ),
        r(
            "parameter file",
            "reference not Hurwitz",
            s(&["params", "check", &unstable]),
            1,
            "Hurwitz",
        ),
        r(
            "log file",
            "does not exist",
            s(&[
                "identify",
                "--test",
                "passive",
                "--log",
                "/nonexistent.mcap",
            ]),
            1,
            "/nonexistent.mcap",
        ),
        r(
            "log file",
            "not an MCAP file",
            s(&["identify", "--test", "passive", "--log", &not_mcap]),
            1,
            "not.mcap",
        ),
        r(
            "log file",
            "truncated MCAP",
            s(&["identify", "--test", "passive", "--log", &truncated]),
            1,
            "truncated",
        ),
        r(
            "log file",
            "shorter than one Welch segment",
            s(&[
                "identify",
                "--test",
                "passive",
                "--log",
                short.to_str().unwrap(),
            ]),
            1,
            "short.mcap",
        ),
        r(
            "log file",
            "recorded for another test",
            s(&["identify", "--test", "reference", "--log", &log]),
            1,
            "good.mcap",
        ),
        r(
            "log file",
            "a record length claiming 4 GB (fuzz find)",
            s(&["identify", "--test", "passive", "--log", &oom]),
            1,
            "corrupt MCAP file: Metadata record at byte",
        ),
        r(
            "log file",
            "recover: file does not exist",
            s(&["log", "recover", "/nonexistent.mcap"]),
            1,
            "/nonexistent.mcap: cannot read",
        ),
        r(
            "log file",
            "recover: empty file",
            s(&["log", "recover", &empty]),
            1,
            "empty file: nothing to recover",
        ),
        r(
            "log file",
            "recover: not an MCAP file",
            s(&["log", "recover", &not_mcap]),
            1,
            "not an MCAP file (it does not start with the MCAP magic bytes)",
        ),
        r(
            "log file",
            "recover: cut off inside its Header record",
            s(&["log", "recover", &header_cut]),
            1,
            "without a complete Header record",
        ),
        r(
            "log file",
            "recover: --out is the input",
            s(&["log", "recover", &truncated, "--out", &truncated]),
            1,
            "the output is the input",
        ),
        r(
            "log file",
            "recover: a damaged chunk before the cut",
            s(&[
                "log",
                "recover",
                &bad_crc,
                "--out",
                &file("bad-crc-fixed.mcap", b""),
            ]),
            0,
            "stopped at a damaged record (Chunk record at byte",
        ),
        r("CAN log", "CAN FD frame", s(&["replay", &fd]), 1, "line 1"),
        r(
            "CAN log",
            "malformed line",
            s(&["replay", &garbled]),
            1,
            "line 2",
        ),
        r(
            "CAN log",
            "frame too short for its codec",
            s(&["replay", &short_frame]),
            0,
            "1 decode error",
        ),
        r(
            "CLI argument",
            "simulate --realtime: unsupported log extension",
            s(&["simulate", "--realtime", "--duration", "0.1", "--out", "x.txt"]),
            1,
            "x.txt",
        ),
    ];
    #[cfg(feature = "live")]
    rows.extend([
        r(
            "CLI argument",
            "simulate --live without --realtime",
            s(&["simulate", "--duration", "0.1", "--live"]),
            1,
            "--live needs --realtime",
        ),
        r(
            "CLI argument",
            "--live address without a port",
            s(&[
                "simulate",
                "--realtime",
                "--duration",
                "0.1",
                "--live",
                "nope",
            ]),
            1,
            "expected HOST:PORT",
        ),
    ]);
    rows
}

fn json_str(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '\n' => o.push_str("\\n"),
            c if (c as u32) < 0x20 => o.push_str(&format!("\\u{:04x}", c as u32)),
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

#[test]
fn every_bad_input_gives_a_clear_message_and_exit_code() {
    let mut json = String::from("[\n");
    let rows = rows();
    for (i, row) in rows.iter().enumerate() {
        let (code, out, err) = run(&row.args);
        let shown = if err.trim().is_empty() { &out } else { &err };
        assert!(
            shown.contains(row.says),
            "{} / {}: `{}` not in the message:\nstdout: {out}\nstderr: {err}",
            row.area,
            row.wrong,
            row.says
        );
        assert_eq!(
            code, row.code,
            "{} / {}: exit {code}\n{err}",
            row.area, row.wrong
        );
        for stream in [&out, &err] {
            assert!(
                !stream.contains("panicked") && !stream.contains("stack backtrace"),
                "{} / {}: {stream}",
                row.area,
                row.wrong
            );
        }
        // Paths of this run's temporary files are shown by name only.
        let dir = dir();
        let whole: Vec<&str> = shown
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        // So are the repository's own files (the fuzz inputs).
        let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
        let msg = whole
            .join(" ⏎ ")
            .replace(
                &format!("{}{}", dir.display(), std::path::MAIN_SEPARATOR),
                "",
            )
            .replace(
                &format!("{}{}", repo.display(), std::path::MAIN_SEPARATOR),
                "",
            );
        println!("{:<15} | {:<40} | {code} | {msg}", row.area, row.wrong);
        let args: Vec<String> = row
            .args
            .iter()
            .map(|a| {
                let p = Path::new(a);
                p.strip_prefix(&dir)
                    .or_else(|_| p.strip_prefix(repo))
                    .map_or(a.clone(), |p| p.display().to_string())
            })
            .collect();
        json.push_str(&format!(
            "  {{\"area\": {}, \"wrong\": {}, \"command\": {}, \"exit_code\": {code}, \"message\": {}}}{}\n",
            json_str(row.area),
            json_str(row.wrong),
            json_str(&format!("sbw {}", args.join(" "))),
            json_str(&msg),
            if i + 1 < rows.len() { "," } else { "" }
        ));
    }
    json.push(']');
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .unwrap()
        .join("reliability");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("bad_inputs.json"), json).unwrap();
}
