//! `sbw run` and `sbw virtual-wheel` as a user runs them: a run over the
//! virtual bus against the virtual SENSO-Wheel and ODrive, its MCAP log,
//! and clear errors for bad arguments and missing interfaces.

mod cli_support;

use cli_support::run as sbw;

fn tmp(name: &str) -> std::path::PathBuf {
    cli_support::scratch("run", name)
}

/// Every controller over the virtual bus, both drives: the run completes
/// in simulated time without a fault, commands torque, and the MCAP log
/// holds one message per period and topic.
#[test]
fn virtual_bus_runs_every_controller_on_both_drives() {
    for motor in ["sensowheel", "odrive"] {
        for controller in ["open", "torque", "position"] {
            let out = tmp(&format!("{motor}-{controller}.mcap"));
            let dump = tmp(&format!("{motor}-{controller}.log"));
            // The default `rig` preset passes the preflight at one sample
            // of delay; the log records it as passed.
            let (code, stdout, err) = sbw(&[
                "run",
                "--bus",
                "virtual",
                "--motor",
                motor,
                "--controller",
                controller,
                "--duration",
                "2",
                "--out",
                out.to_str().unwrap(),
                "--candump",
                dump.to_str().unwrap(),
            ]);
            assert_eq!(code, 0, "{motor} {controller}: {err}");
            assert!(
                stdout.contains("2000 periods")
                    && stdout.contains(" 0 periods with a latched fault"),
                "{motor} {controller}: {stdout}"
            );
            let peak: f64 = stdout
                .split("peak |M_mot| ")
                .nth(1)
                .and_then(|s| s.split(' ').next())
                .and_then(|s| s.parse().ok())
                .unwrap_or_else(|| panic!("no peak in {stdout}"));
            assert!(
                peak > 0.05 && peak <= 7.5,
                "{motor} {controller}: peak {peak}"
            );
            let bytes = std::fs::read(&out).unwrap();
            assert!(bytes.starts_with(b"\x89MCAP0\r\n") && bytes.len() > 10_000);
            // The metadata record (uncompressed) says the preflight
            // passed, with the margins.
            let has = |needle: &[u8]| bytes.windows(needle.len()).any(|w| w == needle);
            assert!(
                has(b"preflight") && has(b"passed: ") && !has(b"forced: "),
                "{motor} {controller}: no preflight metadata"
            );
            assert!(has(b"safety_toml") && has(b"[safety.limit_cycle]"));
            // The measured latency: the virtual drive acts on (SENSO: echoes)
            // a command at its next 1 ms period; in the summary and the log.
            assert!(
                stdout.contains("command-to-effect latency") && stdout.contains("p99 1.000 ms"),
                "{motor} {controller}: {stdout}"
            );
            assert!(has(b"sbw_summary") && has(b"latency_p99_ms"));
            if controller == "position" {
                // The preflight takes the delay from this log: 1 sample.
                let (code, text, err) = sbw(&[
                    "run",
                    "--controller",
                    "position",
                    "--duration",
                    "0.01",
                    "--latency-from",
                    out.to_str().unwrap(),
                ]);
                assert_eq!(code, 0, "{err}");
                assert!(text.contains(": 1 sample(s)"), "{text}");
            }
            let stats = stdout.lines().find(|l| l.contains(": log: ")).unwrap();
            assert!(
                stats.contains("14000 signal records") && stats.contains(" 0 dropped"),
                "{stats}"
            );
            // Raw frames both ways: at least a command and a feedback per period.
            let count = |what: &str| -> u64 {
                stats
                    .split(what)
                    .next()
                    .and_then(|h| h.rsplit(' ').next())
                    .and_then(|n| n.parse().ok())
                    .unwrap_or_else(|| panic!("{what} in {stats}"))
            };
            assert!(
                count(" rx frames") >= 2000 && count(" tx frames") >= 2000,
                "{stats}"
            );
            // The candump log decodes with the same codecs, without errors.
            let mut replay = vec!["replay", dump.to_str().unwrap()];
            if motor == "odrive" {
                replay.extend(["--motor", "odrive", "--node-id", "1"]);
            }
            let (code, text, err) = sbw(&replay);
            assert_eq!(code, 0, "{err}");
            assert!(text.contains(" 0 decode errors"), "{text}");
        }
    }
}

/// `chugh2018`'s torque loop fails the preflight at one sample of delay
/// (issue 15); `--force` runs it anyway, says so and records it.
#[test]
fn forced_preflight_is_announced_and_recorded() {
    let out = tmp("forced.mcap");
    let args = [
        "run",
        "--preset",
        "chugh2018",
        "--controller",
        "torque",
        "--duration",
        "0.2",
    ];
    let (code, _, err) = sbw(&args);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("refusing to enable the drive"), "{err}");
    let mut forced = args.to_vec();
    forced.extend(["--force", "--out", out.to_str().unwrap()]);
    let (code, stdout, err) = sbw(&forced);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("preflight FORCED"), "{stdout}");
    let bytes = std::fs::read(&out).unwrap();
    let has = |needle: &[u8]| bytes.windows(needle.len()).any(|w| w == needle);
    assert!(
        has(b"forced: ") && has(b"L_o_M"),
        "no forced preflight in the log"
    );
}

#[test]
fn bad_arguments_and_missing_interfaces_are_clear_errors() {
    for (args, want) in [
        (
            vec!["run", "--bus", "can0"],
            "expected `virtual` or `socketcan:IFACE`",
        ),
        (vec!["run", "--bus", "socketcan:"], "interface name"),
        (vec!["run", "--duration", "0"], "--duration"),
        (
            vec!["run", "--motor", "odrive", "--node-id", "64"],
            "--node-id 64",
        ),
        (
            vec!["run", "--out", "x.csv", "--duration", "1"],
            "logs to .mcap",
        ),
        (
            vec!["run", "--canlog", "x.trc", "--duration", "1"],
            "x.trc: --canlog writes .log (candump), .asc or .blf (Vector)",
        ),
        (
            vec!["run", "--bus", "socketcan:sbwnope0", "--duration", "1"],
            "socketcan:sbwnope0: cannot open",
        ),
        (
            vec!["run", "--bring-up-timeout-ms", "0", "--duration", "1"],
            "--bring-up-timeout-ms must be in 1..=60000 ms, got 0",
        ),
        (
            vec!["run", "--feedback-timeout-periods", "0", "--duration", "1"],
            "--feedback-timeout-periods must be in 1..=10000, got 0",
        ),
        (
            vec!["run", "--max-rate", "-1", "--duration", "1"],
            "--max-rate must be in (0, 10000] rad/s",
        ),
        (
            vec![
                "virtual-wheel",
                "--bus",
                "socketcan:vcan0",
                "--watchdog-ms",
                "0",
            ],
            "--watchdog-ms must be in 1..=60000 ms, got 0",
        ),
        (
            vec!["virtual-wheel", "--bus", "virtual"],
            "runs on socketcan:IFACE",
        ),
        (
            vec![
                "virtual-wheel",
                "--bus",
                "socketcan:sbwnope0",
                "--duration",
                "1",
            ],
            "socketcan:sbwnope0 (drive): cannot open",
        ),
    ] {
        let (code, _, err) = sbw(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(want),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}
