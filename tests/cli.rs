//! The `sbw` binary as a user runs it: exit codes and messages.

mod cli_support;

use cli_support::run as sbw;

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let path = cli_support::scratch("cli", name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn demo_compares_the_three_controllers() {
    let dir = std::env::temp_dir().join(format!("sbw-cli-demo-{}", std::process::id()));
    let (code, out, err) = sbw(&[
        "demo",
        "--duration",
        "10",
        "--out-dir",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "stderr: {err}");
    for row in ["open ", "torque ", "position "] {
        let line = out
            .lines()
            .find(|l| l.starts_with(row))
            .unwrap_or_else(|| panic!("no {row} row: {out}"));
        // Every controller is bounded on the defaults and reports finite deviations.
        assert!(line.contains(" yes "), "{line}");
        assert!(!line.contains("NaN"), "{line}");
    }
    for c in ["open", "torque", "position"] {
        let log = dir.join(format!("demo-{c}.mcap"));
        assert!(
            std::fs::metadata(&log)
                .map(|m| m.len() > 1000)
                .unwrap_or(false),
            "{}",
            log.display()
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn params_show_round_trips_through_check() {
    let (code, text, _) = sbw(&["params", "show"]);
    assert_eq!(code, 0);
    let path = temp_file("start.toml", &text);
    let (code, out, err) = sbw(&["params", "check", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.ends_with(": ok\n"), "{out}");
}

#[test]
fn bad_parameter_file_names_file_and_field() {
    let (_, text, _) = sbw(&["params", "show", "--preset", "start"]);
    let bad = text.replace("j_mot = 0.0045", "j_mot = -0.0045");
    assert_ne!(bad, text, "the start preset's j_mot line moved");
    let path = temp_file("neg.toml", &bad);
    let (code, _, err) = sbw(&["params", "check", path.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(
        err.contains("neg.toml") && err.contains("`j_mot` must be > 0"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn unknown_key_and_missing_file_are_errors() {
    let (_, text, _) = sbw(&["params", "show"]);
    let path = temp_file("typo.toml", &text.replace("c_arm", "c_armm"));
    let (code, _, err) = sbw(&["params", "check", path.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("c_armm"), "{err}");
    let (code, _, err) = sbw(&["params", "check", "/nonexistent/sbw.toml"]);
    assert_eq!(code, 1);
    assert!(err.contains("/nonexistent/sbw.toml"), "{err}");
}

#[test]
fn bad_arguments_are_usage_errors() {
    let (code, _, err) = sbw(&["demo", "--preset", "nope"]);
    assert_eq!(code, 1);
    assert!(err.contains("unknown preset `nope`"), "{err}");
    let (code, _, err) = sbw(&["demo", "--duration", "-1"]);
    assert_eq!(code, 1);
    assert!(err.contains("--duration"), "{err}");
    let (code, _, _) = sbw(&["demo", "--frobnicate"]);
    assert_eq!(code, 2);
}

#[test]
fn simulate_rejects_values_naming_the_option() {
    for (args, message) in [
        (
            &["--duration", "0"][..],
            "--duration must be in [0.001, 3600], got 0",
        ),
        (&["--delay", "2"], "--delay must be 0 or 1, got 2"),
        (
            &["--oversampling", "0"],
            "--oversampling must be in 1..=1000, got 0",
        ),
        (
            &["--torque-noise", "11"],
            "--torque-noise must be in [0, 10], got 11",
        ),
        (
            &["--controller", "reference", "--c-ref", "-1"],
            "--c-ref must be in [0, 10000], got -1",
        ),
        (
            &["--controller", "reference", "--k-ref", "2000"],
            "--k-ref must be in [0, 1000], got 2000",
        ),
        (
            &["--controller", "motor"],
            "--controller motor is the hands-off motor-excitation test: use --config hands-off",
        ),
        (
            &["--amplitude", "11"],
            "--amplitude must be in [-10, 10], got 11",
        ),
        (&["--f0", "0"], "--f0 must be in [0.001, 200], got 0"),
        (
            &["--excitation", "step", "--f1", "300"],
            "--f1 must be in [0.001, 200], got 300",
        ),
        (
            &["--f0", "5", "--f1", "1"],
            "--f1 (1 Hz) must not be below --f0 (5 Hz)",
        ),
        (
            &["--excitation", "sine", "--hz", "0"],
            "--hz must be in [0.001, 200], got 0",
        ),
    ] {
        let mut all = vec!["simulate"];
        all.extend_from_slice(args);
        let (code, _, err) = sbw(&all);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert_eq!(err.trim(), format!("error: {message}"), "{args:?}");
    }
    // Names outside the choices are clap's errors, listing the choices.
    let (code, _, err) = sbw(&["simulate", "--controller", "open_loop"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("[possible values: open, torque, position, none, reference, motor]"),
        "{err}"
    );
    let (code, _, err) = sbw(&["run", "--controller", "none"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("[possible values: open, torque, position]"),
        "{err}"
    );
}
