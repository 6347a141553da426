//! The host C test of the C ABI: this file is the committed generator of
//! its vectors and its driver.
//!
//! 1. Record a measurement sequence (a steering motion with sensor noise,
//!    a NaN torque sample that latches a fault, a reset) and a schedule of
//!    switches, and step sbw-core's **Rust API** over it: every command of
//!    every controller (open loop, torque, position, switchable; f32 and
//!    f64) and every status of the limit-cycle monitor, as exact bit
//!    patterns, into `vectors.txt`.
//! 2. Compile `tests/c/test_sbw.c` with gcc against `include/sbw.h` and
//!    the host `libsbw_ffi.a` this `cargo test` built, run it on the file:
//!    it steps the same objects through the C ABI and requires every
//!    command to be bit-identical, then checks every error code on bad
//!    input.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use sbw_core::control::{
    Controller, Haptic, Kind, LimitCycleConfig, LimitCycleMonitor, Limits, Measurement, OpenLoop,
    PositionControl, TorqueControl,
};
use sbw_core::params::Params;
use sbw_core::rng::SplitMix64;
use sbw_core::Real;

const N: usize = 3000;
const TS: f64 = 1e-3;
/// The sample whose torque reading is NaN (a broken sensor): every
/// controller latches `M_tb` / non-finite and ramps to zero.
const FAULT_AT: usize = 2700;
/// `reset` of every object.
const RESET_AT: usize = 2900;
/// The switchable controller's schedule: (sample, kind), the kind as its
/// `SbwKind` code. The last one comes after the fault: refused.
const SWITCHES: [(usize, u32); 4] = [(800, 2), (1600, 0), (2200, 1), (2750, 2)];
const INITIAL: Kind = Kind::Torque;

fn kind(code: u32) -> Kind {
    [Kind::OpenLoop, Kind::Torque, Kind::Position][code as usize]
}

/// One row of inputs, in f64 (the f32 objects get the f64 value rounded
/// to nearest, `as f32`, as C's `(float)` conversion does).
struct Row {
    theta: f64,
    m_tb: f64,
    /// Inputs of the limit-cycle monitor: a slow steering torque, then a
    /// 100 Hz ±7.5 Nm square wave on the command (a limit cycle).
    lc_u: f64,
    lc_m_tb: f64,
}

fn sequence() -> Vec<Row> {
    let mut rng = SplitMix64::new(18);
    let tau = 2.0 * core::f64::consts::PI;
    (0..N)
        .map(|k| {
            let t = k as f64 * TS;
            let theta =
                0.4 * (tau * 0.8 * t).sin() + 0.02 * (tau * 17.0 * t).sin() + 1e-4 * rng.normal();
            let mut m_tb = 1.5 * (tau * 0.8 * t + 0.7).sin() + 0.05 * rng.normal();
            if k == FAULT_AT {
                m_tb = f64::NAN;
            }
            let slow = 5.0 * (tau * 2.0 * t).sin();
            let lc_u = if (1500..2000).contains(&k) {
                if (k / 5) % 2 == 0 {
                    7.5
                } else {
                    -7.5
                }
            } else {
                slow
            };
            Row {
                theta,
                m_tb,
                lc_u,
                lc_m_tb: slow,
            }
        })
        .collect()
}

/// Expected outputs of one scalar type: per sample the commands of open
/// loop, torque, position, switchable, the switch status (0 or
/// `SBW_STATUS_FAULT_LATCHED` = 17; 0 where there is no switch) and the
/// monitor's status.
fn expected<T: Real>(
    rows: &[Row],
    cast: impl Fn(f64) -> T,
    bits: impl Fn(T) -> u64,
) -> Vec<[u64; 6]> {
    let p = Params::rig();
    let l = Limits::default();
    let mut ol = OpenLoop::<T>::try_new(&p, &l).unwrap();
    let mut tq = TorqueControl::<T>::try_new(&p, &l).unwrap();
    let mut pos = PositionControl::<T>::try_new(&p, &l).unwrap();
    let mut sw = Haptic::<T>::try_new(&p, &l, INITIAL).unwrap();
    let mut lc = LimitCycleMonitor::<T>::new(&LimitCycleConfig::default(), p.ts).unwrap();
    rows.iter()
        .enumerate()
        .map(|(k, r)| {
            if k == RESET_AT {
                ol.reset();
                tq.reset();
                pos.reset();
                sw.reset();
                lc.reset();
            }
            let m = Measurement::new(cast(r.theta), cast(r.m_tb));
            let mut switch_status = 0;
            if let Some(&(_, code)) = SWITCHES.iter().find(|(at, _)| *at == k) {
                if sw.switch_to(kind(code), &m).is_err() {
                    switch_status = 17;
                }
            }
            let lc_status = match lc.observe(cast(r.lc_u), cast(r.lc_m_tb)) {
                None => 0,
                Some(_) => 17,
            };
            [
                bits(ol.step(&m)),
                bits(tq.step(&m)),
                bits(pos.step(&m)),
                bits(sw.step(&m)),
                switch_status,
                lc_status,
            ]
        })
        .collect()
}

