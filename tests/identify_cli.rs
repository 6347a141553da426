//! `sbw identify` end to end: `sbw simulate … --out x.mcap` then
//! `sbw identify --log x.mcap --json` recovers the preset's J_mot, b_mot for
//! the three tests (MCAP and CSV, with and without transport delay), and
//! every bad input gives one clear `error:` line, a non-zero exit code and
//! no panic.

mod cli_support;

use std::path::{Path, PathBuf};

use cli_support::output as sbw;
use sbw::core::params::Params;
use serde_json::Value;

fn tmp(name: &str) -> PathBuf {
    cli_support::scratch("identify", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `sbw simulate` with `args` into `name` (on the `start` preset unless
/// `args` name one); panics on failure.
fn simulate(name: &str, args: &[&str]) -> PathBuf {
    let out = tmp(name);
    let mut a = vec!["simulate"];
    if !args.contains(&"--preset") && !args.contains(&"--params") {
        a.extend_from_slice(&["--preset", "start"]);
    }
    a.extend_from_slice(args);
    a.extend_from_slice(&["--out", s(&out)]);
    let o = sbw(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

const PASSIVE: &[&str] = &[
    "--controller",
    "none",
    "--excitation",
    "noise",
    "--f1",
    "40",
    "--amplitude",
    "0.2",
    "--duration",
    "60",
];
const REFERENCE: &[&str] = &[
    "--controller",
    "reference",
    "--c-ref",
    "12",
    "--k-ref",
    "0.2",
    "--excitation",
    "noise",
    "--f1",
    "40",
    "--amplitude",
    "0.1",
    "--duration",
    "60",
];
const MOTOR: &[&str] = &[
    "--controller",
    "motor",
    "--config",
    "hands-off",
    "--excitation",
    "noise",
    "--f1",
    "60",
    "--duration",
    "60",
];

/// `base` (flag/value pairs) with the flags of `extra` replaced or added.
fn args(base: &[&'static str], extra: &[&'static str]) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = base
        .chunks(2)
        .filter(|kv| !extra.contains(&kv[0]))
        .flatten()
        .copied()
        .collect();
    v.extend_from_slice(extra);
    v
}

/// `sbw identify --json`, parsed; panics on failure.
fn identify_json(test: &str, log: &Path, extra: &[&str]) -> Value {
    let mut a = vec!["identify", "--test", test, "--log", s(log), "--json"];
    a.extend_from_slice(extra);
    let o = sbw(&a);
    assert!(
        o.status.success(),
        "{test}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("valid JSON")
}

/// The required JSON keys with sane types, and the true values recovered:
/// within `tol` relative and inside the reported 95 % intervals.
fn check_recovered(v: &Value, j: f64, b: f64, tol: f64) {
    let f = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}: {v}"));
    let ci = |k: &str| -> [f64; 2] {
        let a = v[k].as_array().unwrap_or_else(|| panic!("{k}: {v}"));
        assert_eq!(a.len(), 2, "{k}");
        [a[0].as_f64().unwrap(), a[1].as_f64().unwrap()]
    };
    let (jm, bm, jc, bc) = (f("j_mot"), f("b_mot"), ci("j_mot_ci"), ci("b_mot_ci"));
    let bins = v["bins_used"].as_u64().expect("bins_used");
    println!(
        "J {jm:.5e} [{:.5e}, {:.5e}] true {j:.5e} | b {bm:.5e} [{:.5e}, {:.5e}] true {b:.5e} | {bins} bins",
        jc[0], jc[1], bc[0], bc[1]
    );
    assert!(bins >= 100, "{bins} bins");
    assert!(jc[0] < jm && jm < jc[1] && bc[0] < bm && bm < bc[1]);
    assert!((jm / j - 1.0).abs() < tol, "J {jm} vs {j}");
    assert!((bm / b - 1.0).abs() < tol, "b {bm} vs {b}");
    assert!(jc[0] <= j && j <= jc[1], "J {j} outside {jc:?}");
    assert!(bc[0] <= b && b <= bc[1], "b {b} outside {bc:?}");
}

#[test]
fn round_trip_recovers_the_presets_motor_for_the_three_tests() {
    // The default sensors of `sbw simulate` are the rig's (0.009°, 0.01 Nm
    // quantisation).
    let start = Params::start().plant;
    let chugh = Params::chugh2018().plant;
    let a = simulate(
        "a.mcap",
        &args(PASSIVE, &["--preset", "chugh2018", "--seed", "1"]),
    );
    check_recovered(
        &identify_json("passive", &a, &[]),
        chugh.j_mot,
        chugh.b_mot,
        0.01,
    );
    let b = simulate("b.mcap", &args(REFERENCE, &["--seed", "2"]));
    check_recovered(
        &identify_json("reference", &b, &[]),
        start.j_mot,
        start.b_mot,
        0.01,
    );
    let c = simulate("c.mcap", &args(MOTOR, &["--seed", "3"]));
    check_recovered(
        &identify_json("motor", &c, &[]),
        start.j_mot,
        start.b_mot,
        0.05,
    );
}

#[test]
fn delay_from_the_metadata_and_csv_logs() {
    // One period of transport delay, recorded by `sbw simulate --delay 1`:
    // identify must model it (a period's delay is a phase lag ωT, of the
    // order of the phase b_mot produces in (6)).
    let p = Params::start().plant;
    let b = simulate("b1.csv", &args(REFERENCE, &["--delay", "1", "--seed", "4"]));
    check_recovered(&identify_json("reference", &b, &[]), p.j_mot, p.b_mot, 0.01);
    // Without the delay in the metadata the data give it away.
    let no_delay = rewrite_csv(&b, "b1_no_delay.csv", None, |_, l| {
        (!l.starts_with("# delay_samples:")).then(|| l.to_string())
    });
    fails(
        &id("reference", &no_delay),
        "the command reaches the motor 1 period(s) after it is issued",
    );
    // The same experiment as CSV (passive, with noise on the torque sensor).
    let a = simulate(
        "a.csv",
        &args(PASSIVE, &["--torque-noise", "0.005", "--seed", "5"]),
    );
    check_recovered(&identify_json("passive", &a, &[]), p.j_mot, p.b_mot, 0.01);
}

#[test]
fn text_output_and_retune() {
    let a = simulate("a_text.mcap", &args(PASSIVE, &["--duration", "30"]));
    let o = sbw(&["identify", "--test", "passive", "--log", s(&a), "--retune"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    for want in [
        "J_mot = ",
        "b_mot = ",
        "95 % CI",
        "bins kept",
        "fit residuals: RMS gain",
        "retune: identified J_mot",
        "L_in_M",
        "bandwidth",
    ] {
        assert!(out.contains(want), "missing `{want}` in\n{out}");
    }
    // JSON with --retune: the identified plant in the analysis.
    let v = identify_json("passive", &a, &["--retune"]);
    let j = v["j_mot"].as_f64().unwrap();
    assert_eq!(v["retune"]["params"]["j_mot"].as_f64(), Some(j));
    assert!(v["retune"]["loops"].is_array(), "{}", v["retune"]);
    // --coherence and --nperseg reach the fit.
    let v = identify_json("passive", &a, &["--nperseg", "4096", "--coherence", "0.99"]);
    assert_eq!(v["nperseg"].as_u64(), Some(4096));
    assert_eq!(v["coherence_min"].as_f64(), Some(0.99));
}

/// Run identify, expect failure with `want` in the one-line message.
fn fails(args: &[&str], want: &str) {
    let o = sbw(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success(),
        "{args:?} succeeded: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    assert!(err.contains(want), "{args:?}: `{want}` not in: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{args:?}: {err}"
    );
    assert!(o.stdout.is_empty(), "{args:?}: no result may be printed");
}

fn id<'a>(test: &'a str, log: &'a Path) -> Vec<&'a str> {
    vec!["identify", "--test", test, "--log", s(log), "--json"]
}

#[test]
fn bad_files_are_clear_errors() {
    let missing = tmp("does-not-exist.mcap");
    fails(&id("passive", &missing), "cannot read log");
    let text = tmp("text.mcap");
    std::fs::write(&text, "t,measurement.m_tb\n0,1\n").unwrap();
    fails(&id("passive", &text), "not an MCAP file");
    // A real log cut in half.
    let full = simulate("full.mcap", &args(PASSIVE, &["--duration", "20"]));
    let bytes = std::fs::read(&full).unwrap();
    let half = tmp("half.mcap");
    std::fs::write(&half, &bytes[..bytes.len() / 2]).unwrap();
    fails(&id("passive", &half), "truncated MCAP file");
    // A CSV log cut inside a line.
    let csv = simulate("full.csv", &args(PASSIVE, &["--duration", "10"]));
    let text = std::fs::read_to_string(&csv).unwrap();
    let cut = tmp("cut.csv");
    std::fs::write(&cut, &text[..text.len() / 2 + 3]).unwrap();
    fails(&id("passive", &cut), "cut off");
}

/// Rewrite a CSV log: drop column `drop` (if any), edit the metadata and
/// cells with `edit(line_index, line)`.
fn rewrite_csv(
    src: &Path,
    name: &str,
    drop: Option<&str>,
    edit: impl Fn(usize, &str) -> Option<String>,
) -> PathBuf {
    let text = std::fs::read_to_string(src).unwrap();
    let header = text.lines().find(|l| !l.starts_with('#')).unwrap();
    let col = drop.map(|d| header.split(',').position(|c| c == d).expect("column"));
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let Some(line) = edit(i, line) else { continue };
        let line = match (col, line.starts_with('#')) {
            (Some(c), false) => line
                .split(',')
                .enumerate()
                .filter(|(k, _)| *k != c)
                .map(|(_, x)| x)
                .collect::<Vec<_>>()
                .join(","),
            _ => line,
        };
        out.push_str(&line);
        out.push('\n');
    }
    let path = tmp(name);
    std::fs::write(&path, out).unwrap();
    path
}

#[test]
fn bad_contents_are_clear_errors() {
    let a = simulate("a_bad.csv", &args(PASSIVE, &["--duration", "20"]));
    // Missing channel.
    let no_theta = rewrite_csv(&a, "no_theta.csv", Some("measurement.theta_mot"), |_, l| {
        Some(l.to_string())
    });
    fails(
        &id("passive", &no_theta),
        "no channel /measurement.theta_mot",
    );
    // NaN in the data.
    let first_row = std::fs::read_to_string(&a)
        .unwrap()
        .lines()
        .position(|l| !l.starts_with('#'))
        .unwrap()
        + 1;
    let nan = rewrite_csv(&a, "nan.csv", None, |i, l| {
        Some(if i == first_row + 1234 {
            // theta_mot is the first signal column.
            let mut c: Vec<&str> = l.split(',').collect();
            c[1] = "NaN";
            c.join(",")
        } else {
            l.to_string()
        })
    });
    fails(
        &id("passive", &nan),
        "channel /measurement.theta_mot has a non-finite value (NaN or infinite) at sample 1234",
    );
    // Too short for one Welch segment (5 s = 5000 samples < 8192).
    let short = simulate("short.mcap", &args(PASSIVE, &["--duration", "5"]));
    fails(&id("passive", &short), "log too short: 5000 samples");
    // Excitation too weak: a driver so gentle that the torque sensor's
    // 0.01 Nm quantisation swallows it.
    let weak = simulate(
        "weak.mcap",
        &args(PASSIVE, &["--amplitude", "1e-4", "--duration", "20"]),
    );
    fails(&id("passive", &weak), "excitation too weak to identify");
    // A gate nothing passes.
    fails(
        &[&id("passive", &a)[..], &["--coherence", "1.0"]].concat(),
        "excitation too weak to identify",
    );
}

#[test]
fn wrong_test_for_the_log_is_refused() {
    let b = simulate("b_wrong.mcap", &args(REFERENCE, &["--duration", "20"]));
    let a = simulate("a_wrong.mcap", &args(PASSIVE, &["--duration", "20"]));
    // Passive test where the motor was active: the metadata say so …
    fails(
        &id("passive", &b),
        "wrong test for this log: --test passive needs a run with controller `none`",
    );
    // … and without the metadata the data do.
    let b_csv = simulate("b_wrong.csv", &args(REFERENCE, &["--duration", "20"]));
    let anon = rewrite_csv(&b_csv, "b_anon.csv", None, |_, l| {
        (!l.starts_with("# controller:")).then(|| l.to_string())
    });
    fails(&id("passive", &anon), "the motor was active");
    fails(&id("motor", &a), "needs a run with controller `motor`");
    fails(
        &id("reference", &a),
        "needs a run with controller `reference`",
    );
    // A reference log without its law's constants.
    let no_c = rewrite_csv(&b_csv, "b_no_c.csv", None, |_, l| {
        (!l.starts_with("# c_ref:")).then(|| l.to_string())
    });
    fails(&id("reference", &no_c), "needs the known law's c_ref");
    // A drive-clipped run.
    let sat = simulate(
        "c_sat.mcap",
        &args(MOTOR, &["--amplitude", "6", "--duration", "20"]),
    );
    fails(&id("motor", &sat), "the drive limited the motor torque");
}