/// `vectors.txt`: a header with the schedule, then one row per sample.
fn write_vectors(path: &Path) {
    let rows = sequence();
    let e32 = expected::<f32>(&rows, |x| x as f32, |x| u64::from(x.to_bits()));
    let e64 = expected::<f64>(&rows, |x| x, f64::to_bits);
    // The sequence must exercise what it claims to: a latched fault, a
    // refused switch, a limit cycle, commands away from zero.
    assert!(e32.iter().any(|r| r[4] == 17) && e32.iter().any(|r| r[5] == 17));
    assert!(e32[..FAULT_AT]
        .iter()
        .any(|r| f32::from_bits(r[1] as u32).abs() > 0.5));
    let mut s = String::new();
    writeln!(s, "n {N} reset {RESET_AT} initial {}", INITIAL as u32).unwrap();
    writeln!(s, "switches {}", SWITCHES.len()).unwrap();
    for (at, code) in SWITCHES {
        writeln!(s, "{at} {code}").unwrap();
    }
    for (k, r) in rows.iter().enumerate() {
        // Inputs: f64 bit patterns (the C side rounds to float itself).
        write!(
            s,
            "{:016x} {:016x} {:016x} {:016x}",
            r.theta.to_bits(),
            r.m_tb.to_bits(),
            r.lc_u.to_bits(),
            r.lc_m_tb.to_bits()
        )
        .unwrap();
        for v in &e32[k][..4] {
            write!(s, " {v:08x}").unwrap();
        }
        write!(s, " {} {}", e32[k][4], e32[k][5]).unwrap();
        for v in &e64[k][..4] {
            write!(s, " {v:016x}").unwrap();
        }
        writeln!(s, " {} {}", e64[k][4], e64[k][5]).unwrap();
    }
    std::fs::write(path, s).unwrap();
}

/// The host `libsbw_ffi.a` this `cargo test` built: cargo compiles the
/// lib's `staticlib` crate type beside the rlib the test links, in
/// `target/<profile>/deps/libsbw_ffi-<hash>.a` (not copied up to
/// `target/<profile>`); the newest one is this build's.
fn static_lib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    std::fs::read_dir(deps)
        .unwrap()
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            name.starts_with("libsbw_ffi-") && name.ends_with(".a")
        })
        .max_by_key(|p| p.metadata().and_then(|m| m.modified()).ok())
        .expect("no libsbw_ffi-*.a in the deps directory: cargo builds it with the test")
}

#[test]
fn c_program_matches_the_rust_api_bit_for_bit_and_checks_every_error_code() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sbw-ffi-c");
    std::fs::create_dir_all(&tmp).unwrap();
    let vectors = tmp.join("vectors.txt");
    write_vectors(&vectors);

    let lib = static_lib();
    let exe = tmp.join("test_sbw");
    let gcc = Command::new("gcc")
        .args([
            "-std=c11",
            "-O1",
            "-Wall",
            "-Wextra",
            "-Wpedantic",
            "-Werror",
            "-DSBW_F64",
        ])
        .arg("-I")
        .arg(crate_dir.join("include"))
        .arg(crate_dir.join("tests/c/test_sbw.c"))
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&exe)
        .output()
        .expect("gcc not found: the host C test needs gcc on PATH");
    assert!(
        gcc.status.success(),
        "gcc failed:\n{}",
        String::from_utf8_lossy(&gcc.stderr)
    );

    let run = Command::new(&exe).arg(&vectors).output().unwrap();
    let out = String::from_utf8_lossy(&run.stdout);
    let err = String::from_utf8_lossy(&run.stderr);
    println!("{out}{err}");
    assert!(run.status.success(), "the C test failed:\n{out}{err}");
    // Every sample of 10 objects compared, plus the error cases.
    assert!(
        out.contains(&format!("bit-identical: {} commands", 10 * N)),
        "{out}"
    );
    assert!(out.contains("error codes: all"), "{out}");
}
